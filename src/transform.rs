//! Whole-take transforms a user asks for on the command line: a uniform scale, a different up axis for the
//! source, and resampling to another frame rate. Each keeps the Take's guarantees (metres, +Y up, unit
//! quaternions, gaps as gaps) and records what it did in the source metadata, so writers stay unaware.

use nalgebra::{UnitQuaternion, Vector3};

use crate::take::{FloatSamples, Markers, Samples, Skeleton, Take, UpAxis};
use crate::{Error, Result};

/// Multiplies every length in the take by `factor` (offsets, translations, marker positions).
pub fn scale(take: &mut Take, factor: f64) -> Result<()> {
    if !(factor.is_finite() && factor > 0.0) {
        return Err(Error::Invalid(format!("--scale must be a positive number, got {factor}")));
    }
    if let Some(s) = &mut take.skeleton {
        for j in &mut s.joints {
            j.offset *= factor;
            for e in &mut j.end_sites {
                e.offset *= factor;
            }
        }
        for t in &mut s.translations {
            *t *= factor;
        }
    }
    if let Some(m) = &mut take.markers {
        let f = factor as f32;
        for p in &mut m.float_mut().positions {
            for c in p.iter_mut() {
                *c *= f;
            }
        }
    }
    take.source.metres_per_unit *= factor;
    Ok(())
}

/// Re-reads the take as if its source had `up` as its up axis (for files that state it wrongly or not at
/// all). The reader already turned the source's stated axis to +Y up; this undoes that and applies `up`.
pub fn set_source_up(take: &mut Take, up: UpAxis) {
    let from = take.source.up_axis;
    if from == up {
        return;
    }
    let fix = |v: [f64; 3]| up.to_y_up(from.from_y_up(v));
    let fix_vec = |v: &Vector3<f64>| Vector3::from(fix([v.x, v.y, v.z]));
    if let Some(s) = &mut take.skeleton {
        // A change of basis R: positions p -> R p, rotations q -> R q R^-1.
        let r = basis_rotation(from, up);
        for j in &mut s.joints {
            j.offset = fix_vec(&j.offset);
            for e in &mut j.end_sites {
                e.offset = fix_vec(&e.offset);
            }
        }
        for t in &mut s.translations {
            *t = fix_vec(t);
        }
        for q in &mut s.rotations {
            *q = r * *q * r.inverse();
        }
    }
    if let Some(m) = &mut take.markers {
        for p in &mut m.float_mut().positions {
            let v = fix([p[0] as f64, p[1] as f64, p[2] as f64]);
            *p = [v[0] as f32, v[1] as f32, v[2] as f32];
        }
    }
    take.source.up_axis = up;
}

/// The rotation that maps vectors read with up axis `from` onto vectors read with up axis `to`.
fn basis_rotation(from: UpAxis, to: UpAxis) -> UnitQuaternion<f64> {
    match (from, to) {
        (UpAxis::Y, UpAxis::Z) => {
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -std::f64::consts::FRAC_PI_2)
        }
        (UpAxis::Z, UpAxis::Y) => {
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2)
        }
        _ => UnitQuaternion::identity(),
    }
}

/// Resamples the take to `fps` frames per second: translations and marker positions linearly, rotations
/// by slerp; a resampled marker sample is valid only where both source samples around it are valid.
/// Analog data is left at its own rate; events keep their times.
pub fn resample(take: &mut Take, fps: f64) -> Result<()> {
    if !(fps.is_finite() && fps > 0.0) {
        return Err(Error::Invalid(format!("--fps must be a positive number, got {fps}")));
    }
    if take.frames == 0 || (fps - take.frame_rate).abs() < 1e-9 {
        take.frame_rate = fps;
        return Ok(());
    }
    let duration = take.duration();
    let new_frames = (duration * fps + 1e-9).floor() as usize + 1;
    // Bound the output: a resample may not blow the take up beyond a sane size.
    let per_frame =
        take.skeleton.as_ref().map_or(0, |s| s.joints.len()) + take.markers.as_ref().map_or(0, |m| m.count());
    if new_frames.saturating_mul(per_frame.max(1)) > 500_000_000 {
        return Err(Error::Invalid(format!(
            "--fps {fps} would make {new_frames} frames of {per_frame} joints/markers: too large"
        )));
    }
    let old_rate = take.frame_rate;
    let old_frames = take.frames;
    // For each new frame: the source frame below it and the weight of the one above.
    let samples: Vec<(usize, f64)> = (0..new_frames)
        .map(|f| {
            let x = (f as f64 / fps * old_rate).min((old_frames - 1) as f64);
            let i = (x.floor() as usize).min(old_frames - 1);
            (i, x - i as f64)
        })
        .collect();
    if let Some(s) = &mut take.skeleton {
        resample_skeleton(s, old_frames, &samples);
    }
    if let Some(m) = &mut take.markers {
        resample_markers(m, old_frames, &samples);
    }
    take.frames = new_frames;
    take.frame_rate = fps;
    Ok(())
}

fn resample_skeleton(s: &mut Skeleton, old_frames: usize, samples: &[(usize, f64)]) {
    let n = s.joints.len();
    let mut translations = Vec::with_capacity(samples.len() * n);
    let mut rotations = Vec::with_capacity(samples.len() * n);
    for &(i, w) in samples {
        let k = (i + 1).min(old_frames - 1);
        for j in 0..n {
            let (a, b) = (i * n + j, k * n + j);
            translations.push(s.translations[a].lerp(&s.translations[b], w));
            let (qa, qb) = (s.rotations[a], s.rotations[b]);
            rotations.push(qa.try_slerp(&qb, w, 1e-12).unwrap_or(qa));
        }
    }
    s.translations = translations;
    s.rotations = rotations;
}

fn resample_markers(m: &mut Markers, old_frames: usize, samples: &[(usize, f64)]) {
    let n = m.count();
    let mut positions = Vec::with_capacity(samples.len() * n);
    let mut residuals = Vec::with_capacity(samples.len() * n);
    let mut masks = Vec::with_capacity(samples.len() * n);
    for &(i, w) in samples {
        let k = if w > 0.0 { (i + 1).min(old_frames - 1) } else { i };
        for j in 0..n {
            let (a, b) = (i * n + j, k * n + j);
            let valid = m.residual(a) >= 0.0 && m.residual(b) >= 0.0;
            if valid {
                let (pa, pb) = (m.position(a), m.position(b));
                let wf = w as f32;
                positions.push([0, 1, 2].map(|c| pa[c] + (pb[c] - pa[c]) * wf));
                residuals.push(m.residual(a) + (m.residual(b) - m.residual(a)) * wf);
            } else {
                positions.push([f32::NAN; 3]);
                residuals.push(-1.0);
            }
            masks.push(m.camera_mask(a));
        }
    }
    m.samples = Samples::float(FloatSamples { positions, residuals, camera_masks: masks });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::take::{Format, Joint, Source};

    fn take_with_markers(frames: usize, rate: f64) -> Take {
        let mut positions = Vec::new();
        let mut residuals = Vec::new();
        for f in 0..frames {
            positions.push([f as f32, 2.0 * f as f32, 0.5]);
            residuals.push(if f == 3 { -1.0 } else { 0.5 });
        }
        Take {
            frame_rate: rate,
            frames,
            first_frame: 1,
            skeleton: None,
            markers: Some(Markers::new(
                vec!["A".into()],
                vec![String::new()],
                positions,
                residuals,
                vec![0; frames],
            )),
            events: vec![],
            analog: None,
            source: source(),
            parameters: vec![],
            warnings: vec![],
        }
    }

    fn source() -> Source {
        Source {
            format: Format::C3d,
            file_name: "t.c3d".into(),
            unit: "m".into(),
            metres_per_unit: 1.0,
            unit_origin: "file".into(),
            up_axis: UpAxis::Y,
            frame_rate: 10.0,
            first_frame: 1,
            processor: None,
            software: None,
            storage: None,
            point_scale: None,
        }
    }

    #[test]
    fn resample_doubles_frames_and_interpolates_with_gaps() {
        let mut t = take_with_markers(6, 10.0);
        resample(&mut t, 20.0).unwrap();
        assert_eq!(t.frames, 11);
        let m = t.markers.as_ref().unwrap();
        // new frame 3 sits halfway between old frames 1 and 2
        assert!((m.position(3)[0] - 1.5).abs() < 1e-6);
        assert!((m.position(3)[1] - 3.0).abs() < 1e-6);
        // old frame 3 is a gap: new frames 5 (2.5), 6 (3.0) and 7 (3.5) touch it
        for f in [5, 6, 7] {
            assert!(!m.valid(f, 0), "frame {f} should be a gap");
        }
        assert!(m.valid(4, 0) && m.valid(8, 0));
    }

    #[test]
    fn scale_multiplies_lengths_and_metadata() {
        let mut t = take_with_markers(2, 10.0);
        scale(&mut t, 0.5).unwrap();
        assert_eq!(t.markers.as_ref().unwrap().position(1), [0.5, 1.0, 0.25]);
        assert_eq!(t.source.metres_per_unit, 0.5);
        assert!(scale(&mut t, -1.0).is_err());
    }

    #[test]
    fn up_axis_change_keeps_world_positions_consistent() {
        let rot = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.7);
        let mut t = take_with_markers(1, 10.0);
        t.markers = None;
        t.skeleton = Some(Skeleton {
            joints: vec![
                Joint {
                    name: "root".into(),
                    parent: None,
                    offset: Vector3::new(0.0, 1.0, 0.0),
                    channels: vec![],
                    end_sites: vec![],
                },
                Joint {
                    name: "child".into(),
                    parent: Some(0),
                    offset: Vector3::new(0.3, 0.0, 0.2),
                    channels: vec![],
                    end_sites: vec![],
                },
            ],
            translations: vec![Vector3::new(0.1, 1.0, 0.2), Vector3::new(0.3, 0.0, 0.2)],
            rotations: vec![rot, rot],
        });
        let before = t.skeleton.as_ref().unwrap().world_positions(0);
        set_source_up(&mut t, UpAxis::Z);
        let after = t.skeleton.as_ref().unwrap().world_positions(0);
        for (b, a) in before.iter().zip(&after) {
            let expect = UpAxis::Z.to_y_up(UpAxis::Y.from_y_up([b.x, b.y, b.z]));
            for c in 0..3 {
                assert!((a[c] - expect[c]).abs() < 1e-12, "{a:?} vs {expect:?}");
            }
        }
    }
}
