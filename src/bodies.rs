//! Rigid bodies: what the seed segments one at a time ("markers belonging to the same rigid part of the
//! body should be segmented identically in time"), and the per-frame marker trajectories a cost needs.
//!
//! - From a [`Skeleton`](crate::take::Skeleton) ([`skeleton_bodies`]): every joint with at least one child
//!   joint or end site is a body; its "markers" are its children, expressed relative to the joint and in
//!   the joint's parent's frame (the child's local translation, animated where the file animates it,
//!   rotated by the joint's local rotation), so what a segment models is that joint's rotation alone.
//! - From [`Markers`] ([`marker_bodies`]): a marker set ([`MarkerSet`], JSON; presets
//!   in `presets/`), or, without one, automatic grouping of markers whose pairwise distances stay nearly
//!   constant ([`auto_marker_set`]). Positions are expressed relative to the body's joint centre, found by
//!   a least-squares sphere fit in a frame attached to the parent body.
//!
//! What it does not do: no segmentation, no file reading.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::Take;
use crate::take::Markers;

/// One rigid body of a take.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidBody {
    pub name: String,
    /// Index of the parent body in the same list.
    pub parent: Option<usize>,
    /// Names of the body's markers (skeleton: child joints and end sites).
    pub marker_names: Vec<String>,
    /// Skeleton: the joint this body is; markers: `None`.
    pub joint: Option<usize>,
    /// Markers: the take's marker indices, in `marker_names` order; skeleton: empty.
    pub markers: Vec<usize>,
}

/// Per-frame positions of a body's markers, relative to its joint centre, in its parent's frame where it
/// has one. Frame-major: `positions[frame * markers + marker]`. A gap is `valid == false` (position NaN).
#[derive(Debug, Clone, PartialEq)]
pub struct BodyTrajectories {
    pub frames: usize,
    pub markers: usize,
    pub positions: Vec<[f64; 3]>,
    pub valid: Vec<bool>,
}

impl BodyTrajectories {
    /// Trajectories with every sample valid.
    pub fn from_positions(frames: usize, markers: usize, positions: Vec<[f64; 3]>) -> BodyTrajectories {
        let valid = positions.iter().map(|p| p.iter().all(|v| v.is_finite())).collect();
        BodyTrajectories { frames, markers, positions, valid }
    }

    /// Position of a marker at a frame, if valid.
    #[inline]
    pub fn get(&self, frame: usize, marker: usize) -> Option<[f64; 3]> {
        let i = frame * self.markers + marker;
        if *self.valid.get(i)? { self.positions.get(i).copied() } else { None }
    }
}

/// The skeleton's bodies: every joint with a child joint or end site.
pub fn skeleton_bodies(take: &Take) -> Vec<(RigidBody, BodyTrajectories)> {
    let Some(sk) = take.skeleton.as_ref() else { return Vec::new() };
    let nj = sk.joints.len();
    let frames = take.frames.min(sk.rotations.len().min(sk.translations.len()).checked_div(nj).unwrap_or(0));
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); nj];
    for (j, joint) in sk.joints.iter().enumerate() {
        if let Some(p) = joint.parent.filter(|&p| p < j) {
            children[p].push(j);
        }
    }
    let mut body_of = vec![None; nj];
    let mut out = Vec::new();
    for (j, joint) in sk.joints.iter().enumerate() {
        let kids = &children[j];
        let m = kids.len() + joint.end_sites.len();
        if m == 0 {
            continue;
        }
        let mut marker_names: Vec<String> = kids.iter().map(|&k| sk.joints[k].name.clone()).collect();
        marker_names.extend(joint.end_sites.iter().map(|e| e.name.clone()));
        let mut positions = Vec::with_capacity(frames * m);
        for f in 0..frames {
            let r = sk.rotations[sk.index(f, j)];
            for &k in kids {
                let t = sk.translations[sk.index(f, k)];
                positions.push((r * t).into());
            }
            for e in &joint.end_sites {
                positions.push((r * e.offset).into());
            }
        }
        // The parent body: the nearest ancestor that is a body (every ancestor has a child, so the parent).
        let parent = joint.parent.and_then(|p| body_of.get(p).copied().flatten());
        body_of[j] = Some(out.len());
        out.push((
            RigidBody { name: joint.name.clone(), parent, marker_names, joint: Some(j), markers: Vec::new() },
            BodyTrajectories::from_positions(frames, m, positions),
        ));
    }
    out
}

/// A marker set: which markers make up which rigid body (the `--bodies FILE` JSON; schema in
/// `schemas/bodies.schema.json`). Marker names match case-insensitively and ignoring a subject prefix
/// ("A22:LASI" is LASI).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MarkerSet {
    /// The marker set's name ("Plug-in Gait full body").
    pub name: String,
    /// Bodies, a parent before its children.
    pub bodies: Vec<BodySpec>,
}

/// One body of a [`MarkerSet`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    pub name: String,
    /// The parent body's name, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parent: Option<String>,
    /// The body's markers; those absent from a take are skipped (a body with none is dropped).
    pub markers: Vec<String>,
}

impl MarkerSet {
    /// Parses a marker-set JSON document.
    pub fn from_json(path: &std::path::Path, text: &str) -> crate::Result<MarkerSet> {
        serde_json::from_str(text).map_err(|e| crate::Error::at_line(path, e.line(), e.to_string()))
    }

    /// The Plug-in Gait full-body preset shipped in `presets/plug-in-gait.json`.
    pub fn plug_in_gait() -> MarkerSet {
        serde_json::from_str(include_str!("../presets/plug-in-gait.json"))
            .unwrap_or(MarkerSet { name: "Plug-in Gait full body".into(), bodies: Vec::new() })
    }
}

/// A marker label without its subject prefix, upper-cased: "A22:lasi" → "LASI".
pub fn marker_key(label: &str) -> String {
    label.rsplit(':').next().unwrap_or(label).trim().to_ascii_uppercase()
}

fn marker_pos(m: &Markers, frame: usize, i: usize) -> Option<Vector3<f64>> {
    let k = m.index(frame, i);
    let p = m.positions.get(k)?;
    let ok = m.residuals.get(k).is_some_and(|r| *r >= 0.0) && p.iter().all(|v| v.is_finite());
    ok.then(|| Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64))
}

/// Default tolerance of [`auto_marker_set`]: the standard deviation of a pair's distance over the take,
/// metres (10 mm: skin-mounted markers on one segment move a few mm relative to each other).
pub const AUTO_TOLERANCE: f64 = 0.010;

/// Groups markers whose pairwise distances stay nearly constant: complete-linkage agglomeration (two
/// groups merge only if every cross pair's distance has a standard deviation below `tolerance`, over the
/// frames where both markers are valid, with at least 10 such frames). Complete rather than single
/// linkage, so that a marker near a joint (constant distance to both neighbours) cannot chain two
/// segments into one. Groups of one marker are kept (they rotate about nothing and cost nothing).
pub fn auto_marker_set(markers: &Markers, frames: usize, tolerance: f64) -> MarkerSet {
    let m = markers.count();
    let mut sd = vec![f64::INFINITY; m * m];
    for i in 0..m {
        for j in i + 1..m {
            let (mut n, mut s1, mut s2) = (0usize, 0.0, 0.0);
            for f in 0..frames {
                if let (Some(a), Some(b)) = (marker_pos(markers, f, i), marker_pos(markers, f, j)) {
                    let d = (a - b).norm();
                    n += 1;
                    s1 += d;
                    s2 += d * d;
                }
            }
            if n >= 10 {
                let mean = s1 / n as f64;
                let v = (s2 / n as f64 - mean * mean).max(0.0).sqrt();
                sd[i * m + j] = v;
                sd[j * m + i] = v;
            }
        }
    }
    let mut groups: Vec<Vec<usize>> = (0..m).map(|i| vec![i]).collect();
    loop {
        let mut best = (f64::INFINITY, 0, 0);
        for x in 0..groups.len() {
            for y in x + 1..groups.len() {
                let link = groups[x]
                    .iter()
                    .flat_map(|&i| groups[y].iter().map(move |&j| (i, j)))
                    .map(|(i, j)| sd[i * m + j])
                    .fold(0.0, f64::max);
                if link < best.0 {
                    best = (link, x, y);
                }
            }
        }
        if best.0.is_nan() || best.0 >= tolerance {
            break;
        }
        let merged = groups.remove(best.2);
        groups[best.1].extend(merged);
    }
    groups.sort_by_key(|g| std::cmp::Reverse(g.len()));
    MarkerSet {
        name: format!("automatic (distance sd < {} mm)", tolerance * 1000.0),
        bodies: groups
            .iter()
            .enumerate()
            .map(|(k, g)| BodySpec {
                name: format!("group{}", k + 1),
                parent: None,
                markers: g.iter().map(|&i| markers.labels[i].clone()).collect(),
            })
            .collect(),
    }
}

/// Least-squares rigid fit (Kabsch): `R, t` with `cur ≈ R·reference + t` over the pairs given.
fn kabsch(pairs: &[(Vector3<f64>, Vector3<f64>)]) -> Option<(Matrix3<f64>, Vector3<f64>)> {
    if pairs.len() < 3 {
        return None;
    }
    let n = pairs.len() as f64;
    let cr = pairs.iter().map(|p| p.0).sum::<Vector3<f64>>() / n;
    let cc = pairs.iter().map(|p| p.1).sum::<Vector3<f64>>() / n;
    let mut h = Matrix3::zeros();
    for (r, c) in pairs {
        h += (c - cc) * (r - cr).transpose();
    }
    let svd = h.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let mut d = Matrix3::identity();
    if (u * vt).determinant() < 0.0 {
        d[(2, 2)] = -1.0;
    }
    let r = u * d * vt;
    Some((r, cc - r * cr))
}

/// Least-squares centre of concentric spheres: points `x` of marker `i` satisfy `|x - c| = r_i`;
/// linearised as `|x|² = 2 x·c + d_i`. `None` when the motion does not determine the centre.
pub fn sphere_centre(points: &[Vec<Vector3<f64>>]) -> Option<Vector3<f64>> {
    let m = points.len();
    let rows: usize = points.iter().map(Vec::len).sum();
    if rows < 4 + m {
        return None;
    }
    let mut a = nalgebra::DMatrix::zeros(rows, 3 + m);
    let mut y = nalgebra::DVector::zeros(rows);
    let mut r = 0;
    for (i, pts) in points.iter().enumerate() {
        for x in pts {
            a[(r, 0)] = 2.0 * x.x;
            a[(r, 1)] = 2.0 * x.y;
            a[(r, 2)] = 2.0 * x.z;
            a[(r, 3 + i)] = 1.0;
            y[r] = x.norm_squared();
            r += 1;
        }
    }
    let svd = a.svd(true, true);
    let smax = svd.singular_values.max();
    let smin = svd.singular_values.min();
    if smin.is_nan() || smin <= 1e-9 * smax {
        return None;
    }
    let sol = svd.solve(&y, 1e-12).ok()?;
    Some(Vector3::new(sol[0], sol[1], sol[2]))
}

/// A rigid frame per take frame for a body from its markers (Kabsch against its first complete frame).
fn body_frames(markers: &Markers, frames: usize, idx: &[usize]) -> Vec<Option<(Matrix3<f64>, Vector3<f64>)>> {
    let reference =
        (0..frames).find_map(|f| idx.iter().map(|&i| marker_pos(markers, f, i)).collect::<Option<Vec<_>>>());
    let Some(reference) = reference else { return vec![None; frames] };
    (0..frames)
        .map(|f| {
            let pairs: Vec<_> = idx
                .iter()
                .zip(&reference)
                .filter_map(|(&i, r)| marker_pos(markers, f, i).map(|c| (*r, c)))
                .collect();
            kabsch(&pairs)
        })
        .collect()
}

/// The bodies of a marker take under a marker set: each body's markers relative to its joint centre.
/// A body whose parent has at least 3 markers is expressed in the parent's frame (Kabsch), and its joint
/// centre is the sphere centre its markers move on in that frame; other bodies rotate about their own
/// centroid (Kabsch-estimated, so a missing marker does not move it). A frame where the parent's frame is
/// unknown (fewer than 3 parent markers visible) is a gap for the child.
pub fn marker_bodies(take: &Take, set: &MarkerSet) -> Vec<(RigidBody, BodyTrajectories)> {
    let Some(markers) = take.markers.as_ref() else { return Vec::new() };
    let frames = take.frames.min(markers.positions.len() / markers.count().max(1));
    let keys: Vec<String> = markers.labels.iter().map(|l| marker_key(l)).collect();
    let mut specs: Vec<(String, Option<String>, Vec<usize>)> = Vec::new();
    for b in &set.bodies {
        let idx: Vec<usize> = b
            .markers
            .iter()
            .filter_map(|name| {
                let k = marker_key(name);
                keys.iter().position(|x| *x == k)
            })
            .collect();
        if !idx.is_empty() {
            specs.push((b.name.clone(), b.parent.clone(), idx));
        }
    }
    let mut out = Vec::new();
    for (bi, (name, parent, idx)) in specs.iter().enumerate() {
        let parent_i = parent.as_ref().and_then(|p| specs[..bi].iter().position(|s| s.0 == *p));
        let m = idx.len();
        let mut positions = vec![[f64::NAN; 3]; frames * m];
        let mut valid = vec![false; frames * m];
        let parent_frames =
            parent_i.filter(|&p| specs[p].2.len() >= 3).map(|p| body_frames(markers, frames, &specs[p].2));
        match parent_frames {
            Some(pf) => {
                let local = |f: usize, i: usize| -> Option<Vector3<f64>> {
                    let (r, t) = pf[f]?;
                    marker_pos(markers, f, i).map(|x| r.transpose() * (x - t))
                };
                let pts: Vec<Vec<Vector3<f64>>> =
                    idx.iter().map(|&i| (0..frames).filter_map(|f| local(f, i)).collect()).collect();
                let centre = sphere_centre(&pts).unwrap_or_else(|| {
                    let all: Vec<_> = pts.iter().flatten().collect();
                    all.iter().copied().sum::<Vector3<f64>>() / all.len().max(1) as f64
                });
                for f in 0..frames {
                    for (k, &i) in idx.iter().enumerate() {
                        if let Some(x) = local(f, i) {
                            positions[f * m + k] = (x - centre).into();
                            valid[f * m + k] = true;
                        }
                    }
                }
            }
            None => {
                let own = if m >= 3 { body_frames(markers, frames, idx) } else { vec![None; frames] };
                let reference_centroid = (0..frames)
                    .find_map(|f| idx.iter().map(|&i| marker_pos(markers, f, i)).collect::<Option<Vec<_>>>())
                    .map(|r| r.iter().sum::<Vector3<f64>>() / m as f64);
                for f in 0..frames {
                    let centre = match (own[f], reference_centroid) {
                        (Some((r, t)), Some(c)) => Some(r * c + t),
                        _ => {
                            let v: Vec<_> = idx.iter().filter_map(|&i| marker_pos(markers, f, i)).collect();
                            (!v.is_empty()).then(|| v.iter().sum::<Vector3<f64>>() / v.len() as f64)
                        }
                    };
                    let Some(centre) = centre else { continue };
                    for (k, &i) in idx.iter().enumerate() {
                        if let Some(x) = marker_pos(markers, f, i) {
                            positions[f * m + k] = (x - centre).into();
                            valid[f * m + k] = true;
                        }
                    }
                }
            }
        }
        out.push((
            RigidBody {
                name: name.clone(),
                parent: parent_i,
                marker_names: idx.iter().map(|&i| markers.labels[i].clone()).collect(),
                joint: None,
                markers: idx.clone(),
            },
            BodyTrajectories { frames, markers: m, positions, valid },
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::take::{Format, Joint, Skeleton, Source, UpAxis};
    use nalgebra::{Rotation3, Unit, UnitQuaternion};

    fn take_with(skeleton: Option<Skeleton>, markers: Option<Markers>, frames: usize) -> Take {
        Take {
            frame_rate: 120.0,
            frames,
            first_frame: 1,
            skeleton,
            markers,
            events: Vec::new(),
            analog: None,
            source: Source {
                format: Format::Bvh,
                file_name: "synthetic".into(),
                unit: "m".into(),
                metres_per_unit: 1.0,
                unit_origin: "default".into(),
                up_axis: UpAxis::Y,
                frame_rate: 120.0,
                first_frame: 1,
                processor: None,
                software: None,
                storage: None,
                point_scale: None,
            },
            parameters: Vec::new(),
            warnings: Vec::new(),
        }
    }

    fn joint(name: &str, parent: Option<usize>, offset: [f64; 3], end: bool) -> Joint {
        Joint {
            name: name.into(),
            parent,
            offset: offset.into(),
            channels: Vec::new(),
            end_sites: if end {
                vec![crate::take::EndSite {
                    name: format!("{name}_end"),
                    offset: [0.0, -0.2, 0.05].into(),
                    named: false,
                }]
            } else {
                Vec::new()
            },
        }
    }

    #[test]
    fn skeleton_markers_are_children_in_the_parent_frame() {
        // hips -> (spine, leg -> shin[end]); spine[end]. Rotations vary per frame; hips translate.
        let joints = vec![
            joint("hips", None, [0.0, 1.0, 0.0], false),
            joint("spine", Some(0), [0.0, 0.2, 0.0], true),
            joint("leg", Some(0), [0.1, -0.05, 0.0], false),
            joint("shin", Some(2), [0.0, -0.4, 0.02], true),
        ];
        let frames = 5;
        let mut translations = Vec::new();
        let mut rotations = Vec::new();
        for f in 0..frames {
            for (j, jt) in joints.iter().enumerate() {
                let t = if j == 0 { Vector3::new(0.1 * f as f64, 1.0, 0.0) } else { jt.offset };
                translations.push(t);
                let axis = Unit::new_normalize(Vector3::new(1.0 + j as f64, 0.5, -0.3 * f as f64));
                rotations.push(UnitQuaternion::from_axis_angle(&axis, 0.1 * (f + j) as f64));
            }
        }
        let sk = Skeleton { joints, translations, rotations };
        let take = take_with(Some(sk.clone()), None, frames);
        let bodies = skeleton_bodies(&take);
        let names: Vec<&str> = bodies.iter().map(|b| b.0.name.as_str()).collect();
        assert_eq!(names, ["hips", "spine", "leg", "shin"]);
        assert_eq!(bodies[0].0.marker_names, ["spine", "leg"]);
        assert_eq!(bodies[3].0.parent, Some(2));
        for f in 0..frames {
            let world = sk.world_at(f);
            for (body, traj) in &bodies {
                let j = body.joint.unwrap();
                let parent_rot =
                    sk.joints[j].parent.map(|p| world[p].0).unwrap_or_else(UnitQuaternion::identity);
                let kids: Vec<Vector3<f64>> = (0..sk.joints.len())
                    .filter(|&k| sk.joints[k].parent == Some(j))
                    .map(|k| world[k].1.coords)
                    .chain(sk.joints[j].end_sites.iter().map(|e| world[j].1.coords + world[j].0 * e.offset))
                    .collect();
                for (i, world_pos) in kids.iter().enumerate() {
                    let want = parent_rot.inverse() * (world_pos - world[j].1.coords);
                    let got = Vector3::from(traj.get(f, i).unwrap());
                    assert!((got - want).norm() < 1e-12, "{} marker {i} frame {f}", body.name);
                }
            }
        }
    }

    fn markers_from(
        labels: &[&str],
        frames: usize,
        pos: impl Fn(usize, usize) -> Option<Vector3<f64>>,
    ) -> Markers {
        let m = labels.len();
        let mut positions = Vec::new();
        let mut residuals = Vec::new();
        for f in 0..frames {
            for i in 0..m {
                match pos(f, i) {
                    Some(p) => {
                        positions.push([p.x as f32, p.y as f32, p.z as f32]);
                        residuals.push(0.5);
                    }
                    None => {
                        positions.push([f32::NAN; 3]);
                        residuals.push(-1.0);
                    }
                }
            }
        }
        Markers {
            labels: labels.iter().map(|s| s.to_string()).collect(),
            descriptions: vec![String::new(); m],
            positions,
            residuals,
            camera_masks: vec![0; frames * m],
        }
    }

    /// A pelvis moving rigidly and a thigh swinging about a hip centre fixed in the pelvis.
    fn pelvis_and_thigh(frames: usize) -> (Markers, Vector3<f64>, [Vector3<f64>; 2]) {
        let pelvis = [
            Vector3::new(0.12, 0.0, 0.05),
            Vector3::new(-0.12, 0.0, 0.05),
            Vector3::new(0.05, 0.02, -0.1),
            Vector3::new(-0.05, 0.02, -0.1),
        ];
        let hip = Vector3::new(0.08, -0.08, 0.0);
        let thigh = [Vector3::new(0.02, -0.2, 0.05), Vector3::new(0.0, -0.4, 0.03)];
        let labels = ["A22:LASI", "A22:RASI", "a22:lpsi", "A22:RPSI", "A22:LTHI", "A22:LKNE"];
        let m = markers_from(&labels, frames, |f, i| {
            let t = f as f64 / 30.0;
            let pr = Rotation3::from_axis_angle(&Vector3::y_axis(), 0.3 * t)
                * Rotation3::from_axis_angle(&Vector3::x_axis(), 0.1 * t.sin());
            let pt = Vector3::new(t, 0.9, 0.1 * t);
            let tr = Rotation3::from_axis_angle(
                &Unit::new_normalize(Vector3::new(1.0, 0.1, 0.3)),
                0.7 * (2.0 * t).sin(),
            ) * Rotation3::from_axis_angle(&Vector3::z_axis(), 0.3 * (1.3 * t).cos());
            if i == 5 && f % 7 == 3 {
                return None; // a gap
            }
            Some(if i < 4 { pr * pelvis[i] + pt } else { pr * (hip + tr * thigh[i - 4]) + pt })
        });
        (m, hip, thigh)
    }

    #[test]
    fn marker_set_bodies_find_the_hip_centre() {
        let frames = 200;
        let (markers, _hip, thigh) = pelvis_and_thigh(frames);
        let take = take_with(None, Some(markers), frames);
        let bodies = marker_bodies(&take, &MarkerSet::plug_in_gait());
        let names: Vec<&str> = bodies.iter().map(|b| b.0.name.as_str()).collect();
        assert_eq!(names, ["pelvis", "left_thigh"]);
        let (body, traj) = &bodies[1];
        assert_eq!(body.parent, Some(0));
        assert_eq!(body.markers, [4, 5]);
        // Relative to the fitted hip centre, each thigh marker stays at its true distance from the hip.
        for (i, p) in thigh.iter().enumerate() {
            for f in 0..frames {
                match traj.get(f, i) {
                    Some(q) => {
                        assert!((Vector3::from(q).norm() - p.norm()).abs() < 1e-4, "marker {i} frame {f}")
                    }
                    None => assert!(i == 1 && f % 7 == 3),
                }
            }
        }
        assert!(!traj.valid[3 * 2 + 1], "the gap stays a gap");
        // The pelvis, without a parent, rotates about its own centroid.
        let (_, pt) = &bodies[0];
        let c: Vector3<f64> = (0..4).map(|i| Vector3::from(pt.get(0, i).unwrap())).sum();
        assert!(c.norm() < 1e-5);
    }

    #[test]
    fn automatic_grouping_separates_rigid_segments() {
        let frames = 200;
        let (markers, _, _) = pelvis_and_thigh(frames);
        let set = auto_marker_set(&markers, frames, AUTO_TOLERANCE);
        let mut groups: Vec<Vec<String>> = set.bodies.iter().map(|b| b.markers.clone()).collect();
        groups.iter_mut().for_each(|g| g.sort());
        assert_eq!(groups.len(), 2, "{groups:?}");
        assert_eq!(groups[0], ["A22:LASI", "A22:RASI", "A22:RPSI", "a22:lpsi"]);
        assert_eq!(groups[1], ["A22:LKNE", "A22:LTHI"]);
    }

    #[test]
    fn marker_keys_ignore_case_and_subject_prefix() {
        assert_eq!(marker_key("A22:lasi"), "LASI");
        assert_eq!(marker_key("RASI"), "RASI");
        assert_eq!(marker_key("Subj:Sub:c7 "), "C7");
    }
}
