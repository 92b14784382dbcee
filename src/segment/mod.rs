//! Optimal temporal segmentation (seed: "Algorithms for Optimal Segmentation" and "Fitting Motion Capture
//! Data to Dynamic Model").
//!
//! Cost models and solvers are independent, as the seed says ("general, independent of specific dynamic
//! models"): a [`cost::Cost`] answers the error of fitting frames `[a, b)` of one body; a solver in
//! [`mod@solve`] finds the optimal key frames for any cost.
//! - models: [`linear::Linear`] (Fig. 2), [`newton::Newton`] (eq. 6–7, fast O(1)-per-edge formulation) and
//!   [`newton::NewtonDirect`] (the direct per-segment fit, for tests and comparison), [`signal::L2`],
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
pub mod linear;
pub mod newton;
pub mod signal;
pub mod signal_io;
mod simd;
pub mod solve;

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
    }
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
mod tests;
