//! The words labels are made of: a small vocabulary that turns a primitive's parameters, an episode's
//! symbols and an interval's tuple of body primitives into a phrase a person reads, every label at most
//! [`MAX_LABEL`] characters.
//!
//! Directions. Every take is +Y up (metres, right-handed). "Left" is the subject's left, found from the
//! take's left/right pairs of names ([`left_from_pairs`]: `LeftUpLeg`/`RightUpLeg`, `LASI`/`RASI`,
//! `lhumerus`/`rhumerus`, any subject prefix before `:` ignored) at the reference pose; forward is
//! left × up. A take without such pairs is taken to face +Z (glTF's convention: left is +X). A body's
//! rotation axis is in its parent's frame (see `bodies`), so its directions are those of the parent at the
//! reference pose: "LeftKnee swings back" says that the knee's children (the shin and foot) move backwards
//! relative to the thigh, as they would seen from the side with the thigh upright.
//!
//! Words, rotation (the newton model, [`RotationLabeller`]):
//! - `holds still`: the body barely turns (peak speed below the hold speed);
//! - `swings forward|back|left|right|up|down`: where the body's children (its markers' mean position
//!   relative to the joint) move, when the axis is across them;
//! - `turns left|right`: about the vertical (counter-clockwise seen from above is left), when the axis is
//!   along the children or the body has none and the axis is mostly vertical;
//! - `tips forward|back|left|right`: about a horizontal axis along the children (or with no children):
//!   the direction an upright line through the joint would tip;
//! - then the tempo: `steadily` (speed changes by less than 20 %), `, speeding up`, `, slowing`, or
//!   `X then Y` (the turn reverses: `swings forward then back`).
//!
//! Words, translation (the root's body model: velocity `v`, m/frame, and acceleration, m/frame²,
//! [`TranslationLabeller`]), from the mean velocity over the segment, in m/s:
//! - `stands`: below 0.1 m/s;
//! - `rises` / `falls`: vertical speed larger than horizontal;
//! - `steps` (below 0.6 m/s), `walks` (below 2.2 m/s), `runs`, each with `forward|back|left|right`;
//! - then `, speeding up` / `, slowing` when the speed changes by 20 % or more.
//!
//! Every primitive label is `<body> <phrase>`; a body name too long for [`MAX_LABEL`] is cut and ends in
//! `…`. Episodes, whole-body intervals and whole-body episodes are summarised by [`summary`] and
//! [`moving_bodies`].
//!
//! What it leaves to others: the parameters themselves (`segment`), which vectors share a symbol
//! (`primitives`), and where labels are written (`write`).

use crate::understand::primitives::{Labeller, generic_label};

/// The longest label at every level, in characters (Unicode scalar values).
pub const MAX_LABEL: usize = 64;

/// The phrase of a body that does not move (rotation).
pub const HOLDS: &str = "holds still";
/// The phrase of a body that does not move (translation).
pub const STANDS: &str = "stands";

const UP: [f64; 3] = [0.0, 1.0, 0.0];
/// Left when the take says nothing: a subject facing +Z.
const DEFAULT_LEFT: [f64; 3] = [1.0, 0.0, 0.0];

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// `text` cut to at most `max` characters, ending in `…` when cut.
pub fn fit(text: &str, max: usize) -> String {
    if text.chars().count() <= max {
        return text.to_string();
    }
    let mut out: String = text.chars().take(max.saturating_sub(1)).collect();
    out.truncate(out.trim_end().len());
    out.push('…');
    out
}

/// `<body> <phrase>`, the body's name cut so that the whole is at most [`MAX_LABEL`] characters.
pub fn body_phrase(body: &str, phrase: &str) -> String {
    if body.is_empty() {
        return fit(phrase, MAX_LABEL);
    }
    let room = MAX_LABEL.saturating_sub(phrase.chars().count() + 1).max(4);
    fit(&format!("{} {phrase}", fit(body, room)), MAX_LABEL)
}

/// Whether a primitive label says its body does not move.
pub fn is_still(label: &str) -> bool {
    label.ends_with(HOLDS) || label.ends_with(STANDS)
}

/// Which side a name is on, and the name without the side: `LeftUpLeg` → (left, `upleg`), `RASI` →
/// (right, `asi`), `A22:LKNE` → (left, `kne`).
fn side(name: &str) -> Option<(bool, String)> {
    let base = name.rsplit(':').next().unwrap_or(name).to_lowercase();
    for (word, left) in [("left", true), ("right", false)] {
        if let Some(i) = base.find(word) {
            return Some((left, format!("{}{}", &base[..i], &base[i + word.len()..])));
        }
    }
    let rest = base.get(1..).filter(|r| !r.is_empty())?.trim_start_matches('_').to_string();
    match base.as_bytes().first() {
        Some(b'l') => Some((true, rest)),
        Some(b'r') => Some((false, rest)),
        _ => None,
    }
}

/// The subject's left (a horizontal unit vector) from named points at the reference pose: the mean of
/// left − right over every pair of names that differ only in their side, with the vertical part removed.
/// `None` without a pair, or when the pairs do not agree on a horizontal direction.
pub fn left_from_pairs(points: &[(&str, [f64; 3])]) -> Option<[f64; 3]> {
    let sided: Vec<(bool, String, [f64; 3])> = points
        .iter()
        .filter(|(_, p)| p.iter().all(|c| c.is_finite()))
        .filter_map(|(n, p)| side(n).map(|(l, k)| (l, k, *p)))
        .collect();
    let mut sum = [0.0; 3];
    let mut pairs = 0;
    for (_, key, p) in sided.iter().filter(|s| s.0) {
        if let Some((_, _, q)) = sided.iter().find(|s| !s.0 && &s.1 == key) {
            let d = [p[0] - q[0], 0.0, p[2] - q[2]];
            let n = norm(d);
            if n > 1e-6 {
                sum = [sum[0] + d[0] / n, 0.0, sum[2] + d[2] / n];
                pairs += 1;
            }
        }
    }
    let n = norm(sum);
    (pairs > 0 && n > 0.5 * pairs as f64).then(|| scale(sum, 1.0 / n))
}

/// The word for a direction: the largest of its parts along forward, left and up.
fn direction(v: [f64; 3], left: [f64; 3]) -> &'static str {
    let forward = cross(left, UP);
    let parts =
        [(dot(v, forward), "forward", "back"), (dot(v, left), "left", "right"), (dot(v, UP), "up", "down")];
    let best = parts.iter().fold(parts[0], |b, p| if p.0.abs() > b.0.abs() { *p } else { b });
    if best.0 >= 0.0 { best.1 } else { best.2 }
}

fn opposite(word: &str) -> &'static str {
    match word {
        "forward" => "back",
        "back" => "forward",
        "left" => "right",
        "right" => "left",
        "up" => "down",
        _ => "up",
    }
}

/// Labels for the newton (rotation) model: `omega`, `tau`, `axis_x`, `axis_y`, `axis_z`, `duration` in
/// any order (missing names fall back to [`generic_label`]). See the module doc for the words.
///
/// With ω the angular velocity at the segment's start (rad/frame), τ the acceleration (rad/frame²), d the
/// duration (frames; missing counts as 1), ω₁ = ω + τd and `peak = max(|ω|, |ω₁|)`: `peak < hold_speed`
/// holds still; ω and ω₁ beyond `hold_speed` with opposite signs reverses; `|τ|·d < steady_ratio · peak` is
/// steady; `|ω₁| > |ω|` speeds up, else slows. The turning axis is the axis times the sign of the mean
/// velocity ω + ½τd (the plane fit's axis sign is arbitrary; the label is not).
#[derive(Debug, Clone, PartialEq)]
pub struct RotationLabeller {
    /// The body's name, first word of every label.
    pub body: String,
    /// Below this peak |angular velocity| (rad/frame) the body holds still.
    pub hold_speed: f64,
    /// Velocity change below this fraction of the peak speed is steady.
    pub steady_ratio: f64,
    /// The subject's left in the body's parent frame at the reference pose ([`left_from_pairs`]); `None`:
    /// +X (facing +Z).
    pub left: Option<[f64; 3]>,
    /// Where the body's children are, relative to its joint, in its parent's frame (their mean position);
    /// `None` or zero: no children.
    pub reach: Option<[f64; 3]>,
}

impl RotationLabeller {
    /// Defaults: hold below 0.002 rad/frame (0.24 rad/s at 120 Hz), steady below a 20 % change, facing +Z,
    /// no children.
    pub fn new(body: impl Into<String>) -> Self {
        RotationLabeller { body: body.into(), hold_speed: 0.002, steady_ratio: 0.2, left: None, reach: None }
    }

    /// The same with the subject's left and the body's children's mean position.
    pub fn oriented(mut self, left: Option<[f64; 3]>, reach: Option<[f64; 3]>) -> Self {
        self.left = left;
        self.reach = reach;
        self
    }

    /// The motion word and direction for a turn about `axis` (unit, in the sense of the turn).
    fn motion(&self, axis: [f64; 3]) -> (&'static str, &'static str) {
        let left = self.left.unwrap_or(DEFAULT_LEFT);
        if let Some(r) = self.reach.filter(|r| norm(*r) > 1e-9) {
            let m = cross(axis, scale(r, 1.0 / norm(r)));
            if norm(m) >= 0.5 {
                return ("swings", direction(m, left));
            }
        }
        if dot(axis, UP).abs() >= 0.7 {
            return ("turns", if dot(axis, UP) > 0.0 { "left" } else { "right" });
        }
        ("tips", direction(cross(axis, UP), left))
    }
}

impl RotationLabeller {
    /// The label of a stroke primitive (`strokes`): the body turning along `axis` (unit, in the sense of
    /// the turn), or holding still (`None`): `LeftUpLeg swings forward`, `Hips turns left`.
    pub fn stroke(&self, axis: Option<[f64; 3]>) -> String {
        match axis.filter(|a| norm(*a) > 0.0) {
            None => body_phrase(&self.body, HOLDS),
            Some(a) => {
                let (verb, way) = self.motion(scale(a, 1.0 / norm(a)));
                body_phrase(&self.body, &format!("{verb} {way}"))
            }
        }
    }
}

/// One body's strokes in order as one phrase: `LeftUpLeg swings forward then back`, `Spine swings left
/// then turns right`, at most [`MAX_LABEL`] characters. `labels` are the strokes' own labels
/// (`<body> <verb> <direction>`); an empty list is `holds still`.
pub fn strokes_phrase(body: &str, labels: &[&str]) -> String {
    let mut out = String::new();
    let mut last_verb = "";
    for label in labels {
        let rest = label.strip_prefix(body).map(str::trim_start).unwrap_or(label);
        let (verb, way) = rest.split_once(' ').unwrap_or((rest, ""));
        if out.is_empty() {
            out = body_phrase(body, rest);
        } else if verb == last_verb {
            out.push_str(&format!(" then {way}"));
        } else {
            out.push_str(&format!(" then {rest}"));
        }
        last_verb = verb;
    }
    if out.is_empty() {
        return body_phrase(body, HOLDS);
    }
    fit(&out, MAX_LABEL)
}

/// A label without its tempo (`, speeding up`, `, slowing`, ` steadily`): the class of motion it names.
pub fn without_tempo(label: &str) -> &str {
    for tail in [", speeding up", ", slowing", " steadily"] {
        if let Some(head) = label.strip_suffix(tail) {
            return head;
        }
    }
    label
}

impl Labeller for RotationLabeller {
    fn label(&self, names: &[&str], values: &[f64]) -> String {
        let get = |name: &str| names.iter().position(|&n| n == name).and_then(|i| values.get(i)).copied();
        let (Some(omega), Some(tau), Some(ax), Some(ay), Some(az)) =
            (get("omega"), get("tau"), get("axis_x"), get("axis_y"), get("axis_z"))
        else {
            return body_phrase(&self.body, &generic_label(names, values));
        };
        let d = get("duration").unwrap_or(1.0);
        let end = omega + tau * d;
        let peak = omega.abs().max(end.abs());
        let axis = [ax, ay, az];
        let n = norm(axis);
        if peak.is_nan() || peak < self.hold_speed || n.is_nan() || n <= 0.0 {
            return body_phrase(&self.body, HOLDS);
        }
        let axis = scale(axis, 1.0 / n);
        let mean = omega + 0.5 * tau * d;
        if omega.abs() >= self.hold_speed && end.abs() >= self.hold_speed && omega * end < 0.0 {
            let (verb, first) = self.motion(scale(axis, omega.signum()));
            return body_phrase(&self.body, &format!("{verb} {first} then {}", opposite(first)));
        }
        let (verb, way) = self.motion(scale(axis, if mean < 0.0 { -1.0 } else { 1.0 }));
        let tempo = if (tau * d).abs() < self.steady_ratio * peak {
            " steadily"
        } else if end.abs() > omega.abs() {
            ", speeding up"
        } else {
            ", slowing"
        };
        body_phrase(&self.body, &format!("{verb} {way}{tempo}"))
    }
}

/// Labels for the translation model: velocity `v_x`, `v_y`, `v_z` (m/frame at the segment's start) and
/// acceleration `a_x`, `a_y`, `a_z` (m/frame², optional; `alpha` alone is taken along the velocity), with
/// `duration` (frames). See the module doc for the words.
#[derive(Debug, Clone, PartialEq)]
pub struct TranslationLabeller {
    /// The body's name.
    pub body: String,
    /// Frames per second, to speak in m/s.
    pub frame_rate: f64,
    /// The subject's left ([`left_from_pairs`]); `None`: +X.
    pub left: Option<[f64; 3]>,
}

/// Below this speed (m/s) a body stands.
pub const STAND_SPEED: f64 = 0.1;
/// Below this horizontal speed (m/s) a body steps; below [`RUN_SPEED`] it walks.
pub const STEP_SPEED: f64 = 0.6;
/// At or above this horizontal speed (m/s) a body runs.
pub const RUN_SPEED: f64 = 2.2;

impl Labeller for TranslationLabeller {
    fn label(&self, names: &[&str], values: &[f64]) -> String {
        let get = |name: &str| names.iter().position(|&n| n == name).and_then(|i| values.get(i)).copied();
        let first = |list: &[&str]| list.iter().find_map(|n| get(n));
        let (Some(vx), Some(vy), Some(vz)) =
            (first(&["v_x", "vx"]), first(&["v_y", "vy"]), first(&["v_z", "vz"]))
        else {
            return body_phrase(&self.body, &generic_label(names, values));
        };
        let d = get("duration").unwrap_or(1.0);
        let v = [vx, vy, vz];
        let a = match (first(&["a_x", "ax"]), first(&["a_y", "ay"]), first(&["a_z", "az"]), get("alpha")) {
            (Some(x), Some(y), Some(z), _) => [x, y, z],
            (_, _, _, Some(alpha)) if norm(v) > 0.0 => scale(v, alpha / norm(v)),
            _ => [0.0; 3],
        };
        let rate = if self.frame_rate > 0.0 { self.frame_rate } else { 1.0 };
        let start = scale(v, rate);
        let end = scale([v[0] + a[0] * d, v[1] + a[1] * d, v[2] + a[2] * d], rate);
        let mean = scale([v[0] + 0.5 * a[0] * d, v[1] + 0.5 * a[1] * d, v[2] + 0.5 * a[2] * d], rate);
        let peak = norm(start).max(norm(end));
        if peak.is_nan() || peak < STAND_SPEED {
            return body_phrase(&self.body, STANDS);
        }
        let horizontal = [mean[0], 0.0, mean[2]];
        let h = norm(horizontal);
        let phrase = if mean[1].abs() > h {
            (if mean[1] > 0.0 { "rises" } else { "falls" }).to_string()
        } else {
            let verb = if h < STEP_SPEED {
                "steps"
            } else if h < RUN_SPEED {
                "walks"
            } else {
                "runs"
            };
            format!("{verb} {}", direction(horizontal, self.left.unwrap_or(DEFAULT_LEFT)))
        };
        let change = norm(end) - norm(start);
        let tempo = if change.abs() < 0.2 * peak {
            ""
        } else if change > 0.0 {
            ", speeding up"
        } else {
            ", slowing"
        };
        body_phrase(&self.body, &format!("{phrase}{tempo}"))
    }
}

/// An episode's label from its parts' labels, each with a weight (frames): the heaviest label, then
/// `(+N more)` when there are N other distinct labels; at most [`MAX_LABEL`] characters. Empty parts:
/// `"empty"`.
pub fn summary(parts: &[(&str, usize)]) -> String {
    let mut distinct: Vec<(&str, usize)> = Vec::new();
    for &(label, w) in parts {
        match distinct.iter_mut().find(|(l, _)| *l == label) {
            Some(entry) => entry.1 += w,
            None => distinct.push((label, w)),
        }
    }
    let Some(&(top, _)) = distinct.iter().fold(None, |b: Option<&(&str, usize)>, d| match b {
        Some(best) if best.1 >= d.1 => Some(best),
        _ => Some(d),
    }) else {
        return "empty".into();
    };
    if distinct.len() == 1 {
        return fit(top, MAX_LABEL);
    }
    let more = format!(" (+{} more)", distinct.len() - 1);
    format!("{}{more}", fit(top, MAX_LABEL - more.chars().count()))
}

/// The label of a whole-body interval: the liveliest moving body's own label, then how many others move
/// (`LeftLeg swings back then forward; 12 others move`), at most [`MAX_LABEL`] characters.
pub fn leading(top: &str, others: usize) -> String {
    let tail = match others {
        0 => return fit(top, MAX_LABEL),
        1 => "; 1 other moves".to_string(),
        n => format!("; {n} others move"),
    };
    format!("{}{tail}", fit(top, MAX_LABEL - tail.chars().count()))
}

/// The label of a set of moving bodies, most moving first: `all hold still` when there is none, the one
/// body's own label when there is one, else `A, B and N more move` with as many names as fit in
/// [`MAX_LABEL`] characters (at least one, cut if need be).
pub fn moving_bodies(bodies: &[&str], only_label: Option<&str>) -> String {
    match bodies {
        [] => "all hold still".into(),
        [_] if only_label.is_some() => fit(only_label.unwrap_or_default(), MAX_LABEL),
        _ => {
            let tail = |k: usize| {
                if k == bodies.len() {
                    " move".to_string()
                } else {
                    format!(" and {} more move", bodies.len() - k)
                }
            };
            let fits =
                |k: usize| bodies[..k].join(", ").chars().count() + tail(k).chars().count() <= MAX_LABEL;
            let k = (1..=bodies.len()).rev().find(|&k| fits(k)).unwrap_or(1);
            let tail = tail(k);
            format!("{}{tail}", fit(&bodies[..k].join(", "), MAX_LABEL - tail.chars().count()))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NAMES: [&str; 6] = ["omega", "tau", "axis_x", "axis_y", "axis_z", "duration"];

    #[test]
    fn rotation_words_follow_the_documented_rule() {
        // Facing +Z, left +X; a knee whose child is below it.
        let knee = RotationLabeller::new("LeftKnee").oriented(None, Some([0.0, -0.4, 0.0]));
        // Positive turn about +X (left): the child below moves to -Z: back. ω 0.05 → ω₁ 0.03: slowing.
        assert_eq!(
            knee.label(&NAMES, &[0.05, -0.001, 0.9, 0.1, -0.3, 20.0]),
            "LeftKnee swings back, slowing"
        );
        // The same turn with the plane's axis flipped is the same motion.
        assert_eq!(
            knee.label(&NAMES, &[-0.05, 0.001, -0.9, -0.1, 0.3, 20.0]),
            "LeftKnee swings back, slowing"
        );
        assert_eq!(
            knee.label(&NAMES, &[-0.02, -0.0001, 1.0, 0.0, 0.0, 10.0]),
            "LeftKnee swings forward steadily"
        );
        assert_eq!(
            knee.label(&NAMES, &[0.02, -0.002, 1.0, 0.0, 0.0, 20.0]),
            "LeftKnee swings back then forward"
        );
        assert_eq!(knee.label(&NAMES, &[0.0005, 0.00001, 1.0, 0.0, 0.0, 10.0]), "LeftKnee holds still");
        // About the vertical, along the child: a twist, counter-clockwise from above is left.
        assert_eq!(
            knee.label(&NAMES, &[0.01, 0.001, 0.0, 1.0, 0.0, 10.0]),
            "LeftKnee turns left, speeding up"
        );
        // No children: a horizontal axis tips an upright line; +Z (forward) axis tips it to -X (right).
        let root = RotationLabeller::new("Hips");
        assert_eq!(root.label(&NAMES, &[0.01, 0.0, 0.0, 0.0, 1.0, 10.0]), "Hips tips right steadily");
        // A subject facing -Z has its left at -X: the same turn tips it to its left.
        let facing_back = RotationLabeller::new("Hips").oriented(Some([-1.0, 0.0, 0.0]), None);
        assert_eq!(facing_back.label(&NAMES, &[0.01, 0.0, 0.0, 0.0, 1.0, 10.0]), "Hips tips left steadily");
        assert_eq!(root.label(&["a"], &[1.0]), "Hips a=1.000");
    }

    #[test]
    fn translation_words_follow_the_documented_rule() {
        let names = ["v_x", "v_y", "v_z", "a_x", "a_y", "a_z", "duration"];
        let l = TranslationLabeller { body: "root".into(), frame_rate: 100.0, left: None };
        // 1.2 m/s along +Z (forward when facing +Z).
        assert_eq!(l.label(&names, &[0.0, 0.0, 0.012, 0.0, 0.0, 0.0, 50.0]), "root walks forward");
        assert_eq!(l.label(&names, &[0.0, 0.0, -0.03, 0.0, 0.0, 0.0, 50.0]), "root runs back");
        assert_eq!(l.label(&names, &[0.003, 0.0, 0.0, 0.0, 0.0, 0.0, 50.0]), "root steps left");
        assert_eq!(l.label(&names, &[0.0, 0.0005, 0.0, 0.0, 0.0, 0.0, 50.0]), "root stands");
        assert_eq!(l.label(&names, &[0.0, -0.01, 0.0, 0.0, 0.0, 0.0, 5.0]), "root falls");
        assert_eq!(l.label(&names, &[0.0, 0.004, 0.0, 0.0, 0.0002, 0.0, 10.0]), "root rises, speeding up");
        assert_eq!(
            l.label(&["v_x", "v_y", "v_z", "alpha", "duration"], &[0.0, 0.0, 0.012, -0.0001, 50.0]),
            "root walks forward, slowing"
        );
    }

    #[test]
    fn left_comes_from_paired_names() {
        let pts = [
            ("A22:LASI", [0.0, 1.0, 0.1]),
            ("A22:RASI", [0.0, 1.0, -0.1]),
            ("LeftUpLeg", [0.0, 0.9, 0.12]),
            ("RightUpLeg", [0.0, 0.9, -0.08]),
            ("Head", [0.0, 1.7, 0.0]),
        ];
        let left = left_from_pairs(&pts).expect("pairs");
        assert!((left[2] - 1.0).abs() < 1e-12 && left[1] == 0.0, "{left:?}");
        assert_eq!(left_from_pairs(&[("Head", [0.0; 3])]), None);
        assert_eq!(side("lhumerus"), Some((true, "humerus".into())));
        assert_eq!(side("R_Knee"), Some((false, "knee".into())));
        // Facing -X (left is +Z): a forward velocity is along -X.
        let l = TranslationLabeller { body: "root".into(), frame_rate: 100.0, left: Some(left) };
        assert_eq!(l.label(&["v_x", "v_y", "v_z"], &[-0.012, 0.0, 0.0]), "root walks forward");
    }

    #[test]
    fn strokes_read_as_one_phrase() {
        assert_eq!(
            strokes_phrase("LeftUpLeg", &["LeftUpLeg swings forward", "LeftUpLeg swings back"]),
            "LeftUpLeg swings forward then back"
        );
        assert_eq!(
            strokes_phrase("Spine", &["Spine swings left", "Spine turns right"]),
            "Spine swings left then turns right"
        );
        assert_eq!(strokes_phrase("Neck", &[]), "Neck holds still");
        let many = vec!["Hips turns left"; 40];
        assert!(strokes_phrase("Hips", &many).chars().count() <= MAX_LABEL);
        assert_eq!(without_tempo("Hips walks forward, slowing"), "Hips walks forward");
        assert_eq!(without_tempo("Spine turns left steadily"), "Spine turns left");
    }

    #[test]
    fn every_label_fits() {
        let long = "mixamorig:VeryLongJointNameThatSomeExporterWroteWithoutThinkingAboutIt_Left";
        let l = RotationLabeller::new(long).oriented(None, Some([0.0, -1.0, 0.0]));
        let label = l.label(&NAMES, &[0.02, -0.002, 1.0, 0.0, 0.0, 20.0]);
        assert!(
            label.chars().count() <= MAX_LABEL && label.ends_with("… swings back then forward"),
            "{label}"
        );
        assert_eq!(fit("abcdef", 4), "abc…");
        assert_eq!(fit("abc", 4), "abc");
        let parts = [("A swings back", 10), ("B holds still", 30), ("A swings back", 25)];
        assert_eq!(summary(&parts), "A swings back (+1 more)");
        assert_eq!(summary(&[]), "empty");
        let many: Vec<String> = (0..40).map(|i| format!("Joint{i}")).collect();
        let refs: Vec<&str> = many.iter().map(String::as_str).collect();
        let text = moving_bodies(&refs, None);
        assert!(text.chars().count() <= MAX_LABEL && text.starts_with("Joint0, Joint1"), "{text}");
        assert!(text.ends_with("more move"), "{text}");
        assert_eq!(moving_bodies(&["A", "B"], None), "A, B move");
        assert_eq!(moving_bodies(&["A"], Some("A swings up")), "A swings up");
        assert_eq!(moving_bodies(&[], None), "all hold still");
        assert_eq!(leading("A swings up", 0), "A swings up");
        assert_eq!(leading("A swings up", 1), "A swings up; 1 other moves");
        let long = leading(&"B".repeat(80), 12);
        assert!(long.chars().count() == MAX_LABEL && long.ends_with("…; 12 others move"), "{long}");
        assert!(is_still("root stands") && is_still("Hips holds still") && !is_still("Hips tips left"));
    }
}
