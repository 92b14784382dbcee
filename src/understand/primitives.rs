//! Motion primitives (seed: "Motion Primitives and Motion Sequence"): a segment's parameter vector (any
//! dimension: angular velocity, acceleration, axis, duration, ...) quantized into a symbol, so that a body's
//! segments become its motion sequence, plus a readable label per symbol and the whole-body sequence.
//!
//! Two quantizers:
//! - [`Quantizer::Uniform`]: a step per dimension; a dimension's cell is `floor(x / step)`, and each distinct
//!   tuple of cells is one symbol, ids in order of first appearance. The representative of a symbol is its
//!   cell's centre `(cell + ½)·step`.
//! - [`Quantizer::Codebook`]: k-means with `k` centroids. Dimensions are first standardised (z-scores over
//!   the vectors given; a constant dimension is left centred, unscaled) so that no unit dominates; seeded by
//!   k-means++ from a fixed-seed SplitMix64 generator (reproducible across runs and machines); Lloyd
//!   iterations until no assignment changes (or 300 rounds). A centroid left empty is moved to the point
//!   farthest from its centroid. Symbols are the centroids, renumbered in order of first appearance; the
//!   representative is the centroid back in the original units.
//!
//! Labels come from a [`Labeller`]: given the dimension names and a representative vector it returns a
//! short string; the words are in [`vocabulary`](super::vocabulary) (e.g. `"LeftKnee swings back,
//! slowing"`); any layout can fall back to `name=value` pairs ([`generic_label`]).
//!
//! What it leaves to others: fitting the segments (`segment`), and what the symbols are used for
//! (`episodes`).

use std::collections::HashMap;

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// A motion primitive: one symbol of the motion sequence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Primitive {
    /// The symbol.
    pub symbol: u32,
    /// A short readable name.
    pub label: String,
    /// The representative parameter vector (cell centre or centroid), in the input's units.
    pub center: Vec<f64>,
    /// How many input vectors map to this symbol.
    pub count: usize,
}

/// How vectors become symbols.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Quantizer {
    /// A step per dimension (every step finite and > 0).
    Uniform {
        /// One step per dimension.
        steps: Vec<f64>,
    },
    /// Strokes along each body's main axis (`strokes`; the default), which needs the body's rotation
    /// path and is applied by the analysis. Given bare vectors (a model without one), it is the
    /// codebook of [`STROKES_FALLBACK_K`] centroids.
    Strokes,
    /// A k-means codebook of `k` centroids on standardised dimensions.
    Codebook {
        /// Number of centroids (at most the number of distinct vectors is used).
        k: usize,
        /// Seed of the SplitMix64 generator behind k-means++.
        seed: u64,
    },
}

/// The codebook size that [`Quantizer::Strokes`] falls back to on bare vectors.
pub const STROKES_FALLBACK_K: usize = 8;

/// Vectors quantized: one symbol per vector, and the primitives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Quantized {
    /// `symbols[i]` is the symbol of vector `i`.
    pub symbols: Vec<u32>,
    /// `primitives[s]` describes symbol `s`.
    pub primitives: Vec<Primitive>,
}

/// Names a primitive from the dimension names and its representative vector.
pub trait Labeller {
    /// A short label.
    fn label(&self, names: &[&str], values: &[f64]) -> String;
}

impl<F: Fn(&[&str], &[f64]) -> String> Labeller for F {
    fn label(&self, names: &[&str], values: &[f64]) -> String {
        self(names, values)
    }
}

/// `name=value` pairs (3 significant digits), for any layout.
pub fn generic_label(names: &[&str], values: &[f64]) -> String {
    values
        .iter()
        .enumerate()
        .map(|(i, v)| format!("{}={:.3}", names.get(i).copied().unwrap_or("x"), v))
        .collect::<Vec<_>>()
        .join(" ")
}

/// SplitMix64 (Steele, Lea & Flood 2014): a tiny, fast, reproducible generator; enough for seeding k-means.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn check(vectors: &[Vec<f64>]) -> Result<usize> {
    let dim = vectors.first().map_or(0, Vec::len);
    for (i, v) in vectors.iter().enumerate() {
        if v.len() != dim {
            return Err(Error::Invalid(format!(
                "primitives: vector {i} has {} dimensions, vector 0 has {dim}",
                v.len()
            )));
        }
        if let Some(j) = v.iter().position(|x| !x.is_finite()) {
            return Err(Error::Invalid(format!("primitives: vector {i}, dimension {j} is not finite")));
        }
    }
    Ok(dim)
}

/// Quantizes parameter vectors (all of one dimension, finite) into symbols and labels them.
pub fn quantize(
    vectors: &[Vec<f64>],
    quantizer: &Quantizer,
    names: &[&str],
    labeller: &dyn Labeller,
) -> Result<Quantized> {
    let dim = check(vectors)?;
    let (symbols, centers) = match quantizer {
        Quantizer::Uniform { steps } => uniform(vectors, steps, dim)?,
        Quantizer::Codebook { k, seed } => kmeans(vectors, *k, *seed, dim)?,
        Quantizer::Strokes => kmeans(vectors, STROKES_FALLBACK_K, 1, dim)?,
    };
    let mut counts = vec![0usize; centers.len()];
    for &s in &symbols {
        if let Some(c) = counts.get_mut(s as usize) {
            *c += 1;
        }
    }
    let primitives = centers
        .into_iter()
        .zip(counts)
        .enumerate()
        .map(|(s, (center, count))| Primitive {
            symbol: s as u32,
            label: labeller.label(names, &center),
            center,
            count,
        })
        .collect();
    Ok(Quantized { symbols, primitives })
}

type Symbols = (Vec<u32>, Vec<Vec<f64>>);

fn uniform(vectors: &[Vec<f64>], steps: &[f64], dim: usize) -> Result<Symbols> {
    if !vectors.is_empty() && steps.len() != dim {
        return Err(Error::Invalid(format!("primitives: {} steps for {dim} dimensions", steps.len())));
    }
    if let Some(s) = steps.iter().find(|s| !(s.is_finite() && **s > 0.0)) {
        return Err(Error::Invalid(format!("primitives: step {s} is not a positive number")));
    }
    let mut ids: HashMap<Vec<i64>, u32> = HashMap::new();
    let mut centers = Vec::new();
    let mut symbols = Vec::with_capacity(vectors.len());
    for v in vectors {
        // Cells beyond i64 saturate (`as` casts of huge floats clamp), which only merges absurd values.
        let cell: Vec<i64> = v.iter().zip(steps).map(|(x, s)| (x / s).floor() as i64).collect();
        let next = ids.len() as u32;
        let id = *ids.entry(cell.clone()).or_insert_with(|| {
            centers.push(cell.iter().zip(steps).map(|(&c, s)| (c as f64 + 0.5) * s).collect());
            next
        });
        symbols.push(id);
    }
    Ok((symbols, centers))
}

fn distance2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

fn nearest(point: &[f64], centroids: &[Vec<f64>]) -> (usize, f64) {
    let mut best = (0, f64::INFINITY);
    for (c, centroid) in centroids.iter().enumerate() {
        let d = distance2(point, centroid);
        if d < best.1 {
            best = (c, d);
        }
    }
    best
}

fn kmeans(vectors: &[Vec<f64>], k: usize, seed: u64, dim: usize) -> Result<Symbols> {
    if k == 0 {
        return Err(Error::Invalid("primitives: a codebook needs at least one centroid".into()));
    }
    let n = vectors.len();
    if n == 0 {
        return Ok((Vec::new(), Vec::new()));
    }
    // Standardise each dimension.
    let mean: Vec<f64> = (0..dim).map(|j| vectors.iter().map(|v| v[j]).sum::<f64>() / n as f64).collect();
    let scale: Vec<f64> = (0..dim)
        .map(|j| {
            let var = vectors.iter().map(|v| (v[j] - mean[j]).powi(2)).sum::<f64>() / n as f64;
            if var > 0.0 { var.sqrt() } else { 1.0 }
        })
        .collect();
    let points: Vec<Vec<f64>> =
        vectors.iter().map(|v| (0..dim).map(|j| (v[j] - mean[j]) / scale[j]).collect()).collect();
    let mut distinct = points.clone();
    distinct.sort_by(|a, b| {
        a.iter().zip(b).map(|(x, y)| x.total_cmp(y)).find(|o| o.is_ne()).unwrap_or(std::cmp::Ordering::Equal)
    });
    distinct.dedup();
    let k = k.min(distinct.len());
    // k-means++ seeding.
    let mut rng = SplitMix64::new(seed);
    let first = (rng.next_u64() % n as u64) as usize;
    let mut centroids = vec![points[first].clone()];
    let mut d2: Vec<f64> = points.iter().map(|p| distance2(p, &centroids[0])).collect();
    while centroids.len() < k {
        let total: f64 = d2.iter().sum();
        let pick = if total > 0.0 {
            let mut target = rng.next_f64() * total;
            let mut chosen = n - 1;
            for (i, &d) in d2.iter().enumerate() {
                if target < d {
                    chosen = i;
                    break;
                }
                target -= d;
            }
            // Floating round-off can land on a zero-weight point; take the farthest instead.
            if d2[chosen] > 0.0 { chosen } else { farthest(&d2) }
        } else {
            break;
        };
        centroids.push(points[pick].clone());
        for (i, p) in points.iter().enumerate() {
            d2[i] = d2[i].min(distance2(p, &points[pick]));
        }
    }
    // Lloyd iterations.
    let mut assign = vec![usize::MAX; n];
    for _round in 0..300 {
        let mut changed = false;
        for (i, p) in points.iter().enumerate() {
            let (c, _) = nearest(p, &centroids);
            if assign[i] != c {
                assign[i] = c;
                changed = true;
            }
        }
        if !changed {
            break;
        }
        let mut sums = vec![vec![0.0; dim]; centroids.len()];
        let mut counts = vec![0usize; centroids.len()];
        for (p, &c) in points.iter().zip(&assign) {
            counts[c] += 1;
            for (s, x) in sums[c].iter_mut().zip(p) {
                *s += x;
            }
        }
        for c in 0..centroids.len() {
            if counts[c] > 0 {
                centroids[c] = sums[c].iter().map(|s| s / counts[c] as f64).collect();
            } else {
                let far: Vec<f64> =
                    points.iter().zip(&assign).map(|(p, &a)| distance2(p, &centroids[a])).collect();
                centroids[c] = points[farthest(&far)].clone();
            }
        }
    }
    // Renumber in order of first appearance; drop centroids nobody uses.
    let mut renumber = vec![u32::MAX; centroids.len()];
    let mut centers = Vec::new();
    let mut symbols = Vec::with_capacity(n);
    for &c in &assign {
        if renumber[c] == u32::MAX {
            renumber[c] = centers.len() as u32;
            centers.push((0..dim).map(|j| centroids[c][j] * scale[j] + mean[j]).collect());
        }
        symbols.push(renumber[c]);
    }
    Ok((symbols, centers))
}

fn farthest(d: &[f64]) -> usize {
    d.iter().enumerate().fold((0, f64::NEG_INFINITY), |b, (i, &x)| if x > b.1 { (i, x) } else { b }).0
}

/// Symbol of a new vector against a codebook's (or cells') representatives: the nearest representative,
/// in the representatives' own units (no standardisation). `None` for an empty set.
pub fn nearest_symbol(primitives: &[Primitive], vector: &[f64]) -> Option<u32> {
    let centers: Vec<Vec<f64>> = primitives.iter().map(|p| p.center.clone()).collect();
    if centers.is_empty() {
        return None;
    }
    primitives.get(nearest(vector, &centers).0).map(|p| p.symbol)
}

/// The whole-body motion sequence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WholeBody {
    /// Frame intervals `[start, end)` cut by the union of all bodies' key frames.
    pub intervals: Vec<(usize, usize)>,
    /// One whole-body symbol per interval (ids in order of first appearance).
    pub symbols: Vec<u32>,
    /// `tuples[s]`: the per-body primitives of whole-body symbol `s`.
    pub tuples: Vec<Vec<u32>>,
}

/// The whole-body sequence: the union of all bodies' key frames cuts the take into intervals; each
/// interval's tuple of per-body primitives (the primitive of the segment that covers it, per body) is one
/// whole-body symbol.
///
/// `body_key_frames[b]` are body `b`'s segment starts (sorted, starting at 0), `body_symbols[b]` its
/// primitive per segment (same length); `frames` the take's length. Key frames at or past `frames` are
/// ignored.
pub fn whole_body(
    body_key_frames: &[Vec<usize>],
    body_symbols: &[Vec<u32>],
    frames: usize,
) -> Result<WholeBody> {
    if body_key_frames.len() != body_symbols.len() {
        return Err(Error::Invalid(format!(
            "whole body: {} key-frame lists for {} symbol lists",
            body_key_frames.len(),
            body_symbols.len()
        )));
    }
    for (b, (keys, syms)) in body_key_frames.iter().zip(body_symbols).enumerate() {
        if keys.len() != syms.len() {
            return Err(Error::Invalid(format!(
                "whole body: body {b} has {} segments but {} symbols",
                keys.len(),
                syms.len()
            )));
        }
        if keys.first() != Some(&0) && frames > 0 {
            return Err(Error::Invalid(format!("whole body: body {b}'s first segment does not start at 0")));
        }
        if keys.windows(2).any(|w| w[0] >= w[1]) {
            return Err(Error::Invalid(format!("whole body: body {b}'s key frames are not increasing")));
        }
    }
    let mut starts: Vec<usize> = body_key_frames.iter().flatten().copied().filter(|&k| k < frames).collect();
    starts.push(0);
    starts.sort_unstable();
    starts.dedup();
    if frames == 0 {
        starts.clear();
    }
    let mut ids: HashMap<Vec<u32>, u32> = HashMap::new();
    let (mut intervals, mut symbols, mut tuples) = (Vec::new(), Vec::new(), Vec::new());
    let mut cursor = vec![0usize; body_key_frames.len()];
    for (i, &start) in starts.iter().enumerate() {
        let end = starts.get(i + 1).copied().unwrap_or(frames);
        let tuple: Vec<u32> = body_key_frames
            .iter()
            .zip(body_symbols)
            .zip(cursor.iter_mut())
            .map(|((keys, syms), at)| {
                while keys.get(*at + 1).is_some_and(|&k| k <= start) {
                    *at += 1;
                }
                syms.get(*at).copied().unwrap_or(u32::MAX)
            })
            .collect();
        let next = ids.len() as u32;
        let id = *ids.entry(tuple.clone()).or_insert_with(|| {
            tuples.push(tuple);
            next
        });
        intervals.push((start, end));
        symbols.push(id);
    }
    Ok(WholeBody { intervals, symbols, tuples })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plain(_: &[&str], v: &[f64]) -> String {
        format!("{v:?}")
    }

    #[test]
    fn uniform_cells_interned_in_order_of_first_appearance() {
        let v = vec![vec![0.5, -0.1], vec![1.7, 0.2], vec![0.9, -0.4], vec![-0.2, 0.0], vec![1.2, 0.9]];
        let q = quantize(&v, &Quantizer::Uniform { steps: vec![1.0, 0.5] }, &["a", "b"], &plain).expect("ok");
        // cells: (0,-1) (1,0) (0,-1) (-1,0) (1,1)
        assert_eq!(q.symbols, vec![0, 1, 0, 2, 3]);
        assert_eq!(q.primitives[0].center, vec![0.5, -0.25]);
        assert_eq!(q.primitives[2].center, vec![-0.5, 0.25]);
        assert_eq!(q.primitives.iter().map(|p| p.count).collect::<Vec<_>>(), vec![2, 1, 1, 1]);
    }

    #[test]
    fn uniform_rejects_bad_requests() {
        let v = vec![vec![1.0, 2.0]];
        for steps in [vec![1.0], vec![1.0, 0.0], vec![1.0, f64::NAN], vec![-1.0, 1.0]] {
            assert!(quantize(&v, &Quantizer::Uniform { steps }, &[], &plain).is_err());
        }
        assert!(
            quantize(&[vec![1.0], vec![1.0, 2.0]], &Quantizer::Codebook { k: 2, seed: 1 }, &[], &plain)
                .is_err()
        );
        assert!(
            quantize(&[vec![f64::INFINITY]], &Quantizer::Codebook { k: 1, seed: 1 }, &[], &plain).is_err()
        );
        assert!(quantize(&v, &Quantizer::Codebook { k: 0, seed: 1 }, &[], &plain).is_err());
    }

    /// Three well separated clusters in two dimensions of very different units.
    fn clusters() -> (Vec<Vec<f64>>, Vec<usize>) {
        let centres = [(0.0, 0.0), (10.0, 0.0), (5.0, 8.0)];
        let mut rng = SplitMix64::new(99);
        let (mut v, mut truth) = (Vec::new(), Vec::new());
        for i in 0..90 {
            let c = i % 3;
            let (x, y) = centres[c];
            v.push(vec![x + rng.next_f64() - 0.5, 1000.0 * (y + rng.next_f64() - 0.5)]);
            truth.push(c);
        }
        (v, truth)
    }

    #[test]
    fn kmeans_finds_known_clusters_and_is_reproducible() {
        let (v, truth) = clusters();
        let q = quantize(&v, &Quantizer::Codebook { k: 3, seed: 7 }, &["x", "y"], &plain).expect("ok");
        assert_eq!(q.primitives.len(), 3);
        // Same true cluster ⇔ same symbol.
        for i in 0..v.len() {
            for j in 0..v.len() {
                assert_eq!(truth[i] == truth[j], q.symbols[i] == q.symbols[j], "{i} {j}");
            }
        }
        // Centroids near the true centres, in the original units.
        let c = &q.primitives[q.symbols[2] as usize].center;
        assert!((c[0] - 5.0).abs() < 0.3 && (c[1] - 8000.0).abs() < 300.0, "{c:?}");
        let again = quantize(&v, &Quantizer::Codebook { k: 3, seed: 7 }, &["x", "y"], &plain).expect("ok");
        assert_eq!(q, again);
        for seed in 0..10 {
            let other = quantize(&v, &Quantizer::Codebook { k: 3, seed }, &[], &plain).expect("ok");
            assert_eq!(other.symbols, q.symbols, "ids follow first appearance, so any good seed agrees");
        }
        assert_eq!(nearest_symbol(&q.primitives, &[10.1, 50.0]), Some(q.symbols[1]));
    }

    #[test]
    fn kmeans_with_more_centroids_than_points() {
        let v = vec![vec![1.0], vec![1.0], vec![2.0]];
        let q = quantize(&v, &Quantizer::Codebook { k: 10, seed: 3 }, &[], &plain).expect("ok");
        assert_eq!(q.symbols, vec![0, 0, 1]);
        assert!(
            quantize(&[], &Quantizer::Codebook { k: 2, seed: 3 }, &[], &plain)
                .expect("ok")
                .symbols
                .is_empty()
        );
    }

    #[test]
    fn whole_body_intervals_from_the_union_of_key_frames() {
        // Body 0: segments at 0, 4 (symbols 7, 8); body 1: at 0, 2, 6 (symbols 1, 2, 1); 10 frames.
        let w = whole_body(&[vec![0, 4], vec![0, 2, 6]], &[vec![7, 8], vec![1, 2, 1]], 10).expect("ok");
        assert_eq!(w.intervals, vec![(0, 2), (2, 4), (4, 6), (6, 10)]);
        // tuples: (7,1) (7,2) (8,2) (8,1)
        assert_eq!(w.tuples, vec![vec![7, 1], vec![7, 2], vec![8, 2], vec![8, 1]]);
        assert_eq!(w.symbols, vec![0, 1, 2, 3]);
        // A repeated tuple shares its symbol; key frames past the take are ignored.
        let r = whole_body(&[vec![0, 3, 6, 12]], &[vec![5, 6, 5, 9]], 9).expect("ok");
        assert_eq!(r.intervals, vec![(0, 3), (3, 6), (6, 9)]);
        assert_eq!(r.symbols, vec![0, 1, 0]);
        assert!(whole_body(&[vec![0, 2]], &[vec![1]], 5).is_err());
        assert!(whole_body(&[vec![1]], &[vec![1]], 5).is_err());
        assert!(whole_body(&[vec![0, 3, 3]], &[vec![1, 2, 3]], 5).is_err());
        assert!(whole_body(&[vec![0]], &[], 5).is_err());
        assert!(whole_body(&[], &[], 0).expect("ok").intervals.is_empty());
    }
}
