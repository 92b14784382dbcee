//! The annotation document: what the analysis found in a take, in one serde type tree that every output
//! carries (glTF `extras`, USD `customLayerData`, `mocapseg segment --json`). Its JSON Schema is generated
//! from these types into `schemas/annotation.schema.json`; a test keeps the two in step.
//!
//! This module only defines the document and small queries on it; the analysis that fills it lives in
//! `segment` and `understand`, and the writers decide where each part goes in their format.

use std::collections::BTreeMap;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The whole document for one take.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Annotation {
    /// The version of this document's shape.
    pub version: u32,
    /// Frames per second of the take the frames refer to.
    pub frame_rate: f64,
    /// Number of frames in the take.
    pub frames: usize,
    /// What produced it.
    pub settings: Settings,
    /// One entry per rigid body, in the order the bodies were found.
    pub bodies: Vec<BodyAnnotation>,
    /// The whole-body sequence: the union of all bodies' key frames cuts the take into intervals, each
    /// interval's tuple of per-body primitives being one whole-body symbol.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub whole_body: Option<SequenceAnnotation>,
    /// What the analysis could not do as asked, one entry each: markers a marker set names that the take
    /// lacks, bodies it could not build or model (and why), bodies segmented under a fallback bound.
    /// Empty when there were none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<AnalysisWarning>,
    /// The markers whose gaps `--fill-gaps` filled, each with its filled stretches and how each was filled
    /// (`crate::fill`): filled samples are not measured ones. Absent when nothing was filled.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub filled: Vec<FilledMarker>,
    /// The foot strikes and foot offs `--gait-events` found from the foot markers (`crate::gait`), in
    /// frame order. The events the file already had are not here: they stay the file's, in every output.
    /// Absent when none was asked or found.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub gait_events: Vec<GaitEventAnnotation>,
}

/// One detected gait event.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct GaitEventAnnotation {
    /// "Foot Strike" or "Foot Off", as Vicon Nexus labels them.
    pub label: String,
    /// "Left" or "Right" (C3D `EVENT:CONTEXTS`).
    pub context: String,
    /// The frame, 0-based.
    pub frame: usize,
    /// `frame / frame_rate`, seconds. (A C3D output's `EVENT:TIMES` count from the capture's start: this
    /// plus `(first_frame - 1) / frame_rate`.)
    pub time: f64,
    /// "detected": found by mocapseg, never a lab's.
    pub source: String,
}

/// One marker's filled stretches.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct FilledMarker {
    /// The marker's label.
    pub marker: String,
    /// In frame order.
    pub stretches: Vec<FilledStretch>,
}

/// Frames `[start, end)`, 0-based, of a marker that were missing and were filled.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct FilledStretch {
    pub start: usize,
    pub end: usize,
    /// `start / frame_rate`, seconds.
    pub start_time: f64,
    /// `end / frame_rate`, seconds.
    pub end_time: f64,
    /// "rigid" (from the marker's rigid body, seen through its other markers: `donors`) or "curve" (a
    /// cubic curve between the samples on either side).
    pub method: String,
    /// The markers that carried a rigid fill.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub donors: Vec<String>,
}

/// One thing the analysis could not do as asked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct AnalysisWarning {
    /// The body it concerns, if one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body: Option<String>,
    /// What kind of problem, for programs: "missing-markers", "unbuilt-body", "unmodellable-body",
    /// "infeasible-bound", "fallback-bound", "excluded-markers".
    pub kind: String,
    /// The same for people: one line.
    pub message: String,
}

/// The options that produced an annotation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Settings {
    /// Cost model: "linear", "newton", "l2", "poly"; "none" when nothing was segmented (a document that
    /// only lists filled gaps).
    pub model: String,
    /// Polynomial degree, for `poly`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub degree: Option<usize>,
    /// Solver: "segments" (exactly K), "max-error" (fewest K with total error ≤ D), "max-error-linf"
    /// (fewest K with every marker's error on every segment ≤ D).
    pub solver: String,
    /// K, for `segments`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub segments: Option<usize>,
    /// D, for the bounded solvers (metres² for the sum, metres for L∞).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bound: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_len: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_len: Option<usize>,
    /// How primitives were made: "strokes" (the default: each body's turns along its main axis, see the
    /// README), "uniform" (with `quant_step`) or "codebook" (with `codebook`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub primitives: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quant_step: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub codebook: Option<usize>,
    /// Voting Experts window and threshold, when episodes were found.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threshold: Option<f64>,
}

/// One rigid body's segments, motion sequence and episodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct BodyAnnotation {
    /// The body's name (a BVH joint's name, a marker-set body's name).
    pub name: String,
    /// The joint or markers it is made of.
    pub markers: Vec<String>,
    /// The cost model ("linear", "newton", "l2", "poly2", ...).
    pub model: String,
    /// The solver ("k", "max-error", "max-error-linf", "penalised").
    pub solver: String,
    /// How the solver reached its answer ("k-link", "lagrangian", "k-link exact", "pruned dag", "greedy").
    pub method: String,
    /// Sum of the segments' errors (metres²), or their maximum for L∞ (metres).
    pub total_error: f64,
    /// What the markers' positions are measured in: "parent NAME" (that body's frame, relative to the joint
    /// centre), "own" (the body's own centroid: a parentless body's rotation), "world" (positions in the
    /// world, for the translation model), "skeleton" (a skeleton joint's children in its parent's frame).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame: Option<String>,
    /// The bound this body was segmented under, where it differs from `settings.bound` (a fallback), with
    /// the reason.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bound: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bound_reason: Option<String>,
    pub segments: Vec<SegmentAnnotation>,
    /// Episodes of this body's motion sequence (empty when not asked for).
    #[serde(default)]
    pub episodes: Vec<EpisodeAnnotation>,
    /// Where the body rests on the floor (a foot's stance: its start is the foot strike, its end the foot
    /// off), in order; absent when it never does. From its points' speed and height
    /// (`understand::contacts`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub contacts: Vec<ContactAnnotation>,
    /// The sparse keys of the channels that move this body, when `--key-error` chose them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub keys: Option<BodyKeys>,
}

/// What `--key-error D` keeps of the channels that move a body: a skeleton joint's body its rotation, a
/// translation body (`NAME translation`) its joint's translation, a marker body its markers' positions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct BodyKeys {
    /// The bound D asked for, metres (the whole chain's: each channel was held to its share).
    pub bound: f64,
    /// Keys over the body's channels (one per channel per kept frame).
    pub keys: usize,
    /// The frames at which any of them has a key, 0-based, increasing.
    pub frames: Vec<usize>,
    /// The largest error the interpolated channels reach, metres (a rotation's at its lever arm, the
    /// farthest point it moves).
    pub error: f64,
}

/// A stretch of frames `[start, end)`, 0-based, in which a body rests on the floor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ContactAnnotation {
    pub start: usize,
    pub end: usize,
    /// `start / frame_rate`, seconds.
    pub start_time: f64,
    /// `end / frame_rate`, seconds.
    pub end_time: f64,
}

/// One segment: frames `[start, end)`, 0-based, with its fit and primitive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct SegmentAnnotation {
    pub start: usize,
    pub end: usize,
    /// `start / frame_rate`, seconds.
    pub start_time: f64,
    /// `end / frame_rate`, seconds (the segment covers times up to the last frame before it).
    pub end_time: f64,
    /// Sum over the body's markers of squared reconstruction error, metres².
    pub error: f64,
    /// The largest marker's root of summed squared error on this segment, metres (eq. 5's quantity).
    pub error_linf: f64,
    /// The model's fitted parameters by name (e.g. newton: `omega`, `tau`, `axis_x`…).
    #[serde(default)]
    pub params: BTreeMap<String, f64>,
    /// The motion primitive's symbol, when primitives were made.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub symbol: Option<u32>,
    /// The primitive's readable name, at most 64 characters: `<body> <phrase>`. Rotation (newton):
    /// `holds still`, `swings forward|back|left|right|up|down` (where the body's children move),
    /// `turns left|right` (about the vertical), `tips forward|back|left|right` (an upright line through
    /// the joint), then `steadily`, `, speeding up`, `, slowing`, or `X then Y` when the turn reverses.
    /// Translation: `stands`, `rises`, `falls`, `steps|walks|runs forward|back|left|right`. Directions
    /// are the subject's (its left from the take's left/right names; else facing +Z) in the parent's frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
}

/// A sequence of symbols over frame intervals, with its episodes (the whole-body sequence).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct SequenceAnnotation {
    /// Intervals `[start, end)` in frames, contiguous, covering the take.
    pub intervals: Vec<[usize; 2]>,
    /// One symbol per interval.
    pub symbols: Vec<u32>,
    /// The readable name of each distinct symbol, by symbol, at most 64 characters: of the bodies that
    /// move (whose primitive is not `holds still` or `stands`), the fastest one's label and how many others
    /// move (`LeftLeg swings back then forward; 12 others move`), or `all hold still`.
    #[serde(default)]
    pub labels: BTreeMap<u32, String>,
    #[serde(default)]
    pub episodes: Vec<EpisodeAnnotation>,
    /// Activities: maximal stretches where the same episodes recur ("jumping jacks", "walking"); their
    /// boundaries are where behaviour changes. Empty when not found or not asked for.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub activities: Vec<ActivityAnnotation>,
}

/// An activity: frames `[start, end)`, 0-based, half-open like segments; a maximal stretch where the same
/// movements recur, found by `understand::activities` from the bodies' segments and primitives. The
/// activities of a take are contiguous and cover it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ActivityAnnotation {
    /// Shared by every recurrence of the same activity in the take; numbered from 0 in order of first
    /// appearance.
    pub id: u32,
    /// First frame (0-based, inclusive).
    pub start: usize,
    /// One past the last frame (exclusive).
    pub end: usize,
    /// `start / frame_rate`, seconds.
    pub start_time: f64,
    /// `end / frame_rate`, seconds.
    pub end_time: f64,
    /// A readable name, at most 64 characters: the bodies that turn fastest ("Knee L+R" for a left/right
    /// pair) and the number of repeats ("×12") when the movement is periodic, or "still".
    #[schemars(length(max = 64))]
    pub label: String,
    /// The ids of the whole-body episodes that overlap it.
    #[serde(default)]
    pub episodes: Vec<u32>,
    /// The library-wide motion it belongs to (exports of `mocapseg library build --to`, where `label` is
    /// then the motion's name); absent in a take analysed alone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motion: Option<u32>,
}

/// An episode: a run of consecutive segments (or intervals). A body's episodes are cut by Voting Experts
/// over its primitive occurrences; the whole body's (by default, `--whole-body cycles`) are cycles of each
/// activity's leading body: one stride, one jumping jack.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct EpisodeAnnotation {
    /// A body's episode: shared by every repeat of the same symbol string. A whole-body cycle: shared by
    /// the cycles in which the three bodies leading their activity make the same strokes.
    pub id: u32,
    /// First and one-past-last frame.
    pub start: usize,
    pub end: usize,
    pub start_time: f64,
    pub end_time: f64,
    /// The symbols inside, in order.
    pub symbols: Vec<u32>,
    /// A readable name, at most 64 characters. A body's episode: its symbols' label that covers the most
    /// frames, then `(+N more)` for the N other distinct ones. A whole-body episode: the bodies that move
    /// over at least half of its frames, most moving first (`A, B and N more move`; one body: that body's
    /// summary; none: `all hold still`).
    pub label: String,
}

/// The current document version.
pub const VERSION: u32 = 1;

impl Annotation {
    /// A document with no analysis, for what a take carries without one (filled gaps): model and solver
    /// "none", no bodies.
    pub fn without_analysis(frame_rate: f64, frames: usize) -> Annotation {
        Annotation {
            version: VERSION,
            frame_rate,
            frames,
            settings: Settings {
                model: "none".into(),
                degree: None,
                solver: "none".into(),
                segments: None,
                bound: None,
                min_len: None,
                max_len: None,
                primitives: None,
                quant_step: None,
                codebook: None,
                window: None,
                threshold: None,
            },
            bodies: Vec::new(),
            whole_body: None,
            warnings: Vec::new(),
            filled: Vec::new(),
            gait_events: Vec::new(),
        }
    }
}

/// The JSON Schema of [`Annotation`], as checked in at `schemas/annotation.schema.json`.
pub fn schema_json() -> String {
    let schema = schemars::schema_for!(Annotation);
    let mut s = serde_json::to_string_pretty(&schema).unwrap_or_default();
    s.push('\n');
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checked_in_schema_matches_the_types() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/schemas/annotation.schema.json");
        let generated = schema_json();
        if std::env::var_os("MOCAPSEG_BLESS").is_some() {
            std::fs::write(path, &generated).unwrap();
        }
        let on_disk = std::fs::read_to_string(path).unwrap_or_default();
        assert!(
            on_disk == generated,
            "schemas/annotation.schema.json differs from the types; regenerate with MOCAPSEG_BLESS=1 cargo test annotation"
        );
    }

    #[test]
    fn document_round_trips_through_json() {
        let doc = Annotation {
            version: VERSION,
            frame_rate: 120.0,
            frames: 10,
            settings: Settings {
                model: "newton".into(),
                degree: None,
                solver: "segments".into(),
                segments: Some(2),
                bound: None,
                min_len: Some(2),
                max_len: None,
                primitives: Some("uniform".into()),
                quant_step: Some(vec![0.1, 0.2]),
                codebook: None,
                window: Some(4),
                threshold: Some(2.0),
            },
            bodies: vec![BodyAnnotation {
                name: "LeftKnee".into(),
                markers: vec!["LeftAnkle".into()],
                model: "newton".into(),
                solver: "k".into(),
                method: "k-link".into(),
                total_error: 0.25,
                segments: vec![SegmentAnnotation {
                    start: 0,
                    end: 10,
                    start_time: 0.0,
                    end_time: 10.0 / 120.0,
                    error: 0.25,
                    error_linf: 0.5,
                    params: BTreeMap::from([("omega".to_string(), 0.5)]),
                    symbol: Some(3),
                    label: Some("LeftKnee swings back, slowing".into()),
                }],
                episodes: vec![],
                contacts: Vec::new(),
                keys: None,
                frame: Some("skeleton".into()),
                bound: None,
                bound_reason: None,
            }],
            whole_body: None,
            warnings: vec![AnalysisWarning {
                body: Some("Hips".into()),
                kind: "fallback-bound".into(),
                message: "Hips: segmented under 0.03 m".into(),
            }],
            filled: vec![FilledMarker {
                marker: "LTOE".into(),
                stretches: vec![FilledStretch {
                    start: 3,
                    end: 5,
                    start_time: 0.025,
                    end_time: 5.0 / 120.0,
                    method: "rigid".into(),
                    donors: vec!["LHEE".into(), "LANK".into(), "LMT5".into()],
                }],
            }],
            gait_events: vec![GaitEventAnnotation {
                label: "Foot Strike".into(),
                context: "Left".into(),
                frame: 4,
                time: 4.0 / 120.0,
                source: "detected".into(),
            }],
        };
        let text = serde_json::to_string(&doc).unwrap();
        let back: Annotation = serde_json::from_str(&text).unwrap();
        assert_eq!(back, doc);
    }
}
