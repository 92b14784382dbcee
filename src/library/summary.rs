//! A take's understanding in compact form: what a library keeps of each take, written once per take (a
//! line of `summaries.jsonl`) and all that `library build`, `merge` and `--base` read afterwards.
//!
//! A summary holds the take's identity (input path as given, rate, frames, status), its bodies' map to
//! the canonical humanoid ([`crate::humanoid`]), and, for the whole take and for each of its activities, a
//! [`Descriptor`]: a fixed vector over the canonical parts, read off the analysis only:
//! - per part, its **angular speed** (rad/s, from each segment's fitted ω + τ·t, summed over the part's
//!   bodies: a spine of three joints turns as much as a spine of one), its **primitive rate** (how
//!   often per second its bodies' primitive symbol changes: a wave changes often, a reach once), and its
//!   **key pose**: where the
//!   part's far end is at the key frames (the starts of the whole-body intervals, i.e. every body's
//!   segment boundaries, weighted by interval length), relative to the pelvis in the subject's heading
//!   frame (forward, left, up) and divided by the subject's height: its mean, and its 90th and 10th
//!   percentiles, which keep a gesture's reach however long the subject rests around it;
//! - for the pelvis's path, the velocity of its translation segments (v + α·t) in the heading frame and
//!   its speed (m/s), and the spread of its vertical velocity (a run bounces);
//! - from the floor contacts of the legs, the share of frames with no foot down (flight) and with both,
//!   and the foot strikes per second (cadence).
//!
//! A feature the take cannot see (a part it does not have, contacts of a take without legs) is absent,
//! never 0; distances use only what both sides have ([`Descriptor::distance`]).
//! Each activity also keeps, for the parts that move most, the primitives (segment labels, body name
//! removed) that cover most of its frames, so that a motion can say which bodies and primitives define it.
//!
//! What it leaves to others: the analysis that produced the annotation (`analysis`, `understand`), the
//! positions it is given (`analysis` computes them from the take), and what a library does with
//! summaries (`library`).

use serde::{Deserialize, Serialize};

use super::humanoid::{Part, Segment, Side};
use crate::annotation::Annotation;

/// Features per rotation part: speed, primitive rate, pose mean (3), pose reach (3: the 90th
/// percentile), pose low (3: the 10th percentile).
const PER_PART: usize = 11;
/// Features of the pelvis's path: forward, left, up velocity, speed, vertical spread.
const PATH: usize = 5;
/// Features of the contacts: flight share, double-support share, foot strikes per second.
const CONTACT: usize = 3;

/// The rotation parts, in descriptor order (every part but the pelvis path).
pub fn rotation_parts() -> Vec<Part> {
    Part::all().into_iter().filter(|p| p.segment != Segment::PelvisPath).collect()
}

/// Length of a descriptor.
pub fn descriptor_len() -> usize {
    rotation_parts().len() * PER_PART + PATH + CONTACT
}

/// The name of each descriptor feature (`upper_arm_l.speed`, `upper_arm_l.pose_up`, `path.forward`,
/// `contacts.flight`).
pub fn feature_names() -> Vec<String> {
    let mut out = Vec::new();
    for p in rotation_parts() {
        for f in [
            "speed",
            "rate",
            "pose_forward",
            "pose_left",
            "pose_up",
            "high_forward",
            "high_left",
            "high_up",
            "low_forward",
            "low_left",
            "low_up",
        ] {
            out.push(format!("{}.{f}", p.key()));
        }
    }
    for f in ["forward", "left", "up", "speed", "bounce"] {
        out.push(format!("path.{f}"));
    }
    out.push("contacts.flight".into());
    out.push("contacts.double".into());
    out.push("contacts.strikes".into());
    out
}

/// The group (part, path, contacts) each feature belongs to, as an index; a distance weighs groups
/// equally.
pub fn feature_groups() -> Vec<usize> {
    let parts = rotation_parts().len();
    let mut out = Vec::with_capacity(descriptor_len());
    for g in 0..parts {
        out.extend(std::iter::repeat_n(g, PER_PART));
    }
    out.extend(std::iter::repeat_n(parts, PATH));
    out.extend(std::iter::repeat_n(parts + 1, CONTACT));
    out
}

/// A fixed-layout feature vector ([`feature_names`]); `None` where the take cannot see the feature.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(transparent)]
pub struct Descriptor(pub Vec<Option<f32>>);

impl Descriptor {
    /// The distance between two descriptors under per-feature `scale`s (each difference divided by its
    /// feature's scale): the root of the weighted mean, over the feature groups either side sees
    /// ([`feature_groups`], weights [`group_weights`]), of each group's mean squared scaled difference
    /// over the features both sides see. A group only one side sees counts as `missing`, so that two
    /// takes sharing one part are not called alike on that part alone. `None` when they share no group.
    pub fn distance(&self, other: &Descriptor, scale: &[f32], missing: f64) -> Option<f64> {
        static LAYOUT: std::sync::OnceLock<(Vec<usize>, Vec<f64>)> = std::sync::OnceLock::new();
        let (groups, weights) = LAYOUT.get_or_init(|| (feature_groups(), group_weights()));
        let n_groups = weights.len();
        let mut sum = vec![0.0f64; n_groups];
        let mut count = vec![0usize; n_groups];
        let mut seen_any = vec![false; n_groups];
        for (i, (a, b)) in self.0.iter().zip(&other.0).enumerate() {
            let g = groups[i];
            seen_any[g] |= a.is_some() || b.is_some();
            if let (Some(a), Some(b)) = (a, b) {
                let s = scale.get(i).copied().unwrap_or(1.0).max(1e-6) as f64;
                let d = (*a as f64 - *b as f64) / s;
                sum[g] += d * d;
                count[g] += 1;
            }
        }
        let mut total = 0.0;
        let mut weight = 0.0;
        let mut shared = false;
        for g in (0..n_groups).filter(|&g| seen_any[g]) {
            weight += weights[g];
            if count[g] > 0 {
                total += weights[g] * sum[g] / count[g] as f64;
                shared = true;
            } else {
                total += weights[g] * missing;
            }
        }
        shared.then(|| (total / weight).sqrt())
    }
}

/// The weight of each feature group in a distance: 1 for each part, [`PATH_WEIGHT`] for the pelvis's
/// path and [`CONTACT_WEIGHT`] for the contacts.
pub fn group_weights() -> Vec<f64> {
    let mut w = vec![1.0; rotation_parts().len()];
    w.push(PATH_WEIGHT);
    w.push(CONTACT_WEIGHT);
    w
}

/// Where the body goes weighs as much as eight parts' movement and poses, the floor contacts as four:
/// chosen on seven of the 15 styles of the Bandai Namco library (cross-style precision@1 of `similar`,
/// see the README's library section), reported on all.
pub const PATH_WEIGHT: f64 = 8.0;
/// See [`PATH_WEIGHT`].
pub const CONTACT_WEIGHT: f64 = 4.0;

/// A body of the take and the canonical part it maps to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct BodyMap {
    pub body: String,
    /// The part's key (`upper_arm_l`), or absent when the body maps to none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub part: Option<String>,
}

/// A part's primitives in an activity: the labels that cover most of its frames, body name removed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PartPrimitives {
    pub part: String,
    /// Mean angular speed over the activity, rad/s.
    pub speed: f32,
    pub primitives: Vec<String>,
}

/// One activity of a take, as a library keeps it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ActivitySummary {
    /// The take's own activity id (shared by its recurrences within the take).
    pub id: u32,
    /// Frames `[start, end)`, 0-based, half-open.
    pub start: usize,
    pub end: usize,
    /// The take's own label for it.
    pub label: String,
    pub descriptor: Descriptor,
    /// The parts that move most (up to four), with their main primitives.
    pub parts: Vec<PartPrimitives>,
}

/// What a library keeps of one take.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct TakeSummary {
    /// The input path, as it was given.
    pub input: String,
    pub frame_rate: f64,
    pub frames: usize,
    /// `ok`, `empty` (nothing to segment) or `failed` (with `message`).
    pub status: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
    /// Every body of the analysis and its canonical part.
    #[serde(default)]
    pub map: Vec<BodyMap>,
    /// The whole take's descriptor (absent for a take that failed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub descriptor: Option<Descriptor>,
    #[serde(default)]
    pub activities: Vec<ActivitySummary>,
    /// The export written for it (`--to`), relative to the library's folder.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output: Option<String>,
}

impl TakeSummary {
    /// The summary of a take that could not be analysed.
    pub fn failed(input: &str, status: &str, message: String) -> TakeSummary {
        TakeSummary {
            input: input.to_string(),
            frame_rate: 0.0,
            frames: 0,
            status: status.to_string(),
            message: Some(message),
            map: Vec::new(),
            descriptor: None,
            activities: Vec::new(),
            output: None,
        }
    }

    /// The bodies that map to no part.
    pub fn unmapped(&self) -> Vec<&str> {
        self.map.iter().filter(|m| m.part.is_none()).map(|m| m.body.as_str()).collect()
    }
}

const UP: [f64; 3] = [0.0, 1.0, 0.0];

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// Summarises an analysed take. `parts[i]` is the part of `annotation.bodies[i]`; `end(i, f)` is where
/// body `i`'s far end is in the world at frame `f` (its children's mean for a joint, its markers'
/// centroid for a marker body; `None` when unseen or for a translation body).
pub fn summarise(
    input: &str,
    annotation: &Annotation,
    parts: &[Option<Part>],
    end: &dyn Fn(usize, usize) -> Option<[f64; 3]>,
) -> TakeSummary {
    let frames = annotation.frames;
    let rate = annotation.frame_rate;
    let map = annotation
        .bodies
        .iter()
        .zip(parts)
        .map(|(b, p)| BodyMap { body: b.name.clone(), part: p.map(|p| p.key()) })
        .collect();
    let rot = rotation_parts();
    let members: Vec<Vec<usize>> = rot
        .iter()
        .map(|p| {
            (0..annotation.bodies.len()).filter(|&i| parts.get(i).copied().flatten() == Some(*p)).collect()
        })
        .collect();
    let path_bodies: Vec<usize> = (0..annotation.bodies.len())
        .filter(|&i| parts.get(i).copied().flatten().is_some_and(|p| p.segment == Segment::PelvisPath))
        .collect();
    // Per frame angular speed of each part (rad/s), from the segments' fits.
    let mut speed = vec![vec![f32::NAN; frames]; rot.len()];
    for (k, ms) in members.iter().enumerate() {
        if ms.is_empty() {
            continue;
        }
        speed[k].iter_mut().for_each(|s| *s = 0.0);
        for &i in ms {
            for g in &annotation.bodies[i].segments {
                let w = g.params.get("omega").copied().unwrap_or(0.0);
                let t = g.params.get("tau").copied().unwrap_or(0.0);
                for (n, s) in speed[k][g.start.min(frames)..g.end.min(frames)].iter_mut().enumerate() {
                    *s += ((w + t * n as f64).abs() * rate) as f32;
                }
            }
        }
    }
    // Where each part's primitive changes (a frame per change, over its bodies).
    let changes: Vec<Vec<usize>> = members
        .iter()
        .map(|ms| {
            let mut c = Vec::new();
            for &i in ms {
                let segs = &annotation.bodies[i].segments;
                for w in segs.windows(2) {
                    if w[0].symbol != w[1].symbol || w[0].label != w[1].label {
                        c.push(w[1].start);
                    }
                }
            }
            c
        })
        .collect();
    // Key frames: the starts of the whole-body intervals (every body's segment boundaries).
    let mut keys: Vec<usize> =
        annotation.bodies.iter().flat_map(|b| b.segments.iter().map(|g| g.start)).collect();
    keys.push(0);
    keys.sort_unstable();
    keys.dedup();
    keys.retain(|&f| f < frames);
    let part_end = |k: usize, f: usize| -> Option<[f64; 3]> {
        let mut s = [0.0; 3];
        let mut n = 0;
        for &i in &members[k] {
            if let Some(p) = end(i, f) {
                s = [s[0] + p[0], s[1] + p[1], s[2] + p[2]];
                n += 1;
            }
        }
        (n > 0).then(|| s.map(|x| x / n as f64))
    };
    let pelvis = rot.iter().position(|p| p.segment == Segment::Pelvis);
    let pairs: Vec<(usize, usize)> =
        [Segment::UpperLeg, Segment::Clavicle, Segment::UpperArm, Segment::LowerLeg]
            .iter()
            .filter_map(|&s| {
                let l = rot.iter().position(|p| p.segment == s && p.side == Some(Side::Left))?;
                let r = rot.iter().position(|p| p.segment == s && p.side == Some(Side::Right))?;
                Some((l, r))
            })
            .collect();
    // Per key frame: the heading frame (left, forward) and each part's end relative to the pelvis.
    struct Pose {
        frame: usize,
        weight: f64,
        rel: Vec<Option<[f64; 3]>>,
        left: [f64; 3],
    }
    let mut poses: Vec<Pose> = Vec::with_capacity(keys.len());
    let mut heights: Vec<f64> = Vec::new();
    for (n, &f) in keys.iter().enumerate() {
        let next = keys.get(n + 1).copied().unwrap_or(frames);
        let ends: Vec<Option<[f64; 3]>> = (0..rot.len()).map(|k| part_end(k, f)).collect();
        let seen: Vec<[f64; 3]> = ends.iter().flatten().copied().collect();
        if seen.is_empty() {
            continue;
        }
        let centre = pelvis.and_then(|p| ends[p]).unwrap_or_else(|| {
            let s = seen.iter().fold([0.0; 3], |a, p| [a[0] + p[0], a[1] + p[1], a[2] + p[2]]);
            s.map(|x| x / seen.len() as f64)
        });
        let mut left = [0.0; 3];
        for &(l, r) in &pairs {
            if let (Some(a), Some(b)) = (ends[l], ends[r]) {
                let d = [a[0] - b[0], 0.0, a[2] - b[2]];
                let m = dot(d, d).sqrt();
                if m > 1e-6 {
                    left = [left[0] + d[0] / m, 0.0, left[2] + d[2] / m];
                }
            }
        }
        let m = dot(left, left).sqrt();
        let left = if m > 1e-6 { left.map(|x| x / m) } else { [1.0, 0.0, 0.0] };
        let lo = seen.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
        let hi = seen.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max);
        heights.push(hi - lo);
        poses.push(Pose {
            frame: f,
            weight: (next - f) as f64,
            rel: ends.iter().map(|e| e.map(|p| sub(p, centre))).collect(),
            left,
        });
    }
    heights.sort_by(f64::total_cmp);
    let height = heights.get(heights.len() * 9 / 10).copied().filter(|h| *h > 1e-3).unwrap_or(1.0);
    // Per frame heading (the nearest key frame at or before), for the path's velocity.
    let mut heading = vec![[1.0, 0.0, 0.0]; frames];
    {
        let mut k = 0;
        for (f, h) in heading.iter_mut().enumerate() {
            while k + 1 < poses.len() && poses[k + 1].frame <= f {
                k += 1;
            }
            if let Some(p) = poses.get(k) {
                *h = p.left;
            }
        }
    }
    // Per frame pelvis-path velocity in the heading frame (forward, left, up), m/s.
    let path: Option<Vec<[f64; 3]>> = (!path_bodies.is_empty()).then(|| {
        let mut v = vec![[0.0; 3]; frames];
        for &i in &path_bodies {
            for g in &annotation.bodies[i].segments {
                let p = |n: &str| g.params.get(n).copied().unwrap_or(0.0);
                for f in g.start..g.end.min(frames) {
                    let t = (f - g.start) as f64;
                    let w = [p("vx") + p("ax") * t, p("vy") + p("ay") * t, p("vz") + p("az") * t];
                    let left = heading[f];
                    let forward = cross(left, UP);
                    v[f][0] += dot(w, forward) * rate;
                    v[f][1] += dot(w, left) * rate;
                    v[f][2] += w[1] * rate;
                }
            }
        }
        v
    });
    // Floor contacts of the legs, per frame: how many sides are down; None without any leg contact.
    let contact: Option<Vec<u8>> = {
        let mut sides = vec![[false; 2]; frames];
        let mut any = false;
        for (i, b) in annotation.bodies.iter().enumerate() {
            let Some(p) = parts.get(i).copied().flatten() else { continue };
            if !matches!(p.segment, Segment::Foot | Segment::Toes | Segment::LowerLeg) {
                continue;
            }
            let s = usize::from(p.side == Some(Side::Right));
            for c in &b.contacts {
                any = true;
                for d in &mut sides[c.start.min(frames)..c.end.min(frames)] {
                    d[s] = true;
                }
            }
        }
        let legs = annotation.bodies.iter().zip(parts).any(|(_, p)| {
            p.is_some_and(|p| matches!(p.segment, Segment::Foot | Segment::Toes | Segment::LowerLeg))
        });
        (any && legs).then(|| sides.iter().map(|s| s[0] as u8 + s[1] as u8).collect())
    };
    // Foot strikes: where a side comes down (its first contact frame after a frame without).
    let strikes: Vec<usize> = {
        let mut down = vec![[false; 2]; frames];
        for (i, b) in annotation.bodies.iter().enumerate() {
            let Some(p) = parts.get(i).copied().flatten() else { continue };
            if matches!(p.segment, Segment::Foot | Segment::Toes | Segment::LowerLeg) {
                let s = usize::from(p.side == Some(Side::Right));
                for c in &b.contacts {
                    for d in &mut down[c.start.min(frames)..c.end.min(frames)] {
                        d[s] = true;
                    }
                }
            }
        }
        (1..frames).filter(|&f| (0..2).any(|s| down[f][s] && !down[f - 1][s])).collect()
    };
    let describe = |a: usize, b: usize| -> Descriptor {
        let mut out = Vec::with_capacity(descriptor_len());
        let span = b.saturating_sub(a).max(1);
        let inside: Vec<&Pose> = poses.iter().filter(|p| p.frame >= a && p.frame < b).collect();
        for k in 0..rot.len() {
            if members[k].is_empty() {
                out.extend(std::iter::repeat_n(None, PER_PART));
                continue;
            }
            let s: f64 = (a..b).map(|f| speed[k][f] as f64).sum::<f64>() / span as f64;
            out.push(Some(s as f32));
            let n = changes[k].iter().filter(|&&f| f >= a && f < b).count() as f64;
            out.push(Some((n / members[k].len() as f64 * rate / span as f64) as f32));
            let mut w = 0.0;
            let mut m = [0.0; 3];
            let mut seen: Vec<([f64; 3], f64)> = Vec::new();
            for p in &inside {
                if let Some(r) = p.rel[k] {
                    let forward = cross(p.left, UP);
                    let c = [dot(r, forward) / height, dot(r, p.left) / height, r[1] / height];
                    w += p.weight;
                    for j in 0..3 {
                        m[j] += p.weight * c[j];
                    }
                    seen.push((c, p.weight));
                }
            }
            if w > 0.0 {
                out.extend(m.iter().map(|&x| Some((x / w) as f32)));
                for q in [0.9, 0.1] {
                    for j in 0..3 {
                        out.push(Some(weighted_quantile(&mut seen, j, q) as f32));
                    }
                }
            } else {
                out.extend(std::iter::repeat_n(None, 9));
            }
        }
        match &path {
            Some(v) => {
                let n = span as f64;
                let mut mean = [0.0; 3];
                let mut speed = 0.0;
                for w in &v[a..b] {
                    for j in 0..3 {
                        mean[j] += w[j] / n;
                    }
                    speed += dot(*w, *w).sqrt() / n;
                }
                let up_var = v[a..b].iter().map(|w| (w[2] - mean[2]).powi(2)).sum::<f64>() / n;
                out.extend(mean.iter().map(|&x| Some(x as f32)));
                out.push(Some(speed as f32));
                out.push(Some(up_var.sqrt() as f32));
            }
            None => out.extend(std::iter::repeat_n(None, PATH)),
        }
        match &contact {
            Some(c) => {
                let n = span as f64;
                out.push(Some(((a..b).filter(|&f| c[f] == 0).count() as f64 / n) as f32));
                out.push(Some(((a..b).filter(|&f| c[f] == 2).count() as f64 / n) as f32));
                out.push(Some(
                    (strikes.iter().filter(|&&f| f >= a && f < b).count() as f64 * rate / n) as f32,
                ));
            }
            None => out.extend(std::iter::repeat_n(None, CONTACT)),
        }
        Descriptor(out)
    };
    let top_parts = |a: usize, b: usize| -> Vec<PartPrimitives> {
        let span = b.saturating_sub(a).max(1) as f64;
        let mut ranked: Vec<(f64, usize)> = (0..rot.len())
            .filter(|&k| !members[k].is_empty())
            .map(|k| ((a..b).map(|f| speed[k][f] as f64).sum::<f64>() / span, k))
            .collect();
        ranked.sort_by(|x, y| y.0.total_cmp(&x.0));
        ranked
            .into_iter()
            .take(4)
            .map(|(s, k)| {
                let mut cover: Vec<(String, usize)> = Vec::new();
                for &i in &members[k] {
                    let body = &annotation.bodies[i];
                    for g in &body.segments {
                        let o = g.end.min(b).saturating_sub(g.start.max(a));
                        if o == 0 {
                            continue;
                        }
                        let Some(l) = g.label.as_deref() else { continue };
                        let words = l.strip_prefix(body.name.as_str()).unwrap_or(l).trim().to_string();
                        match cover.iter_mut().find(|c| c.0 == words) {
                            Some(c) => c.1 += o,
                            None => cover.push((words, o)),
                        }
                    }
                }
                cover.sort_by(|x, y| y.1.cmp(&x.1).then(x.0.cmp(&y.0)));
                PartPrimitives {
                    part: rot[k].key(),
                    speed: s as f32,
                    primitives: cover.into_iter().take(2).map(|c| c.0).collect(),
                }
            })
            .collect()
    };
    let activities = annotation
        .whole_body
        .as_ref()
        .map(|wb| {
            wb.activities
                .iter()
                .filter(|a| a.end > a.start && a.end <= frames)
                .map(|a| ActivitySummary {
                    id: a.id,
                    start: a.start,
                    end: a.end,
                    label: a.label.clone(),
                    descriptor: describe(a.start, a.end),
                    parts: top_parts(a.start, a.end),
                })
                .collect()
        })
        .unwrap_or_default();
    TakeSummary {
        input: input.to_string(),
        frame_rate: rate,
        frames,
        status: "ok".into(),
        message: None,
        map,
        descriptor: (frames > 0).then(|| describe(0, frames)),
        activities,
        output: None,
    }
}

/// The weighted `q`-quantile of coordinate `j` of `samples` (each `(point, weight)`); sorts them.
fn weighted_quantile(samples: &mut [([f64; 3], f64)], j: usize, q: f64) -> f64 {
    samples.sort_by(|a, b| a.0[j].total_cmp(&b.0[j]));
    let total: f64 = samples.iter().map(|s| s.1).sum();
    let mut acc = 0.0;
    for s in samples.iter() {
        acc += s.1;
        if acc >= q * total {
            return s.0[j];
        }
    }
    samples.last().map_or(0.0, |s| s.0[j])
}
