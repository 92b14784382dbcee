//! Activities: the level above episodes. An activity is a maximal stretch of the take where the same
//! movements recur ("both knees ×12", "still"); its boundaries are where behaviour changes, and an activity
//! that comes back later in the take gets the same id.
//!
//! # What it uses
//! Only the analysis of the take: every body's optimal segments, their primitive symbols and their fitted
//! newton parameters. No joint angle, marker position or label from outside enters. For every body with
//! more than one segment, every frame inherits from the segment that holds it:
//! - the **primitive symbol** (one-hot): which kind of movement the body is making;
//! - the **segment rate** (frame rate / segment length, 1/s): how often the body changes movement;
//! - the **speed**: the newton angular speed `|ω + τ·t|` (rad/s) at that frame, or for a translation body
//!   (the root's or a centroid's piecewise-constant acceleration) its linear speed `|v + α·t|` (m/s);
//! - the **axis** as its outer product `a·aᵀ` (six numbers, so that `a` and `−a` are the same axis),
//!   weighted by `s/(1+s)` for angular speed `s`, so that the axis of a body at rest counts for little.
//!
//! These per-frame features are averaged over windows of [`ActivityOptions::window_seconds`]; every
//! feature is z-scored over the take's windows (a constant one is dropped).
//!
//! # How it cuts
//! 1. Stretches: an exact optimal partition of the windows, least `Σ L2 cost + pen·K` over every
//!    partition into stretches of at least [`ActivityOptions::min_seconds`] (`segment::solve::penalised`
//!    on the generic `segment::signal::L2` cost: piecewise-constant means, PELT, exact). The penalty is
//!    `pen = β·d·ln n` for `d` z-scored features and `n` windows, `β` = [`ActivityOptions::penalty`]:
//!    a cut must explain `β·ln n` per feature, Schwarz's criterion (as Pelt's customary `ln n`): a longer
//!    take, with more places where noise could pass for a cut, asks a little more evidence of each.
//!    This step over-cuts on purpose (a pause inside a set of squats is a stretch of its own).
//! 2. Recurrence: the stretches are clustered by Ward's criterion. Two groups merge (cheapest first) while
//!    `n₁n₂/(n₁+n₂)·‖μ₁−μ₂‖² < β_c·d` (`β_c` = [`ActivityOptions::cluster_penalty`]): the increase of the L2
//!    cost if both were one piecewise-constant level, the same test step 1 makes for a cut, but pooled over
//!    every recurrence, so that a movement seen twice counts twice as much evidence. Ids are numbered in
//!    order of first appearance; adjacent stretches that end up with the same id are one activity, so
//!    the cuts left are the ones between different behaviours.
//! 3. Each activity lists the whole-body episodes that overlap it, and gets a label of at most 64
//!    characters: the (at most three) bodies that turn fastest over every occurrence of its id (mean
//!    angular speed at least half the largest; a left/right pair named once), so that recurrences share
//!    a name, and, when the leading body's speed repeats within this occurrence (autocorrelation peak
//!    above 0.3 at a lag of at least 0.25 s), the number of repeats, e.g. `"Knee L+R, Hip L+R ×12"`;
//!    `"still"` when no body turns faster than [`STILL_RAD_PER_S`] on average.
//!
//! The parameters are the same for every take. A partition that over-cuts and a clustering at β_c = 10
//! that fuses the pieces again, with stretches of at least 0.5 s, was chosen on the known-cut takes (short
//! clips of 1–2 s) and CMU 14_14 (Fox et al. labels). The partition's penalty β = 1.4 per feature and
//! ln n was chosen on pooled F over three sets: 14_14, the known cuts and the content chains of seven of
//! the fifteen Bandai styles (five clips of different contents in one style, end to end). It was then
//! reported on what it was not chosen on: CMU 14_20 and the chains of the other eight styles.
//! `scripts/measure_activities.py` scores all of them beside ruptures' Pelt on the same takes. (A fixed
//! `β·d`, β = 5, the rule before, cut the chains of the held-out styles at F 0.73 against Pelt's 0.86.)
//!
//! What it leaves to others: the segments, primitives and episodes it reads (`segment`, `primitives`,
//! `episodes`), and where the activities are written (the annotation, the writers).

use crate::annotation::{ActivityAnnotation, BodyAnnotation, EpisodeAnnotation};
use crate::segment::cost::Constraints;
use crate::segment::signal::{L2, Signal};
use crate::segment::solve;

/// How activities are found; [`Default`] is what the CLI uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActivityOptions {
    /// Width of the feature windows, seconds.
    pub window_seconds: f64,
    /// Shortest activity, seconds.
    pub min_seconds: f64,
    /// β: the penalty per cut of the partition is β times the number of features times the natural log of
    /// the number of windows.
    pub penalty: f64,
    /// β_c: two groups of stretches share an id while merging them costs less than β_c times the number
    /// of features.
    pub cluster_penalty: f64,
}

impl Default for ActivityOptions {
    fn default() -> Self {
        ActivityOptions { window_seconds: 0.1, min_seconds: 0.5, penalty: 1.4, cluster_penalty: 10.0 }
    }
}

/// Below this mean angular speed (rad/s) on every body, an activity is labelled "still".
pub const STILL_RAD_PER_S: f64 = 0.3;

/// Longest label, characters.
pub const MAX_LABEL: usize = 64;

/// Per-window features of the take, z-scored, with each body's raw mean angular speed per window.
struct Features {
    /// Frames per window.
    hop: usize,
    /// Number of windows.
    windows: usize,
    /// `[window * dims + dim]`, z-scored.
    data: Vec<f64>,
    dims: usize,
    /// Per moving body with a rotation model: its name and angular speed per frame (rad/s).
    speeds: Vec<(String, Vec<f64>)>,
}

/// The speed of a segment's model at frame `t` of it, and whether it is a rotation: the newton angular
/// speed `|ω + τ·t|` (rad/s), or the translation model's linear speed `|v + α·t|` (m/s); `None` for models
/// with neither.
fn segment_speed(
    params: &std::collections::BTreeMap<String, f64>,
    t: usize,
    rate: f64,
) -> Option<(f64, bool)> {
    let t = t as f64;
    let s = if let Some(&w) = params.get("omega") {
        ((w + params.get("tau").copied().unwrap_or(0.0) * t).abs() * rate, true)
    } else {
        let mut sq = 0.0;
        for (v, a) in [("vx", "ax"), ("vy", "ay"), ("vz", "az")] {
            let x = params.get(v)? + params.get(a).copied().unwrap_or(0.0) * t;
            sq += x * x;
        }
        (sq.sqrt() * rate, false)
    };
    s.0.is_finite().then_some(s)
}

fn features(
    bodies: &[BodyAnnotation],
    frames: usize,
    frame_rate: f64,
    options: &ActivityOptions,
) -> Features {
    let rate = if frame_rate.is_finite() && frame_rate > 0.0 { frame_rate } else { 1.0 };
    let hop = ((options.window_seconds * rate).round() as usize).max(1);
    let windows = frames.div_ceil(hop);
    let mut columns: Vec<Vec<f64>> = Vec::new(); // per feature, per window (sums, then means)
    let mut speeds = Vec::new();
    for body in bodies {
        if body.segments.len() < 2 {
            continue;
        }
        let symbols = body.segments.iter().filter_map(|g| g.symbol).max().map_or(0, |m| m as usize + 1);
        let base = columns.len();
        // symbols one-hot, rate, speed, axis outer product (6)
        let width = symbols + 1 + 1 + 6;
        columns.extend((0..width).map(|_| vec![0.0; windows]));
        let mut speed = vec![0.0; frames];
        let mut rotates = false;
        for g in &body.segments {
            let (a, e) = (g.start.min(frames), g.end.min(frames));
            if a >= e {
                continue;
            }
            let seg_rate = rate / (e - a) as f64;
            let axis = [
                g.params.get("axis_x").copied().unwrap_or(0.0),
                g.params.get("axis_y").copied().unwrap_or(0.0),
                g.params.get("axis_z").copied().unwrap_or(0.0),
            ];
            let outer = [
                axis[0] * axis[0],
                axis[0] * axis[1],
                axis[0] * axis[2],
                axis[1] * axis[1],
                axis[1] * axis[2],
                axis[2] * axis[2],
            ];
            for (f, out) in speed.iter_mut().enumerate().take(e).skip(a) {
                let w = f / hop;
                if let Some(s) = g.symbol {
                    columns[base + s as usize][w] += 1.0;
                }
                columns[base + symbols][w] += seg_rate;
                if let Some((s, rotation)) = segment_speed(&g.params, f - a, rate) {
                    rotates |= rotation;
                    *out = s;
                    columns[base + symbols + 1][w] += s;
                    let weight = s / (1.0 + s);
                    for (k, o) in outer.iter().enumerate() {
                        columns[base + symbols + 2 + k][w] += weight * o;
                    }
                }
            }
        }
        // the label ranks bodies by how fast they turn; a translation body's speed (m/s) is a feature only
        if rotates {
            speeds.push((body.name.clone(), speed));
        }
    }
    // window means
    for col in &mut columns {
        for (w, v) in col.iter_mut().enumerate() {
            let n = (frames.min((w + 1) * hop) - w * hop).max(1);
            *v /= n as f64;
        }
    }
    // z-score, dropping constant features
    let mut kept: Vec<Vec<f64>> = Vec::new();
    for col in columns {
        let n = col.len().max(1) as f64;
        let mean = col.iter().sum::<f64>() / n;
        let sd = (col.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n).sqrt();
        if sd > 1e-9 * mean.abs().max(1.0) {
            kept.push(col.iter().map(|v| (v - mean) / sd).collect());
        }
    }
    let dims = kept.len();
    let mut data = vec![0.0; windows * dims];
    for (d, col) in kept.iter().enumerate() {
        for (w, v) in col.iter().enumerate() {
            data[w * dims + d] = *v;
        }
    }
    Features { hop, windows, data, dims, speeds }
}

/// Stretches of windows `[a, b)` from the optimal penalised partition; one stretch when there is nothing
/// to cut.
fn partition(f: &Features, min_windows: usize, pen: f64) -> Vec<(usize, usize)> {
    let whole = vec![(0, f.windows)];
    if f.dims == 0 || f.windows < min_windows.saturating_mul(2) {
        return whole;
    }
    let Ok(signal) = Signal::new(f.windows, f.dims, f.data.clone()) else { return whole };
    let cost = L2::new(&signal);
    match solve::penalised(&cost, pen, Constraints::new(min_windows, None)) {
        Ok(sol) => sol.bounds.windows(2).map(|w| (w[0], w[1])).collect(),
        Err(_) => whole,
    }
}

/// Cluster ids (in order of first appearance) for stretches with feature sums `sums` and sizes `sizes`,
/// by Ward's criterion: merge the cheapest pair while its cost `n₁n₂/(n₁+n₂)·‖μ₁−μ₂‖²` is below `pen`.
/// The costs are kept in a matrix updated by the Lance–Williams formula for Ward's method, so `s`
/// stretches take O(s²·d + s³) time.
pub fn ward_ids(sums: &[Vec<f64>], sizes: &[usize], pen: f64) -> Vec<u32> {
    let s = sums.len();
    let mut size: Vec<f64> = sizes.iter().map(|&n| n as f64).collect();
    let mut alive: Vec<bool> = sizes.iter().map(|&n| n > 0).collect();
    let mut cost = vec![f64::INFINITY; s * s];
    for i in 0..s {
        for j in i + 1..s {
            if alive[i] && alive[j] {
                let (ni, nj) = (size[i], size[j]);
                let d2: f64 = sums[i].iter().zip(&sums[j]).map(|(a, b)| (a / ni - b / nj).powi(2)).sum();
                cost[i * s + j] = ni * nj / (ni + nj) * d2;
                cost[j * s + i] = cost[i * s + j];
            }
        }
    }
    let mut group: Vec<usize> = (0..s).collect();
    loop {
        let mut best: Option<(f64, usize, usize)> = None;
        for i in (0..s).filter(|&i| alive[i]) {
            for j in (i + 1..s).filter(|&j| alive[j]) {
                let c = cost[i * s + j];
                if best.is_none_or(|(bc, _, _)| c < bc) {
                    best = Some((c, i, j));
                }
            }
        }
        let Some((cij, i, j)) = best else { break };
        if cij >= pen || !cij.is_finite() {
            break;
        }
        let (ni, nj) = (size[i], size[j]);
        for k in (0..s).filter(|&k| alive[k] && k != i && k != j) {
            let nk = size[k];
            let c = ((nk + ni) * cost[k * s + i] + (nk + nj) * cost[k * s + j] - nk * cij) / (nk + ni + nj);
            cost[k * s + i] = c;
            cost[i * s + k] = c;
        }
        size[i] += nj;
        alive[j] = false;
        for g in &mut group {
            if *g == j {
                *g = i;
            }
        }
    }
    let mut order: Vec<usize> = Vec::new();
    group
        .iter()
        .map(|g| match order.iter().position(|o| o == g) {
            Some(p) => p as u32,
            None => {
                order.push(*g);
                (order.len() - 1) as u32
            }
        })
        .collect()
}

/// How many times `x` repeats: the lag of the highest autocorrelation peak (normalised, lags from
/// `min_lag` to half the length) gives the period; `None` when that peak is below 0.3 or the count < 2.
pub fn repetitions(x: &[f64], min_lag: usize) -> Option<usize> {
    let n = x.len();
    let min_lag = min_lag.max(1);
    // Saturating: the lag comes from the frame rate, which a file may give as 1e30 Hz (fuzz finding 15).
    if n < min_lag.saturating_mul(4) {
        return None;
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let c: Vec<f64> = x.iter().map(|v| v - mean).collect();
    let var = c.iter().map(|v| v * v).sum::<f64>() / n as f64;
    if var <= 0.0 {
        return None;
    }
    let r: Vec<f64> = (0..=n / 2)
        .map(|lag| {
            c[..n - lag].iter().zip(&c[lag..]).map(|(a, b)| a * b).sum::<f64>() / ((n - lag) as f64 * var)
        })
        .collect();
    let mut best: Option<(f64, usize)> = None;
    for lag in min_lag.max(1)..r.len().saturating_sub(1) {
        if r[lag] > r[lag - 1] && r[lag] >= r[lag + 1] && best.is_none_or(|(v, _)| r[lag] > v) {
            best = Some((r[lag], lag));
        }
    }
    let (v, lag) = best?;
    let count = (n as f64 / lag as f64).round() as usize;
    (v >= 0.3 && count >= 2).then_some(count)
}

/// A body name without its side: `("Knee", 'L')` for `LeftKnee`, `LKnee`, `Knee_L`, `Knee.L`, `lknee`
/// is not split (no case change to tell the side from the name).
fn side(name: &str) -> Option<(String, char)> {
    for (prefix, s) in [("Left", 'L'), ("Right", 'R'), ("left", 'L'), ("right", 'R')] {
        if let Some(rest) = name.strip_prefix(prefix).filter(|r| !r.is_empty()) {
            return Some((rest.to_string(), s));
        }
    }
    for (prefix, s) in [("L", 'L'), ("R", 'R')] {
        if let Some(rest) = name.strip_prefix(prefix).filter(|r| r.starts_with(|c: char| c.is_uppercase())) {
            return Some((rest.to_string(), s));
        }
    }
    for (suffix, s) in [("_L", 'L'), ("_R", 'R'), (".L", 'L'), (".R", 'R')] {
        if let Some(rest) = name.strip_suffix(suffix).filter(|r| !r.is_empty()) {
            return Some((rest.to_string(), s));
        }
    }
    None
}

/// A label of at most [`MAX_LABEL`] characters for frames `[a, b)`: the (at most three) bodies that turn
/// fastest, a left/right pair named once ("Knee L+R"), and the repeats of the leading body's speed.
fn label(speeds: &[(String, Vec<f64>)], same_id: &[(usize, usize)], a: usize, b: usize, rate: f64) -> String {
    // which bodies: over every occurrence of the id (so that recurrences share a name); the repeats: over
    // this occurrence
    let means: Vec<(f64, &str, &[f64])> = speeds
        .iter()
        .map(|(name, s)| {
            let (mut sum, mut n) = (0.0, 0usize);
            for &(x, y) in same_id {
                let part = &s[x.min(s.len())..y.min(s.len())];
                sum += part.iter().sum::<f64>();
                n += part.len();
            }
            let m = if n == 0 { 0.0 } else { sum / n as f64 };
            (m, name.as_str(), &s[a.min(s.len())..b.min(s.len())])
        })
        .collect();
    let top = means.iter().map(|m| m.0).fold(0.0, f64::max);
    if top < STILL_RAD_PER_S {
        return "still".into();
    }
    let mut movers: Vec<&(f64, &str, &[f64])> = means.iter().filter(|m| m.0 >= 0.5 * top).collect();
    movers.sort_by(|x, y| y.0.total_cmp(&x.0));
    let reps = movers.first().and_then(|m| repetitions(m.2, ((0.25 * rate).round() as usize).max(1)));
    let mut names: Vec<String> = Vec::new();
    for m in &movers {
        let name = match side(m.1) {
            Some((key, s)) => {
                let other = if s == 'L' { 'R' } else { 'L' };
                if movers.iter().any(|o| side(o.1).is_some_and(|(k, os)| k == key && os == other)) {
                    format!("{key} L+R")
                } else {
                    m.1.to_string()
                }
            }
            None => m.1.to_string(),
        };
        if !names.contains(&name) {
            names.push(name);
        }
        if names.len() == 3 {
            break;
        }
    }
    let suffix = reps.map(|r| format!(" ×{r}")).unwrap_or_default();
    let room = MAX_LABEL.saturating_sub(suffix.chars().count());
    let head: String = names.join(", ").chars().take(room).collect();
    format!("{head}{suffix}")
}

/// The ids of the `episodes` that overlap frames `[start, end)`, each once, in order of first appearance.
pub fn overlapping_episodes(episodes: &[EpisodeAnnotation], start: usize, end: usize) -> Vec<u32> {
    let mut ids: Vec<u32> = Vec::new();
    for e in episodes.iter().filter(|e| e.start < end && e.end > start) {
        if !ids.contains(&e.id) {
            ids.push(e.id);
        }
    }
    ids
}

/// The activities of a take from its bodies' segments (with symbols and parameters) and its whole-body
/// episodes. Empty when the take has no frames.
pub fn activities(
    bodies: &[BodyAnnotation],
    episodes: &[EpisodeAnnotation],
    frames: usize,
    frame_rate: f64,
    options: &ActivityOptions,
) -> Vec<ActivityAnnotation> {
    if frames == 0 {
        return Vec::new();
    }
    let f = features(bodies, frames, frame_rate, options);
    let rate = if frame_rate.is_finite() && frame_rate > 0.0 { frame_rate } else { 1.0 };
    let min_windows = ((options.min_seconds * rate / f.hop as f64).round() as usize).max(1);
    let pen = options.penalty * f.dims as f64 * (f.windows.max(2) as f64).ln();
    let stretches = partition(&f, min_windows, pen);
    let sums: Vec<Vec<f64>> = stretches
        .iter()
        .map(|&(a, b)| {
            let mut s = vec![0.0; f.dims];
            for w in a..b {
                for (x, v) in s.iter_mut().zip(&f.data[w * f.dims..(w + 1) * f.dims]) {
                    *x += v;
                }
            }
            s
        })
        .collect();
    let sizes: Vec<usize> = stretches.iter().map(|&(a, b)| b - a).collect();
    let ids = ward_ids(&sums, &sizes, options.cluster_penalty * f.dims as f64);
    // maximal: adjacent stretches with one id are one activity
    let mut merged: Vec<(u32, usize, usize)> = Vec::new();
    for (&(a, b), &id) in stretches.iter().zip(&ids) {
        let (a, b) = (a * f.hop, (b * f.hop).min(frames));
        match merged.last_mut() {
            Some(last) if last.0 == id => last.2 = b,
            _ => merged.push((id, a, b)),
        }
    }
    let seconds = |x: usize| if frame_rate > 0.0 { x as f64 / frame_rate } else { 0.0 };
    let occurrences = |id: u32| -> Vec<(usize, usize)> {
        merged.iter().filter(|m| m.0 == id).map(|m| (m.1, m.2)).collect()
    };
    merged
        .iter()
        .map(|&(id, start, end)| ActivityAnnotation {
            id,
            start,
            end,
            start_time: seconds(start),
            end_time: seconds(end),
            label: label(&f.speeds, &occurrences(id), start, end, rate),
            episodes: overlapping_episodes(episodes, start, end),
            motion: None,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::*;
    use crate::annotation::SegmentAnnotation;

    /// A segment with a newton-like parameter set.
    fn seg(start: usize, end: usize, symbol: u32, omega: f64, axis: [f64; 3]) -> SegmentAnnotation {
        let params = BTreeMap::from([
            ("omega".to_string(), omega),
            ("tau".to_string(), 0.0),
            ("axis_x".to_string(), axis[0]),
            ("axis_y".to_string(), axis[1]),
            ("axis_z".to_string(), axis[2]),
        ]);
        SegmentAnnotation {
            start,
            end,
            start_time: 0.0,
            end_time: 0.0,
            error: 0.0,
            error_linf: 0.0,
            params,
            symbol: Some(symbol),
            label: None,
        }
    }

    fn body(name: &str, segments: Vec<SegmentAnnotation>) -> BodyAnnotation {
        BodyAnnotation {
            name: name.into(),
            markers: vec![],
            model: "newton".into(),
            solver: "max-error-linf".into(),
            method: "dp".into(),
            total_error: 0.0,
            frame: None,
            bound: None,
            bound_reason: None,
            segments,
            episodes: vec![],
            contacts: Vec::new(),
            keys: None,
        }
    }

    /// Behaviour `kind` on frames `[a, b)` of one body: 0 = swings about x in 20-frame segments,
    /// fast and slower by turns (symbols 0, 1), 1 = slow turns about z in 40-frame segments (symbol 2), with a
    /// little variation from `jitter` so that no two segments are identical.
    fn behaviour(kind: u8, a: usize, b: usize, jitter: &mut u64) -> Vec<SegmentAnnotation> {
        let mut out = Vec::new();
        let mut f = a;
        let mut i = 0;
        while f < b {
            *jitter = jitter.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let j = ((*jitter >> 33) % 5) as usize;
            let (len, sym, omega, axis) = match kind {
                0 => (20 + j, (i % 2) as u32, if i % 2 == 0 { 0.05 } else { 0.02 }, [1.0, 0.0, 0.0]),
                _ => (38 + j, 2, 0.004, [0.0, 0.0, 1.0]),
            };
            let e = (f + len).min(b);
            out.push(seg(f, e, sym, omega, axis));
            f = e;
            i += 1;
        }
        out
    }

    /// Two bodies, the pattern of behaviours given, 5 s (600 frames at 120 Hz) each.
    fn take(pattern: &[u8]) -> (Vec<BodyAnnotation>, usize) {
        let mut jitter = 7;
        let mut bodies = vec![];
        for name in ["LeftKnee", "RightKnee"] {
            let mut segs = vec![];
            for (k, &kind) in pattern.iter().enumerate() {
                segs.extend(behaviour(kind, 600 * k, 600 * (k + 1), &mut jitter));
            }
            bodies.push(body(name, segs));
        }
        (bodies, 600 * pattern.len())
    }

    #[test]
    fn a_b_a_b_gives_four_activities_with_recurring_ids() {
        let (bodies, frames) = take(&[0, 1, 0, 1]);
        let acts = activities(&bodies, &[], frames, 120.0, &ActivityOptions::default());
        let ids: Vec<u32> = acts.iter().map(|a| a.id).collect();
        assert_eq!(ids, vec![0, 1, 0, 1], "{acts:?}");
        for (a, truth) in acts.iter().skip(1).zip([600, 1200, 1800]) {
            assert!(a.start.abs_diff(truth) <= 12, "cut at {} for {truth}", a.start);
        }
        // contiguous, half-open, covering the take
        assert_eq!(acts[0].start, 0);
        assert_eq!(acts.last().unwrap().end, frames);
        for w in acts.windows(2) {
            assert_eq!(w[0].end, w[1].start);
        }
        for a in &acts {
            assert!(a.label.chars().count() <= MAX_LABEL);
            assert!((a.start_time - a.start as f64 / 120.0).abs() < 1e-12);
        }
        // the fast swings are named after both knees, and counted; a recurrence has the same name
        assert!(acts[0].label.starts_with("Knee L+R ×"), "{}", acts[0].label);
        let name = |l: &str| l.split(" ×").next().unwrap_or_default().to_string();
        assert_eq!(name(&acts[0].label), name(&acts[2].label));
        assert_eq!(name(&acts[1].label), name(&acts[3].label));
    }

    #[test]
    fn one_behaviour_is_one_activity_and_three_kinds_get_three_ids() {
        let (bodies, frames) = take(&[0, 0, 0]);
        let acts = activities(&bodies, &[], frames, 120.0, &ActivityOptions::default());
        assert_eq!(acts.len(), 1, "{acts:?}");
        assert_eq!((acts[0].start, acts[0].end), (0, frames));
        // a third kind: still (every body at rest)
        let (mut bodies, frames) = take(&[0, 1, 0]);
        for b in &mut bodies {
            let mut extra = vec![];
            for k in 0..10 {
                extra.push(seg(frames + 60 * k, frames + 60 * (k + 1), 3, 0.0, [0.0, 1.0, 0.0]));
            }
            b.segments.extend(extra);
        }
        let acts = activities(&bodies, &[], frames + 600, 120.0, &ActivityOptions::default());
        let ids: Vec<u32> = acts.iter().map(|a| a.id).collect();
        assert_eq!(ids, vec![0, 1, 0, 2], "{acts:?}");
        assert_eq!(acts[3].label, "still");
    }

    #[test]
    fn episodes_overlapping_an_activity_are_listed() {
        let (bodies, frames) = take(&[0, 1]);
        let ep = |id, start, end| EpisodeAnnotation {
            id,
            start,
            end,
            start_time: 0.0,
            end_time: 0.0,
            symbols: vec![],
            label: String::new(),
        };
        let eps = vec![ep(0, 0, 300), ep(1, 300, 550), ep(0, 550, 900), ep(2, 900, 1200)];
        let acts = activities(&bodies, &eps, frames, 120.0, &ActivityOptions::default());
        assert_eq!(acts.len(), 2);
        assert_eq!(acts[0].episodes, vec![0, 1]);
        assert_eq!(acts[1].episodes, vec![0, 2]);
    }

    #[test]
    fn nothing_to_cut_gives_one_activity_or_none() {
        assert!(activities(&[], &[], 0, 120.0, &ActivityOptions::default()).is_empty());
        // no body with more than one segment: one still activity over the take
        let b = body("Hips", vec![seg(0, 100, 0, 0.0, [1.0, 0.0, 0.0])]);
        let acts = activities(&[b], &[], 100, 120.0, &ActivityOptions::default());
        assert_eq!(acts.len(), 1);
        assert_eq!((acts[0].start, acts[0].end, acts[0].id), (0, 100, 0));
        assert_eq!(acts[0].label, "still");
    }

    #[test]
    fn ward_merges_close_groups_only() {
        // two tight pairs far apart: ids by first appearance
        let sums = vec![vec![0.0], vec![10.0 * 5.0], vec![0.1 * 5.0], vec![10.1 * 5.0]];
        let sizes = vec![5; 4];
        assert_eq!(ward_ids(&sums, &sizes, 1.0), vec![0, 1, 0, 1]);
        // a penalty too small to merge anything
        assert_eq!(ward_ids(&sums, &sizes, 0.01), vec![0, 1, 2, 3]);
        // a huge one merges everything
        assert_eq!(ward_ids(&sums, &sizes, 1e9), vec![0, 0, 0, 0]);
        // the Lance–Williams update gives the cost of the merged group: {0, 2} (mean 0.05, 10 windows)
        // against {1} (mean 10, 5 windows) costs 10·5/15·9.95² = 330.0; {0, 2} against {1, 3} would be
        // 10·10/20·10.0² = 500
        let three = vec![vec![0.0], vec![10.0 * 5.0], vec![0.1 * 5.0]];
        assert_eq!(ward_ids(&three, &[5, 5, 5], 329.9), vec![0, 1, 0]);
        assert_eq!(ward_ids(&three, &[5, 5, 5], 330.1), vec![0, 0, 0]);
        assert_eq!(ward_ids(&sums, &sizes, 499.9), vec![0, 1, 0, 1]);
        assert_eq!(ward_ids(&sums, &sizes, 500.1), vec![0, 0, 0, 0]);
    }

    #[test]
    fn repetitions_count_periods() {
        let x: Vec<f64> = (0..1200).map(|i| (i as f64 * std::f64::consts::TAU / 100.0).sin()).collect();
        assert_eq!(repetitions(&x, 30), Some(12));
        assert_eq!(repetitions(&vec![1.0; 500], 30), None);
        // A lag from an absurd frame rate (fuzz finding 15: 4 x lag overflowed): no repetition, no panic.
        assert_eq!(repetitions(&x, usize::MAX), None);
        assert_eq!(repetitions(&x, usize::MAX / 3), None);
        // a ramp has no period
        let ramp: Vec<f64> = (0..500).map(|i| i as f64).collect();
        assert_eq!(repetitions(&ramp, 30), None);
    }

    #[test]
    fn sides_are_told_from_names() {
        assert_eq!(side("LeftKnee"), Some(("Knee".into(), 'L')));
        assert_eq!(side("RThumb"), Some(("Thumb".into(), 'R')));
        assert_eq!(side("UpperLeg_R"), Some(("UpperLeg".into(), 'R')));
        assert_eq!(side("lowerneck"), None);
        assert_eq!(side("Left"), None);
    }
}
