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

/// The error–K curve of one body: OPT(K), the least total error with exactly K segments, for K = 1..=kmax,
/// from one unpruned K-link pass ([`solve::k_link_table`]: the pruned pass of [`solve::segments_k`] is
/// exact only below OPT(kmax)'s bound, which leaves the small K unknown). On a long take the key frames
/// are restricted to every `stride`-th frame (the errors still cover every frame), so that the pass
/// stays cheap: each entry is then the least error over those segmentations, an upper bound on the exact
/// OPT(K) that meets it at `stride` 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ErrorCurve {
    pub body: String,
    /// OPT(K) for K = 1..=kmax (index K-1), metres² (sum of squared errors); infinite where no K-segmentation
    /// meets the length constraints.
    pub opt: Vec<f64>,
    /// Key frames on every `stride`-th frame (and the last); 1: every frame, the exact OPT(K).
    pub stride: usize,
}

/// Candidate key frames of an error–K curve: at most this many per body (the stride is the take's
/// frames over this, rounded up).
pub const CURVE_BOUNDARIES: usize = 256;

/// A cost whose boundary `i` is frame `min(i·stride, n)`: the same errors over the same frames, with the
/// key frames restricted to a grid.
struct Strided<C> {
    inner: C,
    stride: usize,
}

impl<C: Cost> Strided<C> {
    #[inline]
    fn frame(&self, i: usize) -> usize {
        (i * self.stride).min(self.inner.len())
    }
}

impl<C: Cost> Cost for Strided<C> {
    fn len(&self) -> usize {
        self.inner.len().div_ceil(self.stride)
    }
    fn error(&self, a: usize, b: usize) -> f64 {
        self.inner.error(self.frame(a), self.frame(b))
    }
    fn error_linf(&self, a: usize, b: usize) -> f64 {
        self.inner.error_linf(self.frame(a), self.frame(b))
    }
    fn is_zero(&self) -> bool {
        self.inner.is_zero()
    }
    fn params(&self, a: usize, b: usize) -> Vec<f64> {
        self.inner.params(self.frame(a), self.frame(b))
    }
    fn name(&self) -> String {
        self.inner.name()
    }
}

/// The error–K curve of one body up to `kmax` (see [`ErrorCurve`]): the model is prepared once, and one
/// K-link pass over at most [`CURVE_BOUNDARIES`] candidate key frames fills every OPT(K).
pub fn error_curve(
    body: &RigidBody,
    traj: &BodyTrajectories,
    model: Model,
    kmax: usize,
    constraints: Constraints,
) -> Result<ErrorCurve> {
    fn run<C: Cost>(inner: C, name: &str, kmax: usize, cons: Constraints) -> Result<ErrorCurve> {
        let stride = inner.len().div_ceil(CURVE_BOUNDARIES).max(1);
        let cost = Strided { inner, stride };
        let cons = Constraints::new(
            constraints_frames(cons.min(), stride, true),
            cons.max_len.map(|m| constraints_frames(m, stride, false).max(1)),
        );
        let kmax = kmax.clamp(1, cost.len().max(1));
        let table = solve::k_link_table(&cost, kmax, cons)?;
        Ok(ErrorCurve { body: name.to_string(), opt: table.opts(), stride })
    }
    match model {
        Model::Linear => run(linear::Linear::new(traj), &body.name, kmax, constraints),
        Model::Newton => run(newton::Newton::new(traj), &body.name, kmax, constraints),
        Model::NewtonDirect => run(newton::NewtonDirect::new(traj), &body.name, kmax, constraints),
        Model::Translation => run(translation::Translation::new(traj), &body.name, kmax, constraints),
    }
}

/// A length in frames as a number of grid steps: rounded up for a minimum, down for a maximum.
fn constraints_frames(frames: usize, stride: usize, up: bool) -> usize {
    if up { frames.div_ceil(stride) } else { frames / stride }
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
