//! Synthetic Take pieces shared by the whole-file tests, `benches/gltf_write.rs` and
//! `examples/usd_speed.rs` (included with `#[path]`): a [`Source`], an empty [`Take`] around it, a joint
//! with named end sites, and the frame-major loops that fill a [`Skeleton`] and a [`Markers`] block from a
//! per-sample function. The motion itself (what each sample is) stays with each caller; this file only
//! spares the literals and the loops, and knows nothing of any reader or writer.
#![allow(dead_code)] // each includer uses its own part of it

use mocapseg::Take;
use mocapseg::take::{EndSite, Format, Joint, Markers, Skeleton, Source, UpAxis};
use nalgebra::{UnitQuaternion, Vector3};

/// A source in metres, +Y up, first frame 1, without C3D metadata; callers change what their case needs
/// with struct update syntax (`Source { unit: "cm".into(), ..source(..) }`).
pub fn source(format: Format, file_name: &str, rate: f64) -> Source {
    Source {
        format,
        file_name: file_name.into(),
        unit: "m".into(),
        metres_per_unit: 1.0,
        unit_origin: "file".into(),
        up_axis: UpAxis::Y,
        frame_rate: rate,
        first_frame: 1,
        processor: None,
        software: None,
        storage: None,
        point_scale: None,
    }
}

/// A take of `frames` frames at the source's rate and first frame, with no skeleton, markers, events,
/// analog channels, parameters or warnings.
pub fn empty_take(source: Source, frames: usize) -> Take {
    Take {
        frame_rate: source.frame_rate,
        frames,
        first_frame: source.first_frame,
        skeleton: None,
        markers: None,
        events: Vec::new(),
        analog: None,
        source,
        parameters: Vec::new(),
        warnings: Vec::new(),
    }
}

/// A joint without channels; its end sites are named (`named: true`).
pub fn joint(name: &str, parent: Option<usize>, offset: [f64; 3], end_sites: &[(&str, [f64; 3])]) -> Joint {
    Joint {
        name: name.into(),
        parent,
        offset: Vector3::from(offset),
        channels: Vec::new(),
        end_sites: end_sites
            .iter()
            .map(|(n, o)| EndSite { name: (*n).into(), offset: Vector3::from(*o), named: true })
            .collect(),
    }
}

/// A skeleton of `joints` over `frames` frames; `pose(frame, joint index, joint)` gives that joint's local
/// translation and rotation at that frame (called frame by frame, joints in order).
pub fn skeleton(
    joints: Vec<Joint>,
    frames: usize,
    mut pose: impl FnMut(usize, usize, &Joint) -> (Vector3<f64>, UnitQuaternion<f64>),
) -> Skeleton {
    let mut translations = Vec::with_capacity(frames * joints.len());
    let mut rotations = Vec::with_capacity(frames * joints.len());
    for f in 0..frames {
        for (j, joint) in joints.iter().enumerate() {
            let (t, r) = pose(f, j, joint);
            translations.push(t);
            rotations.push(r);
        }
    }
    Skeleton { joints, translations, rotations }
}

/// Markers with `labels` over `frames` frames, no descriptions, zero camera masks; `sample(frame, marker)`
/// gives a position and residual, or `None` for a gap (NaN position, residual -1), called frame by frame,
/// markers in order.
pub fn markers(
    labels: Vec<String>,
    frames: usize,
    mut sample: impl FnMut(usize, usize) -> Option<([f32; 3], f32)>,
) -> Markers {
    let count = labels.len();
    let mut positions = Vec::with_capacity(frames * count);
    let mut residuals = Vec::with_capacity(frames * count);
    for f in 0..frames {
        for m in 0..count {
            let (p, r) = sample(f, m).unwrap_or(([f32::NAN; 3], -1.0));
            positions.push(p);
            residuals.push(r);
        }
    }
    Markers::new(labels, vec![String::new(); count], positions, residuals, vec![0; frames * count])
}
