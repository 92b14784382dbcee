//! Optimal temporal segmentation (seed: "Algorithms for Optimal Segmentation" and "Fitting Motion Capture
//! Data to Dynamic Model").
//!
//! Cost models and solvers are independent, as the seed says ("general, independent of specific dynamic
//! models"): a [`cost::Cost`] answers the error of fitting frames `[a, b)` of one body; a solver in
//! [`mod@solve`] finds the optimal key frames for any cost.
//! - models: [`linear::Linear`] (Fig. 2), [`newton::Newton`] (eq. 6–7, fast O(1)-per-edge formulation) and
//!   [`newton::NewtonDirect`] (the direct per-segment fit, for tests and comparison),
//!   [`translation::Translation`] (constant acceleration of points: where a body goes), [`signal::L2`],
//!   [`signal::Poly`] for any signal ([`signal_io`] reads CSV and NPY);
//! - solvers: [`solve::segments_k`], [`solve::max_error`], [`solve::max_error_linf`],
//!   [`solve::penalised`].
//!
//! Frames are 0-based; a segment is `[start, end)`; segments are contiguous and cover `[0, frames)`.
//! What it does not do: no file formats for takes (see `crate::read`), no primitives or episodes.

// Numerical kernels index several parallel arrays by the same loop variable; iterator zips would hide
// the formulas.
#![allow(clippy::needless_range_loop)]

pub mod cost;
pub mod keys;
pub mod linear;
pub mod newton;
pub mod signal;
pub mod signal_io;
mod simd;
pub mod solve;
pub mod translation;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::Result;
use crate::bodies::{BodyTrajectories, RigidBody};
use cost::{Constraints, Cost};
use solve::Solution;

/// One segment of a body's motion: frames `[start, end)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Segment {
    /// First frame (0-based, inclusive).
    pub start: usize,
    /// One past the last frame (exclusive).
    pub end: usize,
    /// Sum over markers of squared reconstruction error (metres² for markers).
    pub error: f64,
    /// Largest marker's `sqrt(sum of squared error)` on this segment (metres for markers): eq. 5's
    /// quantity.
    pub error_linf: f64,
    /// The model's fitted parameters (see the model's `params`).
    pub params: Vec<f64>,
}

/// The optimal segmentation of one body (or signal). What the analysis finds above it (primitives,
/// episodes, and the whole-body activities: stretches `[start, end)` where behaviour stays the same, with
/// an id shared by recurrences and a label of at most 64 characters) is in the annotation document,
/// `schemas/annotation.schema.json` (`whole_body.activities`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Segmentation {
    pub body: String,
    /// "linear", "newton", "newton-direct", "l2", "poly1".."poly3".
    pub model: String,
    /// "k", "max-error", "max-error-linf", "penalised".
    pub solver: String,
    /// How the optimum was found: "k-link", "lagrangian", "k-link exact", "greedy", "dp", "pelt".
    pub method: String,
    /// Sum of the segments' errors.
    pub total_error: f64,
    pub min_len: usize,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_len: Option<usize>,
    /// The error bound (max-error: metres²; max-error-linf: metres) or penalty, where the solver has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bound: Option<f64>,
    pub segments: Vec<Segment>,
}

impl Segmentation {
    /// Builds the output record of a solution.
    pub fn from_solution<C: Cost + ?Sized>(
        cost: &C,
        sol: &Solution,
        body: &str,
        request: &Request,
    ) -> Segmentation {
        let segments = sol
            .bounds
            .windows(2)
            .map(|w| Segment {
                start: w[0],
                end: w[1],
                error: cost.error(w[0], w[1]),
                error_linf: cost.error_linf(w[0], w[1]),
                params: cost.params(w[0], w[1]),
            })
            .collect();
        let (solver, bound) = match request.solver {
            Solver::K(_) => ("k", None),
            Solver::MaxError(d) => ("max-error", Some(d)),
            Solver::MaxErrorLinf(d) => ("max-error-linf", Some(d)),
            Solver::Penalised(p) => ("penalised", Some(p)),
        };
        Segmentation {
            body: body.to_string(),
            model: cost.name(),
            solver: solver.into(),
            method: sol.method.clone(),
            total_error: sol.total_error,
            min_len: request.constraints.min(),
            max_len: request.constraints.max_len,
            bound,
            segments,
        }
    }
}

/// Which solver, with its parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Solver {
    /// Exactly K segments.
    K(usize),
    /// Fewest segments with total error <= D (metres²).
    MaxError(f64),
    /// Fewest segments with every marker's segment error <= D (metres).
    MaxErrorLinf(f64),
    /// Least total error + pen·K.
    Penalised(f64),
}

/// Which body model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Model {
    Linear,
    Newton,
    NewtonDirect,
    /// Constant acceleration of each point ([`translation::Translation`]): where a body goes.
    Translation,
}

/// A segmentation request: solver and length constraints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Request {
    pub solver: Solver,
    pub constraints: Constraints,
}

/// Runs the requested solver on any cost.
pub fn solve<C: Cost + ?Sized>(cost: &C, request: &Request) -> Result<Solution> {
    let cons = request.constraints;
    match request.solver {
        Solver::K(k) => solve::segments_k(cost, k, cons).map(|(s, _)| s),
        Solver::MaxError(d) => solve::max_error(cost, d, cons),
        Solver::MaxErrorLinf(d) => solve::max_error_linf(cost, d, cons),
        Solver::Penalised(p) => solve::penalised(cost, p, cons),
    }
}

/// Segments one body with a model: prepares the cost once, solves, builds the record.
pub fn segment_body(
    body: &RigidBody,
    traj: &BodyTrajectories,
    model: Model,
    request: &Request,
) -> Result<Segmentation> {
    fn run<C: Cost>(cost: C, name: &str, request: &Request) -> Result<Segmentation> {
        // Concrete type here, so the solver's inner loop inlines the cost.
        let sol = solve(&cost, request)?;
        Ok(Segmentation::from_solution(&cost, &sol, name, request))
    }
    match model {
        Model::Linear => run(linear::Linear::new(traj), &body.name, request),
        Model::Newton => run(newton::Newton::new(traj), &body.name, request),
        Model::NewtonDirect => run(newton::NewtonDirect::new(traj), &body.name, request),
        Model::Translation => run(translation::Translation::new(traj), &body.name, request),
    }
}

/// The error–K curve of one body: OPT(K), the least total error with exactly K segments, for K = 1..=kmax.
///
/// Where the exact K-link pass over every frame is affordable ([`EXACT_CURVE_WORK`]), the entries from
/// the smallest K wanted exact up are exact ([`solve::k_link_table_upto`], pruned by an upper bound `U`
/// on that K's OPT: OPT is non-increasing in K, so every edge of those paths costs at most `U`), and so
/// is any smaller K whose OPT comes out at most `U`. Every other entry is an upper bound: the least
/// error over the segmentations whose key frames are candidates (every `stride`-th frame, at most
/// [`CURVE_BOUNDARIES`] of them, and the chosen segmentation's own key frames, so that the chosen
/// segmentation is one of them and its error is never below the curve; the errors still cover every
/// frame). `exact[K-1]` says which is which.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ErrorCurve {
    pub body: String,
    /// OPT(K) for K = 1..=kmax (index K-1), metres² (sum of squared errors); infinite where no K-segmentation
    /// meets the length constraints (or, for an upper bound, none on the candidate key frames does).
    pub opt: Vec<f64>,
    /// The candidate key frames' grid step; 1: every frame, every entry exact.
    pub stride: usize,
    /// Per K: `opt[K-1]` is the exact OPT(K), not an upper bound.
    #[serde(default)]
    pub exact: Vec<bool>,
}

/// Candidate key frames of an error–K curve's upper bound on a grid: at most this many per body (the
/// stride is the take's frames over this, rounded up), besides the chosen segmentation's.
pub const CURVE_BOUNDARIES: usize = 256;

/// Most work the exact error–K pass may take per body, in min-plus steps (K × the edges that the bound
/// leaves, counted first in O(N) bound evaluations): about 0.2 s. On cmu_14_14 (4653 frames) and
/// cmu_01_01 (2752) a body's exact pass would take 10⁸ to 2·10⁹ (the newton bound prunes little on a
/// quiet joint), 40 s for the take's curves where the grid takes 0.3 s; on the samples' short takes it fits.
pub const EXACT_CURVE_WORK: usize = 1 << 26;

/// A cost whose boundary `i` is frame `keys[i]`: the same errors over the same frames, with the key frames
/// restricted to the candidates. The length constraints hold in frames: an edge outside them is infinite.
struct Keyed<'a, C> {
    inner: &'a C,
    keys: Vec<usize>,
    cons: Constraints,
}

impl<'a, C: Cost> Keyed<'a, C> {
    /// Candidates every `stride`-th frame, the last frame, and `also` (frames of `0..=len`).
    fn new(inner: &'a C, stride: usize, also: &[usize], cons: Constraints) -> Self {
        let n = inner.len();
        let mut keys: Vec<usize> = (0..n).step_by(stride.max(1)).collect();
        keys.push(n);
        keys.extend(also.iter().copied().filter(|&f| f <= n));
        keys.sort_unstable();
        keys.dedup();
        Keyed { inner, keys, cons }
    }

    #[inline]
    fn edge(&self, a: usize, b: usize) -> Option<(usize, usize)> {
        let (fa, fb) = (self.keys[a], self.keys[b]);
        let d = fb - fa;
        (d >= self.cons.min() && d <= self.cons.max(self.inner.len())).then_some((fa, fb))
    }
}

impl<C: Cost> Cost for Keyed<'_, C> {
    fn len(&self) -> usize {
        self.keys.len() - 1
    }
    fn error(&self, a: usize, b: usize) -> f64 {
        self.edge(a, b).map_or(f64::INFINITY, |(fa, fb)| self.inner.error(fa, fb))
    }
    fn error_linf(&self, a: usize, b: usize) -> f64 {
        self.edge(a, b).map_or(f64::INFINITY, |(fa, fb)| self.inner.error_linf(fa, fb))
    }
    fn is_zero(&self) -> bool {
        self.inner.is_zero() && self.cons == Constraints::default()
    }
    fn params(&self, a: usize, b: usize) -> Vec<f64> {
        self.inner.params(self.keys[a], self.keys[b])
    }
    fn name(&self) -> String {
        self.inner.name()
    }
}

/// The error–K curve of one body for the Ks `ks` (see [`ErrorCurve`]): up to `ks.end()`, exact from
/// `ks.start()` up where that is affordable, and never above the error of the segmentation whose key
/// frames are `chosen` (its segments' starts; any frames of `0..=N`). The model is prepared once.
pub fn error_curve(
    body: &RigidBody,
    traj: &BodyTrajectories,
    model: Model,
    ks: std::ops::RangeInclusive<usize>,
    chosen: &[usize],
    constraints: Constraints,
) -> Result<ErrorCurve> {
    match model {
        Model::Linear => {
            curve_of(linear::Linear::new(traj), &body.name, &ks, chosen, constraints, EXACT_CURVE_WORK)
        }
        Model::Newton => {
            curve_of(newton::Newton::new(traj), &body.name, &ks, chosen, constraints, EXACT_CURVE_WORK)
        }
        Model::NewtonDirect => {
            curve_of(newton::NewtonDirect::new(traj), &body.name, &ks, chosen, constraints, EXACT_CURVE_WORK)
        }
        Model::Translation => curve_of(
            translation::Translation::new(traj),
            &body.name,
            &ks,
            chosen,
            constraints,
            EXACT_CURVE_WORK,
        ),
    }
}

/// [`error_curve`] for a prepared cost, the exact pass taken when its work is at most `budget`.
fn curve_of<C: Cost>(
    inner: C,
    name: &str,
    ks: &std::ops::RangeInclusive<usize>,
    chosen: &[usize],
    cons: Constraints,
    budget: usize,
) -> Result<ErrorCurve> {
    let n = inner.len();
    let stride = n.div_ceil(CURVE_BOUNDARIES).max(1);
    let kmax = (*ks.end()).clamp(1, n.max(1));
    if stride == 1 {
        let opt = solve::k_link_table(&inner, kmax, cons)?.opts();
        return Ok(ErrorCurve { body: name.to_string(), exact: vec![true; opt.len()], opt, stride });
    }
    let keyed = Keyed::new(&inner, stride, chosen, cons);
    // the key frames carry the length constraints themselves (infinite edges)
    let upper = solve::k_link_table(&keyed, kmax.min(keyed.len()), Constraints::default())?.opts();
    let mut opt: Vec<f64> = (0..kmax).map(|k| upper.get(k).copied().unwrap_or(f64::INFINITY)).collect();
    let mut exact = vec![false; kmax];
    // the first K wanted exact that the candidates can segment into (a smaller K may be infeasible)
    let from = ((*ks.start()).clamp(1, upper.len())..=upper.len()).find(|&k| upper[k - 1].is_finite());
    if let Some(from) = from
        && let bound = upper[from - 1]
        && exact_work(&inner, kmax, cons, bound) <= budget
    {
        let table = solve::k_link_table_upto(&inner, kmax, cons, bound)?;
        for (k, v) in table.opts().into_iter().enumerate() {
            // from `from` up exact everywhere (infinite only where nothing is feasible); below,
            // wherever it came out within the bound
            if k + 1 >= from || v <= bound {
                opt[k] = v;
                exact[k] = true;
            }
        }
    }
    Ok(ErrorCurve { body: name.to_string(), opt, stride, exact })
}

/// The min-plus steps of the exact K-link pass up to `kmax` pruned by `bound`: `kmax` times the edges
/// within the length constraints that the model's [`Cost::lower_bound`] does not put above `bound` (all of
/// them without a bound), counted with a frontier that only moves forward.
fn exact_work<C: Cost>(cost: &C, kmax: usize, cons: Constraints, bound: f64) -> usize {
    let n = cost.len();
    let (minl, maxl) = (cons.min(), cons.max(n));
    let mut p = 0usize;
    let mut edges = 0usize;
    for b in minl..=n {
        let (lo, hi) = (b.saturating_sub(maxl), b - minl);
        p = p.max(lo);
        while p <= hi && cost.lower_bound(p, b).is_some_and(|(g, _)| g > bound) {
            p += 1;
        }
        edges += (hi + 1).saturating_sub(p);
    }
    kmax.saturating_mul(edges)
}

/// What [`segment_body_checked`] found: a segmentation, or that the requested bound cannot be met.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    Segmented(Segmentation),
    /// No segmentation meets the bound; `least` is the least bound that can be met (L∞: to 0.1%, from
    /// above; sum: the least total error any segmentation has).
    Infeasible {
        least: f64,
        message: String,
    },
}

/// [`segment_body`], except that a bounded solver whose bound cannot be met says so with the least bound
/// that can (instead of failing), so that the caller can report it or fall back to it.
pub fn segment_body_checked(
    body: &RigidBody,
    traj: &BodyTrajectories,
    model: Model,
    request: &Request,
) -> Result<Outcome> {
    fn run<C: Cost>(cost: C, name: &str, request: &Request) -> Result<Outcome> {
        match solve(&cost, request) {
            Ok(sol) => Ok(Outcome::Segmented(Segmentation::from_solution(&cost, &sol, name, request))),
            Err(e) => {
                let least = match request.solver {
                    Solver::MaxErrorLinf(d) => least_linf_bound(&cost, request.constraints, d),
                    Solver::MaxError(_) => {
                        solve::penalised(&cost, 0.0, request.constraints).ok().map(|s| s.total_error)
                    }
                    _ => None,
                };
                match least {
                    Some(least) => Ok(Outcome::Infeasible { least, message: e.to_string() }),
                    None => Err(e),
                }
            }
        }
    }
    match model {
        Model::Linear => run(linear::Linear::new(traj), &body.name, request),
        Model::Newton => run(newton::Newton::new(traj), &body.name, request),
        Model::NewtonDirect => run(newton::NewtonDirect::new(traj), &body.name, request),
        Model::Translation => run(translation::Translation::new(traj), &body.name, request),
    }
}

/// The least L∞ bound (metres) that the L∞ solver can meet on this cost, to 0.1% from above, searching up
/// from an infeasible `from`: doubling until feasible, then bisecting on a log scale. `None` when even a
/// bound of 2⁶⁰ times `from` fails (no segmentation at all under the length constraints).
pub fn least_linf_bound<C: Cost + ?Sized>(cost: &C, cons: Constraints, from: f64) -> Option<f64> {
    let feasible = |d: f64| solve::max_error_linf(cost, d, cons).is_ok();
    let mut lo = if from > 0.0 { from } else { 1e-9 };
    let mut hi = lo * 2.0;
    let mut tries = 0;
    while !feasible(hi) {
        lo = hi;
        hi *= 2.0;
        tries += 1;
        if tries > 60 || !hi.is_finite() {
            return None;
        }
    }
    while hi / lo > 1.001 {
        let mid = (lo * hi).sqrt();
        if feasible(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}

/// Segments every body in parallel (rayon), one result per body in input order.
pub fn segment_bodies(
    bodies: &[(RigidBody, BodyTrajectories)],
    model: Model,
    request: &Request,
) -> Vec<Result<Segmentation>> {
    bodies.par_iter().map(|(b, t)| segment_body(b, t, model, request)).collect()
}

#[cfg(test)]
pub(crate) mod tests;
