//! The cost-model contract: a model prepared once for one body (or one signal) answers "what is the
//! error of fitting frames `[a, b)`" in O(1) or cheap time. Solvers (`super::solve`) know nothing else.
//!
//! Convention, everywhere in `segment`: frames are 0-based and a segment is the half-open range
//! `[a, b)`, `0 <= a < b <= len`. The seed's 1-based `(a, b]` (frames `a+1 ..= b`) is the same set of
//! frames: its DAG node `n` is our boundary `n`, between frame `n-1` and frame `n`.
//!
//! Errors:
//! - [`Cost::error`] is the seed's eq. 2 for one segment: the sum over the body's markers (channels) of
//!   the squared distances between data and reconstruction, in metres² for markers.
//! - [`Cost::error_linf`] is the eq. 5 quantity for one segment: the largest, over markers, of the
//!   marker's own error `e_i(a, b] = ‖P̂_i − P_i‖`, the Euclidean norm of the trajectory difference, i.e.
//!   the square root of that marker's sum of squared distances (metres). The L∞ solver prunes with exactly
//!   this number and reports it.

/// A segment-cost model, prepared for one body or signal.
pub trait Cost: Sync {
    /// Number of frames.
    fn len(&self) -> usize;

    /// True when there are no frames.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Sum over markers of the squared reconstruction error on frames `[a, b)`. Requires
    /// `a < b <= len()`; solvers never ask otherwise.
    fn error(&self, a: usize, b: usize) -> f64;

    /// Largest per-marker error `sqrt(sum of that marker's squared distances)` on `[a, b)` (eq. 5).
    fn error_linf(&self, a: usize, b: usize) -> f64;

    /// `(error, error_linf)` at once (models override it where the two share the work).
    fn error_both(&self, a: usize, b: usize) -> (f64, f64) {
        (self.error(a, b), self.error_linf(a, b))
    }

    /// `out[j] = error(lo + j, b)` for every `j < out.len()`: the edges ending at one boundary, which is
    /// how the solvers ask. Models override it to share work across a column; the values must equal
    /// [`Cost::error`]'s exactly.
    fn column(&self, b: usize, lo: usize, out: &mut [f64]) {
        for (j, o) in out.iter_mut().enumerate() {
            *o = self.error(lo + j, b);
        }
    }

    /// [`Cost::column`] for a solver that needs no edge costing more than `t`: `out[j]` is
    /// `error(lo + j, b)` wherever that is at most `t`, and otherwise any number above `t`. Models
    /// override it to stop work on an edge once it is known to cost more.
    fn column_within(&self, b: usize, lo: usize, out: &mut [f64], _t: f64) {
        self.column(b, lo, out);
    }

    /// [`Cost::column`] for [`Cost::error_both`]: `(sum[j], linf[j]) = error_both(lo + j, b)`.
    fn column_both(&self, b: usize, lo: usize, sum: &mut [f64], linf: &mut [f64]) {
        for (j, (s, l)) in sum.iter_mut().zip(linf.iter_mut()).enumerate() {
            (*s, *l) = self.error_both(lo + j, b);
        }
    }

    /// True when every edge costs exactly 0 (a body whose markers never move): solvers may then fill
    /// their tables without asking for a single cost.
    fn is_zero(&self) -> bool {
        false
    }

    /// `(g, g∞)` with `g <= error(a, b)` and `g∞ <= error_linf(a, b)`, such that neither ever decreases
    /// when the segment grows: for `[a, b) ⊆ [a', b')`, `g(a, b) <= error(a', b')`, and the same for `g∞`.
    /// Solvers use it to skip every edge that provably costs more than a known bound; `None` (the
    /// default) when the model has no such bound.
    fn lower_bound(&self, _a: usize, _b: usize) -> Option<(f64, f64)> {
        None
    }

    /// The fitted model parameters on `[a, b)` (model-specific; documented by each model).
    fn params(&self, a: usize, b: usize) -> Vec<f64>;

    /// Short model name ("linear", "newton", "l2", "poly2", ...).
    fn name(&self) -> String;

    /// True when a sub-segment never has a larger [`Cost::error_linf`] than a segment containing it.
    /// Only then may the L∞ solver use its greedy pass. Default: not proven.
    fn hereditary(&self) -> bool {
        false
    }

    /// True when splitting never increases the error: `error(a, c) >= error(a, b) + error(b, c)`.
    /// Only then may PELT prune. Default: not proven.
    fn split_never_hurts(&self) -> bool {
        false
    }
}

impl<C: Cost + ?Sized> Cost for &C {
    fn len(&self) -> usize {
        (**self).len()
    }
    #[inline]
    fn error(&self, a: usize, b: usize) -> f64 {
        (**self).error(a, b)
    }
    fn error_linf(&self, a: usize, b: usize) -> f64 {
        (**self).error_linf(a, b)
    }
    fn error_both(&self, a: usize, b: usize) -> (f64, f64) {
        (**self).error_both(a, b)
    }
    fn column(&self, b: usize, lo: usize, out: &mut [f64]) {
        (**self).column(b, lo, out)
    }
    fn column_both(&self, b: usize, lo: usize, sum: &mut [f64], linf: &mut [f64]) {
        (**self).column_both(b, lo, sum, linf)
    }
    fn lower_bound(&self, a: usize, b: usize) -> Option<(f64, f64)> {
        (**self).lower_bound(a, b)
    }
    fn column_within(&self, b: usize, lo: usize, out: &mut [f64], t: f64) {
        (**self).column_within(b, lo, out, t)
    }
    fn is_zero(&self) -> bool {
        (**self).is_zero()
    }
    fn params(&self, a: usize, b: usize) -> Vec<f64> {
        (**self).params(a, b)
    }
    fn name(&self) -> String {
        (**self).name()
    }
    fn hereditary(&self) -> bool {
        (**self).hereditary()
    }
    fn split_never_hurts(&self) -> bool {
        (**self).split_never_hurts()
    }
}

/// Segment-length constraints in frames: every segment has `min_len <= b - a <= max_len`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Constraints {
    /// At least 1.
    pub min_len: usize,
    /// `None`: unbounded.
    pub max_len: Option<usize>,
}

impl Default for Constraints {
    fn default() -> Self {
        Constraints { min_len: 1, max_len: None }
    }
}

impl Constraints {
    /// Constraints with a minimum and an optional maximum length.
    pub fn new(min_len: usize, max_len: Option<usize>) -> Self {
        Constraints { min_len: min_len.max(1), max_len }
    }

    /// The smallest segment length allowed (at least 1).
    #[inline]
    pub fn min(&self) -> usize {
        self.min_len.max(1)
    }

    /// The largest segment length allowed for a take of `n` frames (at least 1, so that no solver
    /// divides by it; a `max_len` below `min_len` leaves nothing feasible and solvers say so).
    #[inline]
    pub fn max(&self, n: usize) -> usize {
        self.max_len.unwrap_or(n).min(n).max(1)
    }

    /// Whether a segment of this length is allowed.
    #[inline]
    pub fn allows(&self, len: usize, n: usize) -> bool {
        len >= self.min() && len <= self.max(n)
    }
}
