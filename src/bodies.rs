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

/// What a body's model measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BodyKind {
    /// Its markers' rotation about a joint centre, in a reference frame (the seed's dynamic model, or
    /// linear interpolation with `--model linear`).
    Rotation,
    /// Where its points go in the world (or in a parent's frame): the constant-acceleration model
    /// (`segment::translation`).
    Translation,
}

/// One rigid body of a take.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidBody {
    pub name: String,
    /// Index of the parent body in the same list.
    pub parent: Option<usize>,
    /// Names of the body's markers (skeleton: child joints, end sites, or axis points).
    pub marker_names: Vec<String>,
    /// Skeleton: the joint this body is; markers: `None`.
    pub joint: Option<usize>,
    /// Markers: the take's marker indices, in `marker_names` order; skeleton: empty.
    pub markers: Vec<usize>,
    /// What its model measures.
    pub kind: BodyKind,
    /// What the positions are measured in: "skeleton" (a joint's children in its parent's frame),
    /// "parent NAME" (that body's frame, about the joint centre), "own" (about the body's own centroid),
    /// "world".
    pub frame: String,
}

/// Something the body builder could not do as asked: a marker a set names that the take lacks, a body it
/// could not build, a body that does not move. `kind` is one of "missing-markers", "unbuilt-body",
/// "unmodellable-body", "excluded-markers".
#[derive(Debug, Clone, PartialEq)]
pub struct BodyWarning {
    pub body: Option<String>,
    pub kind: &'static str,
    pub message: String,
}

/// The bodies of a take and what could not be built.
#[derive(Debug, Clone, Default)]
pub struct Bodies {
    pub bodies: Vec<(RigidBody, BodyTrajectories)>,
    pub warnings: Vec<BodyWarning>,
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

    /// The largest distance any marker gets from its first valid position (metres): 0 for a body that
    /// never moves, `None` for one with no valid sample.
    pub fn motion(&self) -> Option<f64> {
        let mut any = false;
        let mut most = 0.0f64;
        for i in 0..self.markers {
            let mut first = None;
            for f in 0..self.frames {
                if let Some(q) = self.get(f, i) {
                    any = true;
                    let p = *first.get_or_insert(q);
                    let d = ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) + (q[2] - p[2]).powi(2)).sqrt();
                    most = most.max(d);
                }
            }
        }
        any.then_some(most)
    }
}

/// Below this (metres) a point does not move: a joint's child at zero offset, a constant channel.
pub const STILL_METRES: f64 = 1e-6;

/// The skeleton's bodies (see the module docs): every joint with a child joint or end site whose rotation
/// can be seen, plus a translation body for every joint whose translation is animated (the root).
pub fn skeleton_bodies(take: &Take) -> Bodies {
    let Some(sk) = take.skeleton.as_ref() else { return Bodies::default() };
    let nj = sk.joints.len();
    let frames = take.frames.min(sk.rotations.len().min(sk.translations.len()).checked_div(nj).unwrap_or(0));
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); nj];
    for (j, joint) in sk.joints.iter().enumerate() {
        if let Some(p) = joint.parent.filter(|&p| p < j) {
            children[p].push(j);
        }
    }
    // Which joints' translations are animated, and which joints sit at their parent (zero offset).
    let translates: Vec<bool> = (0..nj)
        .map(|j| {
            let t0 = sk.translations.get(j).copied().unwrap_or_default();
            (0..frames).any(|f| (sk.translations[sk.index(f, j)] - t0).norm() > STILL_METRES)
        })
        .collect();
    let at_zero = |j: usize| frames == 0 || sk.translations[j].norm() <= STILL_METRES;
    // A length for axis points: the median non-zero rest offset of the skeleton.
    let mut lengths: Vec<f64> = sk
        .joints
        .iter()
        .map(|j| j.offset.norm())
        .chain(sk.joints.iter().flat_map(|j| j.end_sites.iter().map(|e| e.offset.norm())))
        .filter(|&l| l > STILL_METRES)
        .collect();
    lengths.sort_by(f64::total_cmp);
    let median = lengths.get(lengths.len() / 2).copied().unwrap_or(0.1);
    // The natural size of a joint whose children sit on it: the longest offset met below it through
    // zero-offset children (where its body parts really are).
    let reach = |j: usize| -> f64 {
        let mut best = 0.0f64;
        let mut stack = vec![j];
        while let Some(x) = stack.pop() {
            for e in &sk.joints[x].end_sites {
                best = best.max(e.offset.norm());
            }
            for &k in &children[x] {
                if at_zero(k) && !translates[k] {
                    stack.push(k);
                } else {
                    best = best.max(sk.translations[k].norm());
                }
            }
        }
        if best > STILL_METRES { best } else { median }
    };
    let mut body_of = vec![None; nj];
    let mut out = Bodies::default();
    for (j, joint) in sk.joints.iter().enumerate() {
        let parent = joint.parent.and_then(|p| body_of.get(p).copied().flatten());
        let kids: Vec<usize> =
            children[j].iter().copied().filter(|&k| !translates[k] && !at_zero(k)).collect();
        let ends: Vec<&crate::take::EndSite> =
            joint.end_sites.iter().filter(|e| e.offset.norm() > STILL_METRES).collect();
        let has_children = !children[j].is_empty() || !joint.end_sites.is_empty();
        if has_children {
            let mut marker_names: Vec<String> = kids.iter().map(|&k| sk.joints[k].name.clone()).collect();
            marker_names.extend(ends.iter().map(|e| e.name.clone()));
            // Children that sit on the joint (or slide) do not show its rotation: points on its local axes,
            // at the distance of its body parts, do.
            let axes = marker_names.is_empty();
            let len = if axes { reach(j) } else { 0.0 };
            if axes {
                marker_names = ["x", "y", "z"].iter().map(|a| format!("{} {a} axis", joint.name)).collect();
            }
            let m = marker_names.len();
            let mut positions = Vec::with_capacity(frames * m);
            for f in 0..frames {
                let r = sk.rotations[sk.index(f, j)];
                if axes {
                    for axis in [Vector3::x(), Vector3::y(), Vector3::z()] {
                        positions.push((r * (axis * len)).into());
                    }
                } else {
                    for &k in &kids {
                        positions.push((r * sk.translations[sk.index(f, k)]).into());
                    }
                    for e in &ends {
                        positions.push((r * e.offset).into());
                    }
                }
            }
            body_of[j] = Some(out.bodies.len());
            out.bodies.push((
                RigidBody {
                    name: joint.name.clone(),
                    parent,
                    marker_names,
                    joint: Some(j),
                    markers: Vec::new(),
                    kind: BodyKind::Rotation,
                    frame: "skeleton".into(),
                },
                BodyTrajectories::from_positions(frames, m, positions),
            ));
        }
        if translates[j] {
            // The root's path in the world; a sliding joint's translation in its parent's frame. Both are
            // the joint's local translation (a root's local frame is the world's).
            let positions: Vec<[f64; 3]> =
                (0..frames).map(|f| sk.translations[sk.index(f, j)].into()).collect();
            let frame = match joint.parent {
                None => "world".to_string(),
                Some(p) => format!("parent {}", sk.joints[p].name),
            };
            let own = body_of[j];
            out.bodies.push((
                RigidBody {
                    name: format!("{} translation", joint.name),
                    parent: if joint.parent.is_none() { None } else { own.or(parent) },
                    marker_names: vec![joint.name.clone()],
                    joint: Some(j),
                    markers: Vec::new(),
                    kind: BodyKind::Translation,
                    frame,
                },
                BodyTrajectories::from_positions(frames, 1, positions),
            ));
        }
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
        serde_json::from_str(text).map_err(|e| {
            // serde quotes what it met (an unknown field's name): a control character in it, such as a
            // JSON "\n", would break the one-line message
            let message: String = e
                .to_string()
                .chars()
                .map(|c| if c.is_control() { c.escape_default().to_string() } else { c.to_string() })
                .collect();
            crate::Error::at_line(path, e.line(), message)
        })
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
    let p = m.get_position(k)?;
    let ok = m.get_residual(k).is_some_and(|r| r >= 0.0) && p.iter().all(|v| v.is_finite());
    ok.then(|| Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64))
}

/// Default tolerance of [`auto_marker_set`]: the standard deviation of a pair's distance over the take,
/// metres (10 mm: skin-mounted markers on one segment move a few mm relative to each other).
pub const AUTO_TOLERANCE: f64 = 0.010;

/// How much looser than the grouping tolerance a lone marker's link to a cluster may be for it to join
/// that cluster ("it moves with it") rather than become a point body of its own.
pub const LONE_MARKER_SLACK: f64 = 1.5;

/// Groups markers whose pairwise distances stay nearly constant: complete-linkage agglomeration (two
/// groups merge only if every cross pair's distance has a standard deviation below `tolerance`, over the
/// frames where both markers are valid, with at least 10 such frames). Complete rather than single
/// linkage, so that a marker near a joint (constant distance to both neighbours) cannot chain two
/// segments into one. A marker left alone then joins the cluster it moves with, if its complete link to
/// it is below [`LONE_MARKER_SLACK`] × `tolerance`; otherwise it stays a group of one (a point body, which
/// [`marker_bodies`] models in the world). Only the markers in `usable` take part (model outputs, markers
/// never seen, are left out).
pub fn auto_marker_set(markers: &Markers, frames: usize, tolerance: f64, usable: &[usize]) -> MarkerSet {
    let groups = auto_groups(markers, frames, tolerance, usable);
    MarkerSet {
        name: format!("automatic (distance sd < {} mm)", tolerance * 1000.0),
        bodies: groups
            .into_iter()
            .map(|(name, g)| BodySpec {
                name,
                parent: None,
                markers: g.iter().map(|&i| markers.labels[i].clone()).collect(),
            })
            .collect(),
    }
}

/// The bodies of automatic grouping ([`auto_marker_set`]), built by marker index (labels may repeat:
/// Motion Analysis files carry duplicate virtual markers).
pub fn auto_bodies(take: &Take, tolerance: f64, usable: &[usize]) -> Bodies {
    let Some(markers) = take.markers.as_ref() else { return Bodies::default() };
    let specs = auto_groups(markers, take.frames, tolerance, usable)
        .into_iter()
        .map(|(name, g)| (name, None, g))
        .collect();
    build_marker_bodies(take, specs, Bodies::default())
}

/// The marker indices of [`auto_marker_set`]'s groups, largest first (for gap filling, `crate::fill`).
pub fn auto_marker_groups(
    markers: &Markers,
    frames: usize,
    tolerance: f64,
    usable: &[usize],
) -> Vec<Vec<usize>> {
    auto_groups(markers, frames, tolerance, usable).into_iter().map(|(_, g)| g).collect()
}

/// [`auto_marker_set`]'s groups: (name, marker indices), largest first.
fn auto_groups(
    markers: &Markers,
    frames: usize,
    tolerance: f64,
    usable: &[usize],
) -> Vec<(String, Vec<usize>)> {
    let m = usable.len();
    let mut sd = vec![f64::INFINITY; m * m];
    for x in 0..m {
        for y in x + 1..m {
            let (i, j) = (usable[x], usable[y]);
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
                sd[x * m + y] = v;
                sd[y * m + x] = v;
            }
        }
    }
    let link = |g: &[usize], h: &[usize]| -> f64 {
        g.iter().flat_map(|&i| h.iter().map(move |&j| (i, j))).map(|(i, j)| sd[i * m + j]).fold(0.0, f64::max)
    };
    let mut groups: Vec<Vec<usize>> = (0..m).map(|i| vec![i]).collect();
    loop {
        let mut best = (f64::INFINITY, 0, 0);
        for x in 0..groups.len() {
            for y in x + 1..groups.len() {
                let l = link(&groups[x], &groups[y]);
                if l < best.0 {
                    best = (l, x, y);
                }
            }
        }
        if best.0.is_nan() || best.0 >= tolerance {
            break;
        }
        let merged = groups.remove(best.2);
        groups[best.1].extend(merged);
    }
    // Lone markers join the cluster (of two or more) they move with, when one is close enough.
    let lone: Vec<usize> = (0..groups.len()).filter(|&g| groups[g].len() == 1).collect();
    let mut joins: Vec<(usize, usize)> = Vec::new();
    for &g in &lone {
        let best = (0..groups.len())
            .filter(|&h| groups[h].len() >= 2)
            .map(|h| (link(&groups[g], &groups[h]), h))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((l, h)) = best.filter(|b| b.0 < LONE_MARKER_SLACK * tolerance) {
            let _ = l;
            joins.push((g, h));
        }
    }
    for &(g, h) in &joins {
        let i = groups[g][0];
        groups[h].push(i);
    }
    let joined: Vec<usize> = joins.iter().map(|j| j.0).collect();
    let mut groups: Vec<Vec<usize>> =
        groups.into_iter().enumerate().filter(|(g, _)| !joined.contains(g)).map(|(_, g)| g).collect();
    groups.sort_by_key(|g| std::cmp::Reverse(g.len()));
    let mut names: Vec<String> = Vec::new();
    groups
        .iter()
        .map(|g| {
            // A group is named after what it holds: its canonical part where its markers' names say one
            // (`left thigh`), else its markers (`M001+M002+M003+2`); a lone marker by its own name.
            let mut name = if g.len() == 1 {
                marker_key(&markers.labels[usable[g[0]]]).to_ascii_lowercase()
            } else {
                let labels: Vec<&str> = g.iter().map(|&i| markers.labels[usable[i]].as_str()).collect();
                crate::humanoid::marker_body_name(&labels)
            };
            if names.contains(&name) {
                name = format!("{name} #{}", names.iter().filter(|n| n.starts_with(&name)).count() + 1);
            }
            names.push(name.clone());
            (name, g.iter().map(|&i| usable[i]).collect())
        })
        .collect()
}

/// Whether a C3D point is a model output rather than a marker: listed in the POINT group's ANGLES,
/// FORCES, MOMENTS, POWERS, REACTIONS or SCALARS parameters, or labelled as the Vicon/Nexus convention
/// names such outputs (ending in Angles, Force, Moment or Power, after the subject prefix).
pub fn model_outputs(take: &Take) -> Vec<bool> {
    let Some(markers) = take.markers.as_ref() else { return Vec::new() };
    let mut listed: std::collections::HashSet<String> = std::collections::HashSet::new();
    for g in take.parameters.iter().filter(|g| g.name.eq_ignore_ascii_case("POINT")) {
        for p in &g.parameters {
            let name = p.name.to_ascii_uppercase();
            if !["ANGLES", "FORCES", "MOMENTS", "POWERS", "REACTIONS", "SCALARS"].contains(&name.as_str()) {
                continue;
            }
            if let crate::take::ParameterValue::Char(bytes) = &p.value {
                let width = p.dimensions.first().copied().unwrap_or(bytes.len()).max(1);
                for chunk in bytes.chunks(width) {
                    let label = String::from_utf8_lossy(chunk).trim().to_string();
                    if !label.is_empty() {
                        listed.insert(marker_key(&label));
                    }
                }
            }
        }
    }
    markers
        .labels
        .iter()
        .map(|l| {
            let key = marker_key(l);
            let suffix = ["ANGLES", "ANGLE", "FORCE", "FORCES", "MOMENT", "MOMENTS", "POWER", "POWERS"]
                .iter()
                .any(|s| key.len() > s.len() && key.ends_with(s));
            listed.contains(&key) || suffix
        })
        .collect()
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

/// The bodies of a take under a marker set (see the module docs for the rules). Markers flagged in
/// `excluded` (model outputs) never join a body. Markers a set names that the take lacks, and bodies left
/// without any marker, are reported in the warnings.
pub fn marker_bodies(take: &Take, set: &MarkerSet, excluded: &[bool]) -> Bodies {
    let mut out = Bodies::default();
    let Some(markers) = take.markers.as_ref() else { return out };
    let frames = take.frames.min(markers.sample_count() / markers.count().max(1));
    let keys: Vec<String> = markers.labels.iter().map(|l| marker_key(l)).collect();
    let seen: Vec<usize> =
        (0..keys.len()).map(|i| (0..frames).filter(|&f| markers.valid(f, i)).count()).collect();
    let mut specs: Vec<(String, Option<String>, Vec<usize>)> = Vec::new();
    for b in &set.bodies {
        let mut missing = Vec::new();
        let idx: Vec<usize> = b
            .markers
            .iter()
            .filter_map(|name| {
                let k = marker_key(name);
                // A label may repeat: the copy with the most valid samples.
                let found = (0..keys.len())
                    .filter(|&i| keys[i] == k && !excluded.get(i).copied().unwrap_or(false))
                    .max_by_key(|&i| (seen[i], std::cmp::Reverse(i)));
                if found.is_none() {
                    missing.push(name.clone());
                }
                found
            })
            .collect();
        if !missing.is_empty() && !idx.is_empty() {
            out.warnings.push(BodyWarning {
                body: Some(b.name.clone()),
                kind: "missing-markers",
                message: format!(
                    "body {}: the take has no marker {} ({} of {} in the set)",
                    b.name,
                    missing.join(", "),
                    missing.len(),
                    b.markers.len()
                ),
            });
        }
        if idx.is_empty() {
            out.warnings.push(BodyWarning {
                body: Some(b.name.clone()),
                kind: "unbuilt-body",
                message: format!(
                    "body {}: not built: the take has none of its markers ({})",
                    b.name,
                    b.markers.join(", ")
                ),
            });
        } else {
            specs.push((b.name.clone(), b.parent.clone(), idx));
        }
    }
    build_marker_bodies(take, specs, out)
}

/// Builds marker bodies from (name, parent name, marker indices), parents first.
fn build_marker_bodies(
    take: &Take,
    specs: Vec<(String, Option<String>, Vec<usize>)>,
    mut out: Bodies,
) -> Bodies {
    let Some(markers) = take.markers.as_ref() else { return out };
    let frames = take.frames.min(markers.sample_count() / markers.count().max(1));
    // Each spec's body index in `out.bodies` (its rotation body, or its point body).
    let mut built: Vec<Option<usize>> = Vec::with_capacity(specs.len());
    let mut root_done = false;
    for (bi, (name, parent, idx)) in specs.iter().enumerate() {
        let parent_i = parent.as_ref().and_then(|p| specs[..bi].iter().position(|s| s.0 == *p));
        let m = idx.len();
        let marker_names: Vec<String> = idx.iter().map(|&i| markers.labels[i].clone()).collect();
        let body = |name: String, parent: Option<usize>, kind: BodyKind, frame: String| RigidBody {
            name,
            parent,
            marker_names: marker_names.clone(),
            joint: None,
            markers: idx.clone(),
            kind,
            frame,
        };
        let parent_body = parent_i.and_then(|p| built[p]);
        // A parent gives a frame when it has at least 3 markers (Kabsch).
        let parent_frame = parent_i.filter(|&p| specs[p].2.len() >= 3);
        if let (Some(p), Some(pb)) = (parent_frame, parent_body) {
            let pf = body_frames(markers, frames, &specs[p].2);
            let traj = in_parent_frame(markers, frames, idx, &pf);
            let frame = format!("parent {}", specs[p].0);
            out.bodies.push((body(name.clone(), Some(pb), BodyKind::Rotation, frame), traj));
            built.push(Some(out.bodies.len() - 1));
            continue;
        }
        if m >= 2 {
            // About its own centroid; and, for the root (the first body without a parent: a set's root, or
            // the largest automatic group), its centroid's path: where the body goes.
            let (traj, centre) = about_own_centroid(markers, frames, idx);
            out.bodies.push((body(name.clone(), parent_body, BodyKind::Rotation, "own".into()), traj));
            built.push(Some(out.bodies.len() - 1));
            if parent_i.is_none() && !root_done {
                root_done = true;
                let path = BodyTrajectories {
                    frames,
                    markers: 1,
                    valid: centre.iter().map(Option::is_some).collect(),
                    positions: centre.iter().map(|c| c.map(Into::into).unwrap_or([f64::NAN; 3])).collect(),
                };
                let mut t = body(format!("{name} translation"), None, BodyKind::Translation, "world".into());
                t.marker_names = vec![format!("{name} centroid")];
                out.bodies.push((t, path));
            }
            continue;
        }
        // One marker and no parent frame: a point in the world.
        let mut positions = vec![[f64::NAN; 3]; frames];
        let mut valid = vec![false; frames];
        for f in 0..frames {
            if let Some(x) = marker_pos(markers, f, idx[0]) {
                positions[f] = x.into();
                valid[f] = true;
            }
        }
        out.bodies.push((
            body(name.clone(), parent_body, BodyKind::Translation, "world".into()),
            BodyTrajectories { frames, markers: 1, positions, valid },
        ));
        built.push(Some(out.bodies.len() - 1));
    }
    out
}

/// A body's markers in its parent's frame, relative to the joint centre (the sphere centre they move
/// on there; their mean position where the motion does not determine one). A frame where the parent's
/// frame is unknown is a gap.
fn in_parent_frame(
    markers: &Markers,
    frames: usize,
    idx: &[usize],
    pf: &[Option<(Matrix3<f64>, Vector3<f64>)>],
) -> BodyTrajectories {
    let m = idx.len();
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
    let mut positions = vec![[f64::NAN; 3]; frames * m];
    let mut valid = vec![false; frames * m];
    for f in 0..frames {
        for (k, &i) in idx.iter().enumerate() {
            if let Some(x) = local(f, i) {
                positions[f * m + k] = (x - centre).into();
                valid[f * m + k] = true;
            }
        }
    }
    BodyTrajectories { frames, markers: m, positions, valid }
}

/// A parentless body's markers about its own centroid, and that centroid per frame. The centroid is
/// carried by the body's rigid frame (Kabsch against its first complete frame, from 3 or more visible
/// markers) or, for two markers, is their midpoint; a frame where it cannot be had that way is a gap for
/// every marker, so that a marker dropping out never moves the reference of the others.
fn about_own_centroid(
    markers: &Markers,
    frames: usize,
    idx: &[usize],
) -> (BodyTrajectories, Vec<Option<Vector3<f64>>>) {
    let m = idx.len();
    let centre: Vec<Option<Vector3<f64>>> = if m >= 3 {
        let own = body_frames(markers, frames, idx);
        let reference = (0..frames)
            .find_map(|f| idx.iter().map(|&i| marker_pos(markers, f, i)).collect::<Option<Vec<_>>>())
            .map(|r| r.iter().sum::<Vector3<f64>>() / m as f64);
        (0..frames).map(|f| own[f].zip(reference).map(|((r, t), c)| r * c + t)).collect()
    } else {
        (0..frames)
            .map(|f| {
                let v: Option<Vec<_>> = idx.iter().map(|&i| marker_pos(markers, f, i)).collect();
                v.map(|v| v.iter().sum::<Vector3<f64>>() / m as f64)
            })
            .collect()
    };
    let mut positions = vec![[f64::NAN; 3]; frames * m];
    let mut valid = vec![false; frames * m];
    for f in 0..frames {
        let Some(c) = centre[f] else { continue };
        for (k, &i) in idx.iter().enumerate() {
            if let Some(x) = marker_pos(markers, f, i) {
                positions[f * m + k] = (x - c).into();
                valid[f * m + k] = true;
            }
        }
    }
    (BodyTrajectories { frames, markers: m, positions, valid }, centre)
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
        let bodies = skeleton_bodies(&take).bodies;
        let names: Vec<&str> = bodies.iter().map(|b| b.0.name.as_str()).collect();
        assert_eq!(names, ["hips", "hips translation", "spine", "leg", "shin"]);
        assert_eq!(bodies[0].0.marker_names, ["spine", "leg"]);
        assert_eq!(bodies[4].0.parent, Some(3));
        assert_eq!((bodies[1].0.kind, bodies[1].0.frame.as_str()), (BodyKind::Translation, "world"));
        for f in 0..frames {
            let world = sk.world_at(f);
            // the root's path: its world position
            let got = Vector3::from(bodies[1].1.get(f, 0).unwrap());
            assert!((got - world[0].1.coords).norm() < 1e-12);
            for (body, traj) in bodies.iter().filter(|b| b.0.kind == BodyKind::Rotation) {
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
        Markers::new(
            labels.iter().map(|s| s.to_string()).collect(),
            vec![String::new(); m],
            positions,
            residuals,
            vec![0; frames * m],
        )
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
        let built = marker_bodies(&take, &MarkerSet::plug_in_gait(), &[]);
        let bodies = &built.bodies;
        let names: Vec<&str> = bodies.iter().map(|b| b.0.name.as_str()).collect();
        assert_eq!(names, ["pelvis", "pelvis translation", "left_thigh"]);
        let (body, traj) = &bodies[2];
        assert_eq!(body.parent, Some(0));
        assert_eq!(body.frame, "parent pelvis");
        // the set's other bodies are named in the warnings: thorax has none of its markers, pelvis lacks SACR
        assert!(
            built.warnings.iter().any(|w| w.kind == "unbuilt-body" && w.body.as_deref() == Some("thorax"))
        );
        assert!(built.warnings.iter().any(|w| w.kind == "missing-markers" && w.message.contains("SACR")));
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
        let usable: Vec<usize> = (0..markers.count()).collect();
        let set = auto_marker_set(&markers, frames, AUTO_TOLERANCE, &usable);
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
