//! Sparse key frames: which source frames each animated channel keeps so that the curve *as written*
//! (LINEAR: slerp between rotation keys, lerp between translation keys, at the source frames' f32 times)
//! holds every joint's (or marker's) world position within a bound `D` of the dense export at every
//! source frame. The keys of one channel are the fewest for its share of `D`: the project's exact L∞
//! solver ([`super::solve::max_error_linf`], the fewest-edge path in the pruned DAG of frames) on a cost
//! whose edge `[a, b)` is "keys at frames `a` and `b`, every frame in between interpolated".
//!
//! How `D` is shared along a chain (a parent's error moves all its descendants):
//! - A translation channel's error `|t̂ − t|` moves its joint and everything below it by at most that much.
//! - A rotation channel's error (angle `θ` between the interpolated and the dense local rotation) moves a
//!   point at distance `ℓ` from the joint by at most `2 sin(θ/2) ℓ`. The distance is bounded, for the dense
//!   and for any interpolated pose, by the path length to the point: the sum of the largest `|t|` each
//!   joint on the way ever has (a lerp of two translations is never longer than the longer one). So a
//!   rotation channel is held to `2 sin(θ/2) · R ≤ e`, with `R` the path length to its farthest descendant
//!   (joint or end site), its *lever arm*.
//! - Changing one channel at a time from the dense pose to the sparse one (a telescoping sum), a point's
//!   error is at most the sum of the `e` of the channels on its chain: the rotations of its strict
//!   ancestors and the translations of its ancestors and itself. Only channels that vary (f32 values not
//!   all equal) count; the others are written exactly.
//! - Each varying channel gets `e = D' / n`, with `n` the largest number of varying channels on any
//!   chain through it (to any point it moves) and `D' = D · (1 − 10⁻³)` (a margin for f32 readers): the
//!   sum along every chain is then at most `D'`. [`KeyFrames::chain_bound`] re-adds the errors the chosen
//!   keys actually reach along every chain, and [`world_error`] measures the world positions themselves.
//! - A joint whose rotation moves no point (a leaf without end sites) is held as if a child hung one bone
//!   length away (at least 1 cm), with the share of a point one level below it.
//! - Widening ([`key_frames`]): the proven shares assume every error on a chain at its worst, at the same
//!   frame and in the same direction, which real takes never reach (on `cmu_01_01_mb.bvh` at 1 mm the
//!   world positions come within 0.35 mm). So the shares are then multiplied by a factor (at most
//!   `WIDENINGS` tries, in log steps up to the room the measured error leaves), and a widened set of
//!   keys replaces the proven one only when [`world_error`], every joint, end site and marker at every
//!   frame posed from the written values, stays within `D'` and the keys are fewer. The bound then rests
//!   on that measurement rather than on the chain sum; [`KeyFrames::widen`] says which.
//! - Markers (C3D, TRC) are translation channels of their own nodes: `e = D'`, on the positions the glTF
//!   writer writes (a gap holds the last seen position, before the first sighting the first one).
//!
//! Exactness: each channel's keys are the fewest for its own `e` (exact L∞ fewest-edge path), with two
//! limits: an edge spans at most [`MAX_SPAN`] frames, and edges whose lower bound (below) exceeds `e` are
//! pruned, which can only cost keys, never the bound. The split of `D` over a chain is a conservative
//! rule, not the joint optimum over all channels.
//!
//! Speed: an edge is accepted without a scan when the box of its frames' values proves it (`U`, below)
//! and skipped when a monotone lower bound (`g`, from triples of frames) proves it infeasible; only the
//! edges in between are interpolated frame by frame, and stop at the first frame above the bound.
//!
//! Shared times ([`KeyTimes::Shared`], for USD, whose `SkelAnimation` arrays hold every joint at each
//! time sample): the shares are the same, and one set of frames is chosen for all the rotations, one for
//! all the translations and one for all the markers, the fewest at which every channel of the set holds
//! its own share (the same exact solver, on the cost "the worst channel's error, in its share"). Marker
//! edges never span a change of the set of visible markers (USD holds `ids` and interpolates `points`
//! only between arrays of one length), except between neighbouring frames.
//!
//! What it does not do: write files (the writers take the [`KeyFrames`] and write those keys).

#![allow(clippy::needless_range_loop)]

use rayon::prelude::*;

use super::cost::{Constraints, Cost};
use super::solve::max_error_linf;
use crate::take::{Markers, Skeleton};
use crate::{Error, Result, Take};

/// Longest interval between two keys of one channel, in frames (34 s at 120 Hz): it bounds the work on
/// long still stretches, where every edge is feasible.
pub const MAX_SPAN: usize = 4096;

/// The margin kept below the user's bound for readers that interpolate and pose in f32.
const MARGIN: f64 = 1e-3;

/// Whether each channel has key times of its own (glTF: one sampler per channel) or the channels of one
/// kind share them (USD: a `SkelAnimation`'s `rotations` and `translations`, and a `Points` prim's
/// `points`, are arrays over every joint or marker, time-sampled as a whole).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KeyTimes {
    /// Every channel keeps only its own keys.
    PerChannel,
    /// Every joint's rotation shares one set of frames, every translation another, every marker a third:
    /// the fewest frames at which all of them, each interpolated between those frames, hold their
    /// shares (the same exact L∞ solver on the cost "every channel within its share").
    Shared,
}

/// The frames each animated channel keeps, and what they cost.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyFrames {
    /// Frames of the take.
    pub frames: usize,
    /// Per channel or shared by every channel of a kind (then `rotations`, `translations` and `markers`
    /// each hold one list repeated for every joint or marker).
    pub times: KeyTimes,
    /// The bound asked for, metres.
    pub bound: f64,
    /// The factor the proven shares were multiplied by (1: not widened; see [`key_frames`]).
    pub widen: f64,
    /// The largest world-position error of these keys, measured at every frame ([`world_error`]).
    pub world_error: f64,
    /// Per joint: the frames kept for its rotation, increasing, first 0 and last `frames - 1`.
    pub rotations: Vec<Vec<u32>>,
    /// Per joint: the frames kept for its translation (every frame's value is written only when it varies).
    pub translations: Vec<Vec<u32>>,
    /// Per marker: the frames kept for its (held) position.
    pub markers: Vec<Vec<u32>>,
    /// One entry per varying channel: its share of the bound and the error its keys reach.
    pub channels: Vec<ChannelKeys>,
    /// The largest, over every joint, end site or marker, of the sum of the reached errors along its
    /// chain: a proven bound on every world position's error (at most `bound` when `widen` is 1).
    pub chain_bound: f64,
}

/// What one channel's keys cost.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelKeys {
    /// "rotation", "translation" or "marker".
    pub kind: &'static str,
    /// Joint or marker index.
    pub index: usize,
    /// The share of the bound the channel was held to, metres.
    pub budget: f64,
    /// The lever arm a rotation's angle was scaled by (1 for translations), metres.
    pub lever: f64,
    /// The largest error of the interpolated curve over every frame, metres (at the lever arm).
    pub reached: f64,
    /// Keys kept.
    pub keys: usize,
}

impl KeyFrames {
    /// Keys over every channel the glTF writer animates: every joint's rotation, the translations and
    /// marker positions that vary (`channels` lists those).
    pub fn total_keys(&self) -> usize {
        let solved: usize = self.channels.iter().filter(|c| c.kind != "rotation").map(|c| c.keys).sum();
        self.rotations.iter().map(Vec::len).sum::<usize>() + solved
    }
}

// ----- the curves as the glTF writer writes them -----

/// Every joint's rotation as written: normalised, each key in the hemisphere of the one before, f32, then
/// normalised again in f64 (as a reader normalises what it reads). `[joint][frame]` as `[x, y, z, w]`.
pub fn written_rotations(s: &Skeleton, frames: usize) -> Vec<Vec<[f64; 4]>> {
    (0..s.joints.len())
        .map(|j| {
            let mut previous: Option<[f64; 4]> = None;
            (0..frames)
                .map(|f| {
                    let q = s.rotations[s.index(f, j)].coords;
                    let mut q = [q.x, q.y, q.z, q.w];
                    let norm = q.iter().map(|c| c * c).sum::<f64>().sqrt();
                    q.iter_mut().for_each(|c| *c /= norm);
                    if let Some(p) = previous
                        && p.iter().zip(&q).map(|(a, b)| a * b).sum::<f64>() < 0.0
                    {
                        q.iter_mut().for_each(|c| *c = -*c);
                    }
                    previous = Some(q);
                    let mut w = q.map(|c| f64::from(c as f32));
                    let n = w.iter().map(|c| c * c).sum::<f64>().sqrt();
                    w.iter_mut().for_each(|c| *c /= n);
                    w
                })
                .collect()
        })
        .collect()
}

/// Every joint's translation as written (f32). `[joint][frame]`.
pub fn written_translations(s: &Skeleton, frames: usize) -> Vec<Vec<[f64; 3]>> {
    (0..s.joints.len())
        .map(|j| {
            (0..frames)
                .map(|f| s.translations[s.index(f, j)].map(|c| f64::from(c as f32)).into())
                .collect::<Vec<[f64; 3]>>()
        })
        .collect()
}

/// A marker's positions as the glTF writer writes them: the last valid position held through a gap, the
/// first one before the first sighting; `None` for a marker never seen.
pub fn held_positions(m: &Markers, marker: usize, frames: usize) -> Option<Vec<[f64; 3]>> {
    let valid = |f: usize| {
        let i = m.index(f, marker);
        m.residual(i) >= 0.0 && m.position(i).iter().all(|c| c.is_finite())
    };
    let first = (0..frames).find(|&f| valid(f))?;
    let mut last = m.position(m.index(first, marker));
    Some(
        (0..frames)
            .map(|f| {
                if valid(f) {
                    last = m.position(m.index(f, marker));
                }
                last.map(f64::from)
            })
            .collect(),
    )
}

/// The key times as written: frame `f` at `(f / rate) as f32` seconds.
pub fn written_times(frames: usize, rate: f64) -> Vec<f64> {
    (0..frames).map(|f| if f == 0 { 0.0 } else { f64::from((f as f64 / rate) as f32) }).collect()
}

fn varies<T: PartialEq>(v: &[T]) -> bool {
    v.iter().any(|x| *x != v[0])
}

// ----- interpolation as a reader does it -----

/// The spec's slerp of unit quaternions `[x, y, z, w]` (no sign flip: the keys are sign-aligned, and an
/// edge whose keys are not is refused before this is asked).
#[inline]
fn slerp(a: &[f64; 4], b: &[f64; 4], u: f64) -> [f64; 4] {
    let dot = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]).clamp(-1.0, 1.0);
    let theta = dot.acos();
    let s = theta.sin();
    let (wa, wb) =
        if s.abs() < 1e-9 { (1.0 - u, u) } else { (((1.0 - u) * theta).sin() / s, (u * theta).sin() / s) };
    let mut q = [0.0; 4];
    for i in 0..4 {
        q[i] = wa * a[i] + wb * b[i];
    }
    let n = q.iter().map(|c| c * c).sum::<f64>().sqrt();
    q.map(|c| c / n)
}

/// `2 sin(θ/2)` for the angle θ between two rotations: twice the norm of the vector part of `conj(a)·b`.
#[inline]
fn rotation_chord(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    let (ax, ay, az, aw) = (-a[0], -a[1], -a[2], a[3]);
    let (bx, by, bz, bw) = (b[0], b[1], b[2], b[3]);
    let x = aw * bx + ax * bw + ay * bz - az * by;
    let y = aw * by - ax * bz + ay * bw + az * bx;
    let z = aw * bz + ax * by - ay * bx + az * bw;
    2.0 * (x * x + y * y + z * z).sqrt()
}

// ----- one channel as a cost -----

/// Largest values over ranges, in O(1) per query after O(N) preparation (blocks of 16 with prefix and
/// suffix maxima, a sparse table over the blocks).
struct RangeMax {
    v: Vec<f64>,
    pre: Vec<f64>,
    suf: Vec<f64>,
    table: Vec<Vec<f64>>,
}

const BLOCK: usize = 16;

impl RangeMax {
    fn new(v: Vec<f64>) -> RangeMax {
        let n = v.len();
        let (mut pre, mut suf) = (v.clone(), v.clone());
        for i in 1..n {
            if i % BLOCK != 0 {
                pre[i] = pre[i].max(pre[i - 1]);
            }
        }
        for i in (0..n.saturating_sub(1)).rev() {
            if (i + 1) % BLOCK != 0 {
                suf[i] = suf[i].max(suf[i + 1]);
            }
        }
        let blocks: Vec<f64> =
            v.chunks(BLOCK).map(|c| c.iter().copied().fold(f64::NEG_INFINITY, f64::max)).collect();
        let mut table = vec![blocks];
        let mut w = 1;
        while 2 * w <= table[0].len() {
            let last = table.last().unwrap();
            let next: Vec<f64> = (0..last.len() - w).map(|i| last[i].max(last[i + w])).collect();
            table.push(next);
            w *= 2;
        }
        RangeMax { v, pre, suf, table }
    }

    /// Largest of `v[l..=r]` (`l <= r < len`).
    fn max(&self, l: usize, r: usize) -> f64 {
        let (bl, br) = (l / BLOCK, r / BLOCK);
        if bl == br {
            return self.v[l..=r].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        }
        let mut m = self.suf[l].max(self.pre[r]);
        if br > bl + 1 {
            let (lo, hi) = (bl + 1, br - 1);
            let k = (usize::BITS - 1 - (hi - lo + 1).leading_zeros()) as usize;
            m = m.max(self.table[k][lo]).max(self.table[k][hi + 1 - (1 << k)]);
        }
        m
    }
}

/// One channel's curve: `dim` values per frame (4: a unit quaternion, 3: a position), keyed LINEAR.
struct Channel<'a> {
    values: &'a [f64],
    dim: usize,
    times: &'a [f64],
    /// Metres per unit of the value's error (a rotation's lever arm; 1 for positions), or budgets per
    /// unit where channels share their keys ([`Together`]).
    scale: f64,
    /// The bound the solver is asked: `column_both` may stop scanning an edge once it is above it.
    cut: f64,
    /// Per spacing `s`: the triple bound `g_s(j)` at frame `j` from frames `j - s, j, j + s`.
    levels: Vec<(usize, RangeMax)>,
}

impl<'a> Channel<'a> {
    fn new(values: &'a [f64], dim: usize, times: &'a [f64], scale: f64, cut: f64) -> Channel<'a> {
        let n = times.len();
        let mut levels = Vec::new();
        let mut s = 1usize;
        while 2 * s < n && s <= MAX_SPAN / 2 {
            let g: Vec<f64> =
                (0..n)
                    .map(|j| {
                        if j < s || j + s >= n {
                            0.0
                        } else {
                            Channel::triple(values, dim, times, scale, j, s)
                        }
                    })
                    .collect();
            levels.push((s, RangeMax::new(g)));
            s = if s < 4 { s + 1 } else { (s as f64 * std::f64::consts::SQRT_2).round() as usize };
        }
        Channel { values, dim, times, scale, cut, levels }
    }

    #[inline]
    fn at(&self, f: usize) -> &[f64] {
        &self.values[f * self.dim..(f + 1) * self.dim]
    }

    /// A lower bound on the error at frame `j` of any interpolated curve that meets the data within it at
    /// frames `j - s` and `j + s`: half the distance of frame `j` from the interpolation between those two
    /// (a line through two points each within ε passes within 2ε... of the middle one's chord). For
    /// rotations the interpolation's dependence on its ends grows as `1 / cos(Ω/2)`, so the divisor grows
    /// with it (a looser bound prunes less, never wrongly).
    fn triple(values: &[f64], dim: usize, times: &[f64], scale: f64, j: usize, s: usize) -> f64 {
        let (i, k) = (j - s, j + s);
        let u = (times[j] - times[i]) / (times[k] - times[i]);
        let get = |f: usize| &values[f * dim..(f + 1) * dim];
        if dim == 3 {
            let (a, b, y) = (get(i), get(k), get(j));
            let d: f64 = (0..3).map(|c| (y[c] - (a[c] + u * (b[c] - a[c]))).powi(2)).sum::<f64>().sqrt();
            scale * d * 0.5 * (1.0 - 1e-9)
        } else {
            let a: [f64; 4] = get(i).try_into().unwrap();
            let b: [f64; 4] = get(k).try_into().unwrap();
            let y: [f64; 4] = get(j).try_into().unwrap();
            let dot: f64 = (0..4).map(|c| a[c] * b[c]).sum();
            if dot < 0.5 {
                return 0.0; // ends more than 120° apart: no bound claimed
            }
            let half = ((1.0 + dot) / 2.0).sqrt(); // cos(Ω/2)
            scale * rotation_chord(&slerp(&a, &b, u), &y) / (1.0 + 1.25 / half)
        }
    }

    /// The error of keys at `a` and `b` at frame `t` (metres).
    #[inline]
    fn error_at(&self, a: usize, b: usize, t: usize, rot: Option<(f64, f64)>) -> f64 {
        let u = (self.times[t] - self.times[a]) / (self.times[b] - self.times[a]);
        let (pa, pb, y) = (self.at(a), self.at(b), self.at(t));
        match rot {
            None => {
                self.scale
                    * (0..3).map(|c| (y[c] - (pa[c] + u * (pb[c] - pa[c]))).powi(2)).sum::<f64>().sqrt()
            }
            Some((theta, s)) => {
                let (wa, wb) = if s.abs() < 1e-9 {
                    (1.0 - u, u)
                } else {
                    (((1.0 - u) * theta).sin() / s, (u * theta).sin() / s)
                };
                let mut q = [0.0; 4];
                for c in 0..4 {
                    q[c] = wa * pa[c] + wb * pb[c];
                }
                let n = q.iter().map(|c| c * c).sum::<f64>().sqrt();
                let q = q.map(|c| c / n);
                self.scale * rotation_chord(&q, y.try_into().unwrap())
            }
        }
    }

    /// The largest error over the frames strictly inside `[a, b]`, scanning until it passes `stop`
    /// (then some value above `stop`). Infinite for a rotation edge whose keys are not sign-aligned.
    fn scan(&self, a: usize, b: usize, stop: f64) -> f64 {
        if b <= a + 1 {
            return 0.0; // two neighbouring keys: nothing in between
        }
        let rot = if self.dim == 4 {
            let (pa, pb) = (self.at(a), self.at(b));
            let dot: f64 = (0..4).map(|c| pa[c] * pb[c]).sum();
            if dot < 0.0 {
                return f64::INFINITY;
            }
            let theta = dot.min(1.0).acos();
            Some((theta, theta.sin()))
        } else {
            None
        };
        let mut worst = 0.0f64;
        for t in a + 1..b {
            worst = worst.max(self.error_at(a, b, t, rot));
            if worst > stop {
                break;
            }
        }
        worst
    }

    /// An upper bound on the edge's error from the box of its values (`lo`, `hi` per coordinate): the
    /// data and the interpolated value both lie in the box (for a rotation, up to the slerp's bulge off
    /// the chord, `1 − cos(Ω/2)`), and a rotation's `2 sin(θ/2)` is at most twice the quaternion distance.
    #[inline]
    fn box_bound(&self, a: usize, b: usize, lo: &[f64; 4], hi: &[f64; 4]) -> f64 {
        let r2: f64 = (0..self.dim).map(|c| (hi[c] - lo[c]).powi(2)).sum();
        if self.dim == 3 {
            return self.scale * r2.sqrt();
        }
        let (pa, pb) = (self.at(a), self.at(b));
        if (0..4).map(|c| pa[c] * pb[c]).sum::<f64>() < 0.0 {
            return f64::INFINITY;
        }
        let c2: f64 = (0..4).map(|c| (pa[c] - pb[c]).powi(2)).sum();
        let bulge = 1.0 - (1.0 - (c2 / 4.0).min(1.0)).sqrt();
        2.0 * self.scale * (r2.sqrt() + bulge) * (1.0 + 1e-9)
    }
}

impl Cost for Channel<'_> {
    fn len(&self) -> usize {
        self.times.len() - 1
    }

    /// Not used to choose keys (ties among the fewest keys go to the earliest): 0.
    fn error(&self, _a: usize, _b: usize) -> f64 {
        0.0
    }

    fn error_linf(&self, a: usize, b: usize) -> f64 {
        self.scan(a, b, f64::INFINITY)
    }

    /// The edges ending at `b`, from `b - 1` back to `lo`, the box of their values growing as they go:
    /// where it proves the edge within the cut, that bound; otherwise the scan, stopped above the cut.
    fn column_both(&self, b: usize, lo: usize, sum: &mut [f64], linf: &mut [f64]) {
        let (mut bl, mut bh) = ([f64::INFINITY; 4], [f64::NEG_INFINITY; 4]);
        let grow = |f: usize, bl: &mut [f64; 4], bh: &mut [f64; 4]| {
            for (c, v) in self.at(f).iter().enumerate() {
                bl[c] = bl[c].min(*v);
                bh[c] = bh[c].max(*v);
            }
        };
        grow(b, &mut bl, &mut bh);
        for a in (lo..b).rev() {
            grow(a, &mut bl, &mut bh);
            let j = a - lo;
            sum[j] = 0.0;
            let upper = self.box_bound(a, b, &bl, &bh);
            linf[j] = if upper <= self.cut { upper } else { self.scan(a, b, self.cut) };
        }
    }

    fn lower_bound(&self, a: usize, b: usize) -> Option<(f64, f64)> {
        let mut g = 0.0f64;
        for (s, level) in &self.levels {
            if a + 2 * s > b {
                break;
            }
            g = g.max(level.max(a + s, b - s));
        }
        Some((0.0, g))
    }

    fn params(&self, _a: usize, _b: usize) -> Vec<f64> {
        Vec::new()
    }

    fn name(&self) -> String {
        "keys".into()
    }
}

/// The fewest keys for one channel under `bound` (metres): frames, and the error they reach.
fn keep(values: &[f64], dim: usize, times: &[f64], scale: f64, bound: f64) -> Result<(Vec<u32>, f64)> {
    let n = times.len();
    if n <= 1 {
        return Ok(((0..n as u32).collect(), 0.0));
    }
    let channel = Channel { values, dim, times, scale, cut: bound, levels: Vec::new() };
    let whole = channel.scan(0, n - 1, bound);
    if whole <= bound && n - 1 <= MAX_SPAN {
        return Ok((vec![0, (n - 1) as u32], whole));
    }
    let channel = Channel::new(values, dim, times, scale, bound);
    let solution = max_error_linf(&channel, bound, Constraints::new(1, Some(MAX_SPAN)))?;
    let reached = solution.bounds.windows(2).map(|w| channel.error_linf(w[0], w[1])).fold(0.0f64, f64::max);
    Ok((solution.bounds.iter().map(|&f| f as u32).collect(), reached))
}

// ----- channels that share their key times (USD) -----

/// Channels written at one set of times (a USD attribute holds every joint's value at each of its time
/// samples): an edge is feasible when every channel's interpolation stays within its own budget. Each
/// channel's `scale` is divided by its budget, so errors are in budgets and the bound is 1.
struct Together<'a> {
    channels: Vec<Channel<'a>>,
    frames: usize,
    /// Markers: per frame, the run of frames with one visible set it belongs to. A USD reader holds
    /// `ids` and interpolates `points` only between samples of one length, so an edge whose interior
    /// frames would be read with another visible set is refused (an edge of two neighbouring frames,
    /// with nothing in between, is always kept).
    runs: Option<Vec<u32>>,
}

impl Together<'_> {
    #[inline]
    fn crosses(&self, a: usize, b: usize) -> bool {
        b > a + 1 && self.runs.as_ref().is_some_and(|r| r[a] != r[b])
    }
}

impl Cost for Together<'_> {
    fn len(&self) -> usize {
        self.frames - 1
    }

    fn error(&self, _a: usize, _b: usize) -> f64 {
        0.0
    }

    fn error_linf(&self, a: usize, b: usize) -> f64 {
        if self.crosses(a, b) {
            return f64::INFINITY;
        }
        self.channels.iter().map(|c| c.scan(a, b, f64::INFINITY)).fold(0.0, f64::max)
    }

    /// As [`Channel`]'s, every channel's box grown as the edge grows; a channel above the bound ends
    /// the edge's work.
    fn column_both(&self, b: usize, lo: usize, sum: &mut [f64], linf: &mut [f64]) {
        let mut boxes = vec![([f64::INFINITY; 4], [f64::NEG_INFINITY; 4]); self.channels.len()];
        let grow = |c: &Channel, f: usize, (bl, bh): &mut ([f64; 4], [f64; 4])| {
            for (k, v) in c.at(f).iter().enumerate() {
                bl[k] = bl[k].min(*v);
                bh[k] = bh[k].max(*v);
            }
        };
        for (c, bx) in self.channels.iter().zip(boxes.iter_mut()) {
            grow(c, b, bx);
        }
        for a in (lo..b).rev() {
            for (c, bx) in self.channels.iter().zip(boxes.iter_mut()) {
                grow(c, a, bx);
            }
            let j = a - lo;
            sum[j] = 0.0;
            if self.crosses(a, b) {
                linf[j] = f64::INFINITY;
                continue;
            }
            let mut worst = 0.0f64;
            for (c, (bl, bh)) in self.channels.iter().zip(&boxes) {
                let upper = c.box_bound(a, b, bl, bh);
                worst = worst.max(if upper <= 1.0 { upper } else { c.scan(a, b, 1.0) });
                if worst > 1.0 {
                    break;
                }
            }
            linf[j] = worst;
        }
    }

    /// The largest of the channels' bounds; infinite across a change of the visible set (monotone: a
    /// longer edge crosses it too).
    fn lower_bound(&self, a: usize, b: usize) -> Option<(f64, f64)> {
        if self.crosses(a, b) {
            return Some((0.0, f64::INFINITY));
        }
        let g = self.channels.iter().filter_map(|c| c.lower_bound(a, b)).map(|(_, g)| g).fold(0.0, f64::max);
        Some((0.0, g))
    }

    fn params(&self, _a: usize, _b: usize) -> Vec<f64> {
        Vec::new()
    }

    fn name(&self) -> String {
        "shared keys".into()
    }
}

/// One curve of a [`Together`] problem: flat values, `dim`, metres per unit of error, budget (metres).
struct Curve {
    values: Vec<f64>,
    dim: usize,
    scale: f64,
    budget: f64,
}

/// The fewest shared key times for `curves` (each within its budget), and the error each curve reaches
/// (metres). `runs`: see [`Together::runs`].
fn keep_together(curves: &[Curve], times: &[f64], runs: Option<Vec<u32>>) -> Result<(Vec<u32>, Vec<f64>)> {
    let n = times.len();
    if n <= 1 {
        return Ok(((0..n as u32).collect(), vec![0.0; curves.len()]));
    }
    let channels: Vec<Channel> =
        curves.par_iter().map(|c| Channel::new(&c.values, c.dim, times, c.scale / c.budget, 1.0)).collect();
    let together = Together { channels, frames: n, runs };
    let solution = max_error_linf(&together, 1.0, Constraints::new(1, Some(MAX_SPAN)))?;
    let reached = together
        .channels
        .par_iter()
        .zip(curves)
        .map(|(c, curve)| {
            let worst = solution.bounds.windows(2).map(|w| c.error_linf(w[0], w[1])).fold(0.0f64, f64::max);
            worst * curve.budget
        })
        .collect();
    Ok((solution.bounds.iter().map(|&f| f as u32).collect(), reached))
}

/// Per frame, the index of the run of frames over which the set of visible markers stays the same.
fn visible_runs(m: &Markers, frames: usize) -> Vec<u32> {
    let visible = |f: usize, k: usize| {
        let i = m.index(f, k);
        m.residual(i) >= 0.0 && m.position(i).iter().all(|c| c.is_finite())
    };
    let mut run = 0u32;
    (0..frames)
        .map(|f| {
            if f > 0 && (0..m.count()).any(|k| visible(f, k) != visible(f - 1, k)) {
                run += 1;
            }
            run
        })
        .collect()
}

// ----- sharing the bound over a skeleton -----

/// Per joint: (rotation budget as a fraction of D', rotation lever arm, translation budget fraction).
struct Shares {
    rotation: Vec<f64>,
    lever: Vec<f64>,
    translation: Vec<f64>,
}

fn shares(s: &Skeleton, translations: &[Vec<[f64; 3]>], rv: &[bool], tv: &[bool]) -> Shares {
    let n = s.joints.len();
    let norm = |v: &[f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    // Longest each joint's translation ever is (its bone, as far as a lever arm is concerned).
    let bone: Vec<f64> =
        (0..n).map(|j| translations[j].iter().map(norm).fold(s.joints[j].offset.norm(), f64::max)).collect();
    // Varying channels on the chain from the root: rotations of j and its ancestors, translations too.
    let (mut cr, mut ct) = (vec![0usize; n], vec![0usize; n]);
    for (j, joint) in s.joints.iter().enumerate() {
        let (pr, pt) = joint.parent.map(|p| (cr[p], ct[p])).unwrap_or((0, 0));
        cr[j] = pr + usize::from(rv[j]);
        ct[j] = pt + usize::from(tv[j]);
    }
    // Per point: the number of varying channels on its chain. Per joint: the largest over its subtree
    // (sub) and over the points strictly below it (below); the lever arm to the farthest point below.
    let own = |j: usize| s.joints[j].parent.map_or(0, |p| cr[p]) + ct[j];
    let mut sub: Vec<usize> = (0..n).map(own).collect();
    let mut below = vec![0usize; n];
    let mut reach = vec![0.0f64; n];
    for (j, joint) in s.joints.iter().enumerate() {
        for site in &joint.end_sites {
            below[j] = below[j].max(cr[j] + ct[j]);
            reach[j] = reach[j].max(site.offset.norm());
        }
    }
    for j in (0..n).rev() {
        sub[j] = sub[j].max(below[j]);
        if let Some(p) = s.joints[j].parent {
            below[p] = below[p].max(sub[j]);
            reach[p] = reach[p].max(bone[j] + reach[j]);
        }
    }
    let mut out = Shares { rotation: vec![0.0; n], lever: vec![0.0; n], translation: vec![0.0; n] };
    for j in 0..n {
        if below[j] > 0 && reach[j] > 0.0 {
            out.rotation[j] = 1.0 / below[j] as f64;
            out.lever[j] = reach[j];
        } else {
            // Moves no point: as if a child hung one bone length away, one level below.
            out.rotation[j] = 1.0 / (own(j) + 1) as f64;
            out.lever[j] = bone[j].max(0.01);
        }
        out.translation[j] = 1.0 / sub[j].max(1) as f64;
    }
    out
}

/// Chooses the keys of every channel of `take` so that every joint's, end site's and marker's world
/// position stays within `bound` metres of the dense export at every frame (see the module docs).
pub fn key_frames(take: &Take, bound: f64) -> Result<KeyFrames> {
    key_frames_for(take, bound, KeyTimes::PerChannel)
}

/// [`key_frames`] for a writer whose channels keep their own key times or share them ([`KeyTimes`]).
pub fn key_frames_for(take: &Take, bound: f64, times: KeyTimes) -> Result<KeyFrames> {
    if !(bound.is_finite() && bound > 0.0) {
        return Err(Error::Invalid(format!(
            "a key error bound must be a positive number of metres, not {bound}"
        )));
    }
    let d = bound * (1.0 - MARGIN);
    let mut best = solve_shared(take, bound, 1.0, times)?;
    best.world_error = world_error(take, &best);
    // Widening: the proven shares assume every error on a chain at its worst, at once and in one
    // direction. Larger shares are tried, in log steps between 1 and the factor the measured error
    // leaves room for, and kept only when the world positions themselves, measured at every frame,
    // stay within D' and the keys are fewer.
    let (mut lo, mut hi) = (1.0f64, if best.world_error > 0.0 { d / best.world_error } else { 1.0 });
    let chained = best.channels.iter().any(|c| c.kind != "marker");
    let mut next = hi * 0.97;
    for _ in 0..WIDENINGS {
        if !chained || next <= lo * 1.05 {
            break;
        }
        let mut candidate = solve_shared(take, bound, next, times)?;
        candidate.world_error = world_error(take, &candidate);
        if candidate.world_error <= d {
            if candidate.total_keys() < best.total_keys() {
                best = candidate;
            }
            lo = next;
        } else {
            hi = next;
        }
        next = (lo * hi).sqrt();
    }
    Ok(best)
}

/// Widening steps [`key_frames`] tries after the proven shares (each one a solve and a measurement).
const WIDENINGS: usize = 3;

/// The keys for the shares of the module docs multiplied by `widen` (1: the proven shares).
fn solve_shared(take: &Take, bound: f64, widen: f64, mode: KeyTimes) -> Result<KeyFrames> {
    let frames = take.frames;
    let times = written_times(frames, take.frame_rate);
    let d = bound * (1.0 - MARGIN);
    let mut out = KeyFrames {
        frames,
        times: mode,
        bound,
        widen,
        world_error: 0.0,
        rotations: Vec::new(),
        translations: Vec::new(),
        markers: Vec::new(),
        channels: Vec::new(),
        chain_bound: 0.0,
    };
    let every = || (0..frames as u32).collect::<Vec<u32>>();
    let ends = || if frames <= 1 { (0..frames as u32).collect() } else { vec![0, (frames - 1) as u32] };

    if let Some(s) = take.skeleton.as_ref().filter(|s| !s.joints.is_empty()) {
        let rotations = written_rotations(s, frames);
        let translations = written_translations(s, frames);
        let rv: Vec<bool> = rotations.iter().map(|c| !c.is_empty() && varies(c)).collect();
        let tv: Vec<bool> = translations.iter().map(|c| !c.is_empty() && varies(c)).collect();
        let sh = shares(s, &translations, &rv, &tv);
        let n = s.joints.len();
        // (kind, joint) for every varying channel, solved in parallel.
        let jobs: Vec<(bool, usize)> = (0..n)
            .filter(|&j| rv[j])
            .map(|j| (true, j))
            .chain((0..n).filter(|&j| tv[j]).map(|j| (false, j)))
            .collect();
        let curve = |&(rot, j): &(bool, usize)| {
            if rot {
                let values: Vec<f64> = rotations[j].iter().flatten().copied().collect();
                Curve { values, dim: 4, scale: sh.lever[j], budget: d * (sh.rotation[j] * widen).min(1.0) }
            } else {
                let values: Vec<f64> = translations[j].iter().flatten().copied().collect();
                Curve { values, dim: 3, scale: 1.0, budget: d * (sh.translation[j] * widen).min(1.0) }
            }
        };
        let solved: Vec<Result<(Vec<u32>, f64)>> = match mode {
            KeyTimes::PerChannel => jobs
                .par_iter()
                .map(|job| {
                    let c = curve(job);
                    keep(&c.values, c.dim, &times, c.scale, c.budget)
                })
                .collect(),
            KeyTimes::Shared => {
                // every rotation on one set of frames, every translation on another
                let split = jobs.iter().filter(|job| job.0).count();
                let solve = |part: &[(bool, usize)]| -> Result<Vec<(Vec<u32>, f64)>> {
                    if part.is_empty() {
                        return Ok(Vec::new());
                    }
                    let curves: Vec<Curve> = part.par_iter().map(curve).collect();
                    let (kept, reached) = keep_together(&curves, &times, None)?;
                    Ok(reached.into_iter().map(|r| (kept.clone(), r)).collect())
                };
                let (r, t) = rayon::join(|| solve(&jobs[..split]), || solve(&jobs[split..]));
                match (r, t) {
                    (Ok(r), Ok(t)) => r.into_iter().chain(t).map(Ok).collect(),
                    (Err(e), _) | (_, Err(e)) => vec![Err(e)],
                }
            }
        };
        out.rotations = vec![ends(); n];
        out.translations = vec![every(); n];
        for (j, t) in out.translations.iter_mut().enumerate() {
            if !tv[j] {
                *t = ends();
            }
        }
        let (mut er, mut et) = (vec![0.0f64; n], vec![0.0f64; n]);
        for (&(rot, j), result) in jobs.iter().zip(solved) {
            let (kept, reached) = result?;
            out.channels.push(ChannelKeys {
                kind: if rot { "rotation" } else { "translation" },
                index: j,
                budget: d * (widen * if rot { sh.rotation[j] } else { sh.translation[j] }).min(1.0),
                lever: if rot { sh.lever[j] } else { 1.0 },
                reached,
                keys: kept.len(),
            });
            if rot {
                er[j] = reached;
                out.rotations[j] = kept;
            } else {
                et[j] = reached;
                out.translations[j] = kept;
            }
        }
        if mode == KeyTimes::Shared {
            // the channels that do not vary are written at the shared frames too (constant there)
            for lists in [&mut out.rotations, &mut out.translations] {
                if let Some(shared) = lists.iter().max_by_key(|l| l.len()).cloned() {
                    lists.iter_mut().for_each(|l| *l = shared.clone());
                }
            }
        }
        // The proven bound: the reached errors summed along every chain (rotations of strict ancestors,
        // translations of the point's joint and its ancestors).
        let (mut sr, mut st) = (vec![0.0f64; n], vec![0.0f64; n]);
        for (j, joint) in s.joints.iter().enumerate() {
            let (pr, pt) = joint.parent.map(|p| (sr[p], st[p])).unwrap_or((0.0, 0.0));
            sr[j] = pr + er[j];
            st[j] = pt + et[j];
            let point = pr + st[j];
            out.chain_bound = out.chain_bound.max(point);
            if !joint.end_sites.is_empty() {
                out.chain_bound = out.chain_bound.max(sr[j] + st[j]);
            }
        }
    }

    if let Some(m) = take.markers.as_ref().filter(|m| m.count() > 0)
        && mode == KeyTimes::Shared
    {
        let held: Vec<Option<Vec<[f64; 3]>>> =
            (0..m.count()).into_par_iter().map(|k| held_positions(m, k, frames)).collect();
        let animated: Vec<usize> =
            (0..m.count()).filter(|&k| held[k].as_ref().is_some_and(|p| varies(p))).collect();
        let curves: Vec<Curve> = animated
            .iter()
            .map(|&k| Curve {
                values: held[k].iter().flatten().flatten().copied().collect(),
                dim: 3,
                scale: 1.0,
                budget: d,
            })
            .collect();
        let (kept, reached) = keep_together(&curves, &times, Some(visible_runs(m, frames)))?;
        for (&k, r) in animated.iter().zip(reached) {
            out.channels.push(ChannelKeys {
                kind: "marker",
                index: k,
                budget: d,
                lever: 1.0,
                reached: r,
                keys: kept.len(),
            });
            out.chain_bound = out.chain_bound.max(r);
        }
        out.markers = vec![kept; m.count()];
    } else if let Some(m) = take.markers.as_ref().filter(|m| m.count() > 0) {
        let solved: Vec<Result<(Vec<u32>, f64, bool)>> = (0..m.count())
            .into_par_iter()
            .map(|k| match held_positions(m, k, frames) {
                Some(p) if varies(&p) => {
                    let flat: Vec<f64> = p.iter().flatten().copied().collect();
                    keep(&flat, 3, &times, 1.0, d).map(|(kept, reached)| (kept, reached, true))
                }
                _ => Ok((ends(), 0.0, false)),
            })
            .collect();
        for (k, result) in solved.into_iter().enumerate() {
            let (kept, reached, animated) = result?;
            if animated {
                out.channels.push(ChannelKeys {
                    kind: "marker",
                    index: k,
                    budget: d,
                    lever: 1.0,
                    reached,
                    keys: kept.len(),
                });
                out.chain_bound = out.chain_bound.max(reached);
            }
            out.markers.push(kept);
        }
    }
    Ok(out)
}

/// The largest distance, over every frame and every joint, end site and marker, between the world
/// position the keys give (interpolated as a glTF reader does, from the written values) and the dense
/// export's: the bound measured rather than proven.
pub fn world_error(take: &Take, keys: &KeyFrames) -> f64 {
    let frames = take.frames;
    let times = written_times(frames, take.frame_rate);
    // Value of a channel at frame f from its keys.
    fn locate(kept: &[u32], f: usize) -> (usize, usize) {
        let k = kept.partition_point(|&x| x as usize <= f);
        let a = kept[k.saturating_sub(1)] as usize;
        let b = kept.get(k).map_or(a, |&x| x as usize);
        (a, b)
    }
    let mut worst = 0.0f64;
    if let Some(s) = take.skeleton.as_ref().filter(|s| !s.joints.is_empty()) {
        let rotations = written_rotations(s, frames);
        let translations = written_translations(s, frames);
        let n = s.joints.len();
        let e = (0..frames)
            .into_par_iter()
            .map(|f| {
                let pose = |sparse: bool| {
                    let mut world: Vec<([f64; 4], [f64; 3])> = Vec::with_capacity(n);
                    for (j, joint) in s.joints.iter().enumerate() {
                        let (mut r, mut t) = (rotations[j][f], translations[j][f]);
                        if sparse {
                            let (a, b) = locate(&keys.rotations[j], f);
                            if a != f && b != a {
                                let u = (times[f] - times[a]) / (times[b] - times[a]);
                                r = slerp(&rotations[j][a], &rotations[j][b], u);
                            }
                            let (a, b) = locate(&keys.translations[j], f);
                            if a != f && b != a {
                                let u = (times[f] - times[a]) / (times[b] - times[a]);
                                let (ta, tb) = (translations[j][a], translations[j][b]);
                                t = [0, 1, 2].map(|c| ta[c] + u * (tb[c] - ta[c]));
                            }
                        }
                        world.push(match joint.parent {
                            None => (r, t),
                            Some(p) => {
                                let (pr, pt) = world[p];
                                let moved = rotate(&pr, &t);
                                (mul(&pr, &r), [pt[0] + moved[0], pt[1] + moved[1], pt[2] + moved[2]])
                            }
                        });
                    }
                    let mut points: Vec<[f64; 3]> = world.iter().map(|w| w.1).collect();
                    for (j, joint) in s.joints.iter().enumerate() {
                        for site in &joint.end_sites {
                            let o =
                                [site.offset.x, site.offset.y, site.offset.z].map(|c| f64::from(c as f32));
                            let moved = rotate(&world[j].0, &o);
                            points.push([0, 1, 2].map(|c| world[j].1[c] + moved[c]));
                        }
                    }
                    points
                };
                let (dense, sparse) = (pose(false), pose(true));
                dense.iter().zip(&sparse).map(|(p, q)| dist(p, q)).fold(0.0f64, f64::max)
            })
            .reduce(|| 0.0, f64::max);
        worst = worst.max(e);
    }
    if let Some(m) = take.markers.as_ref() {
        for k in 0..m.count() {
            if let Some(p) = held_positions(m, k, frames) {
                for f in 0..frames {
                    let (a, b) = locate(&keys.markers[k], f);
                    if a != f && b != a {
                        let u = (times[f] - times[a]) / (times[b] - times[a]);
                        let q = [0, 1, 2].map(|c| p[a][c] + u * (p[b][c] - p[a][c]));
                        worst = worst.max(dist(&q, &p[f]));
                    }
                }
            }
        }
    }
    worst
}

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Hamilton product of `[x, y, z, w]` quaternions.
fn mul(a: &[f64; 4], b: &[f64; 4]) -> [f64; 4] {
    let (ax, ay, az, aw) = (a[0], a[1], a[2], a[3]);
    let (bx, by, bz, bw) = (b[0], b[1], b[2], b[3]);
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}

/// `v` rotated by the unit quaternion `q`.
fn rotate(q: &[f64; 4], v: &[f64; 3]) -> [f64; 3] {
    let u = [q[0], q[1], q[2]];
    let w = q[3];
    let cross = |a: &[f64; 3], b: &[f64; 3]| {
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    };
    let t = cross(&u, v).map(|c| 2.0 * c);
    let ut = cross(&u, &t);
    [0, 1, 2].map(|c| v[c] + w * t[c] + ut[c])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small generator, so that the curves are the same on every run.
    fn noise(seed: &mut u64) -> f64 {
        *seed ^= *seed << 13;
        *seed ^= *seed >> 7;
        *seed ^= *seed << 17;
        (*seed % 10_000) as f64 / 10_000.0 - 0.5
    }

    /// Fewest keys by brute force: every edge's exact error, breadth-first over the frames.
    fn brute(c: &Channel, bound: f64) -> usize {
        let n = c.times.len();
        let mut best = vec![usize::MAX; n];
        best[0] = 1;
        for b in 1..n {
            for a in 0..b {
                if best[a] != usize::MAX && c.error_linf(a, b) <= bound {
                    best[b] = best[b].min(best[a] + 1);
                }
            }
        }
        best[n - 1]
    }

    fn rotation_curve(n: usize, seed: &mut u64, jitter: f64) -> Vec<f64> {
        (0..n)
            .flat_map(|f| {
                let t = f as f64 / 30.0;
                let axis = nalgebra::Vector3::new(1.0, 0.3 * t.sin(), 0.2).normalize();
                let angle = 1.5 * (2.0 * t).sin() + jitter * noise(seed);
                let q =
                    nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle);
                let c = q.coords;
                [c.x, c.y, c.z, c.w]
            })
            .collect()
    }

    #[test]
    fn keys_are_the_brute_force_fewest_for_rotations_and_translations() {
        let mut seed = 0x9E37_79B9_7F4A_7C15u64;
        for trial in 0..12 {
            let n = 30 + 7 * trial;
            let times = written_times(n, 30.0);
            let jitter = [0.0, 0.002, 0.02][trial % 3];
            let rot = rotation_curve(n, &mut seed, jitter);
            let pos: Vec<f64> = (0..n)
                .flat_map(|f| {
                    let t = f as f64 / 30.0;
                    [t.sin(), 0.5 * t * t, 0.1 * (3.0 * t).cos()].map(|v| v + jitter * noise(&mut seed))
                })
                .collect();
            for bound in [1e-3, 1e-2, 5e-2] {
                for (values, dim, scale) in [(&rot, 4, 0.8), (&pos, 3, 1.0)] {
                    let (kept, reached) = keep(values, dim, &times, scale, bound).unwrap();
                    let c = Channel::new(values, dim, &times, scale, bound);
                    assert_eq!(kept.len(), brute(&c, bound), "trial {trial}, dim {dim}, bound {bound}");
                    assert!(reached <= bound);
                    // the reached error is the true one of the kept keys
                    let worst = kept
                        .windows(2)
                        .map(|w| c.error_linf(w[0] as usize, w[1] as usize))
                        .fold(0.0, f64::max);
                    assert_eq!(worst, reached);
                }
            }
        }
    }

    #[test]
    fn shared_keys_are_the_brute_force_fewest_over_every_channel() {
        let mut seed = 0x1234_5678_9ABC_DEF1u64;
        for trial in 0..8 {
            let n = 25 + 9 * trial;
            let times = written_times(n, 60.0);
            let jitter = [0.0, 0.003, 0.02][trial % 3];
            let rot = rotation_curve(n, &mut seed, jitter);
            let pos: Vec<f64> = (0..n)
                .flat_map(|f| {
                    let t = f as f64 / 60.0;
                    [t.cos(), 0.3 * t * t, 0.2 * (5.0 * t).sin()].map(|v| v + jitter * noise(&mut seed))
                })
                .collect();
            let curves = vec![
                Curve { values: rot.clone(), dim: 4, scale: 0.6, budget: 4e-3 },
                Curve { values: pos.clone(), dim: 3, scale: 1.0, budget: 2e-3 },
            ];
            // a visible set that changes twice (only the markers' problem has runs; here both curves)
            let runs: Vec<u32> = (0..n).map(|f| u32::from(f >= n / 3) + u32::from(f >= n / 2 + 3)).collect();
            for runs in [None, Some(runs)] {
                let (kept, reached) = keep_together(&curves, &times, runs.clone()).unwrap();
                let channels: Vec<Channel> = curves
                    .iter()
                    .map(|c| Channel::new(&c.values, c.dim, &times, c.scale, c.budget))
                    .collect();
                let ok = |a: usize, b: usize| {
                    let crosses = b > a + 1 && runs.as_ref().is_some_and(|r| r[a] != r[b]);
                    !crosses && channels.iter().zip(&curves).all(|(c, k)| c.error_linf(a, b) <= k.budget)
                };
                let mut best = vec![usize::MAX; n];
                best[0] = 1;
                for b in 1..n {
                    for a in 0..b {
                        if best[a] != usize::MAX && ok(a, b) {
                            best[b] = best[b].min(best[a] + 1);
                        }
                    }
                }
                assert_eq!(kept.len(), best[n - 1], "trial {trial}, runs {}", runs.is_some());
                assert!(kept.windows(2).all(|w| ok(w[0] as usize, w[1] as usize)));
                for (r, c) in reached.iter().zip(&curves) {
                    assert!(*r <= c.budget * (1.0 + 1e-12), "reached {r} over the budget {}", c.budget);
                }
            }
        }
    }

    #[test]
    fn lower_and_upper_bounds_hold_on_every_edge() {
        let mut seed = 0x2545_F491_4F6C_DD1Du64;
        let n = 60;
        let times = written_times(n, 120.0);
        let rot = rotation_curve(n, &mut seed, 0.01);
        for (values, dim) in [(&rot, 4)] {
            let c = Channel::new(values, dim, &times, 0.7, 0.0);
            for b in 1..n {
                for a in 0..b {
                    let e = c.error_linf(a, b);
                    let (_, g) = c.lower_bound(a, b).unwrap();
                    assert!(g <= e, "g {g} > e {e} on [{a}, {b}]");
                    let (mut lo, mut hi) = ([f64::INFINITY; 4], [f64::NEG_INFINITY; 4]);
                    for f in a..=b {
                        for k in 0..4 {
                            lo[k] = lo[k].min(c.at(f)[k]);
                            hi[k] = hi[k].max(c.at(f)[k]);
                        }
                    }
                    assert!(c.box_bound(a, b, &lo, &hi) >= e, "box below the error on [{a}, {b}]");
                }
            }
        }
    }
}
