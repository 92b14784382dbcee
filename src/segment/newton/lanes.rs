//! The fast newton model evaluated for many edges at once: every segment `[a, b)` ending at one boundary
//! `b`, `LANES` start boundaries at a time. Every per-edge quantity is a [`Lanes`] (one `f64` per edge,
//! structure of arrays) and the arithmetic is the parent module's generic helpers (`circle_terms`,
//! `orient`, `shared_fit`, `angle_residual`, `cross`, ...) instantiated for `Lanes` instead of `f64`, so
//! each lane performs exactly the floating-point operations of the scalar [`Newton::marker`] and
//! [`Newton::errors`], in the same order, by construction; branches are per-lane selects that compute
//! both sides. Only the loop of the plane's eigenvalue iteration is written out here lane by lane (the
//! scalar `plane_normal` breaks out of it), on the shared `eigen_start` and `eigen_step`, with the
//! closed form for the lanes that do not converge. A column is thus bit-identical to calling
//! [`Cost::error`](crate::segment::cost::Cost::error) edge by edge (a test holds every build to that).
//! A gap inside a segment only swaps in that lane's exact integer time moments; the lanes that need the
//! scalar path's rare branch (a degenerate plane normal: a double smallest eigenvalue, as for one or two
//! samples) are recomputed by the scalar path itself.
//!
//! The same code is compiled three times ([`Build`]): portable, and on x86-64 for AVX2 (two registers a
//! batch) and AVX-512F (one), the fastest the CPU has chosen at run time.
//!
//! The prefix sums live per marker in blocks of `LANES` boundaries holding every field ([`slot`]);
//! batches start on block boundaries, so each loads one contiguous run, and the lanes of a batch that
//! fall outside the column are computed and dropped.

use super::real::{Lanes, Mask, Real};
use super::{CircleSums, Newton, Sym, V3, angle_residual, shared_fit};
use crate::segment::simd::Build;

/// Edges per batch: one AVX-512 register of `f64`, two AVX2 ones.
pub(super) const LANES: usize = 8;

// Field indices of the per-marker prefix table.
pub(super) const F_CNT: usize = 0;
pub(super) const F_Q: usize = 1; // 3
pub(super) const F_QQ: usize = 4; // 6
pub(super) const F_PHI: usize = 10; // 3: prefix sums of Φ
pub(super) const F_NPHI: usize = 13; // 3
pub(super) const F_N2PHI: usize = 16; // 3
pub(super) const F_PP: usize = 19; // 6
pub(super) const F_Q4: usize = 25; // 15
/// Φ at frame f itself (not a prefix sum), for the net rotation.
pub(super) const F_PHI_AT: usize = 40; // 3
pub(super) const FIELDS: usize = 43;

/// Where field `field` of marker `i` at boundary `f` lives in the blocked prefix table.
#[inline(always)]
pub(super) fn slot(blocks: usize, i: usize, field: usize, f: usize) -> usize {
    ((i * blocks + f / LANES) * FIELDS + field) * LANES + f % LANES
}

/// One marker's quantities for a batch of edges (what the scalar `FastMarker` holds, per lane).
#[derive(Clone, Copy)]
struct MarkerLanes {
    present: Mask,
    lmin: Lanes,
    r2: Lanes,
    x: [Lanes; 5],
    ctt: Lanes,
}

/// What a batch is asked for.
#[derive(Clone, Copy)]
enum Want {
    /// Sum and L∞ error.
    Both,
    /// The sum alone.
    Sum,
    /// The sum where it is at most the threshold (on every lane), any number above it elsewhere.
    SumWithin(Lanes),
}

impl MarkerLanes {
    /// At most this marker's error on each lane, whatever the shared `ω, τ`: `lmin` plus `r2` times
    /// the least angle residual over every `(ω, τ)` (the marker's own fit), less a margin for rounding
    /// far above the difference in operation order; `lmin` alone where that fit is ill-conditioned.
    #[inline(always)]
    fn lower_bound(&self) -> Lanes {
        let [x0, x1, x2, x3, x4] = self.x;
        let zero = Lanes::splat(0.0);
        let det = x0 * x2 - x1 * x1;
        let fit = (x2 * x3 * x3 - Lanes::splat(2.0) * x1 * x3 * x4 + x0 * x4 * x4) / det;
        let own = (self.ctt - fit - Lanes::splat(1e-9) * self.ctt).max(zero);
        let ok = det.gt(Lanes::splat(1e-6) * x0 * x2);
        let angle = Lanes::select(ok, self.r2 * own, zero);
        (self.lmin + angle) * Lanes::splat(1.0 - 1e-9)
    }
}

impl Default for MarkerLanes {
    fn default() -> Self {
        let z = Lanes::splat(0.0);
        MarkerLanes { present: Mask::splat(false), lmin: z, r2: z, x: [z; 5], ctt: z }
    }
}

/// One marker's prefix sums at a column's end `b` (every field) and `Φ(b-1)`.
struct End {
    hi: [f64; FIELDS],
    top: [f64; 3],
}

/// Field `f` of a marker's block (see [`Newton::block`]).
#[inline(always)]
fn field(blk: &[f64], f: usize) -> Lanes {
    let mut out = [0.0; LANES];
    out.copy_from_slice(&blk[f * LANES..(f + 1) * LANES]);
    Lanes(out)
}

impl Newton {
    /// Marker `i`'s block of every field at the LANES boundaries from `a0`, a multiple of LANES.
    #[inline(always)]
    fn block(&self, i: usize, a0: usize) -> &[f64] {
        &self.cols[self.cols_at + slot(self.blocks, i, 0, a0)..][..FIELDS * LANES]
    }

    /// Marker `i`'s fields at the column's end `b` (read once per column, not per batch), and `Φ(b-1)`.
    fn end(&self, i: usize, b: usize) -> End {
        End {
            hi: std::array::from_fn(|f| self.at(i, f, b)),
            top: std::array::from_fn(|k| self.at(i, F_PHI_AT + k, b - 1)),
        }
    }

    #[inline(always)]
    pub(super) fn at(&self, i: usize, field: usize, f: usize) -> f64 {
        self.cols[self.cols_at + slot(self.blocks, i, field, f)]
    }

    /// Net rotation `h` (sum over markers of `Φ(b-1) - Φ(a)`) per lane.
    #[inline(always)]
    fn h_lanes(&self, a0: usize, ends: &[End]) -> [Lanes; 3] {
        let mut h = [Lanes::splat(0.0); 3];
        for (i, end) in ends.iter().enumerate() {
            let blk = self.block(i, a0);
            for (k, hk) in h.iter_mut().enumerate() {
                *hk = *hk + (Lanes::splat(end.top[k]) - field(blk, F_PHI_AT + k));
            }
        }
        h
    }

    /// Marker `i` on the edges `[a0 + l, b)`, l < LANES, for the lanes marked valid (`a0 + l < b`; the
    /// others compute garbage that is never used). The operations of [`Newton::marker`] lane by lane.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn marker_lanes(
        &self,
        a0: usize,
        b: usize,
        i: usize,
        end: &End,
        h: &[Lanes; 3],
        valid: Mask,
        out: &mut MarkerLanes,
    ) {
        let (zero, two) = (Lanes::splat(0.0), Lanes::splat(2.0));
        let blk = self.block(i, a0);
        // The sum over `[a0 + l, b)` of field `f`: prefix at `b` less prefix at `a0 + l`.
        let d = |f: usize| Lanes::splat(end.hi[f]) - field(blk, f);
        let cnt = d(F_CNT);
        let (mut len, mut af) = ([0.0; LANES], [0.0; LANES]);
        for l in 0..LANES {
            len[l] = b as f64 - (a0 + l) as f64;
            af[l] = (a0 + l) as f64;
        }
        let (len, af) = (Lanes(len), Lanes(af));
        // Lanes the straight-line path cannot take (found below).
        let mut scalar = Mask::splat(false);
        let gappy = valid & !cnt.eq(len);
        // Time moments, no gap (tabulated per length; lengths fall as the lane rises).
        // Lanes past `b` read the zero padding (their length is not positive).
        let j0 = self.n + a0 - b;
        let tload = |k: usize| -> Lanes {
            let base = k * (self.w + LANES) + j0;
            let mut out = [0.0; LANES];
            out.copy_from_slice(&self.times[base..base + LANES]);
            Lanes(out)
        };
        let mut times = [zero; 6];
        for (k, t) in times.iter_mut().enumerate() {
            *t = tload(k);
        }
        if gappy.any() {
            // A gap inside: the exact integer moments of the valid frames, as the scalar path takes them.
            for l in 0..LANES {
                if gappy.get(l) && cnt.0[l] > 0.0 {
                    let (c11, c12, c22, t1, t2, inv) = self.time_moments(a0 + l, b, i);
                    for (t, v) in times.iter_mut().zip([c11, c12, c22, t1, t2, inv]) {
                        t.0[l] = v;
                    }
                }
            }
        }
        let inv = times[5];
        let mut q = [zero; 3];
        let mut sphi = [zero; 3];
        let mut stphi = [zero; 3];
        let mut st2phi = [zero; 3];
        for k in 0..3 {
            q[k] = d(F_Q + k);
            sphi[k] = d(F_PHI + k);
            let snphi = d(F_NPHI + k);
            stphi[k] = snphi - af * sphi[k];
            st2phi[k] = d(F_N2PHI + k) - two * af * snphi + af * af * sphi[k];
        }
        let c = super::scale(q, inv);
        let (mut qq, mut pp, mut s) = ([zero; 6], [zero; 6], [zero; 6]);
        let scat = super::sym_outer(c, q);
        for k in 0..6 {
            qq[k] = d(F_QQ + k);
            pp[k] = d(F_PP + k);
            s[k] = qq[k] - scat[k];
        }
        // plane_normal, straight-line part: the smallest eigenvalue by Newton's method.
        let (c2, c1, c0) = super::char_cubic(&s);
        let lmax = c2.max(zero);
        let mut lmin = super::eigen_start(c2, c1, c0);
        let mut active = Mask::splat(true);
        for _ in 0..8 {
            let (next, stop, done) = super::eigen_step(lmin, c2, c1, c0, lmax);
            let go = active & !stop;
            lmin = Lanes::select(go, next, lmin);
            active = go & !done;
            if !active.any() {
                break;
            }
        }
        if active.any() {
            // Not converged (a nearly double smallest root): the closed form, as `plane_normal` takes it.
            for l in 0..LANES {
                if active.get(l) {
                    let sl: Sym = [s[0].0[l], s[1].0[l], s[2].0[l], s[3].0[l], s[4].0[l], s[5].0[l]];
                    lmin.0[l] = super::smallest_eigenvalue_closed_form(&sl);
                }
            }
        }
        let lmin = lmin.max(zero);
        // Eigenvector, and the scalar path's fallback for a double eigenvalue (or NaN).
        let (u, simple) = super::null_vector(&s, lmin, lmax);
        scalar = scalar | !simple;
        let u = super::orient(u, *h);
        let mut m4 = [zero; 15];
        for (k, m) in m4.iter_mut().enumerate() {
            *m = d(F_Q4 + k);
        }
        let sums = CircleSums { qq, pp, m4, times, sphi, stphi, st2phi };
        let t = super::circle_terms(&sums, lmin, u);
        *out = MarkerLanes { present: cnt.gt(zero), lmin: t.lmin, r2: t.r2, x: t.x, ctt: t.ctt };
        // The scalar path for the lanes that need it (bit-identical by construction: it is the reference).
        // (A lane with no sample needs no scalar call: the marker is absent there, as `marker` finds.)
        let scalar = scalar & valid & cnt.gt(zero);
        if scalar.any() {
            for l in 0..LANES {
                if scalar.get(l) {
                    let hv: V3 = [h[0].0[l], h[1].0[l], h[2].0[l]];
                    match self.marker(a0 + l, b, i, hv) {
                        None => out.present.set(l, false),
                        Some(f) => {
                            out.present.set(l, true);
                            out.lmin.0[l] = f.lmin;
                            out.r2.0[l] = f.r2;
                            for k in 0..5 {
                                out.x[k].0[l] = f.x[k];
                            }
                            out.ctt.0[l] = f.ctt;
                        }
                    }
                }
            }
        }
    }

    /// Sum and (for [`Want::Both`], else zeros) L∞ error of the edges `[a0 + l, b)` for the valid lanes
    /// (`a0` a multiple of LANES), as [`Newton::errors`] sums them.
    #[inline(always)]
    fn batch(
        &self,
        a0: usize,
        b: usize,
        valid: Mask,
        ends: &[End],
        scratch: &mut [MarkerLanes],
        want: Want,
    ) -> (Lanes, Lanes) {
        let zero = Lanes::splat(0.0);
        let h = self.h_lanes(a0, ends);
        // With a cut, the markers go by decreasing spread, and once every lane's lower bound so far
        // (out-of-plane and radial error, plus each marker's own best angle fit, which the shared fit
        // can only exceed) is above the cut, the rest are skipped and that bound is the answer.
        let mut bound = zero;
        for &i in &self.order {
            self.marker_lanes(a0, b, i, &ends[i], &h, valid, &mut scratch[i]);
            if let Want::SumWithin(t) = want {
                let ml = &scratch[i];
                bound = Lanes::select(ml.present, bound + ml.lower_bound(), bound);
                let above = bound.gt(t);
                if (0..LANES).all(|l| !valid.get(l) || above.get(l)) {
                    return (bound, bound);
                }
            }
        }
        let mut acc = [zero; 5];
        for ml in scratch.iter() {
            for k in 0..5 {
                acc[k] = Lanes::select(ml.present, acc[k] + ml.x[k], acc[k]);
            }
        }
        let (w, tau) = shared_fit(&[acc]);
        let (mut sum, mut linf) = (zero, zero);
        for ml in scratch.iter() {
            let e = ml.lmin + ml.r2 * angle_residual(&ml.x, ml.ctt, w, tau).max(zero);
            sum = Lanes::select(ml.present, sum + e, sum);
            if matches!(want, Want::Both) {
                linf = Lanes::select(ml.present, linf.max(e.sqrt()), linf);
            }
        }
        (sum, linf)
    }

    /// `sum[j] = error(lo + j, b)` and, when asked, `linf[j] = error_linf(lo + j, b)`, by the fastest
    /// [`Build`] this CPU runs.
    /// With `cut = Some(t)` (and no `linf`), an edge costing more than `t` may instead get any number
    /// above `t` (`Cost::column_within`).
    pub(super) fn column_impl(
        &self,
        b: usize,
        lo: usize,
        sum: &mut [f64],
        linf: Option<&mut [f64]>,
        cut: Option<f64>,
    ) {
        self.column_build(Build::best(), b, lo, sum, linf, cut);
    }

    /// [`Newton::column_impl`] by the given build; `false` (and nothing written) if the CPU lacks it.
    pub(crate) fn column_build(
        &self,
        build: Build,
        b: usize,
        lo: usize,
        sum: &mut [f64],
        linf: Option<&mut [f64]>,
        cut: Option<f64>,
    ) -> bool {
        if !build.supported() {
            return false;
        }
        #[cfg(target_arch = "x86_64")]
        match build {
            Build::Avx512 => {
                // SAFETY: `column_avx512` only requires AVX-512F, which `supported` found the CPU to have.
                #[allow(unsafe_code)]
                unsafe {
                    self.column_avx512(b, lo, sum, linf, cut)
                };
                return true;
            }
            Build::Avx2 => {
                // SAFETY: `column_avx2` only requires AVX2, which `supported` found the CPU to have.
                #[allow(unsafe_code)]
                unsafe {
                    self.column_avx2(b, lo, sum, linf, cut)
                };
                return true;
            }
            Build::Portable => {}
        }
        self.column_lanes(b, lo, sum, linf, cut);
        true
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn column_avx2(&self, b: usize, lo: usize, sum: &mut [f64], linf: Option<&mut [f64]>, cut: Option<f64>) {
        self.column_lanes(b, lo, sum, linf, cut)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn column_avx512(
        &self,
        b: usize,
        lo: usize,
        sum: &mut [f64],
        linf: Option<&mut [f64]>,
        cut: Option<f64>,
    ) {
        self.column_lanes(b, lo, sum, linf, cut)
    }

    #[inline(always)]
    fn column_lanes(
        &self,
        b: usize,
        lo: usize,
        sum: &mut [f64],
        mut linf: Option<&mut [f64]>,
        cut: Option<f64>,
    ) {
        let count = sum.len();
        if count == 0 {
            return;
        }
        let hi = lo + count - 1;
        let ends: Vec<End> = (0..self.m).map(|i| self.end(i, b)).collect();
        let mut scratch = vec![MarkerLanes::default(); self.m];
        let want = match (&linf, cut) {
            (Some(_), _) => Want::Both,
            (None, Some(t)) => Want::SumWithin(Lanes::splat(t)),
            (None, None) => Want::Sum,
        };
        // Batches start on block boundaries; lanes outside lo..=hi are computed and dropped.
        let mut a0 = lo - lo % LANES;
        while a0 <= hi {
            let valid = Mask::from_fn(|l| a0 + l >= lo && a0 + l <= hi);
            let (s, x) = self.batch(a0, b, valid, &ends, &mut scratch, want);
            for l in 0..LANES {
                if valid.get(l) {
                    sum[a0 + l - lo] = s.0[l];
                    if let Some(li) = linf.as_deref_mut() {
                        li[a0 + l - lo] = x.0[l];
                    }
                }
            }
            a0 += LANES;
        }
    }
}
