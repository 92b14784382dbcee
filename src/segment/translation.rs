//! The translational twin of the seed's dynamic model: within a segment each point moves with constant
//! acceleration, `p(n) = p₀ + v·t + ½·α·t²`, `t = n - a`, fitted per point and coordinate by least squares;
//! the error is the sum of squared distances between the samples and the fit (eq. 1–2, metres²), and a
//! point's L∞ error is the root of its own sum (eq. 5, metres). It models where a body goes: a skeleton's
//! root, a marker cluster's centroid, a lone marker in the world.
//!
//! O(1) per edge after O(N) preparation, like the rotational model: per point, prefix sums over its valid
//! samples of `nᵏ` (k = 0..4, exact in integers), `p, n·p, n²·p` and `|p|²` (double-double, positions
//! centred on the point's whole-take mean). A segment's moments are shifted to its start exactly (integers)
//! or in double-double, and the normal equations are solved in the centred, scaled basis `u = t/L`, whose
//! Gram matrix (formed from exact integer sums) is well conditioned.
//!
//! Gaps: a missing sample leaves the fit. A point with at most 3 valid samples in a segment is fitted
//! exactly (error 0). Growing a segment never lowers a least-squares error, so the error is its own lower
//! bound and the cost is hereditary: the solvers prune with it exactly.
//!
//! Parameters ([`Cost::params`]): `[vx, vy, vz, ax, ay, az]`, the velocity at the segment's start
//! (metres/frame) and the acceleration (metres/frame²), averaged over the points, then per point its
//! position at the start `[x, y, z]` (metres).
//!
//! What it leaves to others: which points a body has and in which frame (`crate::bodies`), the solvers.

use super::cost::Cost;
use super::signal::dd::Dd;
use crate::bodies::BodyTrajectories;

/// Prefix sums of one point at one boundary.
#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    /// `Σ nᵏ`, k = 0..4, over valid frames.
    t: [i128; 5],
    /// `Σ nʲ p_c`, j = 0..2, per coordinate c.
    p: [[Dd; 3]; 3],
    /// `Σ |p|²`.
    q: Dd,
}

/// Constant-acceleration cost for the points of one body.
#[derive(Debug, Clone)]
pub struct Translation {
    n: usize,
    m: usize,
    /// `[(n + 1) * m]`.
    sums: Vec<Sums>,
    /// Per point: its whole-take mean (positions are centred on it).
    mean: Vec<[f64; 3]>,
    still: bool,
}

/// One point's fit on one segment.
struct Fit {
    sse: f64,
    /// Coefficients in `t` per coordinate: constant (absolute), velocity, half the acceleration.
    coef: [[f64; 3]; 3],
    samples: i128,
}

impl Translation {
    /// Prepares the prefix sums for one body's points.
    pub fn new(t: &BodyTrajectories) -> Translation {
        let (n, m) = (t.frames, t.markers);
        let mut mean = vec![[0.0; 3]; m];
        let mut count = vec![0usize; m];
        for f in 0..n {
            for (i, (mu, c)) in mean.iter_mut().zip(count.iter_mut()).enumerate() {
                if let Some(p) = t.get(f, i) {
                    *c += 1;
                    for k in 0..3 {
                        mu[k] += p[k];
                    }
                }
            }
        }
        for (mu, &c) in mean.iter_mut().zip(&count) {
            if c > 0 {
                mu.iter_mut().for_each(|v| *v /= c as f64);
            }
        }
        let mut still = true;
        let mut first: Vec<Option<[f64; 3]>> = vec![None; m];
        let mut sums = vec![Sums::default(); (n + 1) * m];
        for f in 0..n {
            let nf = f as i128;
            let powers = [1, nf, nf * nf, nf * nf * nf, nf * nf * nf * nf];
            for i in 0..m {
                let mut s = sums[f * m + i];
                if let Some(p) = t.get(f, i) {
                    let p0 = *first[i].get_or_insert(p);
                    if (0..3).any(|k| (p[k] - p0[k]).abs() > super::newton::STILL) {
                        still = false;
                    }
                    for k in 0..5 {
                        s.t[k] += powers[k];
                    }
                    let x = [p[0] - mean[i][0], p[1] - mean[i][1], p[2] - mean[i][2]];
                    for c in 0..3 {
                        let v = Dd::from(x[c]);
                        s.p[0][c] = s.p[0][c].add(v);
                        s.p[1][c] = s.p[1][c].add(v.mul_f(f as f64));
                        s.p[2][c] = s.p[2][c].add(v.mul_f(f as f64).mul_f(f as f64));
                        s.q = s.q.add(v.mul_f(x[c]));
                    }
                }
                sums[(f + 1) * m + i] = s;
            }
        }
        Translation { n, m, sums, mean, still }
    }

    fn fit(&self, a: usize, b: usize, i: usize) -> Fit {
        let (lo, hi) = (&self.sums[a * self.m + i], &self.sums[b * self.m + i]);
        let mut t = [0i128; 5];
        for k in 0..5 {
            t[k] = hi.t[k] - lo.t[k];
        }
        let c0 = t[0];
        let mut coef = [[0.0; 3]; 3];
        coef[0] = self.mean[i];
        if c0 == 0 {
            return Fit { sse: 0.0, coef, samples: 0 };
        }
        // Time moments about the segment start, exact: S_k = Σ (n - a)^k.
        let aa = a as i128;
        let s1 = t[1] - aa * t[0];
        let s2 = t[2] - 2 * aa * t[1] + aa * aa * t[0];
        let s3 = t[3] - 3 * aa * t[2] + 3 * aa * aa * t[1] - aa * aa * aa * t[0];
        let s4 =
            t[4] - 4 * aa * t[3] + 6 * aa * aa * t[2] - 4 * aa * aa * aa * t[1] + aa * aa * aa * aa * t[0];
        let mut h = [[Dd::ZERO; 3]; 3];
        let na = Dd::from(-(a as f64));
        for c in 0..3 {
            let p0 = hi.p[0][c].sub(lo.p[0][c]);
            let p1 = hi.p[1][c].sub(lo.p[1][c]);
            let p2 = hi.p[2][c].sub(lo.p[2][c]);
            h[0][c] = p0;
            h[1][c] = p1.add(p0.mul(na));
            h[2][c] = p2.add(p1.mul(na).mul_f(2.0)).add(p0.mul(na).mul(na));
        }
        let q = hi.q.sub(lo.q);
        let cf = c0 as f64;
        let means: [f64; 3] = [0, 1, 2].map(|c| h[0][c].to_f64() / cf);
        let mut cxx = q;
        for c in 0..3 {
            cxx = cxx.sub(h[0][c].mul_f(means[c]));
        }
        for c in 0..3 {
            coef[0][c] += means[c];
        }
        let exact = c0 <= 3;
        let len = (b - a) as f64;
        // Centred, scaled basis g1 = u - ū, g2 = u² - mean(u²), u = t / L; Gram entries from exact integers.
        let num = |x: i128, y: i128, z: i128, w: i128| -> f64 {
            match (x.checked_mul(y), z.checked_mul(w)) {
                (Some(p), Some(r)) => (p - r) as f64,
                _ => x as f64 * y as f64 - z as f64 * w as f64,
            }
        };
        let m11 = num(c0, s2, s1, s1) / (cf * len * len);
        let m12 = num(c0, s3, s1, s2) / (cf * len * len * len);
        let m22 = num(c0, s4, s2, s2) / (cf * len * len * len * len);
        let ubar = s1 as f64 / (cf * len);
        let u2bar = s2 as f64 / (cf * len * len);
        let det = m11 * m22 - m12 * m12;
        let mut fitted = 0.0;
        for c in 0..3 {
            let r1 = h[1][c].mul_f(1.0 / len).sub(h[0][c].mul_f(ubar)).to_f64();
            let r2 = h[2][c].mul_f(1.0 / (len * len)).sub(h[0][c].mul_f(u2bar)).to_f64();
            let (b1, b2) = if det > 1e-12 * m11 * m22 && det > 0.0 {
                ((m22 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det)
            } else if m11 > 0.0 {
                (r1 / m11, 0.0)
            } else {
                (0.0, 0.0)
            };
            fitted += b1 * r1 + b2 * r2;
            // back to t: p = mean + b1 (t/L - ū) + b2 (t²/L² - mean u²)
            coef[0][c] -= b1 * ubar + b2 * u2bar;
            coef[1][c] = b1 / len;
            coef[2][c] = b2 / (len * len);
        }
        let sse = if exact { 0.0 } else { (cxx.to_f64() - fitted).max(0.0) };
        Fit { sse, coef, samples: c0 }
    }
}

impl Cost for Translation {
    fn len(&self) -> usize {
        self.n
    }

    fn error(&self, a: usize, b: usize) -> f64 {
        (0..self.m).map(|i| self.fit(a, b, i).sse).sum()
    }

    fn error_linf(&self, a: usize, b: usize) -> f64 {
        (0..self.m).map(|i| self.fit(a, b, i).sse.sqrt()).fold(0.0, f64::max)
    }

    fn error_both(&self, a: usize, b: usize) -> (f64, f64) {
        let (mut sum, mut linf) = (0.0, 0.0f64);
        for i in 0..self.m {
            let e = self.fit(a, b, i).sse;
            sum += e;
            linf = linf.max(e.sqrt());
        }
        (sum, linf)
    }

    fn is_zero(&self) -> bool {
        self.still
    }

    /// Growing a segment adds samples to every point's least-squares fit, which never lowers its error:
    /// the error itself (less a rounding margin) is the bound.
    fn lower_bound(&self, a: usize, b: usize) -> Option<(f64, f64)> {
        let (s, l) = self.error_both(a, b);
        Some((s * (1.0 - 1e-9) - 1e-18, l * (1.0 - 1e-9) - 1e-18))
    }

    fn params(&self, a: usize, b: usize) -> Vec<f64> {
        let fits: Vec<Fit> = (0..self.m).map(|i| self.fit(a, b, i)).collect();
        let used: Vec<&Fit> = fits.iter().filter(|f| f.samples >= 3).collect();
        let mut out = vec![0.0; 6];
        for f in &used {
            for c in 0..3 {
                out[c] += f.coef[1][c] / used.len() as f64;
                out[3 + c] += 2.0 * f.coef[2][c] / used.len() as f64;
            }
        }
        for f in &fits {
            out.extend_from_slice(&f.coef[0]);
        }
        out
    }

    fn name(&self) -> String {
        "translation".into()
    }

    fn hereditary(&self) -> bool {
        true
    }

    fn split_never_hurts(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::segment::tests::Rng;

    /// The direct fit: least squares of a quadratic in t per coordinate over the valid samples.
    fn direct(t: &BodyTrajectories, a: usize, b: usize, i: usize) -> f64 {
        let pts: Vec<(f64, [f64; 3])> =
            (a..b).filter_map(|f| t.get(f, i).map(|p| ((f - a) as f64, p))).collect();
        if pts.len() <= 3 {
            return 0.0;
        }
        let mut sse = 0.0;
        for c in 0..3 {
            let x = nalgebra::DMatrix::from_fn(pts.len(), 3, |r, k| pts[r].0.powi(k as i32));
            let y = nalgebra::DVector::from_fn(pts.len(), |r, _| pts[r].1[c]);
            let beta = (x.transpose() * &x).lu().solve(&(x.transpose() * &y)).unwrap();
            sse += (&x * beta - y).norm_squared();
        }
        sse
    }

    fn random_path(rng: &mut Rng, n: usize, m: usize, gaps: f64, offset: f64) -> BodyTrajectories {
        let mut positions = Vec::new();
        let mut valid = Vec::new();
        let mut p = vec![[offset, 1.0, -offset]; m];
        let mut v = [0.01, 0.0, 0.02];
        let mut acc = [0.0; 3];
        for _ in 0..n {
            if rng.unif() < 0.2 {
                acc = [0.002 * rng.normal(), 0.002 * rng.normal(), 0.002 * rng.normal()];
            }
            for k in 0..3 {
                v[k] += acc[k];
            }
            for q in p.iter_mut() {
                for k in 0..3 {
                    q[k] += v[k];
                }
                let missing = rng.unif() < gaps;
                valid.push(!missing);
                positions.push(if missing {
                    [f64::NAN; 3]
                } else {
                    [q[0] + 0.003 * rng.normal(), q[1] + 0.003 * rng.normal(), q[2] + 0.003 * rng.normal()]
                });
            }
        }
        BodyTrajectories { frames: n, markers: m, positions, valid }
    }

    #[test]
    fn matches_the_direct_fit_with_gaps_and_far_from_the_origin() {
        let mut rng = Rng::new(7);
        for trial in 0..6 {
            let n = 20 + rng.below(40);
            let m = 1 + rng.below(3);
            let t = random_path(&mut rng, n, m, 0.15 * (trial % 2) as f64, 100.0 * trial as f64);
            let cost = Translation::new(&t);
            for _ in 0..60 {
                let a = rng.below(n - 1);
                let b = a + 1 + rng.below(n - a);
                let want: f64 = (0..t.markers).map(|i| direct(&t, a, b, i)).sum();
                let got = cost.error(a, b);
                assert!(
                    (got - want).abs() <= 1e-9 * (1.0 + want),
                    "trial {trial} [{a},{b}): {got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn a_constant_acceleration_path_is_fitted_exactly_with_its_parameters() {
        let n = 50;
        let p0 = [1.0, 2.0, 3.0];
        let v = [0.01, -0.02, 0.005];
        let acc = [0.001, 0.0, -0.0004];
        let positions: Vec<[f64; 3]> = (0..n)
            .map(|f| {
                let t = f as f64;
                [0, 1, 2].map(|k| p0[k] + v[k] * t + 0.5 * acc[k] * t * t)
            })
            .collect();
        let t = BodyTrajectories::from_positions(n, 1, positions);
        let cost = Translation::new(&t);
        assert!(cost.error(0, n) < 1e-12, "{}", cost.error(0, n));
        let params = cost.params(0, n);
        for k in 0..3 {
            assert!((params[k] - v[k]).abs() < 1e-12, "v {k}: {}", params[k]);
            assert!((params[3 + k] - acc[k]).abs() < 1e-12, "a {k}: {}", params[3 + k]);
            assert!((params[6 + k] - p0[k]).abs() < 1e-9, "p0 {k}: {}", params[6 + k]);
        }
        // a kink in the acceleration costs something
        let mut moved = t.clone();
        for f in 25..n {
            moved.positions[f][1] += 0.0005 * ((f - 25) as f64).powi(2);
        }
        let cost = Translation::new(&moved);
        assert!(cost.error(0, n) > 1e-6);
        assert!(cost.error(0, 26) < 1e-12 && cost.error(25, n) < 1e-12);
    }
}
