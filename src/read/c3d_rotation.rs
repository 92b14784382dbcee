//! C3D `ROTATION` group (the rotation extension Theia3D and Visual3D write): per-segment 4×4 transforms,
//! read into the Take as a [`Skeleton`].
//!
//! The layout, as ezc3d reads it: `ROTATION:DATA_START` is the first block of its own data section,
//! `ROTATION:USED` the number of segments, `ROTATION:LABELS` their names (`pelvis_4X4`, ...), `RATE` and
//! `RATIO` its rate (the point rate times `RATIO`). Per frame and segment: 16 floats, the matrix column by
//! column (so the translation is floats 12-14, in `POINT:UNITS`), then a reliability float, negative (and
//! the matrix NaN) where the segment was not tracked. Each matrix maps the segment's frame to the lab.
//!
//! How the Take is filled: one joint per segment, named without its `_4X4` suffix. Parents come from
//! Theia3D's segment names (pelvis → thighs → shanks → feet → toes; pelvis → torso → clavicles → upper
//! arms → lower arms → hands; torso → neck → head; all under `worldbody`); a segment with another name hangs
//! off `worldbody` when the file has one, else it is a root. A joint's local transform is its parent's
//! world transform, as the skeleton rebuilds it, inverted times its own matrix: so at every frame where a
//! segment is tracked its world transform is its matrix, even where its parent is untracked (held); its
//! offset is its local translation at the first frame where both are tracked; at an untracked frame it
//! keeps the last tracked local transform (before the first, the first; a warning says how many). World transforms are converted to metres and +Y up with the points' unit and up axis; the
//! segment's own axes are kept (the world rotation is the lab-to-Take rotation times the file's).
//!
//! What it leaves as a warning (the rest of the file reads): integer storage, a `RATIO` other than 1, a
//! data section that ends before the take's last frame (checked against the file's length before anything
//! is allocated).

use std::collections::HashMap;

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use crate::read::c3d::{BLOCK, Layout, MAX_COUNT, find, numbers, strings};
use crate::take::{Joint, ParameterGroup, Skeleton, Take, UpAxis};

/// Floats per segment per frame: the 4×4 matrix and the reliability.
const FLOATS: usize = 17;

/// Where the rotation data lies and how much of it to read.
#[derive(Debug, Clone)]
pub struct Located {
    pub offset: usize,
    pub bytes: usize,
    pub frames: usize,
    pub labels: Vec<String>,
}

/// Finds the rotation data from the parameters: `Ok(None)` when the file has none, `Err(warning)` when it
/// has some this reader leaves.
pub fn locate(groups: &[ParameterGroup], l: &Layout, file_len: usize) -> Result<Option<Located>, String> {
    let Some(used) = find(groups, "ROTATION", "USED").and_then(|p| numbers(p).first().copied()) else {
        return Ok(None);
    };
    if used.is_nan() || used > MAX_COUNT as f64 {
        // With no frames the data section bounds nothing, so the count itself must be bounded: a float
        // ROTATION:USED of 3e7 made 30 million joints (32 s, 10 GB; fuzz finding 10).
        return Err(format!(
            "ROTATION:USED {used} is not a segment count (at most {MAX_COUNT}, the 16-bit limit): rotations not read"
        ));
    }
    let used = used as usize;
    if used == 0 {
        return Ok(None);
    }
    if l.frames == 0 {
        // No frame to read a rotation from, so no pose to give the segments: a skeleton of only names
        // (and, past the labels, invented ones; fuzz finding 12 named 32,277 from a 2-KB file) is not made.
        return Err(format!("ROTATION: {used} segments but the take has no frames: rotations not read"));
    }
    let Some(start) = find(groups, "ROTATION", "DATA_START").and_then(|p| numbers(p).first().copied()) else {
        return Err("ROTATION:USED without ROTATION:DATA_START: rotations not read".into());
    };
    let ratio = find(groups, "ROTATION", "RATIO").and_then(|p| numbers(p).first().copied()).unwrap_or(1.0);
    if ratio != 1.0 {
        return Err(format!("ROTATION:RATIO {ratio}: only rotations at the point rate are read"));
    }
    if !l.float {
        return Err("ROTATION data in integer storage is not read".into());
    }
    let offset = (start.max(1.0) as usize - 1).saturating_mul(BLOCK);
    let per_frame = used * FLOATS * 4;
    let fit = file_len.saturating_sub(offset) / per_frame;
    if fit < l.frames {
        return Err(format!(
            "ROTATION data from block {start} holds {fit} of the take's {} frames before the end of the file: rotations not read",
            l.frames
        ));
    }
    let frames = l.frames;
    let mut labels = find(groups, "ROTATION", "LABELS").map(strings).unwrap_or_default();
    labels.resize_with(used, String::new);
    for (k, s) in labels.iter_mut().enumerate() {
        let t = s.trim();
        let t = t.strip_suffix("_4X4").or_else(|| t.strip_suffix("_4x4")).unwrap_or(t);
        *s = if t.is_empty() { format!("segment_{}", k + 1) } else { t.to_string() };
    }
    Ok(Some(Located { offset, bytes: frames * per_frame, frames, labels }))
}

/// Theia3D's parent of a segment, by name.
fn theia_parent(name: &str) -> Option<&'static str> {
    let n = name.to_ascii_lowercase();
    let side = |s: &str| n.strip_prefix("l_").or_else(|| n.strip_prefix("r_")).is_some_and(|r| r == s);
    let pre = n.get(..2).unwrap_or("");
    let sided = |parent: &'static str| -> Option<&'static str> {
        Some(match (pre, parent) {
            ("l_", "thigh") => "l_thigh",
            ("r_", "thigh") => "r_thigh",
            ("l_", "shank") => "l_shank",
            ("r_", "shank") => "r_shank",
            ("l_", "foot") => "l_foot",
            ("r_", "foot") => "r_foot",
            ("l_", "clavicle") => "l_clavicle",
            ("r_", "clavicle") => "r_clavicle",
            ("l_", "uarm") => "l_uarm",
            ("r_", "uarm") => "r_uarm",
            ("l_", "larm") => "l_larm",
            ("r_", "larm") => "r_larm",
            _ => return None,
        })
    };
    match n.as_str() {
        "pelvis" => Some("worldbody"),
        "torso" => Some("pelvis"),
        "neck" => Some("torso"),
        "head" => Some("neck"),
        _ if side("thigh") => Some("pelvis"),
        _ if side("shank") => sided("thigh"),
        _ if side("foot") => sided("shank"),
        _ if side("toes") => sided("foot"),
        _ if side("clavicle") => Some("torso"),
        _ if side("uarm") => sided("clavicle"),
        _ if side("larm") => sided("uarm"),
        _ if side("hand") => sided("larm"),
        _ => None,
    }
}

/// Decodes the rotation data (`data`: the bytes at `located.offset`) into `take.skeleton`.
pub fn attach(take: &mut Take, located: &Located, data: &[u8], decode: impl Fn([u8; 4]) -> f32) {
    let n = located.labels.len();
    let frames = located.frames.min(take.frames);
    let mpu = take.source.metres_per_unit;
    let up = take.source.up_axis;
    let to_y = |v: Vector3<f64>| Vector3::from(up.to_y_up([v.x, v.y, v.z]));
    // The lab-to-Take rotation: +Z up becomes +Y up.
    let lab = match up {
        UpAxis::Y => UnitQuaternion::identity(),
        UpAxis::Z => UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -std::f64::consts::FRAC_PI_2),
    };
    // World transforms (rotation, metres), None where untracked.
    let mut world: Vec<Option<(UnitQuaternion<f64>, Vector3<f64>)>> = Vec::with_capacity(frames * n);
    let mut not_rotations = 0usize;
    for f in 0..frames {
        for k in 0..n {
            let at = (f * n + k) * FLOATS * 4;
            let v: [f64; FLOATS] = std::array::from_fn(|i| {
                data.get(at + 4 * i..at + 4 * i + 4)
                    .map_or(f64::NAN, |b| decode([b[0], b[1], b[2], b[3]]) as f64)
            });
            let ok = v[16] >= 0.0 && v[..16].iter().all(|x| x.is_finite());
            let m = Matrix3::new(v[0], v[4], v[8], v[1], v[5], v[9], v[2], v[6], v[10]);
            // Only a matrix near a rotation is made one: nalgebra's iteration never ends on some others
            // (a zero matrix, huge entries), and such a sample is no rotation anyway.
            let rotation =
                ok && (m.transpose() * m - Matrix3::identity()).norm() < 0.1 && m.determinant() > 0.0;
            not_rotations += usize::from(ok && !rotation);
            world.push(rotation.then(|| {
                let r = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(&m));
                (lab * r, to_y(Vector3::new(v[12], v[13], v[14]) * mpu))
            }));
        }
    }
    // Parents by Theia3D's names; joints in topological order.
    let index: HashMap<String, usize> =
        located.labels.iter().enumerate().map(|(i, s)| (s.to_ascii_lowercase(), i)).collect();
    let root = index.get("worldbody").copied();
    let parent_of: Vec<Option<usize>> = (0..n)
        .map(|k| match theia_parent(&located.labels[k]).and_then(|p| index.get(p).copied()) {
            Some(p) if p != k => Some(p),
            _ if Some(k) != root => root,
            _ => None,
        })
        .collect();
    let mut order: Vec<usize> = Vec::with_capacity(n);
    let mut placed = vec![false; n];
    while order.len() < n {
        let before = order.len();
        for k in 0..n {
            if !placed[k] && parent_of[k].is_none_or(|p| placed[p]) {
                placed[k] = true;
                order.push(k);
            }
        }
        if order.len() == before {
            // A cycle (names that point at each other): the rest become roots.
            for (k, done) in placed.iter_mut().enumerate() {
                if !*done {
                    *done = true;
                    order.push(k);
                }
            }
        }
    }
    let mut joint_of = vec![0usize; n];
    for (j, &k) in order.iter().enumerate() {
        joint_of[k] = j;
    }
    let parent_joint = |k: usize| -> Option<usize> {
        parent_of[k].filter(|&p| joint_of[p] < joint_of[k]).map(|p| joint_of[p])
    };
    let mut translations = vec![Vector3::zeros(); take.frames * n];
    let mut rotations = vec![UnitQuaternion::identity(); take.frames * n];
    // Each segment's world transform as the skeleton rebuilds it (its parent's rebuilt world times its
    // local), by segment and frame, filled in topological order. A tracked segment's local is taken against
    // its parent's rebuilt world, not the parent's matrix: so its world is its own matrix even where the
    // parent is untracked and held (issue 25: Theia's pelvis is untracked at frames 336-337 where the
    // upper body is tracked, and a local against the pelvis's held pose put r_hand 9.7 mm from its matrix).
    let mut rebuilt: Vec<(UnitQuaternion<f64>, Vector3<f64>)> =
        vec![(UnitQuaternion::identity(), Vector3::zeros()); take.frames * n];
    let mut joints = Vec::with_capacity(n);
    let mut held = 0usize;
    for (j, &k) in order.iter().enumerate() {
        let p = parent_joint(k).map(|pj| order[pj]);
        let local_of = |c: (UnitQuaternion<f64>, Vector3<f64>),
                        pw: Option<(UnitQuaternion<f64>, Vector3<f64>)>| {
            match pw {
                None => c,
                Some((pr, pt)) => {
                    let inv = pr.inverse();
                    (inv * c.0, inv * (c.1 - pt))
                }
            }
        };
        // The offset: the local translation at the first frame where the segment and its parent are both
        // tracked (against the parent's own matrix), else where the segment is.
        let both = (0..frames).find_map(|f| {
            let c = world[f * n + k]?;
            match p {
                None => Some(c),
                Some(p) => world[f * n + p].map(|pw| local_of(c, Some(pw))),
            }
        });
        let parent_world =
            |rebuilt: &[(UnitQuaternion<f64>, Vector3<f64>)], f: usize| p.map(|p| rebuilt[f * n + p]);
        let first =
            (0..frames).find_map(|f| world[f * n + k].map(|c| local_of(c, parent_world(&rebuilt, f))));
        let mut last = first.unwrap_or((UnitQuaternion::identity(), Vector3::zeros()));
        for f in 0..take.frames {
            let pw = parent_world(&rebuilt, f);
            match world.get(f * n + k).copied().flatten() {
                Some(c) => last = local_of(c, pw),
                None => held += 1,
            }
            translations[f * n + j] = last.1;
            rotations[f * n + j] = last.0;
            rebuilt[f * n + k] = match pw {
                None => last,
                Some((pr, pt)) => (pr * last.0, pt + pr * last.1),
            };
        }
        joints.push(Joint {
            name: located.labels[k].clone(),
            parent: parent_joint(k),
            offset: both.or(first).map_or(Vector3::zeros(), |t| t.1),
            channels: Vec::new(),
            end_sites: Vec::new(),
        });
    }
    take.warnings.push(format!(
        "ROTATION: {n} segments read as a skeleton (parents from Theia3D's segment names){}",
        if held > 0 {
            format!("; {held} untracked segment-frames keep the nearest tracked pose")
        } else {
            String::new()
        }
    ));
    if not_rotations > 0 {
        take.warnings.push(format!(
            "ROTATION: {not_rotations} segment-frames hold a matrix that is not a rotation (not orthonormal, or \
             a reflection): read as untracked"
        ));
    }
    take.skeleton = Some(Skeleton { joints, translations, rotations });
}
