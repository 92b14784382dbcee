//! Stroke primitives: the default quantization, chosen so that the same movement done twice gets the
//! same primitive string (issue "Understanding that means something").
//!
//! What is quantized. Not the fitted parameters (ω, τ, axis, duration): on real takes a cycle's optimal
//! cuts fall a few frames apart from the previous cycle's, so its segments' durations, accelerations and
//! even their number differ, and any quantizer over them (a k-means codebook, a uniform grid) gives a new
//! string for nearly every repeat (measured: 0.06 of repeated gait cycles identical). What repeats is the
//! *direction* the body turns along its main axis: a hip flexes, then extends; a knee flexes, extends,
//! flexes, extends. So:
//! 1. each segment's net rotation `h` (rad, axis · angle, in the body's frame, see `bodies`) is read off
//!    the body's rotation path ([`rotation_path`]: the mean over its moving markers of the cumulative
//!    minimal rotation between consecutive samples; for a joint with one child this is its swing, which a
//!    plane fit of a nearly straight arc cannot tell apart from a twist);
//! 2. the body's main axis `e` is the principal eigenvector of `Σ h hᵀ` over its segments (the axis it
//!    turns about most, whichever way);
//! 3. the angle along it, `P(k) = Σ_{i<k} h_i · e` at the segment boundaries, is cut into strokes where
//!    it reverses by more than the body's reversal threshold (a zig-zag with hysteresis): normalised by
//!    the body's own range of motion, `max(floor, fraction × (p95 − p5 of P))`, so that a small joint's
//!    strokes count as a large one's, and a tremor below the floor (3°) is no stroke;
//! 4. every segment of a stroke gets the stroke's symbol: "turns +e" or "turns −e" (a body whose whole
//!    range is below the floor holds still). A stroke is one primitive occurrence; adjacent segments
//!    with one symbol are one movement that the optimal segmentation cut where its acceleration changed.
//!
//! How coarse: two directions per body (plus "holds still"). Finer classes (tempo, amplitude, a second
//! axis) were tried on the two walks with at least three cycles and made repeats differ more often than
//! they told movements apart (see `scripts/measure_understanding.py`, part 3).
//!
//! Bodies that translate (the root's path) are quantized by the words of their motion (`walks forward`,
//! `stands`, `rises`: [`vocabulary`](super::vocabulary)) without the tempo, for the same reason.
//!
//! What it leaves to others: the segmentation (`segment`), the words (`vocabulary`), and the episodes
//! found on the stroke sequence (`episodes`).

use crate::bodies::BodyTrajectories;

/// The reversal threshold of a body: `max(floor, fraction × robust range)` (radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StrokeRule {
    /// The least reversal (rad) that ends a stroke, and the least range of motion that is not holding
    /// still.
    pub floor: f64,
    /// The fraction of the body's robust range of motion (p95 − p5 of its angle along the main axis)
    /// that a reversal must exceed.
    pub fraction: f64,
}

impl Default for StrokeRule {
    /// 3° and 5 % (chosen on the pymo and CMU 131 walks; see the module doc).
    fn default() -> Self {
        StrokeRule { floor: 3f64.to_radians(), fraction: 0.05 }
    }
}

/// A body's segments as strokes.
#[derive(Debug, Clone, PartialEq)]
pub struct Strokes {
    /// The body's main axis (unit; zero when the body does not turn).
    pub axis: [f64; 3],
    /// Per segment: `Some(true)` turning along `+axis`, `Some(false)` along `−axis`, `None` holding still.
    pub direction: Vec<Option<bool>>,
    /// Per segment: its net angle along the axis (rad).
    pub angle: Vec<f64>,
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// The rotation vector taking direction `a` to direction `b` about the origin (zero when either is zero
/// or they are parallel).
fn rotvec(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    let w = cross(a, b);
    let s = dot(w, w).sqrt();
    if s <= 1e-300 || !s.is_finite() {
        return [0.0; 3];
    }
    let k = s.atan2(dot(a, b)) / s;
    [w[0] * k, w[1] * k, w[2] * k]
}

/// Per frame, the body's cumulative rotation (rad, axis · angle): the mean over its markers that move of
/// the sum of the minimal rotations between consecutive valid samples about the joint centre. Constant
/// across a gap (the step across it counts when the marker reappears). A body with no marker that moves
/// has a zero path.
pub fn rotation_path(t: &BodyTrajectories) -> Vec<[f64; 3]> {
    let (n, m) = (t.frames, t.markers);
    let mut path = vec![[0.0; 3]; n];
    let mut used = 0usize;
    for i in 0..m {
        let mut cur = [0.0; 3];
        let mut prev: Option<[f64; 3]> = None;
        let mut moved = false;
        let mut mine = vec![[0.0; 3]; n];
        for (f, slot) in mine.iter_mut().enumerate() {
            if let Some(q) = t.get(f, i) {
                if let Some(p) = prev {
                    let r = rotvec(p, q);
                    moved |= r != [0.0; 3];
                    cur = [cur[0] + r[0], cur[1] + r[1], cur[2] + r[2]];
                }
                prev = Some(q);
            }
            *slot = cur;
        }
        if moved {
            used += 1;
            for (p, q) in path.iter_mut().zip(&mine) {
                *p = [p[0] + q[0], p[1] + q[1], p[2] + q[2]];
            }
        }
    }
    if used > 1 {
        let k = 1.0 / used as f64;
        for p in &mut path {
            *p = [p[0] * k, p[1] * k, p[2] * k];
        }
    }
    path
}

/// The net change of `path` over each segment `[start, end)`, read from frame `start` to frame `end`
/// (the next segment's first frame; the last frame for the last segment), so that the changes add up.
pub fn net_changes(path: &[[f64; 3]], segments: &[(usize, usize)]) -> Vec<[f64; 3]> {
    let last = path.len().saturating_sub(1);
    segments
        .iter()
        .map(|&(a, b)| match (path.get(a.min(last)), path.get(b.min(last))) {
            (Some(p), Some(q)) => [q[0] - p[0], q[1] - p[1], q[2] - p[2]],
            _ => [0.0; 3],
        })
        .collect()
}

/// The principal eigenvector of a symmetric 3×3 (power iteration from the largest column; exact enough
/// for a direction, and deterministic).
fn principal(a: [[f64; 3]; 3]) -> [f64; 3] {
    let col = (0..3).max_by(|&i, &j| a[i][i].total_cmp(&a[j][j])).unwrap_or(0);
    let mut v = [a[0][col], a[1][col], a[2][col]];
    for _ in 0..200 {
        let w = [dot(a[0], v), dot(a[1], v), dot(a[2], v)];
        let n = dot(w, w).sqrt();
        if !(n > 0.0 && n.is_finite()) {
            return [0.0; 3];
        }
        let w = [w[0] / n, w[1] / n, w[2] / n];
        if (dot(w, v) / dot(v, v).sqrt()).abs() > 1.0 - 1e-15 {
            v = w;
            break;
        }
        v = w;
    }
    let n = dot(v, v).sqrt();
    if n > 0.0 { [v[0] / n, v[1] / n, v[2] / n] } else { [0.0; 3] }
}

/// The `q`-quantile (0..1) of `values` (nearest rank on a sorted copy).
fn quantile(values: &[f64], q: f64) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// The turning points of `p` (indices) with reversal threshold `delta`: the first and last index, and
/// every extreme that the sequence then leaves by at least `delta` in the other direction.
pub fn zigzag(p: &[f64], delta: f64) -> Vec<usize> {
    let Some(last) = p.len().checked_sub(1) else {
        return Vec::new();
    };
    let mut turns = vec![0];
    let mut ext = 0;
    let mut dir = 0i8;
    for i in 1..p.len() {
        match dir {
            0 => {
                if (p[i] - p[0]).abs() >= delta {
                    dir = if p[i] > p[0] { 1 } else { -1 };
                    ext = i;
                } else if (p[i] - p[0]).abs() > (p[ext] - p[0]).abs() {
                    ext = i;
                }
            }
            1 if p[i] >= p[ext] => ext = i,
            -1 if p[i] <= p[ext] => ext = i,
            1 if p[ext] - p[i] >= delta => {
                turns.push(ext);
                dir = -1;
                ext = i;
            }
            -1 if p[i] - p[ext] >= delta => {
                turns.push(ext);
                dir = 1;
                ext = i;
            }
            _ => {}
        }
    }
    if *turns.last().unwrap_or(&0) != last {
        turns.push(last);
    }
    turns.dedup();
    turns
}

/// A body's segments cut into strokes from their net rotations `net` (one per segment, in order).
pub fn strokes(net: &[[f64; 3]], rule: &StrokeRule) -> Strokes {
    let mut scatter = [[0.0; 3]; 3];
    for h in net.iter().filter(|h| h.iter().all(|x| x.is_finite())) {
        for (r, row) in scatter.iter_mut().enumerate() {
            for (c, cell) in row.iter_mut().enumerate() {
                *cell += h[r] * h[c];
            }
        }
    }
    let mut axis = principal(scatter);
    let angle: Vec<f64> =
        net.iter().map(|h| if h.iter().all(|x| x.is_finite()) { dot(*h, axis) } else { 0.0 }).collect();
    // P at the boundaries 0..=K
    let mut p = Vec::with_capacity(net.len() + 1);
    p.push(0.0);
    for a in &angle {
        p.push(p.last().copied().unwrap_or(0.0) + a);
    }
    let range = quantile(&p, 0.95) - quantile(&p, 0.05);
    let full =
        p.iter().copied().fold(f64::NEG_INFINITY, f64::max) - p.iter().copied().fold(f64::INFINITY, f64::min);
    if full.is_nan() || full < rule.floor {
        return Strokes { axis: [0.0; 3], direction: vec![None; net.len()], angle };
    }
    // A fixed sign for the axis: the first stroke turns along +axis.
    let delta = rule.floor.max(rule.fraction * range);
    let turns = zigzag(&p, delta);
    if let [a, b, ..] = turns[..]
        && p[b] < p[a]
    {
        axis = [-axis[0], -axis[1], -axis[2]];
        for x in &mut p {
            *x = -*x;
        }
    }
    let angle: Vec<f64> = p.windows(2).map(|w| w[1] - w[0]).collect();
    let mut direction = vec![None; net.len()];
    for w in turns.windows(2) {
        let up = p[w[1]] >= p[w[0]];
        for d in direction.iter_mut().take(w[1]).skip(w[0]) {
            *d = Some(up);
        }
    }
    Strokes { axis, direction, angle }
}

/// Runs of equal symbols: `(symbol, first index, one past the last)`.
pub fn runs(symbols: &[u32]) -> Vec<(u32, usize, usize)> {
    let mut out: Vec<(u32, usize, usize)> = Vec::new();
    for (i, &s) in symbols.iter().enumerate() {
        match out.last_mut() {
            Some(r) if r.0 == s => r.2 = i + 1,
            _ => out.push((s, i, i + 1)),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zigzag_ignores_reversals_below_the_threshold() {
        let p = [0.0, 1.0, 2.0, 1.9, 3.0, 1.0, 0.5, 0.6, 2.5];
        assert_eq!(zigzag(&p, 0.5), vec![0, 4, 6, 8]);
        assert_eq!(zigzag(&p, 0.05), vec![0, 2, 3, 4, 6, 8]);
        assert_eq!(zigzag(&p, 10.0), vec![0, 8]);
        assert_eq!(zigzag(&[], 1.0), Vec::<usize>::new());
        assert_eq!(zigzag(&[1.0], 1.0), vec![0]);
    }

    /// Two cycles of a hip swinging ±20° about x, cut at different frames each cycle: the same strokes.
    #[test]
    fn repeated_swings_give_the_same_strokes_whatever_the_cuts() {
        let frames = 240;
        let angle = |f: usize| 20f64.to_radians() * (std::f64::consts::TAU * f as f64 / 120.0).sin();
        // the child below the joint swinging about x, with a little twist noise about y
        let positions: Vec<[f64; 3]> = (0..frames)
            .map(|f| {
                let a = angle(f);
                [0.002 * (f as f64 * 0.7).sin(), -0.4 * a.cos(), 0.4 * a.sin()]
            })
            .collect();
        let t = BodyTrajectories::from_positions(frames, 1, positions);
        let path = rotation_path(&t);
        let cuts_a = [0, 17, 30, 55, 70, 95, 120, 134, 152, 171, 190, 212, 240];
        let segs: Vec<(usize, usize)> = cuts_a.windows(2).map(|w| (w[0], w[1])).collect();
        let s = strokes(&net_changes(&path, &segs), &StrokeRule::default());
        assert!(s.axis[0].abs() > 0.99, "{:?}", s.axis);
        let dirs: Vec<bool> = s.direction.iter().map(|d| d.expect("moves")).collect();
        // up to the peak at 30, down to the trough at 90 (cut at 95: within a segment), up to 150 …
        let first: Vec<bool> = dirs[..6].to_vec();
        let second: Vec<bool> = dirs[6..].to_vec();
        let collapse = |d: &[bool]| {
            let mut v: Vec<bool> = d.to_vec();
            v.dedup();
            v
        };
        assert_eq!(collapse(&first), collapse(&second), "{dirs:?}");
        assert_eq!(collapse(&dirs), vec![true, false, true, false, true]);
    }

    #[test]
    fn a_body_that_barely_turns_holds_still() {
        let positions: Vec<[f64; 3]> =
            (0..50).map(|f| [0.0, -0.4, 0.4 * (0.01 * (f as f64 * 0.3).sin()).sin()]).collect();
        let t = BodyTrajectories::from_positions(50, 1, positions);
        let s = strokes(&net_changes(&rotation_path(&t), &[(0, 25), (25, 50)]), &StrokeRule::default());
        assert_eq!(s.direction, vec![None, None]);
    }

    #[test]
    fn runs_merge_equal_neighbours() {
        assert_eq!(runs(&[0, 0, 1, 1, 1, 0, 2]), vec![(0, 0, 2), (1, 2, 5), (0, 5, 6), (2, 6, 7)]);
        assert!(runs(&[]).is_empty());
    }
}
