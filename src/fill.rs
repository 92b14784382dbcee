//! Gap filling (`--fill-gaps`): a marker's missing samples rebuilt from the rigid body it moves with, or
//! from its own curve, each filled stretch recorded with the method that filled it, so that filled is
//! never mistaken for measured.
//!
//! A Take → Take step between `bodies` (whose automatic grouping says which markers move together) and
//! `segment` (which, with `--fill-gaps`, sees the filled samples as data). For each gap of a marker up to
//! `max_gap` seconds long, the sources the take has:
//! - **rigid** ([`FillMethod::Rigid`]): the marker's body seen through at least 3 other markers that are
//!   visible over the whole gap and both its edges. Donors are ranked two ways: near the gap (the body's
//!   other markers from [`bodies::auto_marker_groups`] first, then the markers whose distance to it varies
//!   least beside the gap) and over the whole take. Each frame's pose of the donors relative to the frame
//!   before the gap is a weighted Kabsch fit; the marker's position in that moving frame is carried from
//!   the frame before the gap and from the frame after it, blended linearly across the gap (Vicon's
//!   rigid-body fill, with the donors chosen from the data rather than by a person). A gap at the take's
//!   start or end is carried from its one side.
//! - **curve** ([`FillMethod::Curve`]): a cubic Hermite curve between the samples on either side, with
//!   the slopes of local quadratic fits: for a lone marker, or a body blind at that time.
//!
//! The best source is chosen on the take's own truth (`best_fill`): the curve and the rigid fills from
//! several donor sets each rebuild stretches of the gap's length just before and after it, where the
//! marker was seen, and the one with the least error fills the gap. Otherwise (longer than `max_gap`, or no
//! source spans it) a gap stays a gap, listed in [`FillReport::unfilled`] for the caller to warn about.
//! The constants below were chosen on c3dorg-s03_gait-pig and cmu_85_02 (`scripts/measure_fill.py`
//! reports the other takes apart).
//!
//! A filled sample gets residual 0 (the C3D convention for an interpolated point) and camera mask 0; the
//! fill reads only measured samples, never another fill. Model outputs (C3D angles, forces, ...) are
//! never filled. What it leaves to others: the annotation's list of filled stretches (the command line
//! puts [`FillReport::filled`] there) and writing the flags (each writer).

use nalgebra::{Matrix3, Vector3};

use crate::Take;
use crate::annotation::{FilledMarker, FilledStretch};
use crate::bodies;

/// The default longest gap filled, seconds.
pub const DEFAULT_MAX_GAP: f64 = 0.5;

/// Most donor markers a rigid fill uses: beyond the three a pose needs, more of them average out the
/// skin's motion of each one.
const MAX_DONORS: usize = 6;

/// A donor whose distance to the gapped marker has a standard deviation above this near the gap (metres)
/// does not move with it rigidly enough to carry it.
const DONOR_SD: f64 = 0.015;

/// Donors this close to a line (the second singular value of their spread, metres) leave the rotation
/// about that line unknown.
const MIN_SPREAD: f64 = 0.01;

/// How a stretch was filled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FillMethod {
    /// From the marker's rigid body, seen through its other markers.
    Rigid,
    /// From the marker's own curve on either side.
    Curve,
}

impl FillMethod {
    /// The name the annotation and `inspect` use.
    pub fn name(self) -> &'static str {
        match self {
            FillMethod::Rigid => "rigid",
            FillMethod::Curve => "curve",
        }
    }
}

/// One filled stretch: frames `[start, end)` of marker `marker` (the take's index).
#[derive(Debug, Clone, PartialEq)]
pub struct Filled {
    pub marker: usize,
    pub start: usize,
    pub end: usize,
    pub method: FillMethod,
    /// The markers that carried a rigid fill (the take's indices); empty for a curve.
    pub donors: Vec<usize>,
}

/// One gap left a gap, and why ("longer than the longest gap filled", "no source spans it").
#[derive(Debug, Clone, PartialEq)]
pub struct Unfilled {
    pub marker: usize,
    pub start: usize,
    pub end: usize,
    pub reason: &'static str,
}

/// What [`fill_gaps`] did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FillReport {
    /// In marker order, then frame order.
    pub filled: Vec<Filled>,
    pub unfilled: Vec<Unfilled>,
}

impl FillReport {
    /// Samples filled.
    pub fn samples(&self) -> usize {
        self.filled.iter().map(|f| f.end - f.start).sum()
    }

    /// The filled stretches as the annotation lists them, per marker (labels from `take`).
    pub fn annotation(&self, take: &Take) -> Vec<FilledMarker> {
        let label =
            |m: usize| take.markers.as_ref().and_then(|k| k.labels.get(m).cloned()).unwrap_or_default();
        let rate = if take.frame_rate > 0.0 { take.frame_rate } else { 1.0 };
        let mut out: Vec<(usize, FilledMarker)> = Vec::new();
        for f in &self.filled {
            let stretch = FilledStretch {
                start: f.start,
                end: f.end,
                start_time: f.start as f64 / rate,
                end_time: f.end as f64 / rate,
                method: f.method.name().into(),
                donors: f.donors.iter().map(|&d| label(d)).collect(),
            };
            match out.last_mut() {
                Some((m, fm)) if *m == f.marker => fm.stretches.push(stretch),
                _ => out.push((f.marker, FilledMarker { marker: label(f.marker), stretches: vec![stretch] })),
            }
        }
        out.into_iter().map(|(_, fm)| fm).collect()
    }

    /// One line on what was left a gap, or `None` when every gap was filled: how many, why, and the
    /// first few by marker and frames.
    pub fn unfilled_summary(&self, take: &Take, max_gap: f64) -> Option<String> {
        if self.unfilled.is_empty() {
            return None;
        }
        let label =
            |m: usize| take.markers.as_ref().and_then(|k| k.labels.get(m).cloned()).unwrap_or_default();
        let long = self.unfilled.iter().filter(|u| u.reason.starts_with("longer")).count();
        let listed: Vec<String> = self
            .unfilled
            .iter()
            .take(4)
            .map(|u| format!("{} frames {}..{}", label(u.marker), u.start, u.end))
            .collect();
        let more = self.unfilled.len().saturating_sub(listed.len());
        Some(format!(
            "--fill-gaps left {} gap(s) unfilled ({long} longer than --max-gap {max_gap} s, {} with no source \
             spanning them): {}{}",
            self.unfilled.len(),
            self.unfilled.len() - long,
            listed.join(", "),
            if more > 0 { format!(" and {more} more") } else { String::new() }
        ))
    }
}

/// Fills every marker gap up to `max_gap` seconds (see the module docs); a take without markers is left
/// as it is. Samples are changed only where the report says they were filled.
pub fn fill_gaps(take: &mut Take, max_gap: f64) -> FillReport {
    let frames = take.frames;
    let outputs = bodies::model_outputs(take);
    let Some(markers) = take.markers.as_ref() else { return FillReport::default() };
    let n = markers.count();
    if n == 0 || frames == 0 || markers.sample_count() != frames * n {
        return FillReport::default();
    }
    let mut pos = vec![[f64::NAN; 3]; frames * n];
    let mut valid = vec![false; frames * n];
    let mut trusted = vec![false; frames * n];
    for i in 0..frames * n {
        let p = markers.position(i);
        if markers.residual(i) >= 0.0 && p.iter().all(|c| c.is_finite()) {
            valid[i] = true;
            // A sample at exactly (0, 0, 0) is measured as the file says, but some writers mark gaps that
            // way: it carries no fill.
            if p != [0.0; 3] {
                trusted[i] = true;
                pos[i] = [p[0] as f64, p[1] as f64, p[2] as f64];
            }
        }
    }
    let seen: Vec<bool> = (0..n).map(|m| (0..frames).any(|f| valid[f * n + m])).collect();
    let usable: Vec<usize> =
        (0..n).filter(|&m| seen[m] && !outputs.get(m).copied().unwrap_or(false)).collect();
    let mut body_of = vec![usize::MAX; n];
    for (b, group) in
        bodies::auto_marker_groups(markers, frames, bodies::AUTO_TOLERANCE, &usable).into_iter().enumerate()
    {
        for m in group {
            body_of[m] = b;
        }
    }
    let data = Data { frames, n, pos, valid, trusted, body_of, usable, rate: take.frame_rate };
    let longest = if max_gap.is_finite() && take.frame_rate > 0.0 {
        (max_gap * take.frame_rate + 1e-9).floor().max(0.0) as usize
    } else {
        0
    };

    let mut report = FillReport::default();
    let mut fills: Vec<(usize, usize, Vec<[f64; 3]>)> = Vec::new();
    for &m in &data.usable {
        for (a, b) in data.gaps(m) {
            if b - a > longest {
                report.unfilled.push(Unfilled {
                    marker: m,
                    start: a,
                    end: b,
                    reason: "longer than the longest gap filled",
                });
                continue;
            }
            let Some((method, donors, points)) = best_fill(&data, m, a, b) else {
                report.unfilled.push(Unfilled {
                    marker: m,
                    start: a,
                    end: b,
                    reason: "no source spans it (at the take's edge, and no body sees it)",
                });
                continue;
            };
            report.filled.push(Filled { marker: m, start: a, end: b, method, donors });
            fills.push((m, a, points));
        }
    }
    if fills.is_empty() {
        return report;
    }
    let Some(markers) = take.markers.as_mut() else { return report };
    let samples = markers.float_mut();
    for (m, a, points) in fills {
        for (k, p) in points.into_iter().enumerate() {
            let i = (a + k) * n + m;
            samples.positions[i] = [p[0] as f32, p[1] as f32, p[2] as f32];
            samples.residuals[i] = 0.0;
            samples.camera_masks[i] = 0;
        }
    }
    report
}

/// The measured samples, frame-major like the take's.
struct Data {
    frames: usize,
    n: usize,
    pos: Vec<[f64; 3]>,
    /// Measured (what the gaps are runs of the opposite of).
    valid: Vec<bool>,
    /// Measured and not at exactly (0, 0, 0): what a fill may stand on.
    trusted: Vec<bool>,
    /// Each marker's automatic body (usize::MAX: none).
    body_of: Vec<usize>,
    usable: Vec<usize>,
    rate: f64,
}

impl Data {
    #[inline]
    fn get(&self, f: usize, m: usize) -> Option<Vector3<f64>> {
        let i = f * self.n + m;
        self.trusted[i].then(|| Vector3::from(self.pos[i]))
    }

    /// A marker's gaps `[a, b)`: every run of missing frames, at the take's edges too, unless it is never
    /// seen at all.
    fn gaps(&self, m: usize) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        let mut start = None;
        for f in 0..self.frames {
            match (self.valid[f * self.n + m], start) {
                (false, None) => start = Some(f),
                (true, Some(a)) => {
                    out.push((a, f));
                    start = None;
                }
                _ => {}
            }
        }
        if let Some(a) = start {
            out.push((a, self.frames));
        }
        out.retain(|&(a, b)| !(a == 0 && b == self.frames));
        out
    }

    /// The frames a fill of `[a, b)` stands on: the one before (if any) and the one after (if any).
    fn anchors(&self, a: usize, b: usize) -> (Option<usize>, Option<usize>) {
        (a.checked_sub(1), (b < self.frames).then_some(b))
    }

    /// Stretches `[a', b')` of `len` frames beside the gap `[a, b)` (two before it and two after it, the
    /// nearest first), where the marker was seen from the frame before to the frame after: where a source
    /// can be tried against the truth.
    fn trials(&self, m: usize, a: usize, b: usize, len: usize) -> Vec<(usize, usize)> {
        let seen = |lo: usize, hi: usize| (lo..=hi).all(|f| self.trusted[f * self.n + m]);
        let mut out = Vec::new();
        for k in 0..2 {
            let shift = k * len;
            // before: [a - 1 - len - shift, a - 1 - shift), anchors one frame either side
            if a >= len + shift + 2 && seen(a - len - shift - 2, a - 1 - shift) {
                out.push((a - 1 - len - shift, a - 1 - shift));
            }
            if b + len + shift + 1 < self.frames && seen(b + shift, b + len + shift + 1) {
                out.push((b + 1 + shift, b + 1 + len + shift));
            }
        }
        out
    }

    /// Donors for marker `m`'s gap `[a, b)`: markers seen on every frame from the anchor before to the
    /// anchor after, ranked two ways, at most [`MAX_DONORS`] each: near the gap (the body's own markers
    /// first, then the others whose distance to `m` varies least within a window beside the gap, each
    /// within [`DONOR_SD`]), and over the whole take (the distance's standard deviation wherever both were
    /// seen, as a person picking donors would judge them).
    fn donors(&self, m: usize, a: usize, b: usize) -> (Vec<usize>, Vec<usize>) {
        let (left, right) = self.anchors(a, b);
        let lo = left.unwrap_or(a);
        let hi = right.unwrap_or(b - 1);
        let window = ((0.5 * self.rate).round() as usize).max(b - a).max(5);
        let near: Vec<usize> = (a.saturating_sub(window)..a)
            .chain(b..(b + window).min(self.frames))
            .filter(|&f| self.trusted[f * self.n + m])
            .collect();
        let sd = |d: usize, frames: &mut dyn Iterator<Item = usize>| -> Option<f64> {
            let (mut k, mut s1, mut s2) = (0usize, 0.0, 0.0);
            for f in frames {
                if let (Some(p), Some(q)) = (self.get(f, m), self.get(f, d)) {
                    let dist = (p - q).norm();
                    k += 1;
                    s1 += dist;
                    s2 += dist * dist;
                }
            }
            (k >= 3).then(|| {
                let mean = s1 / k as f64;
                (s2 / k as f64 - mean * mean).max(0.0).sqrt()
            })
        };
        let mut local: Vec<(bool, f64, usize)> = Vec::new();
        let mut whole: Vec<(f64, usize)> = Vec::new();
        for &d in &self.usable {
            if d == m || !(lo..=hi).all(|f| self.trusted[f * self.n + d]) {
                continue;
            }
            if let Some(v) = sd(d, &mut near.iter().copied())
                && v <= DONOR_SD
            {
                let own = self.body_of[m] != usize::MAX && self.body_of[d] == self.body_of[m];
                local.push((!own, v, d));
            }
            if let Some(v) = sd(d, &mut (0..self.frames)) {
                whole.push((v, d));
            }
        }
        local.sort_by(|x, y| x.0.cmp(&y.0).then(x.1.total_cmp(&y.1)));
        whole.sort_by(|x, y| x.0.total_cmp(&y.0));
        (
            local.into_iter().take(MAX_DONORS).map(|s| s.2).collect(),
            whole.into_iter().take(MAX_DONORS).map(|s| s.1).collect(),
        )
    }
}

/// The best fill of marker `m`'s gap `[a, b)`: of the curve and rigid fills from several donor sets (the
/// best 3, 4, ... of either ranking of [`Data::donors`], and every 3 of the best 5 near the gap), the one
/// that rebuilds best the stretches of the same length beside the gap where the marker was seen
/// ([`Data::trials`]): the source is chosen on the take's own truth. Without such a stretch, the rigid
/// fill from the most donors near the gap, else the curve.
fn best_fill(data: &Data, m: usize, a: usize, b: usize) -> Option<(FillMethod, Vec<usize>, Vec<[f64; 3]>)> {
    let (local, whole) = data.donors(m, a, b);
    let mut candidates: Vec<Option<Vec<usize>>> = Vec::new();
    let mut add = |c: Vec<usize>| {
        let mut key = c.clone();
        key.sort_unstable();
        let seen = candidates.iter().flatten().any(|d| {
            let mut k = d.clone();
            k.sort_unstable();
            k == key
        });
        if !seen {
            candidates.push(Some(c));
        }
    };
    for k in (3..=local.len()).rev() {
        add(local[..k].to_vec());
    }
    for k in (3..=whole.len()).rev() {
        add(whole[..k].to_vec());
    }
    let top = &local[..local.len().min(5)];
    for i in 0..top.len() {
        for j in i + 1..top.len() {
            for k in j + 1..top.len() {
                add(vec![top[i], top[j], top[k]]);
            }
        }
    }
    candidates.push(None);
    let fill = |c: Option<&[usize]>, a: usize, b: usize| match c {
        Some(d) => rigid_fill(data, m, a, b, d),
        None => curve_fill(data, m, a, b),
    };
    // Trials as long as the gap; where the take has none, shorter ones still say which source is better.
    let mut trials = Vec::new();
    let mut len = b - a;
    while trials.is_empty() && len >= 2 {
        trials = data.trials(m, a, b, len);
        len /= 2;
    }
    let mut scored: Vec<(f64, usize)> = Vec::new();
    for (ci, c) in candidates.iter().enumerate() {
        let (mut sum, mut count) = (0.0, 0usize);
        for &(ta, tb) in &trials {
            if let Some(trial) = fill(c.as_deref(), ta, tb) {
                for (f, p) in (ta..tb).zip(&trial) {
                    if let Some(q) = data.get(f, m) {
                        sum += (Vector3::from(*p) - q).norm_squared();
                        count += 1;
                    }
                }
            }
        }
        // a source that cannot be tried beside the gap ranks after those that can, in the order above
        scored.push((if count > 0 { (sum / count as f64).sqrt() } else { f64::INFINITY }, ci));
    }
    scored.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    scored.into_iter().find_map(|(_, ci)| {
        let c = candidates[ci].as_deref();
        let points = fill(c, a, b)?;
        Some(match c {
            Some(d) => (FillMethod::Rigid, d.to_vec(), points),
            None => (FillMethod::Curve, Vec::new(), points),
        })
    })
}

/// A pose `x -> r x + t` that takes the weighted points `from` onto `to` in the least-squares sense
/// (Kabsch), or `None` when they are too close to a line to fix a rotation.
fn kabsch(
    from: &[Vector3<f64>],
    to: &[Vector3<f64>],
    weights: &[f64],
) -> Option<(Matrix3<f64>, Vector3<f64>)> {
    let total: f64 = weights.iter().sum();
    if from.len() < 3 || total <= 0.0 {
        return None;
    }
    let cf = from.iter().zip(weights).map(|(p, w)| p * *w).sum::<Vector3<f64>>() / total;
    let ct = to.iter().zip(weights).map(|(p, w)| p * *w).sum::<Vector3<f64>>() / total;
    let mut h = Matrix3::zeros();
    for ((p, q), w) in from.iter().zip(to).zip(weights) {
        h += (p - cf) * (q - ct).transpose() * *w;
    }
    let svd = h.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let mut d = Matrix3::identity();
    if (vt.transpose() * u.transpose()).determinant() < 0.0 {
        d[(2, 2)] = -1.0;
    }
    let r = vt.transpose() * d * u.transpose();
    Some((r, ct - r * cf))
}

/// Whether points spread in two directions by at least [`MIN_SPREAD`].
fn spread(points: &[Vector3<f64>]) -> bool {
    if points.len() < 3 {
        return false;
    }
    let c = points.iter().sum::<Vector3<f64>>() / points.len() as f64;
    let mut cov = Matrix3::zeros();
    for p in points {
        cov += (p - c) * (p - c).transpose();
    }
    let mut s: Vec<f64> = cov.symmetric_eigenvalues().iter().map(|v| v.max(0.0)).collect();
    s.sort_by(|a, b| b.total_cmp(a));
    (s[1] / points.len() as f64).sqrt() >= MIN_SPREAD
}

/// The rigid fill of marker `m`'s gap `[a, b)` from `donors` (see the module docs), or `None` when they
/// cannot carry it.
fn rigid_fill(data: &Data, m: usize, a: usize, b: usize, donors: &[usize]) -> Option<Vec<[f64; 3]>> {
    if donors.len() < 3 {
        return None;
    }
    let (left, right) = data.anchors(a, b);
    let reference = left.or(right)?;
    let at = |f: usize| -> Option<Vec<Vector3<f64>>> { donors.iter().map(|&d| data.get(f, d)).collect() };
    let base = at(reference)?;
    if !spread(&base) {
        return None;
    }
    // Donors closer to the gapped marker weigh more: their skin moves with it.
    let target = data.get(reference, m)?;
    let weights: Vec<f64> = base.iter().map(|p| 1.0 / (0.05 + (p - target).norm())).collect();
    // The marker in the reference frame's donor configuration, from each side.
    let local = |f: usize| -> Option<Vector3<f64>> {
        let (r, t) = kabsch(&base, &at(f)?, &weights)?;
        Some(r.transpose() * (data.get(f, m)? - t))
    };
    let from_left = left.map(local).map(|v| v.ok_or(())).transpose().ok()?;
    let from_right = right.map(local).map(|v| v.ok_or(())).transpose().ok()?;
    let mut out = Vec::with_capacity(b - a);
    for f in a..b {
        let y = match (from_left, from_right, left, right) {
            (Some(l), Some(r), Some(fl), Some(fr)) => {
                let w = (f - fl) as f64 / (fr - fl) as f64;
                l * (1.0 - w) + r * w
            }
            (Some(l), None, ..) => l,
            (None, Some(r), ..) => r,
            _ => return None,
        };
        let (r, t) = kabsch(&base, &at(f)?, &weights)?;
        let x = r * y + t;
        out.push([x.x, x.y, x.z]);
    }
    Some(out)
}

/// The slope (per frame) at anchor `f` of marker `m`, from a quadratic fit through up to 5 contiguous
/// measured frames ending (`dir` = -1) or starting (`dir` = +1) there; 0 with a single frame.
fn slope(data: &Data, m: usize, f: usize, dir: i64) -> Vector3<f64> {
    let mut pts: Vec<(f64, Vector3<f64>)> = Vec::new();
    for k in 0..5i64 {
        let g = f as i64 + dir * k;
        if g < 0 || g >= data.frames as i64 {
            break;
        }
        match data.get(g as usize, m) {
            Some(p) => pts.push(((dir * k) as f64, p)),
            None => break,
        }
    }
    match pts.len() {
        0 | 1 => Vector3::zeros(),
        2 => (pts[1].1 - pts[0].1) / pts[1].0,
        _ => {
            // least squares p(t) = c0 + c1 t + c2 t², slope at t = 0 is c1
            let mut ata = Matrix3::<f64>::zeros();
            let mut atb = [Vector3::zeros(); 3];
            for (t, p) in &pts {
                let row = [1.0, *t, t * t];
                for i in 0..3 {
                    for j in 0..3 {
                        ata[(i, j)] += row[i] * row[j];
                    }
                    atb[i] += p * row[i];
                }
            }
            let Some(inv) = ata.try_inverse() else { return Vector3::zeros() };
            atb[0] * inv[(1, 0)] + atb[1] * inv[(1, 1)] + atb[2] * inv[(1, 2)]
        }
    }
}

/// The curve fill of an interior gap: a cubic Hermite curve from the frame before to the frame after.
fn curve_fill(data: &Data, m: usize, a: usize, b: usize) -> Option<Vec<[f64; 3]>> {
    let (Some(fl), Some(fr)) = data.anchors(a, b) else { return None };
    let (p0, p1) = (data.get(fl, m)?, data.get(fr, m)?);
    let span = (fr - fl) as f64;
    let (m0, m1) = (slope(data, m, fl, -1) * span, slope(data, m, fr, 1) * span);
    Some(
        (a..b)
            .map(|f| {
                let s = (f - fl) as f64 / span;
                let (s2, s3) = (s * s, s * s * s);
                let x = p0 * (2.0 * s3 - 3.0 * s2 + 1.0)
                    + m0 * (s3 - 2.0 * s2 + s)
                    + p1 * (-2.0 * s3 + 3.0 * s2)
                    + m1 * (s3 - s2);
                [x.x, x.y, x.z]
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::take::{Format, Markers, Source, UpAxis};

    /// A take of `n` markers over `frames` frames at 100 Hz, positions from `at(frame, marker)`.
    fn take(frames: usize, n: usize, at: impl Fn(usize, usize) -> [f64; 3]) -> Take {
        let mut positions = Vec::new();
        for f in 0..frames {
            for m in 0..n {
                let p = at(f, m);
                positions.push([p[0] as f32, p[1] as f32, p[2] as f32]);
            }
        }
        Take {
            frame_rate: 100.0,
            frames,
            first_frame: 1,
            skeleton: None,
            markers: Some(Markers::new(
                (0..n).map(|m| format!("M{m}")).collect(),
                vec![String::new(); n],
                positions,
                vec![1.0; frames * n],
                vec![0; frames * n],
            )),
            events: Vec::new(),
            analog: None,
            source: Source {
                format: Format::C3d,
                file_name: "t.c3d".into(),
                unit: "m".into(),
                metres_per_unit: 1.0,
                unit_origin: "file".into(),
                up_axis: UpAxis::Y,
                frame_rate: 100.0,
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

    fn blank(take: &mut Take, m: usize, a: usize, b: usize) {
        let mk = take.markers.as_mut().unwrap();
        let n = mk.count();
        let s = mk.float_mut();
        for f in a..b {
            s.positions[f * n + m] = [f32::NAN; 3];
            s.residuals[f * n + m] = -1.0;
        }
    }

    /// Four markers on a body that turns and travels: the turning corner of a tetrahedron.
    fn turning(f: usize, m: usize) -> [f64; 3] {
        let corners = [[0.0, 0.0, 0.0], [0.2, 0.0, 0.0], [0.0, 0.15, 0.0], [0.05, 0.05, 0.1]];
        let th = f as f64 * 0.03;
        let c = corners[m];
        let (s, co) = th.sin_cos();
        [co * c[0] + s * c[2] + 0.01 * f as f64, c[1] + 1.0, -s * c[0] + co * c[2]]
    }

    #[test]
    fn a_rigid_body_fills_a_marker_exactly_and_flags_it() {
        let mut t = take(200, 4, turning);
        blank(&mut t, 3, 60, 110);
        let report = fill_gaps(&mut t, 0.5);
        assert_eq!(report.filled.len(), 1);
        assert_eq!(report.filled[0].method, FillMethod::Rigid);
        assert_eq!((report.filled[0].start, report.filled[0].end), (60, 110));
        let mk = t.markers.as_ref().unwrap();
        let mut worst = 0.0f64;
        for f in 60..110 {
            let i = mk.index(f, 3);
            assert_eq!(mk.residual(i), 0.0);
            let (p, q) = (mk.position(i), turning(f, 3));
            worst = worst.max((0..3).map(|k| (p[k] as f64 - q[k]).abs()).fold(0.0, f64::max));
        }
        // f32 storage is the only error left on a truly rigid body
        assert!(worst < 1e-5, "worst {worst}");
    }

    #[test]
    fn a_lone_marker_gets_a_curve_and_a_long_gap_stays() {
        // one marker on a parabola: the Hermite curve with quadratic slopes is exact
        let mut t = take(200, 1, |f, _| {
            let s = f as f64 * 0.01;
            [s, 1.0 - 0.5 * s * s, 0.2 * s]
        });
        blank(&mut t, 0, 50, 80);
        blank(&mut t, 0, 100, 170);
        let report = fill_gaps(&mut t, 0.5);
        assert_eq!(report.filled.len(), 1);
        assert_eq!(report.filled[0].method, FillMethod::Curve);
        assert_eq!(report.unfilled.len(), 1);
        assert_eq!((report.unfilled[0].start, report.unfilled[0].end), (100, 170));
        let mk = t.markers.as_ref().unwrap();
        for f in 50..80 {
            let p = mk.position(mk.index(f, 0));
            let s = f as f64 * 0.01;
            assert!((p[1] as f64 - (1.0 - 0.5 * s * s)).abs() < 1e-5);
        }
        assert!(!mk.valid(120, 0), "a gap past --max-gap stays a gap");
    }

    #[test]
    fn a_gap_at_the_edge_is_carried_from_one_side_or_left() {
        let mut t = take(100, 4, turning);
        blank(&mut t, 3, 0, 20);
        let report = fill_gaps(&mut t, 0.5);
        assert_eq!(report.filled.len(), 1);
        assert_eq!(report.filled[0].method, FillMethod::Rigid);
        let mut lone = take(100, 1, |f, _| [f as f64 * 0.01, 1.0, 0.0]);
        blank(&mut lone, 0, 90, 100);
        let report = fill_gaps(&mut lone, 0.5);
        assert!(report.filled.is_empty());
        assert_eq!(report.unfilled.len(), 1);
    }
}
