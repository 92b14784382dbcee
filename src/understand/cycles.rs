//! Whole-body episodes as cycles: one step, one jumping jack, one punch.
//!
//! Within each activity (a stretch where the same movements recur, `activities`), the body that turns
//! furthest there (along its main axis, `strokes`) leads, and every time its first primitive of the
//! activity comes back a new episode starts: a hip's "swings forward" starts every stride, a shoulder's
//! "swings up" every jumping jack. Activity boundaries are episode boundaries too. A stretch whose leading
//! body makes no stroke is one episode.
//!
//! Ids: two episodes share an id when the [`LEADING_BODIES`] bodies that lead their activity make the
//! same strokes in both (a stroke counts in the episode that holds its middle frame), so the repeats of a
//! movement share an id, and a movement that comes back in a later activity gets its old id again.
//!
//! Voting Experts (`episodes`) stays the per-body episode finder; over the whole-body tuples of every
//! body's symbol it finds nothing to vote on (nearly every tuple is new), which is why this exists.
//!
//! What it leaves to others: the strokes and activities it reads, and the whole-body symbols and labels
//! of the episodes (the analysis).

use crate::annotation::BodyAnnotation;
use crate::understand::strokes;

/// The shortest episode (seconds) that a leading body's cycle makes (an activity may be shorter).
pub const MIN_SECONDS: f64 = 0.25;

/// How many bodies name an episode's movement.
pub const LEADING_BODIES: usize = 3;

/// One whole-body episode: frames `[start, end)` and an id.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Cycle {
    pub start: usize,
    pub end: usize,
    pub id: u32,
    /// The body that leads its activity (index into the bodies given), if any turns.
    pub leader: Option<usize>,
}

/// The bodies that turn furthest over `[start, end)`, most first (at most [`LEADING_BODIES`]; only
/// bodies that turn). `motion[b][k]` is body `b`'s segment `k`'s angle (rad, ≥ 0).
fn leaders(bodies: &[BodyAnnotation], motion: &[Vec<f64>], start: usize, end: usize) -> Vec<usize> {
    let mut total: Vec<(usize, f64)> = bodies
        .iter()
        .zip(motion)
        .enumerate()
        .map(|(b, (body, m))| {
            let sum = body
                .segments
                .iter()
                .zip(m)
                .filter(|(g, _)| g.start < end && g.end > start)
                .map(|(g, a)| {
                    let overlap = g.end.min(end) - g.start.max(start);
                    a * overlap as f64 / (g.end - g.start).max(1) as f64
                })
                .sum::<f64>();
            (b, sum)
        })
        .filter(|(_, s)| *s > 0.0)
        .collect();
    total.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    total.into_iter().take(LEADING_BODIES).map(|(b, _)| b).collect()
}

/// A body's primitive occurrences: `(first frame, one past the last, symbol)` of each run of adjacent
/// segments with one symbol.
pub fn occurrences(body: &BodyAnnotation) -> Vec<(usize, usize, u32)> {
    let symbols: Vec<u32> = body.segments.iter().map(|g| g.symbol.unwrap_or(u32::MAX)).collect();
    strokes::runs(&symbols)
        .into_iter()
        .map(|(s, a, b)| (body.segments[a].start, body.segments[b - 1].end, s))
        .collect()
}

/// The whole-body episodes of a take: cycles of each activity's leading body (see the module doc), none
/// shorter than `min_frames` unless its activity is.
/// `activities` are the activity spans `[start, end)` in order, covering `0..frames`; `motion[b][k]` is
/// body `b`'s segment `k`'s angle along its main axis (rad, ≥ 0; zero for a body without strokes).
pub fn cycles(
    bodies: &[BodyAnnotation],
    motion: &[Vec<f64>],
    activities: &[(usize, usize)],
    frames: usize,
    min_frames: usize,
) -> Vec<Cycle> {
    let spans: Vec<(usize, usize)> =
        if activities.is_empty() && frames > 0 { vec![(0, frames)] } else { activities.to_vec() };
    let runs: Vec<Vec<(usize, usize, u32)>> = bodies.iter().map(occurrences).collect();
    let mut keys: Vec<Vec<(usize, Vec<u32>)>> = Vec::new();
    let mut out = Vec::new();
    for &(start, end) in &spans {
        if end <= start {
            continue;
        }
        let lead = leaders(bodies, motion, start, end);
        let mut cuts = vec![start];
        if let Some(&first) = lead.first() {
            let inside: Vec<&(usize, usize, u32)> =
                runs[first].iter().filter(|r| r.0 >= start && r.0 < end).collect();
            if let Some(kind) = inside.first().map(|r| r.2) {
                for r in inside.iter().filter(|r| r.2 == kind) {
                    let last = cuts.last().copied().unwrap_or(start);
                    if r.0 >= last + min_frames && r.0 + min_frames <= end {
                        cuts.push(r.0);
                    }
                }
            }
        }
        cuts.push(end);
        cuts.dedup();
        for w in cuts.windows(2) {
            let (a, b) = (w[0], w[1]);
            let key: Vec<(usize, Vec<u32>)> = lead
                .iter()
                .map(|&l| {
                    (
                        l,
                        runs[l]
                            .iter()
                            .filter(|r| r.0 + r.1 >= 2 * a && r.0 + r.1 < 2 * b)
                            .map(|r| r.2)
                            .collect(),
                    )
                })
                .collect();
            let id = match keys.iter().position(|k| *k == key) {
                Some(i) => i as u32,
                None => {
                    keys.push(key);
                    (keys.len() - 1) as u32
                }
            };
            out.push(Cycle { start: a, end: b, id, leader: lead.first().copied() });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::annotation::SegmentAnnotation;

    fn body(name: &str, cuts: &[usize], symbols: &[u32]) -> BodyAnnotation {
        BodyAnnotation {
            name: name.into(),
            markers: vec![],
            model: "newton".into(),
            solver: "max-error-linf".into(),
            method: "exact".into(),
            total_error: 0.0,
            segments: cuts
                .windows(2)
                .zip(symbols)
                .map(|(w, &s)| SegmentAnnotation {
                    start: w[0],
                    end: w[1],
                    start_time: 0.0,
                    end_time: 0.0,
                    error: 0.0,
                    error_linf: 0.0,
                    params: Default::default(),
                    symbol: Some(s),
                    label: None,
                })
                .collect(),
            episodes: vec![],
            contacts: Vec::new(),
            keys: None,
            frame: None,
            bound: None,
            bound_reason: None,
        }
    }

    #[test]
    fn a_leading_body_cuts_a_cycle_each_time_its_first_stroke_returns() {
        // hip: + + − + − − + −  over 0..80: its "+" runs start at 0, 25 and 55; the shin turns a little
        let hip = body("Hip", &[0, 10, 20, 25, 40, 50, 55, 65, 80], &[0, 0, 1, 0, 1, 1, 0, 1]);
        let shin = body("Shin", &[0, 30, 50, 80], &[0, 1, 0]);
        let motion = vec![vec![0.3; 8], vec![0.01; 3]];
        let c = cycles(&[hip, shin], &motion, &[(0, 80)], 80, 1);
        let spans: Vec<(usize, usize)> = c.iter().map(|x| (x.start, x.end)).collect();
        assert_eq!(spans, vec![(0, 25), (25, 55), (55, 80)]);
        // every stride is hip "+−"; the shin's strokes (middles 15, 40, 65) are "+", "−", "+"
        assert_eq!(c[0].id, 0);
        assert_ne!(c[1].id, c[0].id, "the second stride's shin stroke differs");
        assert_eq!(c[2].id, c[0].id, "the third stride repeats the first");
    }

    #[test]
    fn activities_cut_and_a_still_stretch_is_one_episode() {
        let hip = body("Hip", &[0, 10, 20, 30, 40, 100], &[0, 1, 0, 1, 2]);
        let motion = vec![vec![0.2, 0.2, 0.2, 0.2, 0.0]];
        let c = cycles(&[hip], &motion, &[(0, 40), (40, 100)], 100, 1);
        // a cut closer than min_frames to the last one (or to the end) is not made
        assert_eq!(
            cycles(
                &[body("Hip", &[0, 10, 20, 30, 40, 100], &[0, 1, 0, 1, 2])],
                &motion,
                &[(0, 40), (40, 100)],
                100,
                25
            )
            .len(),
            2
        );
        let spans: Vec<(usize, usize)> = c.iter().map(|x| (x.start, x.end)).collect();
        assert_eq!(spans, vec![(0, 20), (20, 40), (40, 100)]);
        assert_eq!(c[0].id, c[1].id);
        assert_ne!(c[2].id, c[0].id);
    }
}
