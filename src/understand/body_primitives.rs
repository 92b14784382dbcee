//! A body's primitives: its segments' parameter vectors (in the layout of the body's model), and the
//! quantizers that need the analysis's context: strokes (one symbol per direction the body turns along
//! its main axis, `strokes`), the words of a translation's labels, or a class of labels; with the labels
//! of models without words of their own.
//!
//! What it leaves to others: the quantizers themselves (`primitives`: uniform steps, k-means), the
//! strokes' geometry (`strokes`), the words (`vocabulary`), and the levels above (`whole_body`).

use crate::understand::primitives::{self, Labeller, Quantizer};
use crate::understand::strokes;
use crate::understand::vocabulary::{self, RotationLabeller};

/// The parameter layout of a body's model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// The seed's dynamic model (newton, or its direct fit): ω, τ, axis, then per marker θ₀ and radius.
    Newton,
    /// Where a point goes: v and α.
    Translation,
    /// Linear interpolation: per marker velocity.
    Linear,
    /// Any other (signals): the mean parameter.
    Other,
}

/// The primitive parameter vector of a segment and the names of its dimensions.
///
/// newton: `omega` (rad/frame at the segment's start), `tau` (rad/frame²), the rotation axis, `duration`
/// (frames), with the sign made canonical: the plane fit's axis has no preferred sign, so (ω, τ, axis) and
/// (−ω, −τ, −axis) are the same motion; the one whose mean angular velocity ω + ½τd is ≥ 0 is kept.
/// Other models: their parameters averaged over markers/channels per coordinate, then `duration`.
pub fn primitive_vector(model: Layout, params: &[f64], duration: usize) -> (Vec<f64>, Vec<&'static str>) {
    let d = duration as f64;
    match model {
        Layout::Newton if params.len() >= 5 => {
            let (mut w, mut tau) = (params[0], params[1]);
            let mut axis = [params[2], params[3], params[4]];
            if w + 0.5 * tau * d < 0.0 {
                w = -w;
                tau = -tau;
                axis = axis.map(|a| -a);
            }
            (
                vec![w, tau, axis[0], axis[1], axis[2], d],
                vec!["omega", "tau", "axis_x", "axis_y", "axis_z", "duration"],
            )
        }
        Layout::Translation if params.len() >= 6 => (
            vec![params[0], params[1], params[2], params[3], params[4], params[5], d],
            vec!["vx", "vy", "vz", "ax", "ay", "az", "duration"],
        ),
        Layout::Linear => {
            // per-marker velocity (3 per marker): the mean velocity vector and the mean speed
            let m = (params.len() / 3).max(1);
            let mut v = [0.0; 3];
            let mut speed = 0.0;
            for c in params.chunks(3) {
                for k in 0..c.len() {
                    v[k] += c[k] / m as f64;
                }
                speed += c.iter().map(|x| x * x).sum::<f64>().sqrt() / m as f64;
            }
            (vec![v[0], v[1], v[2], speed, d], vec!["vx", "vy", "vz", "speed", "duration"])
        }
        _ => {
            let mean = if params.is_empty() { 0.0 } else { params.iter().sum::<f64>() / params.len() as f64 };
            (vec![mean, d], vec!["level", "duration"])
        }
    }
}

/// Labels for models other than newton: the body and a few words on the motion.
pub struct PlainLabeller {
    pub body: String,
}

impl Labeller for PlainLabeller {
    fn label(&self, names: &[&str], values: &[f64]) -> String {
        let get = |n: &str| names.iter().position(|&x| x == n).and_then(|i| values.get(i)).copied();
        let phrase = match (get("speed"), get("level"), get("duration")) {
            (Some(s), _, Some(d)) => format!("moves {:.4} m/frame for {:.0} frames", s, d),
            (_, Some(l), Some(d)) => format!("at {:.3} for {:.0} frames", l, d),
            _ => primitives::generic_label(names, values),
        };
        vocabulary::body_phrase(&self.body, &phrase)
    }
}

/// Stroke primitives ([`strokes`]) as symbols: one per direction the body turns (and one for holding
/// still), ids in order of first appearance; the representative is the mean vector of its segments, the
/// label the stroke's words.
pub fn stroke_primitives(
    st: &strokes::Strokes,
    vectors: &[Vec<f64>],
    words: &RotationLabeller,
) -> primitives::Quantized {
    by_class(&st.direction, vectors, |c| {
        words.stroke(c.map(|up| if up { st.axis } else { st.axis.map(|a| -a) }))
    })
}

/// Primitives by the words of their label without the tempo (a translating body: `walks forward`,
/// `stands`), ids in order of first appearance.
pub fn by_words(vectors: &[Vec<f64>], dims: &[&str], labeller: &dyn Labeller) -> primitives::Quantized {
    let classes: Vec<String> =
        vectors.iter().map(|v| vocabulary::without_tempo(&labeller.label(dims, v)).to_string()).collect();
    by_class(&classes, vectors, Clone::clone)
}

/// One symbol per distinct class (ids in order of first appearance), with the mean vector of its members
/// as the representative and `label(class)` as its label.
pub fn by_class<K: PartialEq + Clone>(
    classes: &[K],
    vectors: &[Vec<f64>],
    label: impl Fn(&K) -> String,
) -> primitives::Quantized {
    let mut ids: Vec<K> = Vec::new();
    let symbols: Vec<u32> = classes
        .iter()
        .map(|c| match ids.iter().position(|x| x == c) {
            Some(i) => i as u32,
            None => {
                ids.push(c.clone());
                (ids.len() - 1) as u32
            }
        })
        .collect();
    let primitives = ids
        .iter()
        .enumerate()
        .map(|(sym, c)| {
            let members: Vec<&Vec<f64>> =
                vectors.iter().zip(&symbols).filter(|(_, s)| **s == sym as u32).map(|(v, _)| v).collect();
            primitives::Primitive {
                symbol: sym as u32,
                label: label(c),
                center: mean_vector(&members),
                count: members.len(),
            }
        })
        .collect();
    primitives::Quantized { symbols, primitives }
}

pub fn mean_vector(members: &[&Vec<f64>]) -> Vec<f64> {
    let dim = members.first().map_or(0, |v| v.len());
    let n = members.len().max(1) as f64;
    (0..dim).map(|j| members.iter().map(|v| v[j]).sum::<f64>() / n).collect()
}

/// A quantizer with its steps matched to the vector's dimension: a single uniform step serves every
/// dimension.
pub fn fit_quantizer(q: &Quantizer, dims: usize) -> Quantizer {
    match q {
        Quantizer::Uniform { steps } if steps.len() == 1 && dims > 1 => {
            Quantizer::Uniform { steps: vec![steps[0]; dims] }
        }
        other => other.clone(),
    }
}

/// The peak angular speed (rad/frame) of a newton primitive vector, max(|ω|, |ω + τd|); 0 for other layouts.
pub fn peak_speed(names: &[&str], values: &[f64]) -> f64 {
    let get = |n: &str| names.iter().position(|&x| x == n).and_then(|i| values.get(i)).copied();
    match (get("omega"), get("tau")) {
        (Some(w), Some(t)) => w.abs().max((w + t * get("duration").unwrap_or(1.0)).abs()),
        _ => 0.0,
    }
}
