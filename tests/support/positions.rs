//! Expected positions for the USD round trip, from the Take alone: world joint positions by the Take's own
//! forward kinematics (`Skeleton::world_at`), end sites placed from their joint's world transform, and
//! marker positions with `null` for gaps. Shared by `tests/usd_roundtrip.rs` and
//! `examples/take_positions.rs`; it knows nothing of the USD writer except the documented joint order
//! (Take joints, then end sites in joint order when they are included).

use mocapseg::Take;
use serde_json::{Value, json};

/// `{"joints": [frame][joint][3], "markers": [frame][marker] -> [x, y, z] | null}`; each key only when the
/// take has a skeleton or markers.
pub fn expected_json(take: &Take, end_sites: bool) -> Value {
    let mut out = serde_json::Map::new();
    if let Some(s) = &take.skeleton {
        let frames: Vec<Value> = (0..take.frames)
            .map(|f| {
                let world = s.world_at(f);
                let mut points: Vec<Value> = world.iter().map(|(_, p)| json!([p.x, p.y, p.z])).collect();
                if end_sites {
                    for (joint, (r, p)) in s.joints.iter().zip(&world) {
                        for site in &joint.end_sites {
                            let q = p + r * site.offset;
                            points.push(json!([q.x, q.y, q.z]));
                        }
                    }
                }
                Value::Array(points)
            })
            .collect();
        out.insert("joints".into(), Value::Array(frames));
    }
    if let Some(m) = &take.markers {
        let frames: Vec<Value> = (0..take.frames)
            .map(|f| {
                let row = (0..m.count()).map(|k| {
                    let i = m.index(f, k);
                    let p = m.position(i);
                    if m.residual(i) >= 0.0 && p.iter().all(|c| c.is_finite()) {
                        json!([p[0] as f64, p[1] as f64, p[2] as f64])
                    } else {
                        Value::Null
                    }
                });
                Value::Array(row.collect())
            })
            .collect();
        out.insert("markers".into(), Value::Array(frames));
    }
    Value::Object(out)
}

/// The same expectations as float32 arrays, for takes too long for JSON: `joints` is
/// `[frame][joint (then end sites)][3]` and `markers` `[frame][marker][3]` with NaN for a gap, each with
/// its shape; `None` when the take has no skeleton or markers.
#[allow(dead_code)] // used by examples/take_positions.rs, not by every test that includes this module
pub fn expected_arrays(take: &Take, end_sites: bool) -> [Option<(Vec<usize>, Vec<f32>)>; 2] {
    let joints = take.skeleton.as_ref().map(|s| {
        let mut data = Vec::new();
        let mut per_frame = 0;
        for f in 0..take.frames {
            let world = s.world_at(f);
            let start = data.len();
            data.extend(world.iter().flat_map(|(_, p)| [p.x as f32, p.y as f32, p.z as f32]));
            if end_sites {
                for (joint, (r, p)) in s.joints.iter().zip(&world) {
                    for site in &joint.end_sites {
                        let q = p + r * site.offset;
                        data.extend([q.x as f32, q.y as f32, q.z as f32]);
                    }
                }
            }
            per_frame = (data.len() - start) / 3;
        }
        if take.frames == 0 {
            per_frame = s.joints.len()
                + if end_sites { s.joints.iter().map(|j| j.end_sites.len()).sum::<usize>() } else { 0 };
        }
        (vec![take.frames, per_frame, 3], data)
    });
    let markers = take.markers.as_ref().map(|m| {
        let data = (0..take.frames * m.count())
            .flat_map(|i| {
                let p = m.position(i);
                if m.residual(i) >= 0.0 && p.iter().all(|c| c.is_finite()) { p } else { [f32::NAN; 3] }
            })
            .collect();
        (vec![take.frames, m.count(), 3], data)
    });
    [joints, markers]
}

/// A NumPy `.npy` (format 1.0) of little-endian float32 with the given shape.
#[allow(dead_code)]
pub fn npy(shape: &[usize], data: &[f32]) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let tuple = if dims.len() == 1 { format!("({},)", dims[0]) } else { format!("({})", dims.join(", ")) };
    let mut header = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': {tuple}, }}");
    // Magic (6) + version (2) + length (2) + header, padded with spaces to a multiple of 64, ending in \n.
    while !(10 + header.len() + 1).is_multiple_of(64) {
        header.push(' ');
    }
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + data.len() * 4);
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for v in data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}
