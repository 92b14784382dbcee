//! Solvers: the seed's three variants of optimal segmentation as shortest paths in the DAG of frame
//! boundaries, plus the penalised variant, generic over any [`Cost`].
//!
//! - [`segments_k`]: exactly K segments, least total error: the K-link shortest path, exact, by dynamic
//!   programming in O(K·N·L) (L = `max_len`, or N). The loop runs over the end boundary `b` outermost and
//!   evaluates every edge cost `e(a, b)` once into a column, so the K layers share it and the inner loop is
//!   a flat min-plus scan.
//! - [`max_error`]: fewest segments with total error `<= D`: the seed's Lagrangian (minimise `K + λD`,
//!   i.e. `D + pen·K` with `pen = 1/λ`), binary search on the penalty; where the budget falls between two
//!   vertices of the lower convex hull of OPT(K) the Lagrangian cannot see the K in between, so the exact
//!   K-link table decides those (reported as method "k-link exact" rather than "lagrangian").
//! - [`max_error_linf`]: fewest segments with every marker's error on every segment `<= D` (eq. 5): edges
//!   above the bound pruned, fewest-edge path (ties: least total error). A greedy pass is used only for
//!   costs that declare themselves hereditary and without a minimum length, where it is provably optimal.
//! - [`penalised`]: least `total error + pen·K`, exact; PELT pruning where the cost declares that splitting
//!   never hurts (l2, poly), with pruning delayed by `min_len` frames so that it stays exact.
//!
//! Pruning, for models with a [`Cost::lower_bound`] (a bound that never decreases as a segment grows):
//! the L∞ solver skips every edge whose bound already exceeds D; the penalised DP every edge whose bound
//! exceeds the value of the shortest candidate; the K-link solver, on a long take, first solves with
//! segments of at most twice the mean length (an upper bound U on OPT(K)) and then skips every edge
//! whose bound exceeds U; the short edges of the first pass are kept ([`Cached`]) and read back by the
//! second, which also asks the model for its columns cut at U ([`Cost::column_within`]: an edge above U
//! may come back as any number above U, so the model can stop early on it) and scans, per layer, only
//! the boundaries whose value in the layer below is at most U. No edge of a path costing at most U
//! costs more than U, so all three give exactly the unpruned answer, boundary for boundary
//! (`tests::pruned_solvers_give_the_unpruned_answers`).
//! A cost that is zero everywhere ([`Cost::is_zero`]) gets its K-link table filled without a scan.
//!
//! Ties are broken toward the earliest boundary, as ruptures does. What it does not do: no model, no I/O.

use super::cost::{Constraints, Cost};
#[cfg(target_arch = "x86_64")]
use super::simd::Build;
use crate::{Error, Result};

/// A solved segmentation: boundaries `0 = b_0 < b_1 < ... < b_K = N`, segment k is `[b_k, b_{k+1})`.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    pub bounds: Vec<usize>,
    /// Sum of the segments' [`Cost::error`].
    pub total_error: f64,
    /// How the optimum was found ("k-link", "lagrangian", "k-link exact", "greedy", "dp", "pelt").
    pub method: String,
}

impl Solution {
    /// Number of segments.
    pub fn k(&self) -> usize {
        self.bounds.len().saturating_sub(1)
    }
}

fn check_len<C: Cost + ?Sized>(cost: &C) -> Result<usize> {
    let n = cost.len();
    if n == 0 {
        return Err(Error::Invalid("nothing to segment: the take has no frames".into()));
    }
    Ok(n)
}

fn total<C: Cost + ?Sized>(cost: &C, bounds: &[usize]) -> f64 {
    bounds.windows(2).map(|w| cost.error(w[0], w[1])).sum()
}

/// Minimum over `i` of `p[i] + c[i]`, with the first index on ties (`W` lanes, so it vectorises; the
/// answer does not depend on `W`).
#[inline(always)]
fn argmin_sum<const W: usize>(p: &[f64], c: &[f64]) -> (f64, usize) {
    let len = p.len().min(c.len());
    let (p, c) = (&p[..len], &c[..len]);
    let mut best = [f64::INFINITY; W];
    let mut idx = [usize::MAX; W];
    let mut base = 0;
    for (pc, cc) in p.chunks_exact(W).zip(c.chunks_exact(W)) {
        for l in 0..W {
            let v = pc[l] + cc[l];
            if v < best[l] {
                best[l] = v;
                idx[l] = base + l;
            }
        }
        base += W;
    }
    let (mut bv, mut bi) = (f64::INFINITY, usize::MAX);
    for l in 0..W {
        if best[l] < bv || (best[l] == bv && idx[l] < bi) {
            bv = best[l];
            bi = idx[l];
        }
    }
    for i in base..len {
        let v = p[i] + c[i];
        if v < bv {
            bv = v;
            bi = i;
        }
    }
    (bv, bi)
}

/// One end boundary `b` of the K-link table: every layer's best start among the edges in `col`.
struct Column<'a> {
    b: usize,
    n: usize,
    kmax: usize,
    minl: usize,
    maxl: usize,
    /// The first and last start evaluated; `col[a]` is the edge `[a, b)` for `a` in `lo..=hi`.
    lo: usize,
    hi: usize,
    col: &'a [f64],
    /// Behind an upper bound U: per layer, the first and last boundary whose value is at most U (no
    /// other start extends a path that stays within U); empty without one.
    live: &'a [(usize, usize)],
}

impl Column<'_> {
    /// Fills `opt[k][b]`, `arg[k][b]` from layer `k - 1`. On x86-64 the min-plus scans are compiled
    /// again for AVX-512F and for AVX2 and chosen at run time (same answers: [`argmin_sum`]).
    fn relax(&self, opt: &mut [f64], arg: &mut [u32]) {
        #[cfg(target_arch = "x86_64")]
        match Build::best() {
            // SAFETY: `relax_avx512` only requires AVX-512F, which `best` found the CPU to have.
            #[allow(unsafe_code)]
            Build::Avx512 => return unsafe { self.relax_avx512(opt, arg) },
            // SAFETY: `relax_avx2` only requires AVX2, which `best` found the CPU to have.
            #[allow(unsafe_code)]
            Build::Avx2 => return unsafe { self.relax_avx2(opt, arg) },
            Build::Portable => {}
        }
        self.relax_lanes::<4>(opt, arg)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn relax_avx512(&self, opt: &mut [f64], arg: &mut [u32]) {
        self.relax_lanes::<8>(opt, arg)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn relax_avx2(&self, opt: &mut [f64], arg: &mut [u32]) {
        self.relax_lanes::<4>(opt, arg)
    }

    #[inline(always)]
    fn relax_lanes<const W: usize>(&self, opt: &mut [f64], arg: &mut [u32]) {
        let Column { b, n, kmax, minl, maxl, lo, hi, col, live } = *self;
        let w = n + 1;
        let k_hi = (b / minl).min(kmax);
        let k_lo = b.div_ceil(maxl).max(1);
        for k in k_lo..=k_hi {
            if k == kmax && b != n {
                continue; // the last layer is only read at N
            }
            let (mut a0, mut a1) = (lo.max((k - 1) * minl), hi.min((k - 1).saturating_mul(maxl)));
            if let Some(&(first, last)) = live.get(k - 1) {
                (a0, a1) = (a0.max(first), a1.min(last));
            }
            if a0 > a1 {
                continue;
            }
            let prev = &opt[(k - 1) * w + a0..=(k - 1) * w + a1];
            let (v, i) = argmin_sum::<W>(prev, &col[a0..=a1]);
            if v.is_finite() {
                opt[k * w + b] = v;
                arg[k * w + b] = (a0 + i) as u32;
            }
        }
    }
}

/// The K-link table: `OPT(k)` (least total error with exactly k segments) for k = 1..=kmax, with the
/// paths to recover any of them.
#[derive(Debug, Clone)]
pub struct KLinkTable {
    n: usize,
    kmax: usize,
    opt: Vec<f64>,
    arg: Vec<u32>,
}

impl KLinkTable {
    /// Largest K in the table.
    pub fn kmax(&self) -> usize {
        self.kmax
    }

    /// OPT(k) for the whole take (infinite where no segmentation with k segments meets the constraints).
    pub fn opt(&self, k: usize) -> f64 {
        if k == 0 || k > self.kmax {
            return f64::INFINITY;
        }
        self.opt[k * (self.n + 1) + self.n]
    }

    /// OPT(k) for k = 1..=kmax.
    pub fn opts(&self) -> Vec<f64> {
        (1..=self.kmax).map(|k| self.opt(k)).collect()
    }

    /// The boundaries of the optimal k-segmentation, if one exists.
    pub fn path(&self, k: usize) -> Option<Vec<usize>> {
        if !self.opt(k).is_finite() {
            return None;
        }
        let mut bounds = vec![self.n];
        let mut b = self.n;
        for kk in (1..=k).rev() {
            let a = *self.arg.get(kk * (self.n + 1) + b)? as usize;
            bounds.push(a);
            b = a;
        }
        bounds.reverse();
        (b == 0).then_some(bounds)
    }
}

/// Largest table the K-link solver allocates (entries of `(kmax+1)·(N+1)`).
pub const MAX_TABLE: usize = 1 << 28;

/// Fills the K-link table for k = 1..=kmax. Exact; O(kmax·N·L) min-plus steps and N·L cost evaluations.
pub fn k_link_table<C: Cost + ?Sized>(cost: &C, kmax: usize, cons: Constraints) -> Result<KLinkTable> {
    k_link_table_within(cost, kmax, cons, None)
}

/// The K-link table for k = 1..=kmax, skipping every edge whose cost provably exceeds `within`: every
/// entry at most `within` is the exact OPT(k) (no edge of such a path costs more than the path); an entry
/// above it may be larger than OPT(k), or infinite. With a model that has a [`Cost::lower_bound`] the
/// skipped edges are never evaluated, which is what makes a long take's exact error–K curve affordable.
pub fn k_link_table_upto<C: Cost + ?Sized>(
    cost: &C,
    kmax: usize,
    cons: Constraints,
    within: f64,
) -> Result<KLinkTable> {
    k_link_table_within(cost, kmax, cons, Some(within))
}

/// The first start boundary, for each end boundary `b`, whose edge may cost at most a threshold `t`, by
/// the model's [`Cost::lower_bound`]: the bound never decreases as a segment grows, so an edge `[a, b)`
/// found above `t` stays above it for every `b' >= b` and every start before `a`. The frontier only moves
/// forward: O(N) bound evaluations in all.
struct Frontier {
    p: usize,
    t: f64,
    linf: bool,
}

impl Frontier {
    fn new(t: f64, linf: bool) -> Frontier {
        Frontier { p: 0, t, linf }
    }

    /// The first `a` in `lo..=hi` whose edge to `b` is not provably above the threshold (`hi + 1` if none).
    fn first<C: Cost + ?Sized>(&mut self, cost: &C, b: usize, lo: usize, hi: usize) -> usize {
        self.p = self.p.max(lo);
        while self.p <= hi {
            match cost.lower_bound(self.p, b) {
                Some((g, gl)) if (if self.linf { gl } else { g }) > self.t => self.p += 1,
                _ => break,
            }
        }
        self.p
    }
}

/// The K-link table, skipping every edge whose cost provably exceeds `within` (when given): exact for
/// every OPT(k) that is at most `within`, since no edge of such a path costs more than the whole path
/// (costs are never negative); OPT(k) above it may come out larger, or infinite.
fn k_link_table_within<C: Cost + ?Sized>(
    cost: &C,
    kmax: usize,
    cons: Constraints,
    within: Option<f64>,
) -> Result<KLinkTable> {
    let n = check_len(cost)?;
    let kmax = kmax.min(n);
    let cells = (kmax + 1).checked_mul(n + 1).filter(|&c| c <= MAX_TABLE).ok_or_else(|| {
        Error::Invalid(format!("K-link table of {} x {} cells is too large; bound K or N", kmax + 1, n + 1))
    })?;
    if n > u32::MAX as usize {
        return Err(Error::Invalid(format!("{n} frames is more than the solver indexes")));
    }
    let (minl, maxl) = (cons.min(), cons.max(n));
    let w = n + 1;
    let mut opt = vec![f64::INFINITY; cells];
    let mut arg = vec![0u32; cells];
    opt[0] = 0.0;
    if cost.is_zero() {
        // Every feasible (k, b) costs 0 and the scan would take its first feasible start: the
        // (k-1)-table is finite exactly on (k-1)·minl ..= (k-1)·maxl.
        for k in 1..=kmax {
            for b in minl..=n {
                let a0 = b.saturating_sub(maxl).max((k - 1) * minl);
                let a1 = (b - minl).min((k - 1).saturating_mul(maxl));
                if a0 <= a1 {
                    opt[k * w + b] = 0.0;
                    arg[k * w + b] = a0 as u32;
                }
            }
        }
        return Ok(KLinkTable { n, kmax, opt, arg });
    }
    let mut col = vec![0.0f64; w];
    let mut frontier = within.map(|t| Frontier::new(t, false));
    // Layer 0 is live at boundary 0 only; the others become live as their values come in under U.
    let mut live: Vec<(usize, usize)> = match within {
        Some(_) => (0..kmax).map(|k| if k == 0 { (0, 0) } else { (usize::MAX, 0) }).collect(),
        None => Vec::new(),
    };
    for b in minl..=n {
        let lo = b.saturating_sub(maxl);
        let hi = b - minl;
        let lo = match frontier.as_mut() {
            Some(f) => f.first(cost, b, lo, hi),
            None => lo,
        };
        // Only a boundary some (k-1)-path reaches is worth a cost evaluation.
        let reach = kmax.saturating_sub(1).saturating_mul(maxl);
        let hi_c = hi.min(reach);
        if lo > hi_c {
            continue;
        }
        match within {
            // No edge costing more than U is on a path costing at most U: the model may stop on those
            // early (any number above U will do).
            Some(u) => cost.column_within(b, lo, &mut col[lo..=hi_c], u),
            None => cost.column(b, lo, &mut col[lo..=hi_c]),
        }
        Column { b, n, kmax, minl, maxl, lo, hi: hi_c, col: &col, live: &live }.relax(&mut opt, &mut arg);
        if let Some(u) = within {
            for (k, span) in live.iter_mut().enumerate() {
                if opt[k * w + b] <= u {
                    *span = (span.0.min(b), b);
                }
            }
        }
    }
    Ok(KLinkTable { n, kmax, opt, arg })
}

fn infeasible_k(k: usize, n: usize, cons: Constraints) -> Error {
    Error::Invalid(format!(
        "no segmentation of {n} frames into {k} segments of {}..={} frames",
        cons.min(),
        cons.max(n)
    ))
}

/// Exactly `k` segments with the least total error (K-link shortest path). Returns the solution and the
/// table OPT(1..=k); with pruning, an OPT(j) above OPT(k)'s upper bound may come out larger (or
/// infinite), every other entry is exact.
pub fn segments_k<C: Cost + ?Sized>(cost: &C, k: usize, cons: Constraints) -> Result<(Solution, Vec<f64>)> {
    let n = check_len(cost)?;
    if k == 0 || k > n {
        return Err(infeasible_k(k, n, cons));
    }
    let table = match short_band(cost, k, cons) {
        // The restricted pass evaluates every edge up to `short`, and the full pass asks for all of
        // them again: keep them where that fits.
        Some(short) => match Cached::band(cost, short) {
            Some(cached) => {
                let ub = upper_bound_k(&cached, k, cons, short)?;
                k_link_table_within(&cached, k, cons, ub)?
            }
            None => k_link_table_within(cost, k, cons, upper_bound_k(cost, k, cons, short)?)?,
        },
        None => k_link_table_within(cost, k, cons, None)?,
    };
    let bounds = table.path(k).ok_or_else(|| infeasible_k(k, n, cons))?;
    let total_error = total(cost, &bounds);
    Ok((Solution { bounds, total_error, method: "k-link".into() }, table.opts()))
}

/// For a model with a [`Cost::lower_bound`] on a long take: the segment length, about twice the mean,
/// of the restricted pass that gives the full K-link pass its upper bound. `None` when there is nothing
/// to gain.
fn short_band<C: Cost + ?Sized>(cost: &C, k: usize, cons: Constraints) -> Option<usize> {
    let n = cost.len();
    if n < 2 || cost.lower_bound(0, 1).is_none() {
        return None;
    }
    let short = (2 * n.div_ceil(k)).max(2 * cons.min()).max(16);
    (short < cons.max(n)).then_some(short)
}

/// OPT(k) with segments of at most `short` frames, which no K-segmentation without that limit can
/// exceed. The full K-link pass then skips every edge that costs more than this on its own.
fn upper_bound_k<C: Cost + ?Sized>(
    cost: &C,
    k: usize,
    cons: Constraints,
    short: usize,
) -> Result<Option<f64>> {
    let table = k_link_table(cost, k, Constraints::new(cons.min(), Some(short)))?;
    let ub = table.opt(k);
    Ok(ub.is_finite().then_some(ub))
}

/// Least `total error + pen·K`, exact. Uses PELT where the cost allows it, the full DP otherwise.
pub fn penalised<C: Cost + ?Sized>(cost: &C, pen: f64, cons: Constraints) -> Result<Solution> {
    if cost.split_never_hurts() { penalised_pelt(cost, pen, cons) } else { penalised_dp(cost, pen, cons) }
}

fn back_track(n: usize, arg: &[usize]) -> Vec<usize> {
    let mut bounds = vec![n];
    let mut b = n;
    while b > 0 {
        b = arg[b];
        bounds.push(b);
    }
    bounds.reverse();
    bounds
}

fn penalised_check<C: Cost + ?Sized>(cost: &C, pen: f64, cons: Constraints) -> Result<usize> {
    let n = check_len(cost)?;
    if !pen.is_finite() || pen < 0.0 {
        return Err(Error::Invalid(format!("penalty must be finite and >= 0, got {pen}")));
    }
    if n < cons.min() {
        return Err(infeasible_k(1, n, cons));
    }
    Ok(n)
}

/// Least `total error + pen·K` by the full O(N·L) dynamic programme (any cost).
pub fn penalised_dp<C: Cost + ?Sized>(cost: &C, pen: f64, cons: Constraints) -> Result<Solution> {
    let n = penalised_check(cost, pen, cons)?;
    let (minl, maxl) = (cons.min(), cons.max(n));
    let mut f = vec![f64::INFINITY; n + 1];
    let mut arg = vec![0usize; n + 1];
    f[0] = 0.0;
    let mut col = vec![0.0f64; n + 1];
    let bounded = cost.lower_bound(0, 1).is_some();
    for b in minl..=n {
        let (lo, hi) = (b.saturating_sub(maxl), b - minl);
        if lo > hi {
            continue;
        }
        let lo = if bounded && f[hi].is_finite() {
            // No edge costing more than the shortest candidate's whole value can win (f >= 0).
            first_within(cost, b, lo, hi, f[hi] + cost.error(hi, b))
        } else {
            lo
        };
        cost.column(b, lo, &mut col[lo..=hi]);
        let (v, i) = argmin_sum::<4>(&f[lo..=hi], &col[lo..=hi]);
        if v.is_finite() {
            f[b] = v + pen;
            arg[b] = lo + i;
        }
    }
    if !f[n].is_finite() {
        return Err(Error::Invalid(format!("no segmentation of {n} frames meets the length constraints")));
    }
    let bounds = back_track(n, &arg);
    Ok(Solution { total_error: total(cost, &bounds), bounds, method: "dp".into() })
}

/// The first `a` in `lo..=hi` whose edge to `b` is not provably above `t`, by bisection on the model's
/// [`Cost::lower_bound`] (which never decreases as `a` moves left); `hi` itself is never skipped.
fn first_within<C: Cost + ?Sized>(cost: &C, b: usize, lo: usize, hi: usize, t: f64) -> usize {
    let above = |a: usize| cost.lower_bound(a, b).is_some_and(|(g, _)| g > t);
    if !above(lo) {
        return lo;
    }
    // above(l) holds, above(h) may not: find the first a that is not above.
    let (mut l, mut h) = (lo, hi);
    while l + 1 < h {
        let mid = l + (h - l) / 2;
        if above(mid) { l = mid } else { h = mid }
    }
    h
}

/// Least `total error + pen·K` with PELT pruning (Killick et al. 2012). Exact for costs with
/// [`Cost::split_never_hurts`]; a candidate found dominated at boundary `s` is dropped only from
/// `s + min_len` on, since the shorter ends could not have used `s`.
pub fn penalised_pelt<C: Cost + ?Sized>(cost: &C, pen: f64, cons: Constraints) -> Result<Solution> {
    let n = penalised_check(cost, pen, cons)?;
    let (minl, maxl) = (cons.min(), cons.max(n));
    let mut f = vec![f64::INFINITY; n + 1];
    let mut arg = vec![0usize; n + 1];
    f[0] = 0.0;
    // (candidate boundary, first end at which it is dead)
    let mut cands: Vec<(usize, usize)> = Vec::new();
    let mut vals: Vec<f64> = Vec::new();
    for b in minl..=n {
        let t = b - minl;
        if f[t].is_finite() {
            cands.push((t, usize::MAX));
        }
        cands.retain(|&(t, dead)| dead > b && b - t <= maxl);
        vals.clear();
        let (mut best, mut bi) = (f64::INFINITY, 0usize);
        for &(t, _) in &cands {
            let v = f[t] + cost.error(t, b);
            vals.push(v);
            if v < best {
                best = v;
                bi = t;
            }
        }
        if best.is_finite() {
            f[b] = best + pen;
            arg[b] = bi;
            for (c, &v) in cands.iter_mut().zip(&vals) {
                if v > f[b] {
                    c.1 = c.1.min(b + minl);
                }
            }
        }
    }
    if !f[n].is_finite() {
        return Err(Error::Invalid(format!("no segmentation of {n} frames meets the length constraints")));
    }
    let bounds = back_track(n, &arg);
    Ok(Solution { total_error: total(cost, &bounds), bounds, method: "pelt".into() })
}

/// Fewest segments with total error `<= bound` (seed: Lagrangian `K + λD`, binary search on λ), made
/// exact with the K-link table where the bound falls off the convex hull of OPT(K).
pub fn max_error<C: Cost + ?Sized>(cost: &C, bound: f64, cons: Constraints) -> Result<Solution> {
    // The binary search sweeps the DAG dozens of times: evaluate each edge once where that fits.
    match Cached::new(cost, cons) {
        Some(cached) => {
            let mut s = max_error_sweeps(&cached, bound, cons)?;
            s.total_error = total(cost, &s.bounds);
            Ok(s)
        }
        None => max_error_sweeps(cost, bound, cons),
    }
}

/// Largest number of edge costs [`Cached`] keeps (8 bytes each).
pub const MAX_CACHED_EDGES: usize = 1 << 24;

/// Every edge cost of the (length-banded) DAG evaluated once, in parallel, for solvers that sweep it
/// many times. Edges longer than the band are not stored; asked for, they go to the model.
pub struct Cached<'a, C: Cost + ?Sized> {
    inner: &'a C,
    band: usize,
    /// Row `b` holds the edges `[a, b)` for `a` in `b - band .. b`, ascending: `e[b·band + a + band - b]`.
    e: Vec<f64>,
}

impl<'a, C: Cost + ?Sized> Cached<'a, C> {
    /// Every edge a solver under `cons` can ask for; `None` when that exceeds [`MAX_CACHED_EDGES`].
    pub fn new(inner: &'a C, cons: Constraints) -> Option<Self> {
        Self::band(inner, cons.max(inner.len()))
    }

    /// Every edge of at most `band` frames; `None` when that exceeds [`MAX_CACHED_EDGES`].
    pub fn band(inner: &'a C, band: usize) -> Option<Self> {
        use rayon::prelude::*;
        let n = inner.len();
        let band = band.clamp(1, n.max(1));
        let cells = (n + 1).checked_mul(band).filter(|&c| c <= MAX_CACHED_EDGES)?;
        let mut e = vec![f64::INFINITY; cells];
        e.par_chunks_mut(band).enumerate().for_each(|(b, row)| {
            let d = b.min(band);
            if d > 0 {
                inner.column(b, b - d, &mut row[band - d..]);
            }
        });
        Some(Cached { inner, band, e })
    }
}

impl<C: Cost + ?Sized> Cached<'_, C> {
    /// A column whose starts below `b - band` go to `far` (the model), the rest read back.
    fn split_column(&self, b: usize, lo: usize, out: &mut [f64], far: impl FnOnce(&mut [f64])) {
        let split = b.saturating_sub(self.band).saturating_sub(lo).min(out.len());
        let (f, near) = out.split_at_mut(split);
        if !f.is_empty() {
            far(f);
        }
        if !near.is_empty() {
            let start = b * self.band + lo + split + self.band - b;
            near.copy_from_slice(&self.e[start..start + near.len()]);
        }
    }
}

impl<C: Cost + ?Sized> Cost for Cached<'_, C> {
    fn len(&self) -> usize {
        self.inner.len()
    }
    #[inline]
    fn error(&self, a: usize, b: usize) -> f64 {
        match self.e.get((b * self.band + a + self.band).wrapping_sub(b)) {
            Some(v) if b - a <= self.band => *v,
            _ => self.inner.error(a, b),
        }
    }
    fn column(&self, b: usize, lo: usize, out: &mut [f64]) {
        self.split_column(b, lo, out, |far| self.inner.column(b, lo, far));
    }
    fn column_within(&self, b: usize, lo: usize, out: &mut [f64], t: f64) {
        self.split_column(b, lo, out, |far| self.inner.column_within(b, lo, far, t));
    }
    fn error_linf(&self, a: usize, b: usize) -> f64 {
        self.inner.error_linf(a, b)
    }
    fn params(&self, a: usize, b: usize) -> Vec<f64> {
        self.inner.params(a, b)
    }
    fn name(&self) -> String {
        self.inner.name()
    }
    fn hereditary(&self) -> bool {
        self.inner.hereditary()
    }
    fn is_zero(&self) -> bool {
        self.inner.is_zero()
    }
    fn lower_bound(&self, a: usize, b: usize) -> Option<(f64, f64)> {
        self.inner.lower_bound(a, b)
    }
    fn split_never_hurts(&self) -> bool {
        self.inner.split_never_hurts()
    }
}

fn max_error_sweeps<C: Cost + ?Sized>(cost: &C, bound: f64, cons: Constraints) -> Result<Solution> {
    let n = check_len(cost)?;
    if bound.is_nan() || bound < 0.0 {
        return Err(Error::Invalid(format!("error bound must be >= 0, got {bound}")));
    }
    let k_min = n.div_ceil(cons.max(n));
    let solve = |pen: f64| penalised(cost, pen, cons);
    let mut lo: Option<(f64, Solution)> = None; // total <= bound
    let mut hi: Option<(f64, Solution)> = None; // total > bound
    let mut p = bound.max(f64::MIN_POSITIVE);
    let s = solve(p)?;
    if s.total_error <= bound {
        lo = Some((p, s));
        // Grow the penalty until the bound breaks or K cannot fall further.
        for _ in 0..200 {
            if lo.as_ref().is_none_or(|x| x.1.k() <= k_min) {
                break;
            }
            p *= 4.0;
            let s = solve(p)?;
            if s.total_error <= bound {
                lo = Some((p, s));
            } else {
                hi = Some((p, s));
                break;
            }
        }
    } else {
        hi = Some((p, s));
        for _ in 0..1100 {
            p /= 4.0;
            if p < f64::MIN_POSITIVE {
                p = 0.0;
            }
            let s = solve(p)?;
            if s.total_error <= bound {
                lo = Some((p, s));
                break;
            } else if p == 0.0 {
                return Err(Error::Invalid(format!(
                    "no segmentation meets total error <= {bound} (least possible is {})",
                    s.total_error
                )));
            } else {
                hi = Some((p, s));
            }
        }
    }
    let Some((mut plo, mut slo)) = lo else {
        return Err(Error::Invalid(format!("no segmentation meets total error <= {bound}")));
    };
    if let Some((mut phi, mut shi)) = hi {
        for _ in 0..200 {
            if slo.k() <= shi.k() + 1 {
                break;
            }
            let mid = if plo == 0.0 { phi / 2.0 } else { (plo * phi).sqrt() };
            if !(mid > plo && mid < phi) {
                break;
            }
            let s = solve(mid)?;
            if s.total_error <= bound {
                (plo, slo) = (mid, s);
            } else {
                (phi, shi) = (mid, s);
            }
        }
        // Any k <= K(hi) has OPT(k) > bound (it lies on or above the supporting line at phi); only the
        // K strictly between the two hull vertices can beat the Lagrangian answer.
        let (k_hi, k_lo) = (shi.k(), slo.k());
        if k_lo > k_hi + 1 {
            let table = k_link_table(cost, k_lo - 1, cons)?;
            for k in k_hi + 1..k_lo {
                if table.opt(k) <= bound
                    && let Some(bounds) = table.path(k)
                {
                    let total_error = total(cost, &bounds);
                    return Ok(Solution { bounds, total_error, method: "k-link exact".into() });
                }
            }
        }
    }
    slo.method = "lagrangian".into();
    Ok(slo)
}

/// Fewest segments such that every marker's error on every segment is `<= bound` (eq. 5); among those,
/// the least total error (DP), or any (greedy, for hereditary costs without a minimum length).
pub fn max_error_linf<C: Cost + ?Sized>(cost: &C, bound: f64, cons: Constraints) -> Result<Solution> {
    if cost.hereditary() && cons.min() <= 1 {
        linf_greedy(cost, bound, cons)
    } else {
        linf_dp(cost, bound, cons)
    }
}

fn linf_infeasible(bound: f64) -> Error {
    Error::Invalid(format!("no segmentation keeps every marker's segment error <= {bound}"))
}

/// The L∞ variant by dynamic programming over the pruned DAG (any cost).
pub fn linf_dp<C: Cost + ?Sized>(cost: &C, bound: f64, cons: Constraints) -> Result<Solution> {
    let n = check_len(cost)?;
    let (minl, maxl) = (cons.min(), cons.max(n));
    let mut kk = vec![usize::MAX; n + 1];
    let mut f = vec![f64::INFINITY; n + 1];
    let mut arg = vec![0usize; n + 1];
    kk[0] = 0;
    f[0] = 0.0;
    let mut frontier = Frontier::new(bound, true);
    let (mut col, mut colinf) = (vec![0.0f64; n + 1], vec![0.0f64; n + 1]);
    for b in minl..=n {
        let hi = b - minl;
        let lo = frontier.first(cost, b, b.saturating_sub(maxl), hi);
        if lo > hi {
            continue;
        }
        cost.column_both(b, lo, &mut col[lo..=hi], &mut colinf[lo..=hi]);
        for a in lo..=hi {
            if kk[a] == usize::MAX || kk[a] + 1 > kk[b] {
                continue;
            }
            let (e, linf) = (col[a], colinf[a]);
            if linf > bound {
                continue;
            }
            let v = f[a] + e;
            if kk[a] + 1 < kk[b] || v < f[b] {
                kk[b] = kk[a] + 1;
                f[b] = v;
                arg[b] = a;
            }
        }
    }
    if kk[n] == usize::MAX {
        return Err(linf_infeasible(bound));
    }
    let bounds = back_track(n, &arg);
    Ok(Solution { total_error: total(cost, &bounds), bounds, method: "dp".into() })
}

/// The L∞ variant by the greedy furthest-reach pass: optimal when the cost is hereditary and there is no
/// minimum length (every sub-segment of a feasible segment is feasible).
pub fn linf_greedy<C: Cost + ?Sized>(cost: &C, bound: f64, cons: Constraints) -> Result<Solution> {
    let n = check_len(cost)?;
    let maxl = cons.max(n);
    let mut bounds = vec![0];
    let mut a = 0;
    while a < n {
        let mut b = a;
        while b < n && b + 1 - a <= maxl && cost.error_linf(a, b + 1) <= bound {
            b += 1;
        }
        if b == a {
            return Err(linf_infeasible(bound));
        }
        bounds.push(b);
        a = b;
    }
    Ok(Solution { total_error: total(cost, &bounds), bounds, method: "greedy".into() })
}

#[cfg(test)]
mod tests {
    use super::argmin_sum;

    #[test]
    fn argmin_sum_is_the_first_minimum_at_every_lane_count() {
        // Values from a small set, so that ties are common; some infinite, some NaN (never chosen).
        let mut s = 0x2545_F491_4F6C_DD1Du64;
        let mut next = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        let pick = |r: u64| match r % 9 {
            7 => f64::INFINITY,
            8 => f64::NAN,
            v => v as f64 * 0.5,
        };
        for len in 0..40 {
            for _ in 0..50 {
                let p: Vec<f64> = (0..len).map(|_| pick(next())).collect();
                let c: Vec<f64> = (0..len).map(|_| pick(next())).collect();
                let (mut bv, mut bi) = (f64::INFINITY, usize::MAX);
                for i in 0..len {
                    if p[i] + c[i] < bv {
                        (bv, bi) = (p[i] + c[i], i);
                    }
                }
                for got in [argmin_sum::<1>(&p, &c), argmin_sum::<4>(&p, &c), argmin_sum::<8>(&p, &c)] {
                    assert_eq!((got.0.to_bits(), got.1), (bv.to_bits(), bi), "len {len}: {p:?} + {c:?}");
                }
            }
        }
    }
}
