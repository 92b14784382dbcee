//! TRC writer: a [`Take`]'s markers out as a `.trc` file (Motion Analysis / OpenSim marker trajectories).
//!
//! What it writes: `PathFileType 4 (X/Y/Z)`, the header keys OpenSim reads (`DataRate`, `CameraRate`,
//! `NumFrames`, `NumMarkers`, `Units`, `OrigDataRate`, `OrigDataStartFrame`, `OrigNumFrames`), the label and
//! coordinate rows, a blank line, then one tab-separated row per frame: frame number (`first_frame + f`),
//! time (`f / frame_rate`, 6 decimals) and three coordinates per marker, an empty cell at a gap (as Mokka
//! and OpenSim write them). Lines end with LF.
//!
//! Units and axes: the source's unit when it is a length unit TRC knows (`mm`, `cm`, `m`, `in`, `ft`),
//! else mm. TRC states no up axis; OpenSim's is +Y, so coordinates are written +Y up, except for a take read
//! from TRC, which gets back the axes it was read with. Each coordinate is printed with the fewest decimals
//! that read back to the same f32 metres, so TRC → TRC gives the same take back.
//!
//! A take without markers but with a skeleton gets its joints' world positions (forward kinematics) as
//! markers named after the joints. What it refuses: a take with neither ([`Error::Unsupported`]), array
//! sizes that do not fit the counts, a frame rate that is not positive ([`Error::Invalid`]).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::take::{Format, UpAxis};
use crate::{Error, Result, Take};

/// Writes the take as a TRC file at `path`, atomically.
pub fn write(take: &Take, path: &Path) -> Result<()> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let text = to_string(take, &name).map_err(|e| match e {
        Error::Unsupported { message, .. } => Error::Unsupported { file: path.to_path_buf(), message },
        other => other,
    })?;
    crate::write::atomic_write(path, text.as_bytes())
}

/// Labels and per-frame positions (metres, +Y up, NaN at gaps) of what the TRC file will hold.
fn points(take: &Take) -> Result<(Vec<String>, Vec<[f32; 3]>)> {
    if let Some(m) = &take.markers {
        let n = m.count();
        let (positions, residuals, _) = m.lengths();
        if positions != take.frames * n || residuals != take.frames * n {
            return Err(Error::Invalid(format!(
                "{}: markers hold {positions} positions and {residuals} residuals, {} frames x {n} markers needs {}",
                take.source.file_name,
                take.frames,
                take.frames * n
            )));
        }
        let gaps = m.positions().zip(m.residuals()).map(|(p, r)| if r < 0.0 { [f32::NAN; 3] } else { p });
        return Ok((m.labels.clone(), gaps.collect()));
    }
    let Some(s) = &take.skeleton else {
        return Err(Error::Unsupported {
            file: PathBuf::from(&take.source.file_name),
            message: "TRC holds marker trajectories; this take has no markers and no skeleton".into(),
        });
    };
    let nj = s.joints.len();
    if s.translations.len() != take.frames * nj || s.rotations.len() != take.frames * nj {
        return Err(Error::Invalid(format!(
            "{}: skeleton holds fewer frames than the take",
            take.source.file_name
        )));
    }
    let mut positions = Vec::with_capacity(take.frames * nj);
    for f in 0..take.frames {
        positions.extend(s.world_positions(f).iter().map(|p| [p.x as f32, p.y as f32, p.z as f32]));
    }
    Ok((s.joints.iter().map(|j| j.name.clone()).collect(), positions))
}

/// One label cell: tabs and line ends would break the row, so they become spaces.
fn cell(label: &str) -> String {
    label.replace(['\t', '\r', '\n'], " ").trim().to_string()
}

/// The fewest decimals of `v` (source units) that read back, times `mpu`, to the f32 `metres` (the f64
/// shortest form when no fixed form up to 12 decimals does).
fn push_coordinate(out: &mut String, v: f64, mpu: f64, metres: f32) {
    for d in 0..=12 {
        let fixed = format!("{v:.d$}");
        if fixed.parse::<f64>().is_ok_and(|x| (x * mpu) as f32 == metres) {
            let t =
                if fixed.contains('.') { fixed.trim_end_matches('0').trim_end_matches('.') } else { &fixed };
            out.push_str(if t == "-0" { "0" } else { t });
            return;
        }
    }
    let _ = write!(out, "{v}");
}

/// The take as TRC text; `file_name` goes on the first line.
pub fn to_string(take: &Take, file_name: &str) -> Result<String> {
    if !(take.frame_rate.is_finite() && take.frame_rate > 0.0) {
        return Err(Error::Invalid(format!(
            "{}: frame rate {} is not positive",
            take.source.file_name, take.frame_rate
        )));
    }
    let (labels, positions) = points(take)?;
    let n = labels.len();
    let (unit, mpu) = match crate::read::trc::metres_per_unit(&take.source.unit) {
        Some(m) => (take.source.unit.as_str(), m),
        None => ("mm", 0.001),
    };
    let axis = if take.source.format == Format::Trc { take.source.up_axis } else { UpAxis::Y };
    let rate = take.frame_rate;
    let mut out = String::with_capacity(64 + take.frames * (16 + n * 30));
    let _ = writeln!(out, "PathFileType\t4\t(X/Y/Z)\t{}", cell(file_name));
    out.push_str("DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n");
    let _ = writeln!(
        out,
        "{rate}\t{rate}\t{}\t{n}\t{unit}\t{rate}\t{}\t{}",
        take.frames, take.first_frame, take.frames
    );
    out.push_str("Frame#\tTime");
    for l in &labels {
        let _ = write!(out, "\t{}\t\t", cell(l));
    }
    out.push_str("\n\t");
    for k in 1..=n {
        let _ = write!(out, "\tX{k}\tY{k}\tZ{k}");
    }
    out.push_str("\n\n");
    for f in 0..take.frames {
        let _ = write!(out, "{}\t{:.6}", take.first_frame + f as i64, f as f64 / rate);
        for p in &positions[f * n..(f + 1) * n] {
            if p.iter().all(|v| v.is_finite()) {
                // The axis change only permutes and negates, so each source coordinate is one f32 metre value.
                for c in axis.from_y_up(p.map(f64::from)) {
                    out.push('\t');
                    push_coordinate(&mut out, c / mpu, mpu, c as f32);
                }
            } else {
                out.push_str("\t\t\t");
            }
        }
        out.push('\n');
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trc_round_trip_is_exact_with_gaps() {
        let text = "PathFileType\t4\t(X/Y/Z)\tt.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n120\t120\t2\t2\tmm\nFrame#\tTime\tA\t\t\tB c\t\t\nX1\tY1\tZ1\tX2\tY2\tZ2\n\n5\t0\t617.24762\t-1055.27502\t0.1\t\t\t\n6\t0.008333\t1\t2\t3\t4\t5\t6\n";
        let t = crate::read::trc::read(Path::new("t.trc"), text.as_bytes()).unwrap();
        let out = to_string(&t, "u.trc").unwrap();
        let back = crate::read::trc::read(Path::new("u.trc"), out.as_bytes()).unwrap();
        assert_eq!(back.markers.as_ref().unwrap().labels, ["A", "B c"]);
        let (a, b) = (t.markers.as_ref().unwrap(), back.markers.as_ref().unwrap());
        assert!(a.residuals().eq(b.residuals()));
        for (p, q) in a.positions().zip(b.positions()) {
            assert!(p.iter().zip(&q).all(|(x, y)| x == y || (x.is_nan() && y.is_nan())), "{p:?} {q:?}");
        }
        assert_eq!((back.first_frame, back.frame_rate, back.frames), (5, 120.0, 2));
        // Few digits: no more than the f32 metres carry, and an empty cell at the gap.
        assert!(out.contains("\t617.24764\t-1055.275\t0.1\t\t\t\n"), "{out}");
        assert!(back.warnings.is_empty(), "{:?}", back.warnings);
    }
}
