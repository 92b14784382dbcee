//! The whole body's level of understanding, above each body's primitives: activities (stretches where the
//! same movements recur, `activities`), each body's episodes (its own cycles, or Voting Experts over its
//! primitive occurrences), and the whole body's episodes (cycles of each activity's leading body,
//! consensus cuts, or Voting Experts over the tuples of body symbols), with their labels.
//!
//! It takes the bodies' annotations with their primitives already made ([`body_primitives`]) and fills
//! their episodes and the whole-body [`SequenceAnnotation`]. What it leaves to others: the segments and
//! primitives it reads (`segment`, [`body_primitives`]), and where the document goes (`analysis`, the
//! writers).
//!
//! [`body_primitives`]: super::body_primitives

use std::collections::BTreeMap;

use crate::annotation::{BodyAnnotation, EpisodeAnnotation, SequenceAnnotation};
use crate::understand::episodes::{self as ve, VotingExperts};
use crate::understand::{activities, cycles, primitives, strokes, vocabulary};
use crate::{Error, Result};

use super::body_primitives::peak_speed;

/// How the whole-body episodes are found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WholeBodyEpisodes {
    /// Cuts that the bodies' own episodes agree on: a frame where at least a quarter of the bodies with
    /// any episode cut (and at least two) cut within ±[`CONSENSUS_SECONDS`]; the strongest such frame of a
    /// neighbourhood wins. Measured on real takes (`scripts/measure_understanding.py`), Voting Experts over
    /// the whole-body tuples finds no cut at all: nearly every tuple of per-body symbols is new, so there
    /// is no repeated vocabulary to vote with.
    Consensus,
    /// Cycles of each activity's leading body ([`cycles`]): one step, one jumping jack; ids shared by
    /// the repeats of a movement.
    #[default]
    Cycles,
    /// Voting Experts over the whole-body symbol sequence (one symbol per distinct tuple of body symbols).
    Tuples,
}

impl WholeBodyEpisodes {
    /// Parses `cycles`, `consensus` or `tuples`.
    pub fn parse(name: &str) -> Result<WholeBodyEpisodes> {
        match name {
            "cycles" => Ok(WholeBodyEpisodes::Cycles),
            "consensus" => Ok(WholeBodyEpisodes::Consensus),
            "tuples" => Ok(WholeBodyEpisodes::Tuples),
            _ => Err(Error::Invalid(format!("--whole-body {name}: expected cycles, consensus or tuples"))),
        }
    }
}

/// How near (seconds) two bodies' episode cuts must be to count as the same whole-body cut.
pub const CONSENSUS_SECONDS: f64 = 0.1;

/// What the bodies' primitives give the whole-body level, one entry per body in the annotation's order.
pub struct BodyLevels<'a> {
    /// Each body's primitive symbol per segment.
    pub symbols: &'a [Vec<u32>],
    /// Each body's label per symbol.
    pub labels: &'a [BTreeMap<u32, String>],
    /// Each body's peak angular speed per symbol (rad/frame; 0 for layouts without one).
    pub speeds: &'a [BTreeMap<u32, f64>],
    /// What activities read of each segment: a class that tells movements apart (strokes only).
    pub movement_classes: &'a [Option<Vec<u32>>],
    /// How far each body's segments turn along its main axis (strokes only; empty else).
    pub stroke_motion: &'a [Vec<f64>],
}

/// The whole-body sequence, and the Voting Experts window and threshold used (when used).
pub struct WholeBody {
    pub sequence: SequenceAnnotation,
    pub window: Option<usize>,
    pub threshold: Option<f64>,
}

/// The whole body's understanding of a take: activities, each body's episodes (written into `bodies`),
/// the whole-body intervals, symbols, labels and episodes.
pub fn understand(
    bodies: &mut [BodyAnnotation],
    levels: &BodyLevels,
    voting: &VotingExperts,
    mode: WholeBodyEpisodes,
    by_strokes: bool,
    frames: usize,
    frame_rate: f64,
) -> Result<WholeBody> {
    // Activities first: they read the segments' movement classes, not the episodes, and cycles read
    // the activities.
    let mut classed = bodies.to_vec();
    for (body, classes) in classed.iter_mut().zip(levels.movement_classes) {
        if let Some(classes) = classes {
            for (g, &c) in body.segments.iter_mut().zip(classes) {
                g.symbol = Some(c);
            }
        }
    }
    let mut activities = activities::activities(&classed, &[], frames, frame_rate, &Default::default());
    let spans: Vec<(usize, usize)> = activities.iter().map(|a| (a.start, a.end)).collect();
    let min_frames = ((cycles::MIN_SECONDS * frame_rate).round() as usize).max(1);
    let mut window_used = None;
    let mut threshold_used = None;
    for (b, (body, (symbols, labels))) in
        bodies.iter_mut().zip(levels.symbols.iter().zip(levels.labels)).enumerate()
    {
        if by_strokes {
            // Two symbols alternating leave Voting Experts nothing to vote on: a body's episodes are
            // its own cycles (one back-and-forth), as the whole body's are.
            let found = cycles::cycles(
                std::slice::from_ref(body),
                std::slice::from_ref(&levels.stroke_motion[b]),
                &spans,
                frames,
                min_frames,
            );
            body.episodes = cycle_episodes(&found, std::slice::from_ref(body), frame_rate);
            continue;
        }
        // One symbol per primitive occurrence: adjacent segments with one symbol are one movement
        // (a stroke that the optimal segmentation cut where its acceleration changed).
        let runs = strokes::runs(symbols);
        let run_symbols: Vec<u32> = runs.iter().map(|r| r.0).collect();
        let intervals: Vec<[usize; 2]> =
            runs.iter().map(|r| [body.segments[r.1].start, body.segments[r.2 - 1].end]).collect();
        let (eps, w, t) = find_episodes(voting, &run_symbols, &intervals, labels, frame_rate);
        body.episodes = eps;
        window_used = window_used.or(w);
        threshold_used = threshold_used.or(t);
    }
    let keys: Vec<Vec<usize>> = bodies.iter().map(|b| b.segments.iter().map(|g| g.start).collect()).collect();
    let wb = primitives::whole_body(&keys, levels.symbols, frames)?;
    let intervals: Vec<[usize; 2]> = wb.intervals.iter().map(|&(a, b)| [a, b]).collect();
    let mut labels = std::collections::BTreeMap::new();
    for (sym, tuple) in wb.tuples.iter().enumerate() {
        // a whole-body symbol's label: the liveliest of the bodies that are not holding still
        let mut moving: Vec<(f64, &str)> = tuple
            .iter()
            .zip(levels.labels.iter().zip(levels.speeds))
            .filter_map(|(s, (l, v))| l.get(s).map(|l| (v.get(s).copied().unwrap_or(0.0), l.as_str())))
            .filter(|(_, l)| !vocabulary::is_still(l))
            .collect();
        moving.sort_by(|a, b| b.0.total_cmp(&a.0));
        let label = match moving.first() {
            None => vocabulary::moving_bodies(&[], None),
            Some(top) => vocabulary::leading(top.1, moving.len() - 1),
        };
        labels.insert(sym as u32, label);
    }
    // with cycles over strokes, each episode's label is its leading body's strokes (set below)
    let mut cycle_labels: Vec<EpisodeAnnotation> = Vec::new();
    let mut episodes = match mode {
        WholeBodyEpisodes::Tuples => {
            let (episodes, w, t) = find_episodes(voting, &wb.symbols, &intervals, &labels, frame_rate);
            window_used = window_used.or(w);
            threshold_used = threshold_used.or(t);
            episodes
        }
        WholeBodyEpisodes::Consensus => {
            let body_cuts: Vec<Vec<usize>> =
                bodies.iter().map(|b| b.episodes.iter().skip(1).map(|e| e.start).collect()).collect();
            let tol = ((CONSENSUS_SECONDS * frame_rate).round() as usize).max(1);
            let frames_cut = consensus_cuts(&body_cuts, tol);
            let cuts = interval_cuts(&intervals, &frames_cut);
            episodes_at(&wb.symbols, &cuts, &intervals, &labels, frame_rate)
        }
        WholeBodyEpisodes::Cycles => {
            let found = cycles::cycles(bodies, levels.stroke_motion, &spans, frames, min_frames);
            if by_strokes {
                cycle_labels = cycle_episodes(&found, bodies, frame_rate);
            }
            let frames_cut: Vec<usize> = found.iter().skip(1).map(|c| c.start).collect();
            let cuts = interval_cuts(&intervals, &frames_cut);
            let mut eps = episodes_at(&wb.symbols, &cuts, &intervals, &labels, frame_rate);
            // the cycles' ids, by where each episode starts (every cut is an interval start)
            let mut order: Vec<u32> = Vec::new();
            for e in &mut eps {
                if let Some(c) = found.iter().find(|c| c.start == e.start) {
                    e.id = match order.iter().position(|&i| i == c.id) {
                        Some(i) => i as u32,
                        None => {
                            order.push(c.id);
                            (order.len() - 1) as u32
                        }
                    };
                }
            }
            eps
        }
    };
    for e in &mut episodes {
        e.label = whole_body_episode_label(bodies, e.start, e.end);
    }
    if !cycle_labels.is_empty() {
        let named = &cycle_labels;
        let others = |start: usize, end: usize| {
            bodies
                .iter()
                .filter(|b| {
                    b.segments.iter().any(|g| {
                        g.start < end
                            && g.end > start
                            && !vocabulary::is_still(g.label.as_deref().unwrap_or(""))
                    })
                })
                .count()
        };
        for e in &mut episodes {
            if let Some(n) = named.iter().find(|n| n.start == e.start) {
                let more = others(e.start, e.end).saturating_sub(1);
                e.label = vocabulary::leading(&n.label, more);
            }
        }
    }
    for a in &mut activities {
        a.episodes = activities::overlapping_episodes(&episodes, a.start, a.end);
    }
    Ok(WholeBody {
        sequence: SequenceAnnotation { intervals, symbols: wb.symbols, labels, episodes, activities },
        window: window_used.or(Some(voting.window)),
        threshold: threshold_used.map(|t| t as f64),
    })
}

/// The time of frame `f` from the take's start, seconds (0 at a rate that is not positive).
fn frame_seconds(f: usize, frame_rate: f64) -> f64 {
    if frame_rate > 0.0 { f as f64 / frame_rate } else { 0.0 }
}

/// Episodes of cycles (`cycles`): frames and ids as found, the leading body's strokes as symbols, and
/// its strokes as one phrase for a label (`LeftUpLeg swings forward then back`); a cycle without a
/// leader is `all hold still`.
pub(crate) fn cycle_episodes(
    found: &[cycles::Cycle],
    bodies: &[BodyAnnotation],
    frame_rate: f64,
) -> Vec<EpisodeAnnotation> {
    let seconds = |f: usize| frame_seconds(f, frame_rate);
    found
        .iter()
        .map(|c| {
            let (symbols, label) = match c.leader.and_then(|l| bodies.get(l)) {
                None => (Vec::new(), vocabulary::moving_bodies(&[], None)),
                Some(body) => {
                    let inside: Vec<(usize, usize, u32)> = cycles::occurrences(body)
                        .into_iter()
                        .filter(|r| r.0 + r.1 >= 2 * c.start && r.0 + r.1 < 2 * c.end)
                        .collect();
                    let labels: Vec<&str> = inside
                        .iter()
                        .filter_map(|r| {
                            body.segments.iter().find(|g| g.start == r.0).and_then(|g| g.label.as_deref())
                        })
                        .collect();
                    (inside.iter().map(|r| r.2).collect(), vocabulary::strokes_phrase(&body.name, &labels))
                }
            };
            EpisodeAnnotation {
                id: c.id,
                start: c.start,
                end: c.end,
                start_time: seconds(c.start),
                end_time: seconds(c.end),
                symbols,
                label,
            }
        })
        .collect()
}

/// Whole-body cuts (frames) from per-body cuts: every body's cut is a candidate; its support is the number
/// of bodies with a cut within `tol` frames of it. Candidates with support of at least a quarter of the
/// bodies that cut at all (and at least 2) are kept strongest first (ties: earlier frame), each
/// suppressing candidates within `2·tol` of it. Sorted.
pub(crate) fn consensus_cuts(body_cuts: &[Vec<usize>], tol: usize) -> Vec<usize> {
    let voters = body_cuts.iter().filter(|c| !c.is_empty()).count();
    let need = voters.div_ceil(4).max(2);
    let mut candidates: Vec<(usize, usize)> = body_cuts
        .iter()
        .flatten()
        .map(|&f| {
            let support = body_cuts.iter().filter(|c| c.iter().any(|&g| g.abs_diff(f) <= tol)).count();
            (support, f)
        })
        .filter(|&(support, _)| support >= need)
        .collect();
    candidates.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
    let mut kept: Vec<usize> = Vec::new();
    for (_, f) in candidates {
        if kept.iter().all(|&k| k.abs_diff(f) > 2 * tol) {
            kept.push(f);
        }
    }
    kept.sort_unstable();
    kept
}

/// Frame cuts as cut positions in a sequence of contiguous `intervals`: the interval start nearest each
/// frame (position 0 and repeats dropped).
pub(crate) fn interval_cuts(intervals: &[[usize; 2]], frames: &[usize]) -> Vec<usize> {
    let mut cuts: Vec<usize> = frames
        .iter()
        .filter_map(|&f| (1..intervals.len()).min_by_key(|&i| intervals[i][0].abs_diff(f)))
        .collect();
    cuts.dedup();
    cuts
}

/// Voting Experts over a symbol sequence whose symbols cover frame `intervals`; episodes in frames.
pub(crate) fn find_episodes(
    voting: &VotingExperts,
    symbols: &[u32],
    intervals: &[[usize; 2]],
    labels: &std::collections::BTreeMap<u32, String>,
    frame_rate: f64,
) -> (Vec<EpisodeAnnotation>, Option<usize>, Option<usize>) {
    if symbols.is_empty() {
        return (Vec::new(), None, None);
    }
    let analysis = voting.analyse(symbols);
    let out = episodes_at(symbols, &analysis.cuts, intervals, labels, frame_rate);
    (out, Some(analysis.window), Some(analysis.threshold))
}

/// The episodes that `cuts` (positions in `symbols`) make, in frames, labelled.
pub(crate) fn episodes_at(
    symbols: &[u32],
    cuts: &[usize],
    intervals: &[[usize; 2]],
    labels: &std::collections::BTreeMap<u32, String>,
    frame_rate: f64,
) -> Vec<EpisodeAnnotation> {
    let eps = ve::episodes(symbols, cuts);
    let seconds = |f: usize| frame_seconds(f, frame_rate);
    eps.into_iter()
        .filter_map(|e| {
            let start = intervals.get(e.start)?[0];
            let end = intervals.get(e.end.checked_sub(1)?)?[1];
            let parts: Vec<(&str, usize)> = (e.start..e.end)
                .filter_map(|k| {
                    let l = labels.get(symbols.get(k)?).map(String::as_str).unwrap_or("?");
                    Some((l, intervals.get(k).map_or(1, |i| i[1] - i[0])))
                })
                .collect();
            Some(EpisodeAnnotation {
                id: e.id,
                start,
                end,
                start_time: seconds(start),
                end_time: seconds(end),
                symbols: e.symbols,
                label: vocabulary::summary(&parts),
            })
        })
        .collect()
}

/// A whole-body episode's label: the bodies that move (a primitive that is not still) over at least half
/// of its frames, fastest first (frame-weighted mean of their segments' peak speed;
/// [`vocabulary::moving_bodies`]; one body alone: its own episode-style summary over those frames).
pub(crate) fn whole_body_episode_label(bodies: &[BodyAnnotation], start: usize, end: usize) -> String {
    let span = end.saturating_sub(start).max(1);
    let mut moving: Vec<(f64, &str, String)> = Vec::new();
    for b in bodies {
        let mut parts: Vec<(&str, usize)> = Vec::new();
        let (mut frames, mut speed) = (0, 0.0);
        for g in &b.segments {
            let overlap = g.end.min(end).saturating_sub(g.start.max(start));
            let label = g.label.as_deref().unwrap_or("?");
            if overlap > 0 && !vocabulary::is_still(label) {
                frames += overlap;
                parts.push((label, overlap));
                let p = |n: &str| g.params.get(n).copied().unwrap_or(0.0);
                let d = (g.end - g.start) as f64;
                speed +=
                    overlap as f64 * peak_speed(&["omega", "tau", "duration"], &[p("omega"), p("tau"), d]);
            }
        }
        if 2 * frames >= span {
            moving.push((speed / frames.max(1) as f64, b.name.as_str(), vocabulary::summary(&parts)));
        }
    }
    moving.sort_by(|a, b| b.0.total_cmp(&a.0));
    let names: Vec<&str> = moving.iter().map(|m| m.1).collect();
    vocabulary::moving_bodies(&names, moving.first().map(|m| m.2.as_str()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn consensus_keeps_cuts_that_enough_bodies_share() {
        // eight bodies cut; a quarter is 2. Frame ~100: four bodies within 3 frames; frame 300: two
        // bodies; frame 200 and 400: one body each (not enough).
        let cuts = vec![
            vec![100, 300],
            vec![102, 200],
            vec![98],
            vec![101, 302],
            vec![400],
            vec![500],
            vec![600],
            vec![700],
            vec![],
        ];
        assert_eq!(consensus_cuts(&cuts, 3), vec![100, 300]);
        // with a tolerance of 1 frame, 101 is the best supported (100, 101 and 102 are all within 1 of it)
        // and suppresses its neighbours; 300 and 302 are 2 apart and no longer agree
        assert_eq!(consensus_cuts(&cuts, 1), vec![101]);
    }

    #[test]
    fn consensus_needs_two_bodies_and_suppresses_neighbours() {
        assert!(consensus_cuts(&[vec![50]], 3).is_empty());
        assert!(consensus_cuts(&[], 3).is_empty());
        // 10 and 14 both have support 2 (each within 4 of the other); the earlier wins, the other is within
        // 2·tol and is suppressed
        assert_eq!(consensus_cuts(&[vec![10], vec![14]], 4), vec![10]);
        // far apart pairs both survive
        assert_eq!(consensus_cuts(&[vec![10, 90], vec![11, 91]], 2), vec![10, 90]);
    }

    #[test]
    fn frame_cuts_map_to_the_nearest_interval_start() {
        let intervals = [[0, 5], [5, 9], [9, 20], [20, 30]];
        assert_eq!(interval_cuts(&intervals, &[8, 21]), vec![2, 3]);
        // a frame before the first boundary maps to position 1, never 0
        assert_eq!(interval_cuts(&intervals, &[0]), vec![1]);
        assert!(interval_cuts(&[[0, 30]], &[10]).is_empty());
        let eps = episodes_at(&[0, 1, 0, 1], &[2], &intervals, &Default::default(), 10.0);
        assert_eq!(eps.len(), 2);
        assert_eq!((eps[0].start, eps[0].end, eps[1].start, eps[1].end), (0, 9, 9, 30));
        assert_eq!(eps[0].id, eps[1].id, "the same symbol string is the same episode");
    }
}
