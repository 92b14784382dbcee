//! Exactness of every solver on every cost against brute-force enumeration of all segmentations, and the
//! costs against direct O(length) computation.

use super::cost::{Constraints, Cost};
use super::linear::Linear;
use super::newton::{Build, Newton, NewtonDirect};
use super::signal::{L2, Poly, Signal};
use super::solve;
use super::translation::Translation;
use crate::bodies::BodyTrajectories;

/// A small deterministic generator (xorshift64*), so the tests need no extra dependency.
pub(crate) struct Rng(u64);
impl Rng {
    pub(crate) fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub(crate) fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    pub(crate) fn unif(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub(crate) fn normal(&mut self) -> f64 {
        let (u, v) = (self.unif().max(1e-300), self.unif());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
    pub(crate) fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Every segmentation of `n` frames meeting the constraints: (bounds, total error, max linf).
fn brute<C: Cost + ?Sized>(cost: &C, cons: Constraints) -> Vec<(Vec<usize>, f64, f64)> {
    let n = cost.len();
    let mut out = Vec::new();
    for mask in 0u32..(1 << (n - 1)) {
        let mut bounds = vec![0];
        for i in 1..n {
            if mask & (1 << (i - 1)) != 0 {
                bounds.push(i);
            }
        }
        bounds.push(n);
        if !bounds.windows(2).all(|w| cons.allows(w[1] - w[0], n)) {
            continue;
        }
        let total: f64 = bounds.windows(2).map(|w| cost.error(w[0], w[1])).sum();
        let linf = bounds.windows(2).map(|w| cost.error_linf(w[0], w[1])).fold(0.0, f64::max);
        out.push((bounds, total, linf));
    }
    out
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()))
}

fn random_signal(rng: &mut Rng, n: usize, ch: usize) -> Signal {
    let mut data = Vec::with_capacity(n * ch);
    let mut level = vec![0.0; ch];
    for _ in 0..n {
        if rng.unif() < 0.3 {
            level.iter_mut().for_each(|l| *l = 3.0 * rng.normal());
        }
        for l in &level {
            data.push(l + rng.normal());
        }
    }
    Signal::new(n, ch, data).unwrap()
}

/// A rigid body of `m` markers rotating about the origin with piecewise-constant angular acceleration,
/// plus noise; `gaps` marks random samples missing.
pub(crate) fn random_body(rng: &mut Rng, n: usize, m: usize, noise: f64, gaps: f64) -> BodyTrajectories {
    let markers: Vec<[f64; 3]> =
        (0..m).map(|_| [0.3 * rng.normal(), 0.3 * rng.normal() + 0.2, 0.3 * rng.normal()]).collect();
    let mut axis = [rng.normal(), rng.normal(), rng.normal()];
    let (mut angle, mut w, mut tau) = (0.0f64, 0.05 * rng.normal(), 0.0);
    let mut positions = Vec::with_capacity(n * m);
    let mut valid = Vec::with_capacity(n * m);
    for _ in 0..n {
        if rng.unif() < 0.15 {
            axis = [rng.normal(), rng.normal(), rng.normal()];
            tau = 0.01 * rng.normal();
        }
        w += tau;
        angle += w;
        let rot = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis.into()), angle);
        for p in &markers {
            let q = rot * nalgebra::Vector3::from(*p);
            let missing = rng.unif() < gaps;
            valid.push(!missing);
            positions.push(if missing {
                [f64::NAN; 3]
            } else {
                [q.x + noise * rng.normal(), q.y + noise * rng.normal(), q.z + noise * rng.normal()]
            });
        }
    }
    BodyTrajectories { frames: n, markers: m, positions, valid }
}

fn check_all_solvers<C: Cost>(cost: &C, cons: Constraints, rng: &mut Rng, label: &str) {
    let n = cost.len();
    let all = brute(cost, cons);
    if all.is_empty() {
        return;
    }
    let kmax = all.iter().map(|x| x.0.len() - 1).max().unwrap();
    // K-link: the whole table.
    let table = solve::k_link_table(cost, kmax, cons).unwrap();
    for k in 1..=kmax {
        let best = all.iter().filter(|x| x.0.len() - 1 == k).map(|x| x.1).fold(f64::INFINITY, f64::min);
        let got = table.opt(k);
        assert!(
            (best.is_infinite() && got.is_infinite()) || close(best, got),
            "{label} n={n} {cons:?} k={k}: brute {best} vs k-link {got}"
        );
        if best.is_finite() {
            let (sol, opts) = solve::segments_k(cost, k, cons).unwrap();
            assert_eq!(sol.k(), k);
            assert!(close(sol.total_error, best), "{label} k={k}: {} vs {best}", sol.total_error);
            assert_eq!(opts.len(), k);
        }
    }
    // Penalised: DP and, where allowed, PELT.
    for _ in 0..3 {
        let pen = rng.unif() * all[0].1.max(1e-9) / 2.0;
        let best = all.iter().map(|x| x.1 + pen * (x.0.len() - 1) as f64).fold(f64::INFINITY, f64::min);
        let dp = solve::penalised_dp(cost, pen, cons).unwrap();
        let obj = |s: &solve::Solution| s.total_error + pen * s.k() as f64;
        assert!(close(obj(&dp), best), "{label} pen={pen}: dp {} vs brute {best}", obj(&dp));
        if cost.split_never_hurts() {
            let p = solve::penalised_pelt(cost, pen, cons).unwrap();
            assert!(close(obj(&p), best), "{label} pen={pen}: pelt {} vs brute {best}", obj(&p));
        }
    }
    // Max total error: budgets between consecutive distinct OPT(k), so no float tie decides the answer.
    let mut opts: Vec<f64> = (1..=kmax).map(|k| table.opt(k)).filter(|v| v.is_finite()).collect();
    opts.sort_by(f64::total_cmp);
    opts.dedup_by(|a, b| close(*a, *b));
    for w in opts.windows(2) {
        let bound = 0.5 * (w[0] + w[1]);
        let want = all.iter().filter(|x| x.1 <= bound).map(|x| x.0.len() - 1).min().unwrap();
        let got = solve::max_error(cost, bound, cons).unwrap();
        assert_eq!(got.k(), want, "{label} n={n} {cons:?} bound={bound}: {} via {}", got.k(), got.method);
        assert!(got.total_error <= bound * (1.0 + 1e-12));
    }
    // L∞ bound: between distinct achievable maxima.
    let mut linfs: Vec<f64> = all.iter().map(|x| x.2).collect();
    linfs.sort_by(f64::total_cmp);
    linfs.dedup_by(|a, b| close(*a, *b));
    for _ in 0..4 {
        let i = rng.below(linfs.len());
        let bound =
            if i + 1 < linfs.len() { 0.5 * (linfs[i] + linfs[i + 1]) } else { linfs[i] * 1.01 + 1e-12 };
        let want = all.iter().filter(|x| x.2 <= bound).map(|x| x.0.len() - 1).min().unwrap();
        let got = solve::max_error_linf(cost, bound, cons).unwrap();
        assert_eq!(got.k(), want, "{label} linf bound={bound} via {}", got.method);
        let dp = solve::linf_dp(cost, bound, cons).unwrap();
        assert_eq!(dp.k(), want, "{label} linf dp");
        for s in [&got, &dp] {
            for w in s.bounds.windows(2) {
                assert!(cost.error_linf(w[0], w[1]) <= bound);
            }
        }
    }
}

fn constraint_cases(n: usize, rng: &mut Rng) -> Vec<Constraints> {
    vec![
        Constraints::default(),
        Constraints::new(2, None),
        Constraints::new(1 + rng.below(3), Some(2 + rng.below(n.max(3) - 1))),
    ]
}

#[test]
fn signal_costs_match_brute_force() {
    let mut rng = Rng::new(1);
    for trial in 0..12 {
        let n = 4 + rng.below(8);
        let ch = 1 + rng.below(3);
        let s = random_signal(&mut rng, n, ch);
        for cons in constraint_cases(n, &mut rng) {
            check_all_solvers(&L2::new(&s), cons, &mut rng, &format!("l2 #{trial}"));
            for d in 1..=3 {
                check_all_solvers(&Poly::new(&s, d).unwrap(), cons, &mut rng, &format!("poly{d} #{trial}"));
            }
        }
    }
}

#[test]
fn body_costs_match_brute_force() {
    let mut rng = Rng::new(2);
    for trial in 0..8 {
        let n = 4 + rng.below(7);
        let gaps = if trial % 2 == 0 { 0.0 } else { 0.15 };
        let m = 1 + rng.below(3);
        let t = random_body(&mut rng, n, m, 0.01, gaps);
        for cons in constraint_cases(n, &mut rng) {
            check_all_solvers(&Linear::new(&t), cons, &mut rng, &format!("linear #{trial}"));
            check_all_solvers(&Newton::new(&t), cons, &mut rng, &format!("newton #{trial}"));
            check_all_solvers(&NewtonDirect::new(&t), cons, &mut rng, &format!("newton-direct #{trial}"));
            check_all_solvers(&Translation::new(&t), cons, &mut rng, &format!("translation #{trial}"));
        }
    }
}

/// Direct O(length) l2: sum of squared deviations from the mean per channel.
fn l2_direct(s: &Signal, a: usize, b: usize) -> f64 {
    (0..s.channels)
        .map(|c| {
            let xs: Vec<f64> = (a..b).map(|f| s.data[f * s.channels + c]).collect();
            let m = xs.iter().sum::<f64>() / xs.len() as f64;
            xs.iter().map(|x| (x - m).powi(2)).sum::<f64>()
        })
        .sum()
}

/// Direct polynomial least squares via nalgebra's SVD on centred, scaled time.
fn poly_direct(s: &Signal, a: usize, b: usize, d: usize) -> f64 {
    let l = b - a;
    let d = d.min(l - 1);
    let mid = (a + b - 1) as f64 / 2.0;
    let half = ((l as f64 - 1.0) / 2.0).max(1.0);
    let x = nalgebra::DMatrix::from_fn(l, d + 1, |r, k| (((a + r) as f64 - mid) / half).powi(k as i32));
    (0..s.channels)
        .map(|c| {
            let y = nalgebra::DVector::from_fn(l, |r, _| s.data[(a + r) * s.channels + c]);
            let beta = x.clone().svd(true, true).solve(&y, 1e-14).unwrap();
            (&y - &x * beta).norm_squared()
        })
        .sum()
}

#[test]
fn l2_and_poly_match_direct_computation() {
    let mut rng = Rng::new(3);
    let s = random_signal(&mut rng, 200, 3);
    let l2 = L2::new(&s);
    let polys: Vec<Poly> = (1..=3).map(|d| Poly::new(&s, d).unwrap()).collect();
    for _ in 0..200 {
        let a = rng.below(199);
        let b = a + 1 + rng.below(200 - a);
        assert!(close(l2.error(a, b), l2_direct(&s, a, b)));
        for (d, p) in polys.iter().enumerate() {
            let want = poly_direct(&s, a, b, d + 1);
            let got = p.error(a, b);
            assert!((got - want).abs() <= 1e-8 * (1.0 + want), "poly{} [{a},{b}) {got} vs {want}", d + 1);
        }
    }
}

#[test]
fn poly_is_accurate_at_a_million_frames() {
    // A cubic trend plus small noise: far from the origin the raw power sums reach 10^24.
    let n = 1_000_000;
    let mut rng = Rng::new(4);
    let data: Vec<f64> = (0..n)
        .map(|f| {
            let t = f as f64 / n as f64;
            5.0 + 3.0 * t - 2.0 * t * t + t * t * t + 1e-3 * rng.normal()
        })
        .collect();
    let s = Signal::new(n, 1, data).unwrap();
    let p = Poly::new(&s, 3).unwrap();
    for (a, b) in
        [(999_000, 1_000_000), (999_990, 1_000_000), (500_000, 500_007), (0, 1_000_000), (10, 300_000)]
    {
        let want = poly_direct(&s, a, b, 3);
        let got = p.error(a, b);
        assert!((got - want).abs() <= 1e-6 * want, "[{a},{b}): {got} vs {want}");
    }
}

/// Direct linear-interpolation error, following the documented key-frame rule.
fn linear_direct(t: &BodyTrajectories, a: usize, b: usize) -> f64 {
    let mut total = 0.0;
    for i in 0..t.markers {
        let valid: Vec<usize> = (a..b).filter(|&f| t.get(f, i).is_some()).collect();
        let Some(&e) = valid.last() else { continue };
        let s = (0..a).rev().find(|&f| t.get(f, i).is_some()).unwrap_or(valid[0]);
        let (ps, pe) = (t.get(s, i).unwrap(), t.get(e, i).unwrap());
        for &f in &valid {
            let u = if e > s { (f as f64 - s as f64) / (e - s) as f64 } else { 0.0 };
            let q = t.get(f, i).unwrap();
            total += (0..3).map(|k| (q[k] - ps[k] - u * (pe[k] - ps[k])).powi(2)).sum::<f64>();
        }
    }
    total
}

#[test]
fn linear_matches_direct_computation_with_gaps() {
    let mut rng = Rng::new(5);
    let t = random_body(&mut rng, 300, 4, 0.005, 0.1);
    let lin = Linear::new(&t);
    for _ in 0..300 {
        let a = rng.below(299);
        let b = a + 1 + rng.below(300 - a);
        let (got, want) = (lin.error(a, b), linear_direct(&t, a, b));
        assert!((got - want).abs() <= 1e-9 * (1.0 + want), "[{a},{b}): {got} vs {want}");
    }
}

#[test]
fn newton_reconstructs_a_uniformly_accelerated_rotation_exactly() {
    // One rigid body, fixed axis, constant angular acceleration: the model holds exactly, so both the
    // direct and the fast error must vanish on any segment, and the fitted ω, τ must be the true ones.
    let (n, m) = (120, 3);
    let axis = nalgebra::Unit::new_normalize(nalgebra::Vector3::new(0.3, 1.0, -0.2));
    let pts = [[0.2, 0.1, 0.0], [-0.1, 0.3, 0.2], [0.0, -0.2, 0.25]];
    let (w0, tau) = (0.02, 0.0004);
    let mut positions = Vec::new();
    for f in 0..n {
        let th = w0 * f as f64 + 0.5 * tau * (f * f) as f64;
        let r = nalgebra::Rotation3::from_axis_angle(&axis, th);
        for p in &pts {
            positions.push((r * nalgebra::Vector3::from(*p)).into());
        }
    }
    let t = BodyTrajectories::from_positions(n, m, positions);
    let (direct, fast) = (NewtonDirect::new(&t), Newton::new(&t));
    for (a, b) in [(0, 120), (10, 50), (30, 33), (100, 120)] {
        assert!(direct.error(a, b) < 1e-18, "direct [{a},{b}) {}", direct.error(a, b));
        assert!(fast.error(a, b) < 1e-6, "fast [{a},{b}) {}", fast.error(a, b));
        let pd = direct.params(a, b);
        assert!((pd[0] - (w0 + tau * a as f64)).abs() < 1e-9 && (pd[1] - tau).abs() < 1e-9, "{pd:?}");
        let pf = fast.params(a, b);
        assert!(
            (pf[0] - pd[0]).abs() < 1e-3 * pd[0].abs() && (pf[1] - tau).abs() < 1e-3 * tau,
            "{pf:?} vs {pd:?}"
        );
        let dot = pd[2] * axis.x + pd[3] * axis.y + pd[4] * axis.z;
        assert!(dot > 1.0 - 1e-9, "axis {pd:?}");
    }
}

/// Smooth, real-like joint motion: a swinging rotation about a slowly turning axis, 1 mm noise.
pub(crate) fn smooth_body(rng: &mut Rng, n: usize, m: usize) -> BodyTrajectories {
    let markers: Vec<nalgebra::Vector3<f64>> = (0..m)
        .map(|_| nalgebra::Vector3::new(0.05 * rng.normal(), -0.1 - 0.3 * rng.unif(), 0.05 * rng.normal()))
        .collect();
    let (f1, f2, ph) = (0.004 + 0.01 * rng.unif(), 0.002 + 0.004 * rng.unif(), rng.unif() * 6.0);
    let mut positions = Vec::with_capacity(n * m);
    for f in 0..n {
        let t = f as f64;
        let axis = nalgebra::Vector3::new(1.0, 0.3 * (std::f64::consts::TAU * f2 * t).sin(), 0.2);
        let angle = 0.8 * (std::f64::consts::TAU * f1 * t + ph).sin();
        let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle);
        for p in &markers {
            let q = r * p;
            positions.push([q.x + 1e-3 * rng.normal(), q.y + 1e-3 * rng.normal(), q.z + 1e-3 * rng.normal()]);
        }
    }
    BodyTrajectories::from_positions(n, m, positions)
}

#[test]
fn newton_fast_tracks_direct_on_smooth_motion() {
    // Measures the fast formulation against the direct fit on real-like motion: per-edge relative
    // difference, and, for K = 4, 8, 16, the direct error of each one's optimal K-segmentation.
    let (n, m) = (240, 3);
    let cons = Constraints::new(3, None);
    let mut worst_gap: f64 = 0.0;
    let (mut same, mut cases) = (0, 0);
    let mut rel = Vec::new();
    for seed in 0..4 {
        let mut rng = Rng::new(60 + seed);
        let t = smooth_body(&mut rng, n, m);
        let (direct, fast) = (NewtonDirect::new(&t), Newton::new(&t));
        for _ in 0..100 {
            let a = rng.below(n - 10);
            let b = a + 5 + rng.below((n - a - 4).min(60));
            let (d, f) = (direct.error(a, b), fast.error(a, b));
            rel.push((d - f).abs() / d.max(1e-12));
        }
        let (td, tf) =
            (solve::k_link_table(&direct, 16, cons).unwrap(), solve::k_link_table(&fast, 16, cons).unwrap());
        for k in [4, 8, 16] {
            let (bd, bf) = (td.path(k).unwrap(), tf.path(k).unwrap());
            let direct_of_fast: f64 = bf.windows(2).map(|w| direct.error(w[0], w[1])).sum();
            let gap = direct_of_fast / td.opt(k) - 1.0;
            eprintln!(
                "newton seed {seed} K={k}: direct optimum {:.6e}, direct error of fast optimum {direct_of_fast:.6e} \
                 (+{:.3}%), same key frames: {}",
                td.opt(k),
                100.0 * gap,
                bd == bf
            );
            worst_gap = worst_gap.max(gap);
            same += usize::from(bd == bf);
            cases += 1;
        }
    }
    rel.sort_by(f64::total_cmp);
    let (median, p90) = (rel[rel.len() / 2], rel[rel.len() * 9 / 10]);
    eprintln!(
        "newton fast vs direct: edge rel. diff median {median:.4} p90 {p90:.4}; optimum gap worst +{:.3}%, \
         same key frames {same}/{cases}",
        100.0 * worst_gap
    );
    assert!(median < 0.05 && p90 < 0.6, "median {median}, p90 {p90}");
    assert!(worst_gap < 0.02, "fast optimum is {worst_gap} worse under the direct cost");
}

/// Searches for `a <= c < d <= b` with `linf(c, d) > linf(a, b)`: a counterexample to heredity.
fn hereditary_counterexample<C: Cost>(
    cost: &C,
    rng: &mut Rng,
    tries: usize,
) -> Option<(usize, usize, usize, usize)> {
    let n = cost.len();
    for _ in 0..tries {
        let a = rng.below(n - 1);
        let b = a + 2 + rng.below(n - a - 1);
        let c = a + rng.below(b - a);
        let d = c + 1 + rng.below(b - c);
        if cost.error_linf(c, d).powi(2) > cost.error_linf(a, b).powi(2) * (1.0 + 1e-9) + 1e-10 {
            return Some((a, b, c, d));
        }
    }
    None
}

#[test]
fn heredity_holds_where_declared() {
    let mut rng = Rng::new(7);
    let s = random_signal(&mut rng, 60, 2);
    assert_eq!(hereditary_counterexample(&L2::new(&s), &mut rng, 20_000), None);
    for d in 1..=3 {
        assert_eq!(hereditary_counterexample(&Poly::new(&s, d).unwrap(), &mut rng, 20_000), None);
    }
    let t = random_body(&mut rng, 60, 2, 0.01, 0.0);
    // Linear interpolation is not hereditary (a sub-segment's key frames move) and declares so.
    let lin = Linear::new(&t);
    assert!(hereditary_counterexample(&lin, &mut rng, 20_000).is_some());
    assert!(!lin.hereditary());
    // Neither is the Newton model (the plane and angle fits change with the window).
    assert!(hereditary_counterexample(&NewtonDirect::new(&t), &mut rng, 20_000).is_some());
    assert!(hereditary_counterexample(&Newton::new(&t), &mut rng, 20_000).is_some());
}

#[test]
fn max_error_finds_k_below_the_convex_hull() {
    // Search random inputs for a budget where the Lagrangian misses the least K; the solver must then say
    // "k-link exact" and still return the brute-force minimum (checked in check_all_solvers too).
    let mut rng = Rng::new(8);
    let mut found = 0;
    for _ in 0..300 {
        let n = 8 + rng.below(5);
        let t = random_body(&mut rng, n, 1, 0.02, 0.0);
        let cost = Linear::new(&t);
        let table = solve::k_link_table(&cost, n, Constraints::default()).unwrap();
        for k in 2..n {
            let bound = table.opt(k) * (1.0 + 1e-9);
            if bound >= table.opt(k - 1) {
                continue;
            }
            let want = (1..=n).find(|&j| table.opt(j) <= bound).unwrap();
            let got = solve::max_error(&cost, bound, Constraints::default()).unwrap();
            assert_eq!(got.k(), want);
            if got.method == "k-link exact" {
                found += 1;
            }
        }
    }
    assert!(found > 0, "no non-convex OPT(K) met: the exact fallback went untested");
}

#[test]
fn impossible_constraints_are_errors_not_panics() {
    let mut rng = Rng::new(9);
    let s = random_signal(&mut rng, 30, 1);
    let cost = L2::new(&s);
    for cons in [Constraints::new(5, Some(0)), Constraints::new(5, Some(3)), Constraints::new(40, None)] {
        assert!(solve::segments_k(&cost, 3, cons).is_err(), "{cons:?}");
        assert!(solve::penalised_dp(&cost, 1.0, cons).is_err());
        assert!(solve::penalised_pelt(&cost, 1.0, cons).is_err());
        assert!(solve::max_error(&cost, 1.0, cons).is_err());
        assert!(solve::max_error_linf(&cost, 10.0, cons).is_err());
    }
    assert!(solve::segments_k(&cost, 0, Constraints::default()).is_err());
    assert!(solve::segments_k(&cost, 31, Constraints::default()).is_err());
    assert!(solve::penalised(&cost, f64::NAN, Constraints::default()).is_err());
}

mod props {
    use super::*;
    use proptest::prelude::*;

    fn check_cover(bounds: &[usize], n: usize, cons: Constraints) -> Result<(), TestCaseError> {
        prop_assert_eq!(bounds.first(), Some(&0));
        prop_assert_eq!(bounds.last(), Some(&n));
        for w in bounds.windows(2) {
            prop_assert!(w[0] < w[1]);
            prop_assert!(cons.allows(w[1] - w[0], n), "segment {:?} breaks {:?}", w, cons);
        }
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn solvers_keep_their_promises(seed in 0u64..1_000_000, n in 20usize..120, minl in 1usize..4,
                                       maxl in 8usize..40, k in 1usize..6) {
            let mut rng = super::Rng::new(seed);
            let s = random_signal(&mut rng, n, 2);
            let cost = L2::new(&s);
            let cons = Constraints::new(minl, Some(maxl));
            let kk = k.max(n.div_ceil(maxl));
            if kk * minl <= n {
                let (sol, _) = solve::segments_k(&cost, kk, cons).unwrap();
                prop_assert_eq!(sol.k(), kk);
                check_cover(&sol.bounds, n, cons)?;
            }
            let least = solve::penalised_dp(&cost, 0.0, cons).unwrap().total_error;
            let bound = least + (cost.error(0, n) - least) * rng.unif();
            let sol = solve::max_error(&cost, bound, cons).unwrap();
            check_cover(&sol.bounds, n, cons)?;
            prop_assert!(sol.total_error <= bound);
            let lb = rng.unif() * 3.0 + 0.5;
            if let Ok(sol) = solve::max_error_linf(&cost, lb, cons) {
                check_cover(&sol.bounds, n, cons)?;
                for w in sol.bounds.windows(2) {
                    prop_assert!(cost.error_linf(w[0], w[1]) <= lb);
                }
            }
            let pen = rng.unif() * 10.0;
            let (a, b) = (solve::penalised_pelt(&cost, pen, cons).unwrap(), solve::penalised_dp(&cost, pen, cons).unwrap());
            check_cover(&a.bounds, n, cons)?;
            prop_assert!(close(a.total_error + pen * a.k() as f64, b.total_error + pen * b.k() as f64));
        }
    }
}

#[test]
fn newton_columns_equal_edge_by_edge() {
    // The lane batches must give exactly the scalar path's numbers, gaps, noise and static markers
    // included, for every column length (whole batches and tails).
    let mut rng = Rng::new(4242);
    let mut bodies = vec![smooth_body(&mut rng, 70, 3), random_body(&mut rng, 60, 2, 0.01, 0.15)];
    bodies.push(random_body(&mut rng, 50, 1, 0.0, 0.0));
    let still = BodyTrajectories::from_positions(40, 2, vec![[0.1, -0.3, 0.05]; 80]);
    bodies.push(still);
    let mut checked = 0;
    let mut ran = std::collections::BTreeSet::new();
    for t in &bodies {
        let cost = Newton::new(t);
        let n = cost.len();
        for b in 1..=n {
            for lo in [0, b / 3, b.saturating_sub(9), b - 1] {
                let k = b - lo;
                let (mut s, mut l, mut s2) = (vec![0.0; k], vec![0.0; k], vec![0.0; k]);
                cost.column_both(b, lo, &mut s, &mut l);
                cost.column(b, lo, &mut s2);
                // And every build of the lane loop this CPU runs (portable, AVX2, AVX-512F), each forced.
                let mut builds = Vec::new();
                for build in Build::ALL {
                    let (mut bs, mut bl, mut bs2) = (vec![0.0; k], vec![0.0; k], vec![0.0; k]);
                    if cost.column_build(build, b, lo, &mut bs, Some(&mut bl), None) {
                        assert!(cost.column_build(build, b, lo, &mut bs2, None, None));
                        builds.push((build, bs, bl, bs2));
                    }
                }
                assert!(builds.iter().any(|x| x.0 == Build::Portable));
                ran.extend(builds.iter().map(|x| x.0));
                for j in 0..k {
                    let (e, linf) = cost.error_both(lo + j, b);
                    assert_eq!(s[j].to_bits(), e.to_bits(), "sum, edge [{}, {b})", lo + j);
                    assert_eq!(s2[j].to_bits(), e.to_bits(), "column, edge [{}, {b})", lo + j);
                    assert_eq!(l[j].to_bits(), linf.to_bits(), "linf, edge [{}, {b})", lo + j);
                    for (build, bs, bl, bs2) in &builds {
                        assert_eq!(bs[j].to_bits(), e.to_bits(), "{build:?} sum, edge [{}, {b})", lo + j);
                        assert_eq!(bs2[j].to_bits(), e.to_bits(), "{build:?} column, edge [{}, {b})", lo + j);
                        assert_eq!(bl[j].to_bits(), linf.to_bits(), "{build:?} linf, edge [{}, {b})", lo + j);
                    }
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 10_000, "{checked}");
    eprintln!("newton columns: {checked} edges, builds {ran:?}");
}

#[test]
fn newton_lower_bound_holds_on_every_enclosing_segment() {
    // What the pruned solvers rely on: for [a, b) ⊆ [a2, b2), bound(a, b) <= error(a2, b2), for the sum
    // and for the L∞ form; on noisy, gappy, smooth and spinning bodies.
    let mut rng = Rng::new(99);
    let mut bodies = vec![
        smooth_body(&mut rng, 36, 2),
        random_body(&mut rng, 32, 3, 0.02, 0.2),
        random_body(&mut rng, 30, 1, 0.0, 0.0),
    ];
    // A body spinning many turns (large cumulative rotation) with 0.1 mm noise.
    let spin: Vec<[f64; 3]> = (0..40)
        .flat_map(|f| {
            let th = 0.7 * f as f64 + 0.002 * (f * f) as f64;
            [[0.3 * th.cos(), 0.05 + 1e-4 * rng.normal(), 0.3 * th.sin()]]
        })
        .collect();
    bodies.push(BodyTrajectories::from_positions(40, 1, spin));
    let (mut checked, mut useful) = (0usize, 0usize);
    for t in &bodies {
        let cost = Newton::new(t);
        let n = cost.len();
        for a in 0..n {
            for b in a + 1..=n {
                let (g, gl) = cost.lower_bound(a, b).unwrap();
                assert!(g >= 0.0 && gl >= 0.0);
                if g > 0.05 * cost.error(a, b) {
                    useful += 1;
                }
                for a2 in (0..=a).step_by(3) {
                    for b2 in (b..=n).step_by(3) {
                        let (e, el) = cost.error_both(a2, b2);
                        assert!(g <= e, "[{a},{b}) bound {g} > error {e} of [{a2},{b2})");
                        assert!(gl <= el, "[{a},{b}) linf bound {gl} > {el} of [{a2},{b2})");
                        checked += 1;
                    }
                }
            }
        }
    }
    assert!(checked > 30_000, "{checked}");
    eprintln!("lower bound: {checked} nested pairs, a real fraction of the error on {useful} edges");
    // Not vacuous: on a good share of the edges the bound is a real fraction of the error.
    assert!(useful > 500, "{useful}");
}

/// A cost with its lower bound and zero flag hidden: the solvers' unpruned reference.
struct Unpruned<'a, C: Cost>(&'a C);

impl<C: Cost> Cost for Unpruned<'_, C> {
    fn len(&self) -> usize {
        self.0.len()
    }
    fn error(&self, a: usize, b: usize) -> f64 {
        self.0.error(a, b)
    }
    fn error_linf(&self, a: usize, b: usize) -> f64 {
        self.0.error_linf(a, b)
    }
    fn error_both(&self, a: usize, b: usize) -> (f64, f64) {
        self.0.error_both(a, b)
    }
    fn params(&self, a: usize, b: usize) -> Vec<f64> {
        self.0.params(a, b)
    }
    fn name(&self) -> String {
        self.0.name()
    }
}

#[test]
fn pruned_solvers_give_the_unpruned_answers() {
    // The lower-bound pruning (K-link behind an upper bound, L∞ frontier, penalised bisection) and the
    // zero-cost shortcut must not change a single boundary.
    let mut rng = Rng::new(2026);
    let mut bodies = vec![
        smooth_body(&mut rng, 260, 2),
        smooth_body(&mut rng, 300, 1),
        random_body(&mut rng, 200, 2, 0.004, 0.05),
        BodyTrajectories::from_positions(120, 1, vec![[0.0, 0.2, 0.0]; 120]),
    ];
    bodies.push(random_body(&mut rng, 180, 3, 0.0, 0.0));
    let mut pruned_somewhere = false;
    for (bi, t) in bodies.iter().enumerate() {
        let cost = Newton::new(t);
        let plain = Unpruned(&cost);
        let n = cost.len();
        for cons in [Constraints::default(), Constraints::new(3, None), Constraints::new(2, Some(90))] {
            for k in [2, 7, 15] {
                match (solve::segments_k(&cost, k, cons), solve::segments_k(&plain, k, cons)) {
                    (Ok((a, _)), Ok((b, _))) => {
                        assert_eq!(a.bounds, b.bounds, "body {bi} {cons:?} K={k}");
                        assert_eq!(a.total_error.to_bits(), b.total_error.to_bits());
                    }
                    (Err(_), Err(_)) => assert!(k * cons.max(n) < n),
                    (a, b) => panic!("body {bi} K={k}: {a:?} vs {b:?}"),
                }
            }
            let whole = cost.error(0, n).max(1e-12);
            for frac in [1e-4, 1e-2, 0.2] {
                let pen = frac * whole;
                let (a, b) = (
                    solve::penalised_dp(&cost, pen, cons).unwrap(),
                    solve::penalised_dp(&plain, pen, cons).unwrap(),
                );
                assert_eq!(a.bounds, b.bounds, "body {bi} {cons:?} pen={pen}");
                let d = (frac * whole / 20.0).sqrt();
                let (a, b) = (solve::linf_dp(&cost, d, cons), solve::linf_dp(&plain, d, cons));
                match (a, b) {
                    (Ok(a), Ok(b)) => assert_eq!(a.bounds, b.bounds, "body {bi} {cons:?} linf {d}"),
                    (Err(_), Err(_)) => {}
                    (a, b) => panic!("body {bi} linf {d}: {a:?} vs {b:?}"),
                }
            }
        }
        // The bound does prune on these bodies (it is not vacuous): some long edge is provably useless.
        if let Some((g, _)) = cost.lower_bound(0, n) {
            pruned_somewhere |= g > 1e-3 * cost.error(0, n) && g > 0.0;
        }
    }
    assert!(pruned_somewhere);
}

#[test]
fn cached_band_answers_as_the_model_does() {
    // The K-link solver keeps the short edges in a band and asks the model for the rest: every column,
    // whether it lies inside the band, beyond it or across its edge, must be the model's own numbers.
    let mut rng = Rng::new(77);
    let s = random_signal(&mut rng, 60, 2);
    let cost = L2::new(&s);
    for band in [1, 7, 59, 60, 200] {
        let cached = solve::Cached::band(&cost, band).expect("a small band fits");
        for b in 1..=60usize {
            for lo in [0, b / 3, b.saturating_sub(band + 1), b.saturating_sub(band), b - 1] {
                let (mut got, mut want) = (vec![0.0; b - lo], vec![0.0; b - lo]);
                cached.column(b, lo, &mut got);
                cost.column(b, lo, &mut want);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&got), bits(&want), "band {band} b {b} lo {lo}");
                for (j, g) in got.iter().enumerate() {
                    assert_eq!(cached.error(lo + j, b).to_bits(), g.to_bits());
                }
            }
        }
    }
}

#[test]
fn newton_cut_columns_keep_every_edge_within_the_cut() {
    // `column_within`: an edge at most the threshold gets its exact cost (bit for bit), any other a
    // number above the threshold (and at most its cost). Thresholds around the edges' own costs, so that
    // both sides and the skipping of markers (several markers, one of them gappy) are exercised, on
    // every build.
    let mut rng = Rng::new(99);
    let bodies = [smooth_body(&mut rng, 90, 4), random_body(&mut rng, 80, 3, 0.01, 0.15)];
    let (mut exact, mut cut) = (0, 0);
    for t in &bodies {
        let cost = Newton::new(t);
        let n = cost.len();
        let whole = cost.error(0, n);
        for b in (2..=n).step_by(3) {
            for th in [1e-4, 1e-2, 0.03, 0.1, 0.5].map(|frac| frac * whole) {
                let lo = b / 4;
                let k = b - lo;
                for build in Build::ALL {
                    let mut out = vec![0.0; k];
                    if !cost.column_build(build, b, lo, &mut out, None, Some(th)) {
                        continue;
                    }
                    for j in 0..k {
                        let e = cost.error(lo + j, b);
                        if e <= th {
                            assert_eq!(out[j].to_bits(), e.to_bits(), "{build:?} edge [{}, {b})", lo + j);
                            exact += 1;
                        } else {
                            assert!(
                                out[j] > th && out[j] <= e,
                                "{build:?} [{}, {b}): {} vs {e}",
                                lo + j,
                                out[j]
                            );
                            cut += usize::from(out[j] != e);
                        }
                    }
                }
            }
        }
    }
    assert!(exact > 1000 && cut > 1000, "exact {exact}, cut short {cut}");
}

/// The error–K curve on a take longer than the grid: with the exact pass out of budget every entry is
/// an upper bound on the exact OPT(K), and never above the chosen segmentation's error, whose key frames
/// are off the grid (odd frames, stride 2); with it in budget every K from the first wanted exact up is
/// the exact OPT(K), and so is any other entry it marks exact. With and without length constraints.
#[test]
fn error_curve_is_exact_where_it_says_and_never_above_the_chosen_segmentation() {
    let mut rng = Rng::new(2025);
    let n = 300;
    let steps = [37, 101, 151, 203, 251];
    let data: Vec<f64> = (0..n * 2)
        .map(|i| steps.iter().filter(|&&s| i / 2 >= s).count() as f64 + 0.05 * rng.normal())
        .collect();
    let s = Signal::new(n, 2, data).unwrap();
    let cost = L2::new(&s);
    let chosen = [0, 37, 101, 151, 203, 251];
    let chosen_error: f64 =
        chosen.windows(2).map(|w| cost.error(w[0], w[1])).sum::<f64>() + cost.error(251, n);
    for cons in [Constraints::new(1, None), Constraints::new(5, Some(120))] {
        let exact = solve::k_link_table(&cost, 12, cons).unwrap().opts();
        let bound = super::curve_of(&cost, "x", &(3..=12), &chosen, cons, 0).unwrap();
        assert_eq!(bound.stride, 2);
        assert!(bound.exact.iter().all(|&e| !e), "{cons:?}: out of budget, nothing is exact");
        assert!(
            bound.opt[5] <= chosen_error * (1.0 + 1e-12),
            "{cons:?}: {} above the chosen {chosen_error}",
            bound.opt[5]
        );
        for k in 0..12 {
            assert!(bound.opt[k] >= exact[k] * (1.0 - 1e-12), "{cons:?} K={}: below the exact OPT", k + 1);
        }
        let grid = super::curve_of(&cost, "x", &(3..=12), &[], cons, 0).unwrap();
        assert!(grid.opt[5] > chosen_error * 1.5, "{cons:?}: the grid alone finds the steps");
        let full = super::curve_of(&cost, "x", &(3..=12), &chosen, cons, usize::MAX).unwrap();
        for k in 0..12 {
            assert!(full.exact[k] || k < 2, "{cons:?} K={}: not exact", k + 1);
            if full.exact[k] {
                assert!((full.opt[k] - exact[k]).abs() <= 1e-12 * (1.0 + exact[k]), "{cons:?} K={}", k + 1);
            } else {
                assert_eq!(full.opt[k], bound.opt[k]);
            }
        }
    }
}

/// The error–K curve's grid: with stride 1 it is the exact table; with a stride, every entry is the cost of
/// a real segmentation whose key frames are on the grid (brute force over the grid), hence at least the
/// exact OPT(K).
#[test]
fn strided_curve_is_the_grid_optimum_and_bounds_the_exact_one() {
    let mut rng = Rng::new(77);
    for trial in 0..6 {
        let n = 17 + rng.below(6);
        let data: Vec<f64> = (0..n * 2).map(|i| ((i / 10) as f64) + 0.3 * rng.normal()).collect();
        let s = Signal::new(n, 2, data).unwrap();
        let cost = L2::new(&s);
        let cons = Constraints::new(1, None);
        let exact = solve::k_link_table(&cost, 6, cons).unwrap().opts();
        let same = super::Keyed::new(&cost, 1, &[], cons);
        assert_eq!(solve::k_link_table(&same, 6, cons).unwrap().opts(), exact, "#{trial}");
        let stride = 2 + trial % 3;
        let grid = super::Keyed::new(&cost, stride, &[], cons);
        let opts = solve::k_link_table(&grid, 6, cons).unwrap().opts();
        // brute force over the grid's key frames: frames i·stride (and n)
        let m = grid.len();
        let mut best = [f64::INFINITY; 7];
        for mask in 0u32..(1 << (m - 1)) {
            let mut frames = vec![0];
            frames.extend((1..m).filter(|i| mask >> (i - 1) & 1 == 1).map(|i| i * stride));
            frames.push(n);
            let k = frames.len() - 1;
            if k <= 6 {
                let e: f64 = frames.windows(2).map(|w| cost.error(w[0], w[1])).sum();
                best[k] = best[k].min(e);
            }
        }
        for k in 1..=6.min(m) {
            assert!((opts[k - 1] - best[k]).abs() <= 1e-9 * (1.0 + best[k]), "#{trial} K={k}");
            assert!(opts[k - 1] >= exact[k - 1] - 1e-9, "#{trial} K={k}: grid below the exact optimum");
        }
    }
}
