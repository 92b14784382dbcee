//! The seed's dynamic model (eq. 6–7): within a segment each marker moves on a circle about the joint,
//! with angle `θ_i(n) = θ_i + ω·t + ½·τ·t²`, `t = n - a`, the angular velocity `ω` and acceleration `τ`
//! shared by all markers of the body and the phase `θ_i` per marker.
//!
//! Per segment and marker (positions `q` relative to the joint centre, valid samples only):
//! 1. least-squares plane of the samples: centroid `c`, normal `u` (smallest eigenvector of the scatter);
//!    all markers' normals are oriented along the body's net rotation `h` over the segment (the sum of
//!    the per-step rotation vectors), so their angles turn the same way;
//! 2. the circle's centre is the joint's projection onto the plane, `o = (c·u)·u`; its radius `r_i` is the
//!    mean in-plane distance of the samples from `o`;
//! 3. `θ_i(n)` is the angle of `q(n) - o` in the plane, unwrapped; eq. 7 fits `θ_i, ω, τ` by pooled least
//!    squares;
//! 4. reconstruction `p̂(n) = o + r_i·(cos θ̂ e₁ + sin θ̂ e₂)`; error = sum of `|q - p̂|²` (eq. 1).
//!
//! Markers that never move (at the joint centre, or fixed in the parent's frame) have no angle; both forms
//! leave them out ([`moving_markers`]).
//!
//! [`NewtonDirect`] does exactly that, O(length) per edge. [`Newton`] is the fast O(1)-per-edge form (its
//! columns, every edge ending at one boundary, are evaluated 8 edges at a time in `lanes`, bit-identical):
//! - the plane fit from prefix sums of `q` and `q qᵀ` and a 3×3 eigen-solve (the smallest root of the
//!   characteristic cubic by Newton's method from a lower bound, to 1e-13 of it; the trigonometric closed
//!   form where that root is nearly double); the out-of-plane part of the error is that eigenvalue;
//! - the angle is not measured per segment with atan2 but from a per-frame cumulative rotation vector
//!   `Φ(n)` (sum of the axis-angle steps between consecutive valid samples, independent of any plane):
//!   `θ(n) ≈ κ·(Φ(n)·u)`, `κ = Σ|q|² / Σρ²` (ρ: distance from the axis `u` through the joint), which is
//!   exact to first order per step for motion on a circle about `u`. Prefix sums of `Φ, nΦ, n²Φ, ΦΦᵀ`
//!   then give eq. 7's normal equations in O(1) (time moments exact in integers);
//! - the in-plane error is approximated as radial + tangential: radial `Σ(ρ - r̄)² ≈ L·Var(ρ²)/(4·mean ρ²)`
//!   (delta method, from prefix sums of the 15 quartic moments of `q`), tangential `r̄²·Σ(θ - θ̂)²` with
//!   `r̄² = Σρ²/L` (`1 - cos δ ≈ δ²/2`, and `ρ ≈ r̄` in the cross term).
//!
//! `tests` and `scripts/bench_segment.sh` measure how far apart the two are. Parameters
//! ([`Cost::params`]): `[ω (rad/frame), τ (rad/frame²), axis x, y, z]` then per marker `[θ_i, r_i]`.

mod lanes;
mod real;

#[cfg(test)]
pub(crate) use super::simd::Build;

use super::cost::Cost;
use super::signal::power_sum;
use crate::bodies::BodyTrajectories;
use real::Real;

type V3 = [f64; 3];

// The helpers the fast model's per-edge arithmetic is made of are generic over [`Real`], so that the lane
// batches (`lanes`) run them unchanged: the same operations in the same order, one edge per lane.

#[inline(always)]
fn dot<T: Real>(a: [T; 3], b: [T; 3]) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline(always)]
fn cross<T: Real>(a: [T; 3], b: [T; 3]) -> [T; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

#[inline(always)]
fn scale<T: Real>(a: [T; 3], s: T) -> [T; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

#[inline(always)]
fn sub<T: Real>(a: [T; 3], b: [T; 3]) -> [T; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline]
fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}

/// Symmetric 3×3 as `[xx, yy, zz, xy, xz, yz]`.
type Sym = [f64; 6];

#[inline(always)]
fn quad<T: Real>(s: &[T; 6], u: [T; 3]) -> T {
    s[0] * u[0] * u[0]
        + s[1] * u[1] * u[1]
        + s[2] * u[2] * u[2]
        + T::splat(2.0) * (s[3] * u[0] * u[1] + s[4] * u[0] * u[2] + s[5] * u[1] * u[2])
}

/// Any unit vector perpendicular to `v` (deterministic).
fn perpendicular(v: V3) -> V3 {
    let a = if v[0].abs() <= v[1].abs() && v[0].abs() <= v[2].abs() {
        [1.0, 0.0, 0.0]
    } else if v[1].abs() <= v[2].abs() {
        [0.0, 1.0, 0.0]
    } else {
        [0.0, 0.0, 1.0]
    };
    let c = cross(v, a);
    let n = norm(c);
    if n > 0.0 { scale(c, 1.0 / n) } else { [0.0, 0.0, 1.0] }
}

/// Smallest eigenvalue of a symmetric 3×3 by the trigonometric closed form (Smith 1961).
fn smallest_eigenvalue_closed_form(s: &Sym) -> f64 {
    let (a00, a11, a22, a01, a02, a12) = (s[0], s[1], s[2], s[3], s[4], s[5]);
    let p1 = a01 * a01 + a02 * a02 + a12 * a12;
    let q = (a00 + a11 + a22) / 3.0;
    let p2 = (a00 - q).powi(2) + (a11 - q).powi(2) + (a22 - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    if p <= 1e-300 {
        return q;
    }
    let b = |x: f64| x / p;
    let (b00, b11, b22, b01, b02, b12) = (b(a00 - q), b(a11 - q), b(a22 - q), b(a01), b(a02), b(a12));
    let det = b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02);
    let phi = (det / 2.0).clamp(-1.0, 1.0).acos() / 3.0;
    q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos()
}

/// The characteristic cubic `λ³ - c2 λ² + c1 λ - c0` of a symmetric 3×3: `(c2, c1, c0)`.
#[inline(always)]
fn char_cubic<T: Real>(s: &[T; 6]) -> (T, T, T) {
    let (a00, a11, a22, a01, a02, a12) = (s[0], s[1], s[2], s[3], s[4], s[5]);
    let c2 = a00 + a11 + a22;
    let c1 = a00 * a11 - a01 * a01 + a00 * a22 - a02 * a02 + a11 * a22 - a12 * a12;
    let c0 = a00 * (a11 * a22 - a12 * a12) - a01 * (a01 * a22 - a12 * a02) + a02 * (a01 * a12 - a11 * a02);
    (c2, c1, c0)
}

/// Where Newton's method starts on the cubic: `h₅/h₆` of the reciprocal roots `μᵢ = 1/λᵢ`, where `hₖ`
/// is the complete homogeneous symmetric polynomial of degree `k` (the sum of every monomial of degree
/// `k`). Since `hₖ(μ) = μ₁ hₖ₋₁(μ) + hₖ(μ₂, μ₃)` with every term positive, `hₖ₋₁/hₖ <= 1/μ₁ = λ₁`,
/// the smallest root, within a relative `(λ₁/λ₂)⁶` or so of it: Newton's method from 0 (whose first step
/// is `h₀/h₁`) takes three or four steps to get as close. The `hₖ` follow from the coefficients by
/// `hₖ = e₁hₖ₋₁ - e₂hₖ₋₂ + e₃hₖ₋₃` with `e = (c1, c2, 1)/c0`; scaled by `c0ᵏ`, no division is left but
/// the last. 0 where that is not a finite number at most the trace (a degenerate cubic, or under- or
/// overflow).
#[inline(always)]
fn eigen_start<T: Real>(c2: T, c1: T, c0: T) -> T {
    let zero = T::splat(0.0);
    let c02 = c0 * c2;
    let c00 = c0 * c0;
    let h2 = c1 * c1 - c02;
    let h3 = c1 * h2 - c02 * c1 + c00;
    let h4 = c1 * h3 - c02 * h2 + c00 * c1;
    let h5 = c1 * h4 - c02 * h3 + c00 * h2;
    let h6 = c1 * h5 - c02 * h4 + c00 * h3;
    let x = c0 * h5 / h6;
    T::pick(x.le(c2), || x.max(zero), || zero)
}

/// One Newton step on the cubic from `x` below its smallest root: `(next, stop, done)`. `stop`: `x` is
/// at (or, by rounding, just past) the root, or the cubic is no longer rising, so `x` is kept. `done`:
/// the error left after the step, at most `|f''(x)| δ² / (2 f'(x))` for the step `δ` (the cubic is
/// concave below its smallest root, and `|f''|` falls towards it), is below `1e-13` of the root (or
/// `1e-16` of `lmax`, the trace, for a root at 0).
#[inline(always)]
fn eigen_step<T: Real>(x: T, c2: T, c1: T, c0: T, lmax: T) -> (T, T::Mask, T::Mask) {
    let (zero, two, three, six) = (T::splat(0.0), T::splat(2.0), T::splat(3.0), T::splat(6.0));
    let f = ((x - c2) * x + c1) * x - c0;
    let fp = (three * x - two * c2) * x + c1;
    let stop = fp.is_nan() | fp.le(zero) | f.ge(zero);
    let step = f / fp;
    let next = x - step;
    let left = (two * c2 - six * x) * step * step;
    let done = left.le(T::splat(2e-13) * next * fp) | left.le(T::splat(2e-16) * lmax * fp);
    (next, stop, done)
}

/// The unit eigenvector of `S` for its smallest eigenvalue `lmin`, and whether that eigenvalue is simple:
/// the longest of the cross products of two rows of `S - lmin·I`. A simple smallest eigenvalue makes
/// some cross product of order (gap · scale); a double one (or NaN) makes them all vanish, and the
/// vector is then of no use. `trace` sets the scale.
#[inline(always)]
fn null_vector<T: Real>(s: &[T; 6], lmin: T, trace: T) -> ([T; 3], T::Mask) {
    let (a00, a11, a22, a01, a02, a12) = (s[0], s[1], s[2], s[3], s[4], s[5]);
    let r0 = [a00 - lmin, a01, a02];
    let r1 = [a01, a11 - lmin, a12];
    let r2 = [a02, a12, a22 - lmin];
    let cands = [cross(r0, r1), cross(r0, r2), cross(r1, r2)];
    let mut best = cands[0];
    let mut bn = dot(best, best);
    for cd in &cands[1..] {
        let dd = dot(*cd, *cd);
        let longer = dd.gt(bn);
        for k in 0..3 {
            best[k] = T::pick(longer, || cd[k], || best[k]);
        }
        bn = T::pick(longer, || dd, || bn);
    }
    let scale2 = trace.abs().max(T::splat(f64::MIN_POSITIVE));
    let simple = bn.gt(T::splat(1e-18) * scale2 * scale2 * scale2 * scale2);
    (scale(best, T::splat(1.0) / bn.sqrt()), simple)
}

/// Smallest eigenvalue and its unit eigenvector of a scatter matrix. The eigenvalue is the smallest root
/// of the characteristic cubic, found by Newton's method from [`eigen_start`] (below the root): the
/// cubic is concave and increasing below its smallest root (which is at most the mean eigenvalue), so
/// the iteration rises monotonically to it, in one or two steps for most segments (no trigonometry),
/// and stops once the error left is below `1e-13` of the root ([`eigen_step`]); a nearly double root,
/// where Newton is slow, falls back to the closed form. When
/// the smallest eigenvalue is double (collinear or too few samples), the plane through the samples' line
/// and the joint is chosen: `u ∝ direction × centroid`.
fn plane_normal(s: &Sym, centroid: V3) -> (f64, V3) {
    let (a00, a11, a22, a01, a02, a12) = (s[0], s[1], s[2], s[3], s[4], s[5]);
    let (c2, c1, c0) = char_cubic(s);
    let lmax = c2.max(0.0);
    let mut lmin = eigen_start(c2, c1, c0);
    let mut converged = false;
    for _ in 0..8 {
        let (next, stop, done) = eigen_step(lmin, c2, c1, c0, lmax);
        if stop {
            converged = true;
            break;
        }
        lmin = next;
        if done {
            converged = true;
            break;
        }
    }
    if !converged {
        // A nearly double smallest root: Newton is only linear there; take the closed form.
        lmin = smallest_eigenvalue_closed_form(s);
    }
    let lmin = lmin.max(0.0);
    let (u, simple) = null_vector(s, lmin, lmax);
    if simple {
        return (lmin, u);
    }
    let r0 = [a00 - lmin, a01, a02];
    let r1 = [a01, a11 - lmin, a12];
    let r2 = [a02, a12, a22 - lmin];
    let scale2 = lmax.abs().max(f64::MIN_POSITIVE);
    let mut dir = r0;
    for r in [r1, r2] {
        if dot(r, r) > dot(dir, dir) {
            dir = r;
        }
    }
    let u = if dot(dir, dir) > 1e-24 * scale2 * scale2 {
        let n = cross(dir, centroid);
        if norm(n) > 1e-12 * norm(dir) * norm(centroid).max(f64::MIN_POSITIVE) {
            scale(n, 1.0 / norm(n))
        } else {
            perpendicular(dir)
        }
    } else if norm(centroid) > 0.0 {
        perpendicular(centroid)
    } else {
        [0.0, 0.0, 1.0]
    };
    (lmin, u)
}

/// How far (metres) a marker may stray from its first valid position and still count as not moving.
pub const STILL: f64 = 1e-9;

/// The indices of the body's markers that move (see [`moving_markers`]): the markers whose `[θ_i, r_i]`
/// follow the shared parameters in [`Cost::params`], in this order.
pub fn moving(t: &BodyTrajectories) -> Vec<usize> {
    let moves = |i: usize| {
        let mut first = None;
        (0..t.frames).filter_map(|f| t.get(f, i)).any(|q| {
            let p = *first.get_or_insert(q);
            (0..3).any(|k| (q[k] - p[k]).abs() > STILL)
        })
    };
    (0..t.markers).filter(|&i| moves(i)).collect()
}

/// The body's markers that move. A marker that never leaves its first position (by more than [`STILL`])
/// sits at the joint or is fixed in the parent's frame: it has no angle for eq. 7 to fit, so the model
/// leaves it out. It has no error to contribute, and kept in it would only pull the shared `ω, τ` of the
/// other markers towards 0. A body with no moving marker has zero error on every segment.
pub fn moving_markers(t: &BodyTrajectories) -> BodyTrajectories {
    let keep = moving(t);
    if keep.len() == t.markers {
        return t.clone();
    }
    let mut positions = Vec::with_capacity(t.frames * keep.len());
    let mut valid = Vec::with_capacity(t.frames * keep.len());
    for f in 0..t.frames {
        for &i in &keep {
            let k = f * t.markers + i;
            positions.push(t.positions.get(k).copied().unwrap_or([f64::NAN; 3]));
            valid.push(t.valid.get(k).copied().unwrap_or(false));
        }
    }
    BodyTrajectories { frames: t.frames, markers: keep.len(), positions, valid }
}

/// The rotation vector (axis · angle) taking direction `a` to direction `b` about the origin.
#[inline]
fn rotvec(a: V3, b: V3) -> V3 {
    let w = cross(a, b);
    let s = norm(w);
    if s <= 1e-300 {
        return [0.0; 3];
    }
    scale(w, s.atan2(dot(a, b)) / s)
}

/// Per-frame cumulative rotation vectors `Φ[f * m + i]` (constant across a gap; the step across it is
/// counted when the marker reappears).
fn cumulative_rotation(t: &BodyTrajectories) -> Vec<V3> {
    let (n, m) = (t.frames, t.markers);
    let mut phi = vec![[0.0; 3]; n * m];
    for i in 0..m {
        let mut cur = [0.0; 3];
        let mut prev: Option<V3> = None;
        for f in 0..n {
            if let Some(q) = t.get(f, i) {
                if let Some(pq) = prev {
                    let r = rotvec(pq, q);
                    cur = [cur[0] + r[0], cur[1] + r[1], cur[2] + r[2]];
                }
                prev = Some(q);
            }
            phi[f * m + i] = cur;
        }
    }
    phi
}

/// The body's net rotation over `[a, b)`, the reference that orients every marker's plane normal.
fn net_rotation(phi: &[V3], m: usize, a: usize, b: usize) -> V3 {
    let mut h = [0.0; 3];
    for i in 0..m {
        let d = sub(phi[(b - 1) * m + i], phi[a * m + i]);
        h = [h[0] + d[0], h[1] + d[1], h[2] + d[2]];
    }
    h
}

/// Pooled least squares of eq. 7 from per-marker centred moments `(C11, C12, C22, C1θ, C2θ)` with
/// `x1 = t`, `x2 = t²/2`: returns `(ω, τ)`; falls back to `ω` alone, or nothing, when the design is
/// singular (segments of one or two frames).
#[inline(always)]
fn shared_fit<T: Real>(m: &[[T; 5]]) -> (T, T) {
    let zero = T::splat(0.0);
    let (mut s11, mut s12, mut s22, mut r1, mut r2) = (zero, zero, zero, zero, zero);
    for x in m {
        s11 = s11 + x[0];
        s12 = s12 + x[1];
        s22 = s22 + x[2];
        r1 = r1 + x[3];
        r2 = r2 + x[4];
    }
    let det = s11 * s22 - s12 * s12;
    let full = det.gt(T::splat(1e-10) * s11 * s22) & det.gt(zero);
    let w = T::pick(full, || (s22 * r1 - s12 * r2) / det, || T::pick(s11.gt(zero), || r1 / s11, || zero));
    let tau = T::pick(full, || (s11 * r2 - s12 * r1) / det, || zero);
    (w, tau)
}

/// Per-marker angle residual `Σ(θ - θ_i - ω x1 - τ x2)²` from its centred moments and `C(θ,θ)`.
#[inline(always)]
fn angle_residual<T: Real>(x: &[T; 5], ctt: T, w: T, tau: T) -> T {
    let two = T::splat(2.0);
    ctt - two * w * x[3] - two * tau * x[4] + w * w * x[0] + two * w * tau * x[1] + tau * tau * x[2]
}

/// The direct fit of the seed's model, O(length) per edge. For tests and as the reference for [`Newton`].
#[derive(Debug, Clone)]
pub struct NewtonDirect {
    traj: BodyTrajectories,
    phi: Vec<V3>,
}

type DirectFit = (Vec<f64>, (f64, f64), Vec<(MarkerFit, f64)>);

/// A marker's fitted geometry on one segment.
struct MarkerFit {
    o: V3,
    e1: V3,
    e2: V3,
    r: f64,
    /// (frame, unwrapped angle, sample) of the valid samples.
    samples: Vec<(usize, f64, V3)>,
}

impl NewtonDirect {
    /// Keeps the trajectories (and the per-frame rotation steps that orient the planes).
    pub fn new(t: &BodyTrajectories) -> NewtonDirect {
        let t = moving_markers(t);
        let phi = cumulative_rotation(&t);
        NewtonDirect { traj: t, phi }
    }

    /// (params, (ω, τ), per-marker fit and phase θ_i).
    fn fit(&self, a: usize, b: usize) -> DirectFit {
        let m = self.traj.markers;
        let h = net_rotation(&self.phi, m, a, b);
        let mut fits = Vec::with_capacity(m);
        let mut moments = Vec::with_capacity(m);
        for i in 0..m {
            let samples: Vec<(usize, V3)> =
                (a..b).filter_map(|f| self.traj.get(f, i).map(|q| (f, q))).collect();
            let l = samples.len() as f64;
            if samples.is_empty() {
                fits.push(None);
                continue;
            }
            let mut c = [0.0; 3];
            for (_, q) in &samples {
                c = [c[0] + q[0] / l, c[1] + q[1] / l, c[2] + q[2] / l];
            }
            let mut s = [0.0; 6];
            for (_, q) in &samples {
                let d = sub(*q, c);
                s[0] += d[0] * d[0];
                s[1] += d[1] * d[1];
                s[2] += d[2] * d[2];
                s[3] += d[0] * d[1];
                s[4] += d[0] * d[2];
                s[5] += d[1] * d[2];
            }
            let (_, mut u) = plane_normal(&s, c);
            if dot(u, h) < 0.0 {
                u = scale(u, -1.0);
            }
            let o = scale(u, dot(c, u));
            let first = sub(samples[0].1, o);
            let inplane = sub(first, scale(u, dot(first, u)));
            let e1 =
                if norm(inplane) > 1e-12 { scale(inplane, 1.0 / norm(inplane)) } else { perpendicular(u) };
            let e2 = cross(u, e1);
            let mut out = Vec::with_capacity(samples.len());
            let mut prev: Option<f64> = None;
            let mut rsum = 0.0;
            for (f, q) in &samples {
                let d = sub(*q, o);
                let (x, y) = (dot(d, e1), dot(d, e2));
                rsum += x.hypot(y);
                let raw = y.atan2(x);
                let th = match prev {
                    None => raw,
                    Some(p) => {
                        let mut dth = raw - p.rem_euclid(std::f64::consts::TAU);
                        dth = (dth + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                            - std::f64::consts::PI;
                        p + dth
                    }
                };
                prev = Some(th);
                out.push((*f, th, *q));
            }
            // centred moments with x1 = t, x2 = t²/2
            let (mut s1, mut s2, mut st) = (0.0, 0.0, 0.0);
            for (f, th, _) in &out {
                let t = (f - a) as f64;
                s1 += t;
                s2 += t * t / 2.0;
                st += th;
            }
            let (m1, m2, mt) = (s1 / l, s2 / l, st / l);
            let mut x = [0.0; 5];
            let mut ctt = 0.0;
            for (f, th, _) in &out {
                let t = (f - a) as f64;
                let (d1, d2, dt) = (t - m1, t * t / 2.0 - m2, th - mt);
                x[0] += d1 * d1;
                x[1] += d1 * d2;
                x[2] += d2 * d2;
                x[3] += d1 * dt;
                x[4] += d2 * dt;
                ctt += dt * dt;
            }
            moments.push(x);
            fits.push(Some((MarkerFit { o, e1, e2, r: rsum / l, samples: out }, ctt, [m1, m2, mt])));
        }
        let (w, tau) = shared_fit(&moments);
        let mut params = vec![w, tau];
        let mut axis = [0.0; 3];
        let mut result = Vec::with_capacity(m);
        let mut per_marker = Vec::with_capacity(2 * m);
        for fit in fits {
            match fit {
                None => per_marker.extend([0.0, 0.0]),
                Some((mf, _, [m1, m2, mt])) => {
                    let theta0 = mt - w * m1 - tau * m2;
                    v_add(&mut axis, cross(mf.e1, mf.e2));
                    per_marker.extend([theta0, mf.r]);
                    result.push((mf, theta0));
                }
            }
        }
        let an = norm(axis);
        params.extend(if an > 0.0 { scale(axis, 1.0 / an) } else { [0.0; 3] });
        params.extend(per_marker);
        (params, (w, tau), result)
    }

    /// Per-marker squared error on `[a, b)` (markers with no valid sample omitted).
    fn marker_errors(&self, a: usize, b: usize) -> Vec<f64> {
        let (_, (w, tau), fits) = self.fit(a, b);
        fits.iter()
            .map(|(mf, theta0)| {
                mf.samples
                    .iter()
                    .map(|(f, _, q)| {
                        let t = (f - a) as f64;
                        let th = theta0 + w * t + 0.5 * tau * t * t;
                        let p = [
                            mf.o[0] + mf.r * (th.cos() * mf.e1[0] + th.sin() * mf.e2[0]),
                            mf.o[1] + mf.r * (th.cos() * mf.e1[1] + th.sin() * mf.e2[1]),
                            mf.o[2] + mf.r * (th.cos() * mf.e1[2] + th.sin() * mf.e2[2]),
                        ];
                        let d = sub(*q, p);
                        dot(d, d)
                    })
                    .sum()
            })
            .collect()
    }
}

impl Cost for NewtonDirect {
    fn len(&self) -> usize {
        self.traj.frames
    }
    fn error(&self, a: usize, b: usize) -> f64 {
        self.marker_errors(a, b).iter().sum()
    }
    fn error_linf(&self, a: usize, b: usize) -> f64 {
        self.marker_errors(a, b).iter().map(|e| e.sqrt()).fold(0.0, f64::max)
    }
    fn params(&self, a: usize, b: usize) -> Vec<f64> {
        self.fit(a, b).0
    }
    fn is_zero(&self) -> bool {
        self.traj.markers == 0
    }
    fn name(&self) -> String {
        "newton-direct".into()
    }
}

/// Per-marker prefix sums for the fast model.
#[derive(Debug, Clone, Copy, Default)]
struct Acc {
    /// Σ n^k over valid frames, k = 0..=4 (exact).
    t: [i128; 5],
    q: V3,
    qq: Sym,
    phi: V3,
    nphi: V3,
    n2phi: V3,
    pp: Sym,
    /// Σ x^a y^b z^c over the 15 monomials of degree 4 (order of [`QUARTIC`]).
    q4: [f64; 15],
}

/// Exponents `(a, b, c)` and multinomial coefficient of the degree-4 monomials.
const QUARTIC: [(i32, i32, i32, f64); 15] = [
    (4, 0, 0, 1.0),
    (0, 4, 0, 1.0),
    (0, 0, 4, 1.0),
    (3, 1, 0, 4.0),
    (3, 0, 1, 4.0),
    (1, 3, 0, 4.0),
    (0, 3, 1, 4.0),
    (1, 0, 3, 4.0),
    (0, 1, 3, 4.0),
    (2, 2, 0, 6.0),
    (2, 0, 2, 6.0),
    (0, 2, 2, 6.0),
    (2, 1, 1, 12.0),
    (1, 2, 1, 12.0),
    (1, 1, 2, 12.0),
];

#[inline]
fn mono(v: V3, e: (i32, i32, i32, f64)) -> f64 {
    v[0].powi(e.0) * v[1].powi(e.1) * v[2].powi(e.2)
}

/// The weight `r̄²` of the squared angle residual: `Σρ²/L`; for a marker on the axis (`ρ ≈ 0`, where
/// `κ = 1`), `Σ|q|²/L`, so that the weight is never below the mean `|q|²` (what [`Newton`]'s lower bound
/// relies on; the angle residual of such a marker is a twist that moves it by ~0 anyway).
#[inline(always)]
fn angle_weight<T: Real>(rho2: T, q2: T, inv: T) -> T {
    T::pick(rho2.gt(T::splat(1e-12) * q2), || rho2 * inv, || q2 * inv)
}

/// `(Σ|q|⁴, Σ|q|²(q·u)², Σ(q·u)⁴)` from the 15 quartic moments (order of [`QUARTIC`]).
#[inline(always)]
fn quartic_terms<T: Real>(m4: &[T; 15], u: [T; 3]) -> (T, T, T) {
    let (two, four, six, twelve) = (T::splat(2.0), T::splat(4.0), T::splat(6.0), T::splat(12.0));
    let q4 = m4[0] + m4[1] + m4[2] + two * (m4[9] + m4[10] + m4[11]);
    let q2u2 = u[0] * u[0] * (m4[0] + m4[9] + m4[10])
        + u[1] * u[1] * (m4[9] + m4[1] + m4[11])
        + u[2] * u[2] * (m4[10] + m4[11] + m4[2])
        + two * u[0] * u[1] * (m4[3] + m4[5] + m4[14])
        + two * u[0] * u[2] * (m4[4] + m4[7] + m4[13])
        + two * u[1] * u[2] * (m4[6] + m4[8] + m4[12]);
    let (x2, y2, z2) = (u[0] * u[0], u[1] * u[1], u[2] * u[2]);
    let u4 = x2 * x2 * m4[0]
        + y2 * y2 * m4[1]
        + z2 * z2 * m4[2]
        + four
            * (x2 * u[0] * u[1] * m4[3]
                + x2 * u[0] * u[2] * m4[4]
                + y2 * u[1] * u[0] * m4[5]
                + y2 * u[1] * u[2] * m4[6]
                + z2 * u[2] * u[0] * m4[7]
                + z2 * u[2] * u[1] * m4[8])
        + six * (x2 * y2 * m4[9] + x2 * z2 * m4[10] + y2 * z2 * m4[11])
        + twelve * (x2 * u[1] * u[2] * m4[12] + y2 * u[0] * u[2] * m4[13] + z2 * u[0] * u[1] * m4[14]);
    (q4, q2u2, u4)
}

/// The fast O(1)-per-edge form of the seed's model (see the module docs for the approximation).
#[derive(Debug, Clone)]
pub struct Newton {
    n: usize,
    m: usize,
    /// Per marker with a gap: the exact `Σ n^k` (k = 0..5) over valid frames, per boundary.
    tsum: Vec<Option<Vec<[i128; 5]>>>,
    phi: Vec<V3>,
    /// `w = n + 1`; `cols`: the prefix sums of `acc` again for the lane batches of [`lanes`], per marker
    /// in blocks of `LANES` boundaries, each block holding all fields (`lanes::slot`), so that a batch
    /// reads one contiguous run; `blocks` per marker, one spare.
    w: usize,
    blocks: usize,
    cols: Vec<f64>,
    /// Where the table starts in `cols`: its first 64-byte boundary, so that no field of a block
    /// straddles two cache lines.
    cols_at: usize,
    /// Per segment length `len` (no gap), at `k * (w + LANES) + (n - len)` (zeros past `n`): the centred time moments `C11, C12, C22`,
    /// `Σt, Σt²` and `1/len` (k = 0..6), so that a lane batch, whose lengths fall as `a` rises, reads
    /// them as contiguous runs.
    times: Vec<f64>,
    /// Per marker: the least `|q|²` over its valid samples (the angle weight never falls below it).
    qmin2: Vec<f64>,
    /// Per marker: the out-of-plane error `λ_min(S)` of the whole take (plus rounding), which no
    /// segment's exceeds.
    plane_max: Vec<f64>,
    /// The markers by decreasing whole-take spread, the order in which a cut column computes them.
    order: Vec<usize>,
}

/// The weights `β` tried by [`Newton::marker_lower_bound`].
const BETAS: [f64; 8] = [1.0, 4.0, 16.0, 64.0, 256.0, 1024.0, 4096.0, 16384.0];

#[inline(always)]
fn sym_outer<T: Real>(a: [T; 3], b: [T; 3]) -> [T; 6] {
    [a[0] * b[0], a[1] * b[1], a[2] * b[2], a[0] * b[1], a[0] * b[2], a[1] * b[2]]
}

fn sym_add(a: &mut Sym, b: Sym) {
    for k in 0..6 {
        a[k] += b[k];
    }
}

fn v_add(a: &mut V3, b: V3) {
    for k in 0..3 {
        a[k] += b[k];
    }
}

/// A marker's prefix sums at both ends of a segment `[a, b)`, its time moments
/// `(C11, C12, C22, Σt, Σt², 1/L)`, and `Σq`, `ΣΦ`, `Σ tΦ`, `Σ t²Φ` (`t = n - a`).
struct SegSums {
    lo: Acc,
    hi: Acc,
    times: (f64, f64, f64, f64, f64, f64),
    q: V3,
    sphi: V3,
    stphi: V3,
    st2phi: V3,
}

/// Plane normal `u` turned to point along the net rotation `h` (so every marker's angle turns one way).
#[inline(always)]
fn orient<T: Real>(u: [T; 3], h: [T; 3]) -> [T; 3] {
    let flip = dot(u, h).lt(T::splat(0.0));
    let m1 = T::splat(-1.0);
    [
        T::pick(flip, || u[0] * m1, || u[0]),
        T::pick(flip, || u[1] * m1, || u[1]),
        T::pick(flip, || u[2] * m1, || u[2]),
    ]
}

/// A marker's sums on a segment that the circle part of the fast model reads: `Σ q qᵀ`, `Σ ΦΦᵀ`, the
/// quartic moments, the time moments `(C11, C12, C22, Σt, Σt², 1/L)`, `ΣΦ`, `Σ tΦ`, `Σ t²Φ`.
struct CircleSums<T> {
    qq: [T; 6],
    pp: [T; 6],
    m4: [T; 15],
    times: [T; 6],
    sphi: [T; 3],
    stphi: [T; 3],
    st2phi: [T; 3],
}

/// What [`circle_terms`] gives: out-of-plane plus radial error, the angle weight, the centred moments
/// `(C11, C12, C22, C1θ, C2θ)`, `C(θ,θ)` and `κ`.
struct CircleTerms<T> {
    lmin: T,
    r2: T,
    x: [T; 5],
    ctt: T,
    kappa: T,
}

/// The fast model's per-marker terms once the plane (smallest eigenvalue `lmin`, oriented normal `u`) is
/// known; one edge, or one per lane.
#[inline(always)]
fn circle_terms<T: Real>(s: &CircleSums<T>, lmin: T, u: [T; 3]) -> CircleTerms<T> {
    let CircleSums { qq, pp, m4, times: [c11, c12, c22, t1, t2, inv], sphi, stphi, st2phi } = *s;
    let (zero, two, four) = (T::splat(0.0), T::splat(2.0), T::splat(4.0));
    let q2 = qq[0] + qq[1] + qq[2];
    let rho2 = (q2 - quad(&qq, u)).max(zero);
    let kappa = T::pick(rho2.gt(T::splat(1e-12) * q2), || q2 / rho2, || T::splat(1.0));
    // Radial spread about the circle: Σ(ρ - r̄)² ≈ L·Var(ρ²) / (4 mean ρ²) (delta method), with
    // Σρ⁴ = Σ(|q|² - (q·u)²)² from the quartic moments.
    let (q4, q2u2, u4) = quartic_terms(&m4, u);
    let rho4 = q4 - two * q2u2 + u4;
    let radial =
        T::pick(rho2.gt(zero), || ((rho4 - rho2 * rho2 * inv) / (four * rho2 * inv)).max(zero), || zero);
    // C(t,θ), C(t²/2,θ), C(θ,θ) with θ = κ Φ·u
    let c1p = sub(stphi, scale(sphi, t1 * inv));
    let c2p = scale(sub(st2phi, scale(sphi, t2 * inv)), T::splat(0.5));
    let mut cpp = pp;
    let o = sym_outer(sphi, sphi);
    for k in 0..6 {
        cpp[k] = cpp[k] - o[k] * inv;
    }
    let x = [c11, c12, c22, kappa * dot(c1p, u), kappa * dot(c2p, u)];
    let ctt = kappa * kappa * quad(&cpp, u);
    CircleTerms { lmin: lmin + radial, r2: angle_weight(rho2, q2, inv), x, ctt, kappa }
}

/// Per-marker quantities of one segment in the fast model.
struct FastMarker {
    /// Out-of-plane plus radial error.
    lmin: f64,
    r2: f64,
    x: [f64; 5],
    ctt: f64,
    means: [f64; 3],
    u: V3,
}

impl Newton {
    /// Prepares the prefix sums for one body.
    pub fn new(t: &BodyTrajectories) -> Newton {
        let t = &moving_markers(t);
        let (n, m) = (t.frames, t.markers);
        let phi = cumulative_rotation(t);
        let w = n + 1;
        let blocks = w.div_ceil(lanes::LANES) + 1;
        let mut cols = vec![0.0; m * blocks * lanes::FIELDS * lanes::LANES + lanes::LANES];
        let cols_at = match cols.as_ptr().align_offset(64) {
            k if k < lanes::LANES => k,
            _ => 0,
        };
        // Exact integer time sums are kept only for markers with a gap (without one, every segment
        // takes the closed forms).
        let gappy: Vec<bool> = (0..m).map(|i| (0..n).any(|f| t.get(f, i).is_none())).collect();
        let mut tsum: Vec<Option<Vec<[i128; 5]>>> =
            gappy.iter().map(|&g| g.then(|| vec![[0i128; 5]; w])).collect();
        let mut cur = vec![Acc::default(); m];
        for f in 0..=n {
            for i in 0..m {
                let s = &mut cur[i];
                if f > 0
                    && let Some(q) = t.get(f - 1, i)
                {
                    let fi = (f - 1) as i128;
                    let mut pw = 1i128;
                    for k in 0..5 {
                        s.t[k] += pw;
                        pw *= fi;
                    }
                    let p = phi[(f - 1) * m + i];
                    let nf = (f - 1) as f64;
                    v_add(&mut s.q, q);
                    sym_add(&mut s.qq, sym_outer(q, q));
                    v_add(&mut s.phi, p);
                    v_add(&mut s.nphi, scale(p, nf));
                    v_add(&mut s.n2phi, scale(p, nf * nf));
                    sym_add(&mut s.pp, sym_outer(p, p));
                    for (k, e) in QUARTIC.iter().enumerate() {
                        s.q4[k] += mono(q, *e);
                    }
                }
                if let Some(ts) = tsum[i].as_mut() {
                    ts[f] = s.t;
                }
                let s = &cur[i];
                let mut put = |field: usize, v: f64| cols[cols_at + lanes::slot(blocks, i, field, f)] = v;
                put(lanes::F_CNT, s.t[0] as f64);
                for k in 0..3 {
                    put(lanes::F_Q + k, s.q[k]);
                    put(lanes::F_PHI + k, s.phi[k]);
                    put(lanes::F_NPHI + k, s.nphi[k]);
                    put(lanes::F_N2PHI + k, s.n2phi[k]);
                    put(lanes::F_PHI_AT + k, if f < n { phi[f * m + i][k] } else { 0.0 });
                }
                for k in 0..6 {
                    put(lanes::F_QQ + k, s.qq[k]);
                    put(lanes::F_PP + k, s.pp[k]);
                }
                for k in 0..15 {
                    put(lanes::F_Q4 + k, s.q4[k]);
                }
            }
        }
        let tw = w + lanes::LANES;
        let mut times = vec![0.0; 6 * tw];
        for len in 1..=n {
            let (s1, s2, s3, s4) =
                (power_sum(len, 1), power_sum(len, 2), power_sum(len, 3), power_sum(len, 4));
            let inv = 1.0 / len as f64;
            let vals =
                [s2 - s1 * s1 * inv, (s3 - s1 * s2 * inv) * 0.5, (s4 - s2 * s2 * inv) * 0.25, s1, s2, inv];
            for (k, v) in vals.into_iter().enumerate() {
                times[k * tw + n - len] = v;
            }
        }
        let qmin2 = (0..m)
            .map(|i| (0..n).filter_map(|f| t.get(f, i)).map(|q| dot(q, q)).fold(f64::INFINITY, f64::min))
            .map(|v| if v.is_finite() { v } else { 0.0 })
            .collect();
        // Per marker, the whole take's scatter about its centroid: its smallest eigenvalue (plus rounding)
        // bounds every segment's out-of-plane error, and its trace (how much the marker moves) orders
        // the markers, most first, so that a column cut at a threshold stops after as few as it can.
        let scatter: Vec<Option<Sym>> = cur
            .iter()
            .map(|hi| {
                let cnt = hi.t[0] as f64;
                (cnt != 0.0).then(|| {
                    let so = sym_outer(scale(hi.q, 1.0 / cnt), hi.q);
                    std::array::from_fn(|k| hi.qq[k] - so[k])
                })
            })
            .collect();
        let plane_max = scatter
            .iter()
            .zip(&cur)
            .map(|(s, hi)| match s {
                Some(s) => {
                    let size = hi.qq[0] + hi.qq[1] + hi.qq[2];
                    smallest_eigenvalue_closed_form(s).max(0.0) * (1.0 + 1e-7) + 1e-9 * size
                }
                None => 0.0,
            })
            .collect();
        let spread = |i: usize| scatter[i].map_or(0.0, |s| s[0] + s[1] + s[2]);
        let mut order: Vec<usize> = (0..m).collect();
        order.sort_by(|&x, &y| spread(y).total_cmp(&spread(x)));
        Newton { n, m, tsum, phi, w, blocks, cols, cols_at, times, qmin2, plane_max, order }
    }

    /// Marker `i`'s prefix sums at boundary `f`, read back from the blocked table (the same numbers the
    /// lanes read); the integer time sums beyond the count only for a marker with a gap.
    fn pref(&self, i: usize, f: usize) -> Acc {
        let v = |field: usize| self.at(i, field, f);
        let mut s = Acc { t: self.tsum_at(i, f), ..Acc::default() };
        for k in 0..3 {
            s.q[k] = v(lanes::F_Q + k);
            s.phi[k] = v(lanes::F_PHI + k);
            s.nphi[k] = v(lanes::F_NPHI + k);
            s.n2phi[k] = v(lanes::F_N2PHI + k);
        }
        for k in 0..6 {
            s.qq[k] = v(lanes::F_QQ + k);
            s.pp[k] = v(lanes::F_PP + k);
        }
        for k in 0..15 {
            s.q4[k] = v(lanes::F_Q4 + k);
        }
        s
    }

    /// Marker `i`'s `Σ n^k` (k = 0..5) over the valid frames before boundary `f` (only the count for a
    /// marker without a gap, whose time moments come from the table by length).
    #[inline]
    fn tsum_at(&self, i: usize, f: usize) -> [i128; 5] {
        match self.tsum[i].as_ref() {
            Some(ts) => ts[f],
            None => [f as i128, 0, 0, 0, 0],
        }
    }

    /// Marker `i`'s sums on `[a, b)` that both the model and its lower bound start from; `None` when the
    /// marker has no sample there.
    fn seg_sums(&self, a: usize, b: usize, i: usize) -> Option<SegSums> {
        let (lo, hi) = (self.pref(i, a), self.pref(i, b));
        if hi.t[0] - lo.t[0] <= 0 {
            return None;
        }
        let times = self.time_moments(a, b, i);
        let af = a as f64;
        let mut q = [0.0; 3];
        let mut sphi = [0.0; 3];
        let mut stphi = [0.0; 3];
        let mut st2phi = [0.0; 3];
        for k in 0..3 {
            q[k] = hi.q[k] - lo.q[k];
            sphi[k] = hi.phi[k] - lo.phi[k];
            let snphi = hi.nphi[k] - lo.nphi[k];
            stphi[k] = snphi - af * sphi[k];
            st2phi[k] = (hi.n2phi[k] - lo.n2phi[k]) - 2.0 * af * snphi + af * af * sphi[k];
        }
        Some(SegSums { lo, hi, times, q, sphi, stphi, st2phi })
    }

    #[inline]
    fn marker(&self, a: usize, b: usize, i: usize, h: V3) -> Option<FastMarker> {
        let SegSums { lo, hi, times: (c11, c12, c22, t1, t2, inv), q, sphi, stphi, st2phi } =
            self.seg_sums(a, b, i)?;
        let (lo, hi) = (&lo, &hi);
        let c = scale(q, inv);
        let mut qq = [0.0; 6];
        let mut pp = [0.0; 6];
        for k in 0..6 {
            qq[k] = hi.qq[k] - lo.qq[k];
            pp[k] = hi.pp[k] - lo.pp[k];
        }
        let scat = sym_outer(c, q);
        let mut s = qq;
        for k in 0..6 {
            s[k] -= scat[k];
        }
        let (lmin, u) = plane_normal(&s, c);
        let u = orient(u, h);
        let mut m4 = [0.0; 15];
        for k in 0..15 {
            m4[k] = hi.q4[k] - lo.q4[k];
        }
        let sums = CircleSums { qq, pp, m4, times: [c11, c12, c22, t1, t2, inv], sphi, stphi, st2phi };
        let CircleTerms { lmin, r2, x, ctt, kappa } = circle_terms(&sums, lmin, u);
        let means = [t1 * inv, t2 * inv * 0.5, kappa * dot(sphi, u) * inv];
        Some(FastMarker { lmin, r2, x, ctt, means, u })
    }

    /// The lower bound of [`Cost::lower_bound`] for marker `i` on `[a, b)`: `λ_min(S + c·M)`, less a
    /// margin for rounding. `S` is the samples' scatter (its `λ_min` is the out-of-plane error), `M` the
    /// residual matrix of a quadratic-in-time fit of the cumulative rotation `Φ` (for any unit `u`,
    /// `uᵀMu` is the marker's own least-squares angle residual of `Φ·u`, which the shared fit can only
    /// exceed) and `c` the least `|q|²` (the angle weight `r̄²κ² = (Σ|q|²)²/(LΣρ²)` is at least the mean
    /// `|q|²`). At the plane's `u`, `uᵀSu = λ_min(S) <= Λ`, the whole take's out-of-plane error, so for
    /// any `β >= 1`, `e_i >= uᵀSu + c·uᵀMu >= λ_min(βS + cM) - (β - 1)Λ`; a large `β` keeps the radial
    /// spread of an arc (which the circle explains) out of the bound, and is what makes it bite on
    /// hinge-like joints. Adding samples only adds positive semi-definite terms to `S` and to `M` (a
    /// least-squares residual never falls when the data grow), so for each `β` the bound never
    /// decreases as the segment grows, and neither does the best over the `β` tried.
    fn marker_lower_bound(&self, a: usize, b: usize, i: usize) -> Option<f64> {
        let SegSums { lo, hi, times: (c11, c12, c22, t1, t2, inv), q, sphi, stphi, st2phi } =
            self.seg_sums(a, b, i)?;
        let (lo, hi) = (&lo, &hi);
        let c = scale(q, inv);
        let c1p = sub(stphi, scale(sphi, t1 * inv));
        let c2p = scale(sub(st2phi, scale(sphi, t2 * inv)), 0.5);
        let so = sym_outer(c, q);
        let po = sym_outer(sphi, sphi);
        let mut mm = [0.0; 6];
        for k in 0..6 {
            mm[k] = (hi.pp[k] - lo.pp[k]) - po[k] * inv;
        }
        let det = c11 * c22 - c12 * c12;
        if det > 1e-10 * c11 * c22 && det > 0.0 {
            let (o11, o22) = (sym_outer(c1p, c1p), sym_outer(c2p, c2p));
            let o12 = sym_outer(c1p, c2p);
            let o21 = sym_outer(c2p, c1p);
            for k in 0..6 {
                mm[k] -= (c22 * o11[k] - c12 * (o12[k] + o21[k]) + c11 * o22[k]) / det;
            }
        } else if c11 > 0.0 {
            let o11 = sym_outer(c1p, c1p);
            for k in 0..6 {
                mm[k] -= o11[k] / c11;
            }
        }
        let cw = self.qmin2[i];
        let mut sc = [0.0; 6];
        for k in 0..6 {
            sc[k] = (hi.qq[k] - lo.qq[k]) - so[k];
        }
        // Rounding: the prefix sums are differenced, so their own size (not the segment's) sets the noise.
        let (qsize, psize) = (hi.qq[0] + hi.qq[1] + hi.qq[2], cw * (hi.pp[0] + hi.pp[1] + hi.pp[2]));
        let mut best = 0.0f64;
        for beta in BETAS {
            let mut s = [0.0; 6];
            for k in 0..6 {
                s[k] = beta * sc[k] + cw * mm[k];
            }
            let g = smallest_eigenvalue_closed_form(&s);
            let g = g * (1.0 - 1e-7) - 1e-9 * (beta * qsize + psize) - (beta - 1.0) * self.plane_max[i];
            best = best.max(g);
        }
        Some(best)
    }

    /// `(C11, C12, C22, Σt, Σt², 1/L)` of marker `i`'s valid frames in `[a, b)` (`t = n - a`).
    fn time_moments(&self, a: usize, b: usize, i: usize) -> (f64, f64, f64, f64, f64, f64) {
        let (lo, hi) = (self.tsum_at(i, a), self.tsum_at(i, b));
        let cnt = hi[0] - lo[0];
        if cnt as usize == b - a {
            let j = self.n - (b - a);
            let t = |k: usize| self.times[k * (self.w + lanes::LANES) + j];
            return (t(0), t(1), t(2), t(3), t(4), t(5));
        }
        let mut raw = [0i128; 5];
        for k in 0..5 {
            raw[k] = hi[k] - lo[k];
        }
        let na = -(a as i128);
        let binom: [[i128; 5]; 5] =
            [[1, 0, 0, 0, 0], [1, 1, 0, 0, 0], [1, 2, 1, 0, 0], [1, 3, 3, 1, 0], [1, 4, 6, 4, 1]];
        let mut ts = [0i128; 5];
        for k in 0..5 {
            let mut pw = 1i128;
            for j in (0..=k).rev() {
                ts[k] += binom[k][j] * pw * raw[j];
                pw *= na;
            }
        }
        let inv = 1.0 / cnt as f64;
        (
            (cnt * ts[2] - ts[1] * ts[1]) as f64 * inv,
            (cnt * ts[3] - ts[1] * ts[2]) as f64 * inv * 0.5,
            (cnt * ts[4] - ts[2] * ts[2]) as f64 * inv * 0.25,
            ts[1] as f64,
            ts[2] as f64,
            inv,
        )
    }

    fn markers(&self, a: usize, b: usize) -> (Vec<FastMarker>, (f64, f64)) {
        let h = net_rotation(&self.phi, self.m, a, b);
        let ms: Vec<FastMarker> = (0..self.m).filter_map(|i| self.marker(a, b, i, h)).collect();
        let moments: Vec<[f64; 5]> = ms.iter().map(|f| f.x).collect();
        let fit = shared_fit(&moments);
        (ms, fit)
    }

    #[inline]
    fn errors(&self, a: usize, b: usize, mut each: impl FnMut(f64)) {
        let h = net_rotation(&self.phi, self.m, a, b);
        let mut ms = [const { None }; 8];
        if self.m <= 8 {
            let (mut s11, mut s12, mut s22, mut r1, mut r2) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for (i, slot) in ms.iter_mut().enumerate().take(self.m) {
                *slot = self.marker(a, b, i, h);
                if let Some(f) = slot {
                    s11 += f.x[0];
                    s12 += f.x[1];
                    s22 += f.x[2];
                    r1 += f.x[3];
                    r2 += f.x[4];
                }
            }
            let (w, tau) = shared_fit(&[[s11, s12, s22, r1, r2]]);
            for f in ms.iter().take(self.m).flatten() {
                each(f.lmin + f.r2 * angle_residual(&f.x, f.ctt, w, tau).max(0.0));
            }
        } else {
            let (ms, (w, tau)) = self.markers(a, b);
            for f in &ms {
                each(f.lmin + f.r2 * angle_residual(&f.x, f.ctt, w, tau).max(0.0));
            }
        }
    }
}

impl Cost for Newton {
    fn len(&self) -> usize {
        self.n
    }

    #[inline]
    fn error(&self, a: usize, b: usize) -> f64 {
        let mut s = 0.0;
        self.errors(a, b, |e| s += e);
        s
    }

    fn error_linf(&self, a: usize, b: usize) -> f64 {
        let mut s: f64 = 0.0;
        self.errors(a, b, |e| s = s.max(e.sqrt()));
        s
    }

    fn error_both(&self, a: usize, b: usize) -> (f64, f64) {
        let (mut s, mut m) = (0.0f64, 0.0f64);
        self.errors(a, b, |e| {
            s += e;
            m = m.max(e.sqrt());
        });
        (s, m)
    }

    fn column(&self, b: usize, lo: usize, out: &mut [f64]) {
        self.column_impl(b, lo, out, None, None);
    }

    fn column_within(&self, b: usize, lo: usize, out: &mut [f64], t: f64) {
        self.column_impl(b, lo, out, None, Some(t));
    }

    fn is_zero(&self) -> bool {
        self.m == 0
    }

    fn lower_bound(&self, a: usize, b: usize) -> Option<(f64, f64)> {
        let (mut s, mut l) = (0.0f64, 0.0f64);
        for i in 0..self.m {
            if let Some(g) = self.marker_lower_bound(a, b, i) {
                s += g;
                l = l.max(g.sqrt());
            }
        }
        Some((s, l))
    }

    fn column_both(&self, b: usize, lo: usize, sum: &mut [f64], linf: &mut [f64]) {
        self.column_impl(b, lo, sum, Some(linf), None);
    }

    fn params(&self, a: usize, b: usize) -> Vec<f64> {
        let (ms, (w, tau)) = self.markers(a, b);
        let mut axis = [0.0; 3];
        for f in &ms {
            v_add(&mut axis, f.u);
        }
        let an = norm(axis);
        let mut out = vec![w, tau];
        out.extend(if an > 0.0 { scale(axis, 1.0 / an) } else { [0.0; 3] });
        for f in &ms {
            out.extend([f.means[2] - w * f.means[0] - tau * f.means[1], f.r2.sqrt()]);
        }
        out
    }

    fn name(&self) -> String {
        "newton".into()
    }
}

#[cfg(test)]
mod eigen_tests {
    use super::*;
    use crate::segment::tests::Rng;

    /// `R diag(l) Rᵀ` for a random rotation `R` (from a random unit quaternion).
    fn sym_with(rng: &mut Rng, l: [f64; 3]) -> Sym {
        let mut q = [rng.normal(), rng.normal(), rng.normal(), rng.normal()];
        let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
        q.iter_mut().for_each(|v| *v /= n);
        let [w, x, y, z] = q;
        let r = nalgebra::Matrix3::new(
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        );
        let s = r * nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::from(l)) * r.transpose();
        [s[(0, 0)], s[(1, 1)], s[(2, 2)], s[(0, 1)], s[(0, 2)], s[(1, 2)]]
    }

    #[test]
    fn newton_eigenvalue_starts_below_the_smallest_and_converges_to_it() {
        // Scatter matrices of every shape the segments give: near-planar (λ₁ ≪ λ₂), near-collinear
        // (λ₁ ≈ λ₂ ≪ λ₃), near-isotropic, exact planes, and sizes from 1e-10 to 1e6 (m² · frames).
        let mut rng = Rng::new(31);
        let (mut fast, mut cases) = (0, 0);
        for case in 0..40_000 {
            let size = 10f64.powf(-10.0 + 16.0 * rng.unif());
            let l3 = size;
            let l2 = l3 * 10f64.powf(-6.0 * rng.unif());
            let l1 = match case % 4 {
                0 => l2 * 10f64.powf(-8.0 * rng.unif()),
                1 => l2 * (1.0 - 1e-3 * rng.unif()),
                2 => l2 * rng.unif(),
                _ => 0.0,
            };
            let s = sym_with(&mut rng, [l1, l2, l3]);
            let truth = nalgebra::Matrix3::new(s[0], s[3], s[4], s[3], s[1], s[5], s[4], s[5], s[2])
                .symmetric_eigenvalues()
                .min();
            let (c2, c1, c0) = char_cubic(&s);
            let x0 = eigen_start(c2, c1, c0);
            // What the cubic can resolve: its coefficients carry rounding of order ε·λ₃³, and its slope
            // at the root is λ₂λ₃ (for the old start from 0 just as for this one).
            let abs = 1e-14 * l3 * (l3 / l2);
            // The start is never above the root (beyond that rounding) ...
            assert!(x0 >= 0.0 && x0 <= truth.max(0.0) + abs, "case {case}: start {x0} above {truth}");
            // ... and, where the root is simple, within 7 (λ₁/λ₂)⁶ of it.
            let r = truth / l2;
            if r < 0.5 && truth > 1e-9 * l3 {
                cases += 1;
                assert!(x0 >= truth * (1.0 - 7.0 * r.powi(6)) - abs, "case {case}: start {x0} of {truth}");
                if x0 >= truth * (1.0 - 1e-3) {
                    fast += 1;
                }
            }
            let (lmin, u) = plane_normal(&s, [0.0, 0.0, 1.0]);
            // The root itself: to 1e-12 of it where it is simple; a nearly double root of a cubic is only
            // determined to about √ε of the scale (its graph is flat there).
            let tol = if r < 0.5 { 1e-12 * truth + abs } else { 1e-7 * l3 + abs };
            assert!(
                (lmin - truth.max(0.0)).abs() <= tol,
                "case {case}: {lmin} vs {truth}, l = {l1:e} {l2:e} {l3:e}"
            );
            // And the vector: a unit vector the matrix maps to lmin times itself.
            assert!((norm(u) - 1.0).abs() < 1e-12);
            if r < 0.5 {
                let su = [
                    s[0] * u[0] + s[3] * u[1] + s[4] * u[2],
                    s[3] * u[0] + s[1] * u[1] + s[5] * u[2],
                    s[4] * u[0] + s[5] * u[1] + s[2] * u[2],
                ];
                let res = norm(sub(su, scale(u, lmin)));
                assert!(res <= 1e-7 * l3, "case {case}: residual {res} of {l3}");
            }
        }
        // Most simple roots start within 1e-3 (where Newton from 0 would take four or five steps).
        assert!(fast * 10 > cases * 8, "{fast} of {cases} started close");
    }
}
