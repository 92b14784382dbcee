//! The fast newton model evaluated for many edges at once: every segment `[a, b)` ending at one boundary
//! `b`, `LANES` start boundaries at a time, in straight-line lane arithmetic that the compiler turns into
//! SIMD. Each lane performs exactly the floating-point operations of the scalar [`Newton::marker`], in
//! the same order, so a column is bit-identical to calling [`Cost::error`] edge by edge (a test holds it
//! to that). A gap inside a segment only swaps in that lane's exact integer time moments; lanes that
//! need one of the scalar path's rare branches (a nearly double smallest eigenvalue, a degenerate plane
//! normal) are recomputed by the scalar path itself.
//!
//! The prefix sums live per marker in blocks of `LANES` boundaries holding every field ([`slot`]);
//! batches start on block boundaries, so each loads one contiguous run, and the lanes of a batch that
//! fall outside the column are computed and dropped.

use super::{Newton, V3, angle_residual, shared_fit};

/// Edges per batch.
pub(super) const LANES: usize = 8;
type L = [f64; LANES];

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
    present: [bool; LANES],
    lmin: L,
    r2: L,
    x: [L; 5],
    ctt: L,
}

impl Default for MarkerLanes {
    fn default() -> Self {
        MarkerLanes {
            present: [false; LANES],
            lmin: [0.0; LANES],
            r2: [0.0; LANES],
            x: [[0.0; LANES]; 5],
            ctt: [0.0; LANES],
        }
    }
}

#[inline(always)]
fn splat(v: f64) -> L {
    [v; LANES]
}

impl Newton {
    /// `field` of marker `i` at the LANES boundaries from `a0`, a multiple of LANES (one block's run).
    #[inline(always)]
    fn load(&self, i: usize, field: usize, a0: usize) -> L {
        let base = slot(self.blocks, i, field, a0);
        let mut out = [0.0; LANES];
        out.copy_from_slice(&self.cols[base..base + LANES]);
        out
    }

    #[inline(always)]
    pub(super) fn at(&self, i: usize, field: usize, f: usize) -> f64 {
        self.cols[slot(self.blocks, i, field, f)]
    }

    /// Net rotation `h` (sum over markers of `Φ(b-1) - Φ(a)`) per lane.
    #[inline(always)]
    fn h_lanes(&self, a0: usize, b: usize) -> [L; 3] {
        let mut h = [[0.0; LANES]; 3];
        for i in 0..self.m {
            for (k, hk) in h.iter_mut().enumerate() {
                let top = self.at(i, F_PHI_AT + k, b - 1);
                let lo = self.load(i, F_PHI_AT + k, a0);
                for l in 0..LANES {
                    hk[l] += top - lo[l];
                }
            }
        }
        h
    }

    /// Marker `i` on the edges `[a0 + l, b)`, l < LANES, for the lanes marked valid (`a0 + l < b`; the
    /// others compute garbage that is never used).
    #[inline(always)]
    fn marker_lanes(
        &self,
        a0: usize,
        b: usize,
        i: usize,
        h: &[L; 3],
        valid: &[bool; LANES],
        out: &mut MarkerLanes,
    ) {
        let hi = |f: usize| self.at(i, f, b);
        let cnt = {
            let lo = self.load(i, F_CNT, a0);
            let t = hi(F_CNT);
            let mut c = [0.0; LANES];
            for l in 0..LANES {
                c[l] = t - lo[l];
            }
            c
        };
        // Lanes the straight-line path cannot take: no sample at all (the marker is absent there).
        let mut scalar = [false; LANES];
        let mut gap = false;
        let mut len = [0.0; LANES];
        for l in 0..LANES {
            len[l] = b as f64 - (a0 + l) as f64;
            scalar[l] = valid[l] && cnt[l] == 0.0;
            gap |= valid[l] && cnt[l] != len[l];
        }
        // Time moments, no gap (tabulated per length; lengths fall as the lane rises).
        // Lanes past `b` read the zero padding (their length is not positive).
        let j0 = self.n + a0 - b;
        let tload = |k: usize| -> L {
            let base = k * (self.w + LANES) + j0;
            let mut out = [0.0; LANES];
            out.copy_from_slice(&self.times[base..base + LANES]);
            out
        };
        let (mut c11, mut c12, mut c22, mut t1, mut t2, mut inv) =
            (tload(0), tload(1), tload(2), tload(3), tload(4), tload(5));
        if gap {
            // A gap inside: the exact integer moments of the valid frames, as the scalar path takes them.
            for l in 0..LANES {
                if valid[l] && cnt[l] != len[l] && cnt[l] > 0.0 {
                    (c11[l], c12[l], c22[l], t1[l], t2[l], inv[l]) = self.time_moments(a0 + l, b, i);
                }
            }
        }
        let mut af = [0.0; LANES];
        for (l, v) in af.iter_mut().enumerate() {
            *v = (a0 + l) as f64;
        }
        let mut q = [[0.0; LANES]; 3];
        let mut sphi = [[0.0; LANES]; 3];
        let mut stphi = [[0.0; LANES]; 3];
        let mut st2phi = [[0.0; LANES]; 3];
        for k in 0..3 {
            let (lq, lp, lnp, ln2p) = (
                self.load(i, F_Q + k, a0),
                self.load(i, F_PHI + k, a0),
                self.load(i, F_NPHI + k, a0),
                self.load(i, F_N2PHI + k, a0),
            );
            let (hq, hp, hnp, hn2p) = (hi(F_Q + k), hi(F_PHI + k), hi(F_NPHI + k), hi(F_N2PHI + k));
            for l in 0..LANES {
                q[k][l] = hq - lq[l];
                sphi[k][l] = hp - lp[l];
                let snphi = hnp - lnp[l];
                stphi[k][l] = snphi - af[l] * sphi[k][l];
                st2phi[k][l] = (hn2p - ln2p[l]) - 2.0 * af[l] * snphi + af[l] * af[l] * sphi[k][l];
            }
        }
        let mut c = [[0.0; LANES]; 3];
        for l in 0..LANES {
            for k in 0..3 {
                c[k][l] = q[k][l] * inv[l];
            }
        }
        let mut qq = [[0.0; LANES]; 6];
        let mut pp = [[0.0; LANES]; 6];
        for k in 0..6 {
            let (lqq, lpp) = (self.load(i, F_QQ + k, a0), self.load(i, F_PP + k, a0));
            let (hqq, hpp) = (hi(F_QQ + k), hi(F_PP + k));
            for l in 0..LANES {
                qq[k][l] = hqq - lqq[l];
                pp[k][l] = hpp - lpp[l];
            }
        }
        // Scatter about the centroid: qq - c qᵀ (sym_outer order: xx yy zz xy xz yz).
        const PAIRS: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];
        let mut s = qq;
        for (k, &(x, y)) in PAIRS.iter().enumerate() {
            for l in 0..LANES {
                s[k][l] -= c[x][l] * q[y][l];
            }
        }
        // plane_normal, straight-line part: the smallest eigenvalue by Newton's method from 0.
        let mut c0 = [0.0; LANES];
        let mut c1 = [0.0; LANES];
        let mut c2 = [0.0; LANES];
        let mut lmax = [0.0; LANES];
        for l in 0..LANES {
            let (a00, a11, a22, a01, a02, a12) = (s[0][l], s[1][l], s[2][l], s[3][l], s[4][l], s[5][l]);
            c2[l] = a00 + a11 + a22;
            c1[l] = a00 * a11 - a01 * a01 + a00 * a22 - a02 * a02 + a11 * a22 - a12 * a12;
            c0[l] =
                a00 * (a11 * a22 - a12 * a12) - a01 * (a01 * a22 - a12 * a02) + a02 * (a01 * a12 - a11 * a02);
            lmax[l] = c2[l].max(0.0);
        }
        let mut lmin = [0.0f64; LANES];
        let mut active = [true; LANES];
        for _ in 0..8 {
            for l in 0..LANES {
                let x = lmin[l];
                let f = ((x - c2[l]) * x + c1[l]) * x - c0[l];
                let fp = (3.0 * x - 2.0 * c2[l]) * x + c1[l];
                let stop = fp.is_nan() || fp <= 0.0 || f >= 0.0;
                let step = f / fp;
                let next = x - step;
                let done = -step <= 1e-10 * next || -step <= 1e-14 * lmax[l];
                let go = active[l] && !stop;
                lmin[l] = if go { next } else { x };
                active[l] = go && !done;
            }
            if !active.iter().any(|&v| v) {
                break;
            }
        }
        for l in 0..LANES {
            scalar[l] |= active[l]; // not converged: the scalar path takes the closed form
            lmin[l] = lmin[l].max(0.0);
        }
        // Eigenvector: the longest cross product of two rows of (S - λI).
        let mut u = [[0.0; LANES]; 3];
        for l in 0..LANES {
            let lm = lmin[l];
            let r0 = [s[0][l] - lm, s[3][l], s[4][l]];
            let r1 = [s[3][l], s[1][l] - lm, s[5][l]];
            let r2 = [s[4][l], s[5][l], s[2][l] - lm];
            let cands = [super::cross(r0, r1), super::cross(r0, r2), super::cross(r1, r2)];
            let mut best = cands[0];
            let mut bn = super::dot(best, best);
            for cd in &cands[1..] {
                let d = super::dot(*cd, *cd);
                if d > bn {
                    best = *cd;
                    bn = d;
                }
            }
            let scale2 = lmax[l].abs().max(f64::MIN_POSITIVE);
            let floor = 1e-18 * scale2 * scale2 * scale2 * scale2;
            scalar[l] |= bn <= floor || bn.is_nan();
            let inv = 1.0 / bn.sqrt();
            let mut v = [best[0] * inv, best[1] * inv, best[2] * inv];
            let hd = h[0][l] * v[0] + h[1][l] * v[1] + h[2][l] * v[2];
            if hd < 0.0 {
                v = [-v[0], -v[1], -v[2]];
            }
            for k in 0..3 {
                u[k][l] = v[k];
            }
        }
        let mut m4 = [[0.0; LANES]; 15];
        for (k, m) in m4.iter_mut().enumerate() {
            let lo = self.load(i, F_Q4 + k, a0);
            let top = hi(F_Q4 + k);
            for l in 0..LANES {
                m[l] = top - lo[l];
            }
        }
        for l in 0..LANES {
            let u = [u[0][l], u[1][l], u[2][l]];
            let qql = [qq[0][l], qq[1][l], qq[2][l], qq[3][l], qq[4][l], qq[5][l]];
            let il = inv[l];
            let q2 = qql[0] + qql[1] + qql[2];
            let rho2 = (q2 - super::quad(&qql, u)).max(0.0);
            let kappa = if rho2 > 1e-12 * q2 { q2 / rho2 } else { 1.0 };
            let m4: [f64; 15] = std::array::from_fn(|k| m4[k][l]);
            let (q4, q2u2, u4) = super::quartic_terms(&m4, u);
            let rho4 = q4 - 2.0 * q2u2 + u4;
            let radial =
                if rho2 > 0.0 { ((rho4 - rho2 * rho2 * il) / (4.0 * rho2 * il)).max(0.0) } else { 0.0 };
            let sp = [sphi[0][l], sphi[1][l], sphi[2][l]];
            let c1p = super::sub([stphi[0][l], stphi[1][l], stphi[2][l]], super::scale(sp, t1[l] * il));
            let c2p = super::scale(
                super::sub([st2phi[0][l], st2phi[1][l], st2phi[2][l]], super::scale(sp, t2[l] * il)),
                0.5,
            );
            let mut cpp = [pp[0][l], pp[1][l], pp[2][l], pp[3][l], pp[4][l], pp[5][l]];
            let o = super::sym_outer(sp, sp);
            for k in 0..6 {
                cpp[k] -= o[k] * il;
            }
            out.present[l] = cnt[l] > 0.0;
            out.lmin[l] = lmin[l] + radial;
            out.r2[l] = super::angle_weight(rho2, q2, il);
            out.x[0][l] = c11[l];
            out.x[1][l] = c12[l];
            out.x[2][l] = c22[l];
            out.x[3][l] = kappa * super::dot(c1p, u);
            out.x[4][l] = kappa * super::dot(c2p, u);
            out.ctt[l] = kappa * kappa * super::quad(&cpp, u);
        }
        // The scalar path for the lanes that need it (bit-identical by construction: it is the reference).
        for l in 0..LANES {
            if scalar[l] && valid[l] {
                let a = a0 + l;
                let hv: V3 = [h[0][l], h[1][l], h[2][l]];
                match self.marker(a, b, i, hv) {
                    None => out.present[l] = false,
                    Some(f) => {
                        out.present[l] = true;
                        out.lmin[l] = f.lmin;
                        out.r2[l] = f.r2;
                        for k in 0..5 {
                            out.x[k][l] = f.x[k];
                        }
                        out.ctt[l] = f.ctt;
                    }
                }
            }
        }
    }

    /// Sum and L∞ error of the edges `[a0 + l, b)` for the valid lanes (`a0` a multiple of LANES).
    #[inline(always)]
    fn batch(
        &self,
        a0: usize,
        b: usize,
        valid: &[bool; LANES],
        scratch: &mut Vec<MarkerLanes>,
        sum: &mut L,
        linf: &mut L,
    ) {
        let h = self.h_lanes(a0, b);
        scratch.resize(self.m, MarkerLanes::default());
        let mut acc = [[0.0; LANES]; 5];
        for (i, ml) in scratch.iter_mut().enumerate() {
            self.marker_lanes(a0, b, i, &h, valid, ml);
            for k in 0..5 {
                for l in 0..LANES {
                    if ml.present[l] {
                        acc[k][l] += ml.x[k][l];
                    }
                }
            }
        }
        let mut w = [0.0; LANES];
        let mut tau = [0.0; LANES];
        for l in 0..LANES {
            (w[l], tau[l]) = shared_fit(&[[acc[0][l], acc[1][l], acc[2][l], acc[3][l], acc[4][l]]]);
        }
        *sum = splat(0.0);
        *linf = splat(0.0);
        for ml in scratch.iter() {
            for l in 0..LANES {
                if ml.present[l] {
                    let x = [ml.x[0][l], ml.x[1][l], ml.x[2][l], ml.x[3][l], ml.x[4][l]];
                    let e = ml.lmin[l] + ml.r2[l] * angle_residual(&x, ml.ctt[l], w[l], tau[l]).max(0.0);
                    sum[l] += e;
                    linf[l] = linf[l].max(e.sqrt());
                }
            }
        }
    }

    /// `sum[j] = error(lo + j, b)` and, when asked, `linf[j] = error_linf(lo + j, b)`. On x86-64 CPUs
    /// with AVX2 the same code is compiled a second time for 256-bit vectors and chosen at run time (no
    /// fused multiply-adds either way, so both give the scalar path's numbers exactly).
    pub(super) fn column_impl(&self, b: usize, lo: usize, sum: &mut [f64], linf: Option<&mut [f64]>) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: `column_avx2` only requires AVX2, which the CPU was just found to have.
            #[allow(unsafe_code)]
            return unsafe { self.column_avx2(b, lo, sum, linf) };
        }
        self.column_lanes(b, lo, sum, linf)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn column_avx2(&self, b: usize, lo: usize, sum: &mut [f64], linf: Option<&mut [f64]>) {
        self.column_lanes(b, lo, sum, linf)
    }

    #[inline(always)]
    fn column_lanes(&self, b: usize, lo: usize, sum: &mut [f64], mut linf: Option<&mut [f64]>) {
        let count = sum.len();
        if count == 0 {
            return;
        }
        let hi = lo + count - 1;
        let mut scratch = Vec::with_capacity(self.m);
        // Batches start on block boundaries; lanes outside lo..=hi are computed and dropped.
        let mut a0 = lo - lo % LANES;
        while a0 <= hi {
            let valid: [bool; LANES] = std::array::from_fn(|l| a0 + l >= lo && a0 + l <= hi);
            let (mut s, mut x) = ([0.0; LANES], [0.0; LANES]);
            self.batch(a0, b, &valid, &mut scratch, &mut s, &mut x);
            for l in 0..LANES {
                if valid[l] {
                    sum[a0 + l - lo] = s[l];
                    if let Some(li) = linf.as_deref_mut() {
                        li[a0 + l - lo] = x[l];
                    }
                }
            }
            a0 += LANES;
        }
    }
}
