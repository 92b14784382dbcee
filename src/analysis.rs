//! The analysis pipeline, end to end: a Take (or a plain signal) → rigid bodies → optimal segmentation per
//! body → motion primitives → episodes → the [`Annotation`] document. This is the one module that knows
//! every stage; each stage knows only the one before it. No file formats here: readers made the Take,
//! writers take the Annotation.

use std::time::Instant;

use crate::annotation::{
    AnalysisWarning, Annotation, BodyAnnotation, ContactAnnotation, EpisodeAnnotation, SegmentAnnotation,
    SequenceAnnotation, Settings, VERSION,
};
use crate::bodies::{self, BodyKind, MarkerSet, RigidBody};
use crate::library::summary::TakeSummary;
use crate::segment::cost::{Constraints, Cost};
use crate::segment::signal::{L2, Poly, Signal};
use crate::segment::{self, Model, Request, Segmentation, Solver};
use crate::understand::episodes::{self as ve, VotingExperts};
use crate::understand::primitives::{self, Labeller, Quantizer};
use crate::understand::strokes;
use crate::understand::vocabulary::{self, RotationLabeller};
use crate::understand::{activities, contacts, cycles};
use crate::{Error, Result, Take};

/// The cost model, by its command-line name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelChoice {
    Linear,
    Newton,
    /// The direct per-segment newton fit (slow; for comparison).
    NewtonDirect,
    L2,
    Poly(usize),
    /// The translation bodies' model (not chosen on the command line: every translation body takes it).
    Translation,
}

impl ModelChoice {
    /// Parses `linear`, `newton`, `newton-direct`, `l2`, `poly` (with `degree`).
    pub fn parse(name: &str, degree: usize) -> Result<ModelChoice> {
        Ok(match name {
            "linear" => ModelChoice::Linear,
            "newton" => ModelChoice::Newton,
            "newton-direct" => ModelChoice::NewtonDirect,
            "l2" => ModelChoice::L2,
            "poly" if (1..=3).contains(&degree) => ModelChoice::Poly(degree),
            "poly" => {
                return Err(Error::Invalid(format!("--degree {degree}: poly takes a degree from 1 to 3")));
            }
            _ => {
                return Err(Error::Invalid(format!(
                    "--model {name}: expected linear, newton, newton-direct, l2 or poly"
                )));
            }
        })
    }

    /// The name in the output.
    pub fn name(self) -> String {
        match self {
            ModelChoice::Linear => "linear".into(),
            ModelChoice::Newton => "newton".into(),
            ModelChoice::NewtonDirect => "newton-direct".into(),
            ModelChoice::L2 => "l2".into(),
            ModelChoice::Translation => "translation".into(),
            ModelChoice::Poly(d) => format!("poly{d}"),
        }
    }
}

/// Where a C3D take's rigid bodies come from.
#[derive(Debug, Clone, Default)]
pub enum BodySource {
    /// Automatic grouping of markers whose pairwise distances stay nearly constant.
    #[default]
    Auto,
    /// A marker-set file or preset.
    Set(MarkerSet),
}

/// Everything the analysis needs to be told.
#[derive(Debug, Clone)]
pub struct Options {
    pub model: ModelChoice,
    pub solver: Solver,
    pub min_len: usize,
    pub max_len: Option<usize>,
    pub bodies: BodySource,
    /// Only these bodies (by name, exact); empty: all.
    pub only: Vec<String>,
    /// Not these bodies (by name, exact).
    pub exclude: Vec<String>,
    /// A body that an explicit bound cannot fit is an error, not a warning.
    pub strict: bool,
    /// The solver is the default one (no solver option given): a body that cannot meet its bound gets
    /// the least bound it can meet instead (recorded in the annotation).
    pub solver_is_default: bool,
    /// Make primitives (and, with `episodes`, episodes).
    pub primitives: Option<Quantizer>,
    pub episodes: Option<VotingExperts>,
    /// How the whole body's episodes are found (with `episodes`).
    pub whole_body: WholeBodyEpisodes,
}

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

/// Tolerance (metres, standard deviation of a pairwise distance) of the automatic marker grouping.
pub const AUTO_GROUP_TOLERANCE: f64 = 0.01;

/// What one body took, for the table view.
#[derive(Debug, Clone)]
pub struct Timing {
    pub body: String,
    pub seconds: f64,
}

/// Rigid bodies of a take: the skeleton's joints (and the root's translation), else marker groups; with
/// what could not be built. Model outputs (C3D angles, forces, moments, powers) never become bodies.
pub fn take_bodies(take: &Take, source: &BodySource) -> bodies::Bodies {
    if take.skeleton.is_some() {
        return bodies::skeleton_bodies(take);
    }
    let Some(markers) = take.markers.as_ref() else { return bodies::Bodies::default() };
    let outputs = bodies::model_outputs(take);
    let mut seen = vec![false; markers.count()];
    for f in 0..take.frames {
        for (i, s) in seen.iter_mut().enumerate() {
            *s = *s || markers.valid(f, i);
        }
    }
    let usable: Vec<usize> =
        (0..markers.count()).filter(|&i| seen[i] && !outputs.get(i).copied().unwrap_or(false)).collect();
    let mut out = match source {
        BodySource::Set(set) => bodies::marker_bodies(take, set, &outputs),
        BodySource::Auto => bodies::auto_bodies(take, AUTO_GROUP_TOLERANCE, &usable),
    };
    let n_out = outputs.iter().filter(|&&o| o).count();
    if n_out > 0 {
        let names: Vec<&str> = markers
            .labels
            .iter()
            .zip(&outputs)
            .filter(|(_, o)| **o)
            .map(|(l, _)| l.as_str())
            .take(4)
            .collect();
        out.warnings.push(bodies::BodyWarning {
            body: None,
            kind: "excluded-markers",
            message: format!(
                "{n_out} points are model outputs (angles, forces, moments, powers), not markers, and join no body: {}{}",
                names.join(", "),
                if n_out > names.len() { ", ..." } else { "" }
            ),
        });
    }
    out
}

/// The analysis's warning for a body the builder reported.
fn warning(w: bodies::BodyWarning) -> AnalysisWarning {
    AnalysisWarning { body: w.body, kind: w.kind.to_string(), message: w.message }
}

/// One body's result, for [`annotate`].
struct BodyResult {
    seg: Segmentation,
    markers: Vec<String>,
    frame: String,
    bound: Option<(f64, String)>,
    /// The markers of the per-marker parameters (see [`param_map`]).
    fitted: Vec<String>,
    /// The body's markers' mean position (for the labels' directions).
    reach: Option<[f64; 3]>,
    /// A rotation body's rotation path, for the stroke primitives ([`strokes::rotation_path`]).
    path: Option<Vec<[f64; 3]>>,
    /// Where it rests on the floor ([`contacts`]).
    contacts: Vec<[usize; 2]>,
}

/// Analyses a take: every body segmented (in parallel), then primitives and episodes as asked.
pub fn analyse_take(take: &Take, options: &Options) -> Result<(Annotation, Vec<Timing>)> {
    if !matches!(options.model, ModelChoice::Linear | ModelChoice::Newton | ModelChoice::NewtonDirect) {
        return Err(Error::Invalid(format!(
            "{}: --model {} is for signals (CSV/NPY); a take's bodies take linear or newton",
            take.source.file_name,
            options.model.name()
        )));
    }
    if let Some(max) = options.max_len.filter(|&m| m < options.min_len.max(1)) {
        return Err(Error::Invalid(format!(
            "--max-len {max} is shorter than --min-len {}: no segment length is allowed",
            options.min_len.max(1)
        )));
    }
    let found = take_bodies(take, &options.bodies);
    let mut warnings: Vec<AnalysisWarning> = found.warnings.into_iter().map(warning).collect();
    let mut bodies = found.bodies;
    if !options.only.is_empty() {
        for name in &options.only {
            if !bodies.iter().any(|(b, _)| &b.name == name) {
                let names: Vec<&str> = bodies.iter().map(|(b, _)| b.name.as_str()).collect();
                return Err(Error::Invalid(format!(
                    "--body {name}: no such body; the bodies are: {}",
                    names.join(", ")
                )));
            }
        }
        bodies.retain(|(b, _)| options.only.contains(&b.name));
    }
    for name in &options.exclude {
        if !bodies.iter().any(|(b, _)| &b.name == name) {
            let names: Vec<&str> = bodies.iter().map(|(b, _)| b.name.as_str()).collect();
            return Err(Error::Invalid(format!(
                "--exclude-body {name}: no such body; the bodies are: {}",
                names.join(", ")
            )));
        }
    }
    bodies.retain(|(b, _)| !options.exclude.contains(&b.name));
    // A body that cannot see any motion is reported, never segmented into an exact 0.
    bodies.retain(|(b, t)| {
        let reason = match t.motion() {
            None => Some("no valid sample".to_string()),
            Some(m) if m <= bodies::STILL_METRES => Some(match (b.kind, b.joint.is_some()) {
                (BodyKind::Rotation, true) => {
                    "its rotation never changes (it moves only with its parent)".into()
                }
                (BodyKind::Rotation, false) => format!("its markers do not move in its frame ({})", b.frame),
                (BodyKind::Translation, _) => "it never moves".into(),
            }),
            Some(_) => None,
        };
        if let Some(reason) = &reason {
            warnings.push(AnalysisWarning {
                body: Some(b.name.clone()),
                kind: "unmodellable-body".into(),
                message: format!("body {}: not segmented: {reason}", b.name),
            });
        }
        reason.is_none()
    });
    if let (true, BodySource::Set(set), Some(m)) = (bodies.is_empty(), &options.bodies, take.markers.as_ref())
        && warnings.iter().all(|w| w.kind == "unbuilt-body" || w.kind == "excluded-markers")
    {
        let names: Vec<&str> = m.labels.iter().map(String::as_str).take(12).collect();
        return Err(Error::Invalid(format!(
            "{}: the marker set \"{}\" names none of the take's {} markers ({}{})",
            take.source.file_name,
            set.name,
            m.count(),
            names.join(", "),
            if m.count() > names.len() { ", ..." } else { "" }
        )));
    }
    if bodies.is_empty() {
        let why: Vec<&str> = warnings.iter().map(|w| w.message.as_str()).take(3).collect();
        return Err(Error::NothingToSegment(format!(
            "{}: no rigid body to segment ({})",
            take.source.file_name,
            if why.is_empty() {
                if take.skeleton.is_none() && take.markers.is_none() {
                    "no skeleton, no markers".to_string()
                } else {
                    "no body could be built".to_string()
                }
            } else {
                why.join("; ")
            }
        )));
    }
    if take.frames == 0 {
        return Err(Error::NothingToSegment(format!("{}: no frames to segment", take.source.file_name)));
    }
    if options.min_len > take.frames {
        warnings.push(AnalysisWarning {
            body: None,
            kind: "min-len".into(),
            message: format!(
                "--min-len {} is longer than the take ({} frames): every body is one segment",
                options.min_len, take.frames
            ),
        });
    }
    let rotation_model = match options.model {
        ModelChoice::Linear => Model::Linear,
        ModelChoice::NewtonDirect => Model::NewtonDirect,
        _ => Model::Newton,
    };
    let model_of = |b: &RigidBody| match b.kind {
        BodyKind::Rotation => rotation_model,
        BodyKind::Translation => Model::Translation,
    };
    let request = request(options, take.frames);
    type Done = (Result<(segment::Outcome, Option<segment::Outcome>)>, f64);
    let results: Vec<Done> = {
        use rayon::prelude::*;
        // Largest bodies first (markers, as every body has the same frames), each taken by the next free
        // thread, so that no long body starts last and runs alone.
        let mut order: Vec<usize> = (0..bodies.len()).collect();
        order.sort_by_key(|&i| std::cmp::Reverse(bodies[i].1.markers));
        let mut done: Vec<(usize, Done)> = order
            .into_iter()
            .par_bridge()
            .map(|i| {
                let (b, t) = &bodies[i];
                let t0 = Instant::now();
                let model = model_of(b);
                let r = segment::segment_body_checked(b, t, model, &request).and_then(|first| {
                    // The default bound is a default: a body that cannot meet it gets the least it can.
                    let again = match (&first, options.solver_is_default, request.solver) {
                        (segment::Outcome::Infeasible { least, .. }, true, Solver::MaxErrorLinf(_)) => {
                            let fallback = Request { solver: Solver::MaxErrorLinf(*least), ..request };
                            Some(segment::segment_body_checked(b, t, model, &fallback)?)
                        }
                        _ => None,
                    };
                    Ok((first, again))
                });
                (i, (r, t0.elapsed().as_secs_f64()))
            })
            .collect();
        done.sort_by_key(|(i, _)| *i);
        done.into_iter().map(|(_, r)| r).collect()
    };
    let mut done = Vec::with_capacity(results.len());
    let mut timings = Vec::with_capacity(results.len());
    let bound_text = |s: Solver| match s {
        Solver::MaxErrorLinf(d) => format!("--max-error-linf {d}"),
        Solver::MaxError(d) => format!("--max-error {d}"),
        Solver::K(k) => format!("--segments {k}"),
        Solver::Penalised(p) => format!("--penalty {p}"),
    };
    let (world, point_ids) = WorldPoints::new(take, &bodies);
    let at = |i: usize, f: usize| world.at(i, f);
    let points = contacts::Points { frames: take.frames, at: &at };
    let floor = contacts::floor(&points, &point_ids.concat());
    for (((b, t), (r, secs)), ids) in bodies.iter().zip(results).zip(&point_ids) {
        let (first, again) =
            r.map_err(|e| Error::Invalid(format!("{}: body {}: {e}", take.source.file_name, b.name)))?;
        let (seg, bound) = match (first, again) {
            (segment::Outcome::Segmented(s), _) => (s, None),
            (segment::Outcome::Infeasible { least, .. }, Some(segment::Outcome::Segmented(s))) => {
                let reason = format!(
                    "the default bound ({}) cannot be met; {least:.4} m is the least this body can meet (to 0.1%)",
                    bound_text(request.solver)
                );
                warnings.push(AnalysisWarning {
                    body: Some(b.name.clone()),
                    kind: "fallback-bound".into(),
                    message: format!("body {}: segmented under {least:.4} m: {reason}", b.name),
                });
                (s, Some((least, reason)))
            }
            (segment::Outcome::Infeasible { least, message }, _) => {
                let unit = if matches!(request.solver, Solver::MaxError(_)) { "m²" } else { "m" };
                let text = format!(
                    "body {}: not segmented: {message}; the least bound it can meet is {least:.6} {unit} (or leave it out with --exclude-body {})",
                    b.name, b.name
                );
                if options.strict {
                    return Err(Error::Invalid(format!("{}: {text}", take.source.file_name)));
                }
                warnings.push(AnalysisWarning {
                    body: Some(b.name.clone()),
                    kind: "infeasible-bound".into(),
                    message: text,
                });
                continue;
            }
        };
        timings.push(Timing { body: b.name.clone(), seconds: secs });
        // The markers the per-marker parameters belong to, in order: newton fits the moving ones.
        let fitted = match model_of(b) {
            Model::Linear => b.marker_names.clone(),
            Model::Translation => Vec::new(),
            _ => segment::newton::moving(t)
                .into_iter()
                .filter_map(|i| b.marker_names.get(i).cloned())
                .collect(),
        };
        let reach = mean_position(t);
        let path = (matches!(options.primitives, Some(Quantizer::Strokes)) && b.kind == BodyKind::Rotation)
            .then(|| strokes::rotation_path(t));
        done.push(BodyResult {
            seg,
            markers: b.marker_names.clone(),
            frame: b.frame.clone(),
            bound,
            fitted,
            reach,
            path,
            contacts: floor
                .map(|floor| {
                    contacts::contacts(
                        &points,
                        ids,
                        take.frame_rate,
                        floor,
                        &contacts::ContactOptions::default(),
                    )
                })
                .unwrap_or_default(),
        });
    }
    if done.is_empty() {
        let why: Vec<&str> = warnings.iter().rev().map(|w| w.message.as_str()).take(2).collect();
        return Err(Error::Invalid(format!(
            "{}: no body could be segmented: {}",
            take.source.file_name,
            why.join("; ")
        )));
    }
    let segs: Vec<Segmentation> = done.iter().map(|d| d.seg.clone()).collect();
    let markers: Vec<Vec<String>> = done.iter().map(|d| d.markers.clone()).collect();
    let words = Orientation {
        left: take_left(take),
        reach: done.iter().map(|d| d.reach).collect(),
        paths: done.iter_mut().map(|d| d.path.take()).collect(),
    };
    let mut annotation = annotate(take.frame_rate, take.frames, &segs, &markers, &words, options)?;
    let seconds = |f: usize| frame_seconds(f, take.frame_rate);
    for (body, d) in annotation.bodies.iter_mut().zip(&done) {
        body.frame = Some(d.frame.clone());
        body.contacts = d
            .contacts
            .iter()
            .map(|&[start, end]| ContactAnnotation {
                start,
                end,
                start_time: seconds(start),
                end_time: seconds(end),
            })
            .collect();
        if let Some((least, reason)) = &d.bound {
            body.bound = Some(*least);
            body.bound_reason = Some(reason.clone());
        }
    }
    annotation.warnings = warnings;
    // Parameters by name, per fitted marker where the model has per-marker parameters.
    for (body, d) in annotation.bodies.iter_mut().zip(&done) {
        let model = if d.seg.model == "translation" { ModelChoice::Translation } else { options.model };
        for (a, g) in body.segments.iter_mut().zip(&d.seg.segments) {
            a.params = param_map(model, &g.params, &d.fitted);
        }
    }
    Ok((annotation, timings))
}

/// The library's summary of an analysed take ([`crate::library::summary`]): each body of the annotation
/// mapped to the canonical humanoid (a joint by its skeleton's names, a marker body by its markers', a
/// translation body of the root or the largest marker group as the pelvis's path), and where each body's
/// far end is at each frame (a joint's children and end sites, a marker body's centroid).
pub fn summarise(take: &Take, options: &Options, annotation: &Annotation, input: &str) -> TakeSummary {
    use crate::library::humanoid::{self, Part, Segment};
    let found = take_bodies(take, &options.bodies).bodies;
    let joint_parts = take.skeleton.as_ref().map(|sk| {
        let names: Vec<&str> = sk.joints.iter().map(|j| j.name.as_str()).collect();
        humanoid::map_joints(&names)
    });
    let labels: Vec<&str> =
        take.markers.as_ref().map(|m| m.labels.iter().map(String::as_str).collect()).unwrap_or_default();
    let index: Vec<Option<usize>> =
        annotation.bodies.iter().map(|a| found.iter().position(|(b, _)| b.name == a.name)).collect();
    let parts: Vec<Option<Part>> = index
        .iter()
        .map(|i| {
            let (b, _) = &found[(*i)?];
            let own = match (b.joint, &joint_parts) {
                (Some(j), Some(map)) => map.get(j).copied().flatten(),
                _ => {
                    let names: Vec<&str> = b.markers.iter().filter_map(|&m| labels.get(m).copied()).collect();
                    humanoid::marker_body_part(&names)
                }
            };
            match b.kind {
                BodyKind::Rotation => own,
                BodyKind::Translation => {
                    // The pelvis's path: a skeleton root's translation, or the centroid path of a marker
                    // group of the trunk; a lone marker's path (a point body) is no part's.
                    let path = match (b.joint, take.skeleton.as_ref()) {
                        (Some(j), Some(sk)) => sk.joints.get(j).is_some_and(|x| x.parent.is_none()),
                        _ => {
                            b.name.ends_with(" translation")
                                && own.is_some_and(|p| {
                                    matches!(p.segment, Segment::Pelvis | Segment::Spine | Segment::Chest)
                                })
                        }
                    };
                    path.then_some(Part { segment: Segment::PelvisPath, side: None })
                }
            }
        })
        .collect();
    let in_order: Vec<(RigidBody, bodies::BodyTrajectories)> =
        index.iter().filter_map(|i| i.map(|i| found[i].clone())).collect();
    let (world, ids) = WorldPoints::new(take, &in_order);
    // ids per annotation body (in_order drops bodies the annotation lacks, which none does)
    let mut per_body: Vec<Vec<usize>> = Vec::with_capacity(index.len());
    let mut k = 0;
    for i in &index {
        if i.is_some() {
            let mut v = ids[k].clone();
            if in_order[k].0.joint.is_some() && v.len() > 1 {
                v.remove(0);
            }
            per_body.push(v);
            k += 1;
        } else {
            per_body.push(Vec::new());
        }
    }
    let end = |b: usize, f: usize| -> Option<[f64; 3]> {
        let ids = per_body.get(b)?;
        let mut s = [0.0; 3];
        let mut n = 0;
        for &p in ids {
            if let Some(q) = world.at(p, f) {
                s = [s[0] + q[0], s[1] + q[1], s[2] + q[2]];
                n += 1;
            }
        }
        (n > 0).then(|| s.map(|x| x / n as f64))
    };
    crate::library::summary::summarise(input, annotation, &parts, &end)
}

/// The time of frame `f` from the take's start, seconds (0 at a rate that is not positive).
fn frame_seconds(f: usize, frame_rate: f64) -> f64 {
    if frame_rate > 0.0 { f as f64 / frame_rate } else { 0.0 }
}

/// The take's points in the world for the contacts, and which of them make each body: a marker body's
/// markers (ids `0..markers`); a skeleton joint's body, the joint, its child joints and its end sites
/// (what moves with its rotation; ids after the markers, their world positions computed once, f32). A
/// translation body has none: its points belong to the rotation bodies already.
struct WorldPoints<'a> {
    take: &'a Take,
    markers: usize,
    /// Skeleton points per frame: `[frame * per_frame + point]`.
    skeleton: Vec<[f32; 3]>,
    per_frame: usize,
}

impl<'a> WorldPoints<'a> {
    fn new(
        take: &'a Take,
        bodies: &[(RigidBody, bodies::BodyTrajectories)],
    ) -> (WorldPoints<'a>, Vec<Vec<usize>>) {
        let markers = take.markers.as_ref().map_or(0, |m| m.count());
        let mut skeleton = Vec::new();
        let mut per_frame = 0;
        let mut end_base = Vec::new();
        if let Some(sk) = take.skeleton.as_ref().filter(|_| bodies.iter().any(|(b, _)| b.joint.is_some())) {
            let nj = sk.joints.len();
            per_frame = nj;
            for j in &sk.joints {
                end_base.push(per_frame);
                per_frame += j.end_sites.len();
            }
            let frames = take.frames.min(sk.rotations.len().checked_div(nj).unwrap_or(0));
            skeleton.reserve(frames * per_frame);
            for f in 0..frames {
                let w = sk.world_at(f);
                skeleton.extend(w.iter().map(|(_, p)| [p.x as f32, p.y as f32, p.z as f32]));
                for (j, joint) in sk.joints.iter().enumerate() {
                    for e in &joint.end_sites {
                        let q = w[j].1 + w[j].0 * e.offset;
                        skeleton.push([q.x as f32, q.y as f32, q.z as f32]);
                    }
                }
            }
        }
        let ids = bodies
            .iter()
            .map(|(b, _)| match (b.kind, b.joint, take.skeleton.as_ref()) {
                (BodyKind::Translation, _, _) => Vec::new(),
                (_, Some(j), Some(sk)) if j < sk.joints.len() => {
                    let mut ids = vec![markers + j];
                    ids.extend(
                        (0..sk.joints.len()).filter(|&k| sk.joints[k].parent == Some(j)).map(|k| markers + k),
                    );
                    ids.extend((0..sk.joints[j].end_sites.len()).map(|e| markers + end_base[j] + e));
                    ids
                }
                _ => b.markers.clone(),
            })
            .collect();
        (WorldPoints { take, markers, skeleton, per_frame }, ids)
    }

    fn at(&self, point: usize, frame: usize) -> Option<[f64; 3]> {
        let p = if point < self.markers {
            let m = self.take.markers.as_ref()?;
            if !m.valid(frame, point) {
                return None;
            }
            m.get_position(m.index(frame, point))?
        } else {
            *self.skeleton.get(frame * self.per_frame + point - self.markers)?
        };
        p.iter().all(|v| v.is_finite()).then(|| [p[0] as f64, p[1] as f64, p[2] as f64])
    }
}

/// The error–K curve of every body an annotation of this take has (by name), for the Ks that `ks` gives
/// for the body's annotation (exact from its start where affordable, up to its end;
/// [`segment::error_curve`]), with the body's own model as [`analyse_take`] picks it, never above the
/// error of the body's annotated segmentation. Bodies in parallel, in the annotation's order. For the
/// report page, which shows how the error falls with K and where the chosen K sits.
pub fn error_curves(
    take: &Take,
    options: &Options,
    annotation: &Annotation,
    ks: impl Fn(&BodyAnnotation) -> std::ops::RangeInclusive<usize> + Sync,
) -> Result<Vec<segment::ErrorCurve>> {
    use rayon::prelude::*;
    let rotation_model = match options.model {
        ModelChoice::Linear => Model::Linear,
        ModelChoice::NewtonDirect => Model::NewtonDirect,
        _ => Model::Newton,
    };
    let request = request(options, take.frames);
    let bodies = take_bodies(take, &options.bodies).bodies;
    annotation
        .bodies
        .par_iter()
        .filter_map(|a| bodies.iter().find(|(b, _)| b.name == a.name).map(|bt| (a, bt)))
        .map(|(a, (b, t))| {
            let ks = ks(a);
            let kmax = (*ks.end()).min(take.frames / request.constraints.min().max(1)).max(1);
            let model = match b.kind {
                BodyKind::Rotation => rotation_model,
                BodyKind::Translation => Model::Translation,
            };
            let chosen: Vec<usize> = a.segments.iter().map(|g| g.start).collect();
            segment::error_curve(b, t, model, *ks.start()..=kmax, &chosen, request.constraints).map_err(|e| {
                Error::Invalid(format!("{}: body {}: error curve: {e}", take.source.file_name, b.name))
            })
        })
        .collect()
}

/// The annotation of a take with nothing to segment (no skeleton or markers, none that moves, no
/// frames): no bodies, and the reason as its one warning. What `segment` prints for such a take, so that
/// the defaults finish on every file the readers read.
pub fn nothing_to_segment(take: &Take, options: &Options, why: &str) -> Result<Annotation> {
    let plain = Options { episodes: None, primitives: None, ..options.clone() };
    let mut a = annotate(take.frame_rate, take.frames, &[], &[], &Orientation::default(), &plain)?;
    a.warnings.push(AnalysisWarning {
        body: None,
        kind: "nothing-to-segment".into(),
        message: why.to_string(),
    });
    Ok(a)
}

/// What the labels' directions need ([`vocabulary`]): the subject's left, and each body's children's mean
/// position relative to its joint; and what the stroke primitives need: each rotation body's path.
#[derive(Debug, Clone, Default)]
struct Orientation {
    left: Option<[f64; 3]>,
    reach: Vec<Option<[f64; 3]>>,
    paths: Vec<Option<Vec<[f64; 3]>>>,
}

/// The subject's left from the take's paired names: a skeleton's joints at rest, else the markers at the
/// first frame where at least half of them are seen.
fn take_left(take: &Take) -> Option<[f64; 3]> {
    if let Some(sk) = &take.skeleton {
        let mut world: Vec<nalgebra::Vector3<f64>> = Vec::with_capacity(sk.joints.len());
        for j in &sk.joints {
            let base = j.parent.and_then(|p| world.get(p).copied()).unwrap_or_default();
            world.push(base + j.offset);
        }
        let points: Vec<(&str, [f64; 3])> =
            sk.joints.iter().zip(&world).map(|(j, p)| (j.name.as_str(), [p.x, p.y, p.z])).collect();
        return vocabulary::left_from_pairs(&points);
    }
    let m = take.markers.as_ref()?;
    let n = m.count();
    let frames = take.frames.min(m.sample_count() / n.max(1));
    let seen = |f: usize, i: usize| {
        let k = m.index(f, i);
        m.get_residual(k).is_some_and(|r| r >= 0.0) && m.position(k).iter().all(|c| c.is_finite())
    };
    let f = (0..frames).find(|&f| 2 * (0..n).filter(|&i| seen(f, i)).count() >= n.max(1))?;
    let points: Vec<(&str, [f64; 3])> = (0..n)
        .filter(|&i| seen(f, i))
        .map(|i| (m.labels[i].as_str(), m.position(m.index(f, i)).map(f64::from)))
        .collect();
    vocabulary::left_from_pairs(&points)
}

/// A body's markers' mean position relative to its joint, over every valid sample.
fn mean_position(t: &crate::bodies::BodyTrajectories) -> Option<[f64; 3]> {
    let mut sum = [0.0; 3];
    let mut n = 0usize;
    for (p, _) in t.positions.iter().zip(&t.valid).filter(|(_, v)| **v) {
        for k in 0..3 {
            sum[k] += p[k];
        }
        n += 1;
    }
    (n > 0).then(|| sum.map(|x| x / n as f64))
}

/// Analyses a plain multichannel signal (CSV/NPY) as one body named "signal", with `l2` or `poly`.
pub fn analyse_signal(
    signal: &Signal,
    frame_rate: f64,
    options: &Options,
) -> Result<(Annotation, Vec<Timing>)> {
    let request = request(options, signal.frames);
    let t0 = Instant::now();
    let name = "signal";
    let seg = match options.model {
        ModelChoice::L2 => run(&L2::new(signal), name, &request)?,
        ModelChoice::Poly(d) => run(&Poly::new(signal, d)?, name, &request)?,
        m => {
            return Err(Error::Invalid(format!(
                "--model {}: a signal file takes l2 or poly (linear and newton need a take's 3-D bodies)",
                m.name()
            )));
        }
    };
    let timings = vec![Timing { body: name.into(), seconds: t0.elapsed().as_secs_f64() }];
    let channels = if signal.names.is_empty() {
        (0..signal.channels).map(|c| format!("channel {c}")).collect()
    } else {
        signal.names.clone()
    };
    let annotation =
        annotate(frame_rate, signal.frames, &[seg], &[channels], &Orientation::default(), options)?;
    Ok((annotation, timings))
}

fn run<C: Cost>(cost: &C, name: &str, request: &Request) -> Result<Segmentation> {
    let sol = segment::solve(cost, request)?;
    Ok(Segmentation::from_solution(cost, &sol, name, request))
}

/// The solver request; a take shorter than `min_len` gets one segment of its whole length.
fn request(options: &Options, frames: usize) -> Request {
    let min_len = options.min_len.min(frames).max(1);
    Request { solver: options.solver, constraints: Constraints::new(min_len, options.max_len) }
}

/// The primitive parameter vector of a segment and the names of its dimensions.
///
/// newton: `omega` (rad/frame at the segment's start), `tau` (rad/frame²), the rotation axis, `duration`
/// (frames), with the sign made canonical: the plane fit's axis has no preferred sign, so (ω, τ, axis) and
/// (−ω, −τ, −axis) are the same motion; the one whose mean angular velocity ω + ½τd is ≥ 0 is kept.
/// Other models: their parameters averaged over markers/channels per coordinate, then `duration`.
fn primitive_vector(model: ModelChoice, params: &[f64], duration: usize) -> (Vec<f64>, Vec<&'static str>) {
    let d = duration as f64;
    match model {
        ModelChoice::Newton | ModelChoice::NewtonDirect if params.len() >= 5 => {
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
        ModelChoice::Translation if params.len() >= 6 => (
            vec![params[0], params[1], params[2], params[3], params[4], params[5], d],
            vec!["vx", "vy", "vz", "ax", "ay", "az", "duration"],
        ),
        ModelChoice::Linear => {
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
struct PlainLabeller {
    body: String,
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

/// Builds the annotation document from per-body segmentations.
fn annotate(
    frame_rate: f64,
    frames: usize,
    segs: &[Segmentation],
    markers: &[Vec<String>],
    words: &Orientation,
    options: &Options,
) -> Result<Annotation> {
    let seconds = |f: usize| frame_seconds(f, frame_rate);
    let (solver, segments_k, bound) = match options.solver {
        Solver::K(k) => ("segments", Some(k), None),
        Solver::MaxError(d) => ("max-error", None, Some(d)),
        Solver::MaxErrorLinf(d) => ("max-error-linf", None, Some(d)),
        Solver::Penalised(p) => ("penalty", None, Some(p)),
    };
    let (prim_kind, quant_step, codebook) = match &options.primitives {
        None => (None, None, None),
        Some(Quantizer::Uniform { steps }) => (Some("uniform".to_string()), Some(steps.clone()), None),
        Some(Quantizer::Codebook { k, .. }) => (Some("codebook".to_string()), None, Some(*k)),
        Some(Quantizer::Strokes) => (Some("strokes".to_string()), None, None),
    };
    let settings = Settings {
        model: options.model.name(),
        degree: match options.model {
            ModelChoice::Poly(d) => Some(d),
            _ => None,
        },
        solver: solver.into(),
        segments: segments_k,
        bound,
        min_len: Some(options.min_len),
        max_len: options.max_len,
        primitives: prim_kind,
        quant_step,
        codebook,
        window: None,
        threshold: None,
    };
    let mut out = Annotation {
        version: VERSION,
        frame_rate,
        frames,
        settings,
        bodies: Vec::new(),
        whole_body: None,
        warnings: Vec::new(),
        filled: Vec::new(),
    };
    let mut body_symbols: Vec<Vec<u32>> = Vec::new();
    let mut movement_classes: Vec<Option<Vec<u32>>> = Vec::new();
    // How far (rad) each body's segments turn along its main axis (stroke primitives only; empty else).
    let mut stroke_motion: Vec<Vec<f64>> = vec![Vec::new(); segs.len()];
    let mut body_labels: Vec<std::collections::BTreeMap<u32, String>> = Vec::new();
    // How fast each body's primitives turn (peak rad/frame of the representative; 0 for other layouts),
    // to name the liveliest body first.
    let mut body_speeds: Vec<std::collections::BTreeMap<u32, f64>> = Vec::new();
    for (b, (s, names)) in segs.iter().zip(markers).enumerate() {
        // translation bodies take their own model whatever --model says
        let body_model = if s.model == "translation" { ModelChoice::Translation } else { options.model };
        let mut body = BodyAnnotation {
            name: s.body.clone(),
            markers: names.clone(),
            model: s.model.clone(),
            solver: s.solver.clone(),
            method: s.method.clone(),
            total_error: s.total_error,
            segments: s
                .segments
                .iter()
                .map(|g| SegmentAnnotation {
                    start: g.start,
                    end: g.end,
                    start_time: seconds(g.start),
                    end_time: seconds(g.end),
                    error: g.error,
                    error_linf: g.error_linf,
                    params: param_map(body_model, &g.params, &[]),
                    symbol: None,
                    label: None,
                })
                .collect(),
            episodes: Vec::new(),
            contacts: Vec::new(),
            frame: None,
            bound: None,
            bound_reason: None,
        };
        if let Some(q) = &options.primitives {
            let mut vectors = Vec::with_capacity(s.segments.len());
            let mut dims: Vec<&str> = Vec::new();
            for g in &s.segments {
                let (v, n) = primitive_vector(body_model, &g.params, g.end - g.start);
                vectors
                    .push(v.into_iter().map(|x| if x.is_finite() { x } else { 0.0 }).collect::<Vec<f64>>());
                dims = n;
            }
            let q = fit_quantizer(q, dims.len());
            let path = words.paths.get(b).and_then(Option::as_ref);
            let rotation_words = || {
                let reach = words.reach.get(b).copied().flatten();
                RotationLabeller::new(s.body.clone()).oriented(words.left, reach)
            };
            let labeller: Box<dyn Labeller> = match body_model {
                ModelChoice::Newton | ModelChoice::NewtonDirect => Box::new(rotation_words()),
                ModelChoice::Translation => Box::new(vocabulary::TranslationLabeller {
                    body: s.body.clone(),
                    frame_rate,
                    left: words.left,
                }),
                _ => Box::new(PlainLabeller { body: s.body.clone() }),
            };
            let quantized = match (&q, body_model, path) {
                (Quantizer::Strokes, ModelChoice::Newton | ModelChoice::NewtonDirect, Some(path)) => {
                    let spans: Vec<(usize, usize)> = s.segments.iter().map(|g| (g.start, g.end)).collect();
                    let net = strokes::net_changes(path, &spans);
                    let st = strokes::strokes(&net, &Default::default());
                    stroke_motion[b] = st.angle.iter().map(|a| a.abs()).collect();
                    stroke_primitives(&st, &vectors, &rotation_words())
                }
                (Quantizer::Strokes, ModelChoice::Translation, _) => {
                    by_words(&vectors, &dims, labeller.as_ref())
                }
                _ => primitives::quantize(&vectors, &q, &dims, labeller.as_ref())?,
            };
            let mut labels = std::collections::BTreeMap::new();
            for (g, &sym) in body.segments.iter_mut().zip(&quantized.symbols) {
                let label =
                    quantized.primitives.get(sym as usize).map(|p| p.label.clone()).unwrap_or_default();
                labels.insert(sym, label.clone());
                g.symbol = Some(sym);
                g.label = Some(label);
            }
            body_speeds.push(
                quantized.primitives.iter().map(|p| (p.symbol, peak_speed(&dims, &p.center))).collect(),
            );
            // What activities read of a segment: a class that tells movements apart (the codebook over the
            // fitted parameters), not the strokes, which are built to repeat (+, −, +, − in every cyclic
            // movement alike).
            if matches!(q, Quantizer::Strokes) {
                let codebook = Quantizer::Codebook { k: primitives::STROKES_FALLBACK_K, seed: 1 };
                movement_classes
                    .push(Some(primitives::quantize(&vectors, &codebook, &dims, labeller.as_ref())?.symbols));
            } else {
                movement_classes.push(None);
            }
            body_symbols.push(quantized.symbols);
            body_labels.push(labels);
        }
        out.bodies.push(body);
    }
    if let Some(voting) = &options.episodes {
        if options.primitives.is_none() {
            return Err(Error::Invalid("episodes need primitives (a quantizer)".into()));
        }
        // Activities first: they read the segments' movement classes, not the episodes, and cycles read
        // the activities.
        let mut classed = out.bodies.clone();
        for (body, classes) in classed.iter_mut().zip(&movement_classes) {
            if let Some(classes) = classes {
                for (g, &c) in body.segments.iter_mut().zip(classes) {
                    g.symbol = Some(c);
                }
            }
        }
        let mut activities = activities::activities(&classed, &[], frames, frame_rate, &Default::default());
        let spans: Vec<(usize, usize)> = activities.iter().map(|a| (a.start, a.end)).collect();
        let min_frames = ((cycles::MIN_SECONDS * frame_rate).round() as usize).max(1);
        let by_strokes = matches!(options.primitives, Some(Quantizer::Strokes));
        let mut window_used = None;
        let mut threshold_used = None;
        for (b, (body, (symbols, labels))) in
            out.bodies.iter_mut().zip(body_symbols.iter().zip(&body_labels)).enumerate()
        {
            if by_strokes {
                // Two symbols alternating leave Voting Experts nothing to vote on: a body's episodes are
                // its own cycles (one back-and-forth), as the whole body's are.
                let found = cycles::cycles(
                    std::slice::from_ref(body),
                    std::slice::from_ref(&stroke_motion[b]),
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
        let keys: Vec<Vec<usize>> =
            out.bodies.iter().map(|b| b.segments.iter().map(|g| g.start).collect()).collect();
        let wb = primitives::whole_body(&keys, &body_symbols, frames)?;
        let intervals: Vec<[usize; 2]> = wb.intervals.iter().map(|&(a, b)| [a, b]).collect();
        let mut labels = std::collections::BTreeMap::new();
        for (sym, tuple) in wb.tuples.iter().enumerate() {
            // a whole-body symbol's label: the liveliest of the bodies that are not holding still
            let mut moving: Vec<(f64, &str)> = tuple
                .iter()
                .zip(body_labels.iter().zip(&body_speeds))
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
        let mut episodes = match options.whole_body {
            WholeBodyEpisodes::Tuples => {
                let (episodes, w, t) = find_episodes(voting, &wb.symbols, &intervals, &labels, frame_rate);
                window_used = window_used.or(w);
                threshold_used = threshold_used.or(t);
                episodes
            }
            WholeBodyEpisodes::Consensus => {
                let body_cuts: Vec<Vec<usize>> =
                    out.bodies.iter().map(|b| b.episodes.iter().skip(1).map(|e| e.start).collect()).collect();
                let tol = ((CONSENSUS_SECONDS * frame_rate).round() as usize).max(1);
                let frames_cut = consensus_cuts(&body_cuts, tol);
                let cuts = interval_cuts(&intervals, &frames_cut);
                episodes_at(&wb.symbols, &cuts, &intervals, &labels, frame_rate)
            }
            WholeBodyEpisodes::Cycles => {
                let found = cycles::cycles(&out.bodies, &stroke_motion, &spans, frames, min_frames);
                if by_strokes {
                    cycle_labels = cycle_episodes(&found, &out.bodies, frame_rate);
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
            e.label = whole_body_episode_label(&out.bodies, e.start, e.end);
        }
        if !cycle_labels.is_empty() {
            let named = &cycle_labels;
            let others = |start: usize, end: usize| {
                out.bodies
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
        out.settings.window = window_used.or(Some(voting.window));
        out.settings.threshold = threshold_used.map(|t| t as f64);
        for a in &mut activities {
            a.episodes = activities::overlapping_episodes(&episodes, a.start, a.end);
        }
        out.whole_body =
            Some(SequenceAnnotation { intervals, symbols: wb.symbols, labels, episodes, activities });
    }
    Ok(out)
}

/// Episodes of cycles (`cycles`): frames and ids as found, the leading body's strokes as symbols, and
/// its strokes as one phrase for a label (`LeftUpLeg swings forward then back`); a cycle without a
/// leader is `all hold still`.
fn cycle_episodes(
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

/// Stroke primitives ([`strokes`]) as symbols: one per direction the body turns (and one for holding
/// still), ids in order of first appearance; the representative is the mean vector of its segments, the
/// label the stroke's words.
fn stroke_primitives(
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
fn by_words(vectors: &[Vec<f64>], dims: &[&str], labeller: &dyn Labeller) -> primitives::Quantized {
    let classes: Vec<String> =
        vectors.iter().map(|v| vocabulary::without_tempo(&labeller.label(dims, v)).to_string()).collect();
    by_class(&classes, vectors, Clone::clone)
}

/// One symbol per distinct class (ids in order of first appearance), with the mean vector of its members
/// as the representative and `label(class)` as its label.
fn by_class<K: PartialEq + Clone>(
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

fn mean_vector(members: &[&Vec<f64>]) -> Vec<f64> {
    let dim = members.first().map_or(0, |v| v.len());
    let n = members.len().max(1) as f64;
    (0..dim).map(|j| members.iter().map(|v| v[j]).sum::<f64>() / n).collect()
}

/// A quantizer with its steps matched to the vector's dimension: a single uniform step serves every
/// dimension.
fn fit_quantizer(q: &Quantizer, dims: usize) -> Quantizer {
    match q {
        Quantizer::Uniform { steps } if steps.len() == 1 && dims > 1 => {
            Quantizer::Uniform { steps: vec![steps[0]; dims] }
        }
        other => other.clone(),
    }
}

/// A segment's parameters by name. newton: `omega`, `tau`, `axis_x/y/z`, then per fitted (moving) marker
/// `<marker>.theta0` (rad, the angle at the segment's start) and `<marker>.radius` (m); linear: per marker
/// `<marker>.vx/.vy/.vz` (m/frame). `markers` names the per-marker blocks in order; where it does not
/// match the parameters (signals), the rest are `p000`, `p001`, ...
fn param_map(
    model: ModelChoice,
    params: &[f64],
    markers: &[String],
) -> std::collections::BTreeMap<String, f64> {
    let (shared, per): (&[&str], &[&str]) = match model {
        ModelChoice::Newton | ModelChoice::NewtonDirect => {
            (&["omega", "tau", "axis_x", "axis_y", "axis_z"], &["theta0", "radius"])
        }
        ModelChoice::Linear => (&[], &["vx", "vy", "vz"]),
        ModelChoice::Translation => (&["vx", "vy", "vz", "ax", "ay", "az"], &[]),
        _ => (&[], &[]),
    };
    let by_marker = !per.is_empty() && params.len() == shared.len() + per.len() * markers.len();
    params
        .iter()
        .enumerate()
        .filter(|(_, v)| v.is_finite())
        .map(|(i, &v)| match shared.get(i) {
            Some(n) => ((*n).to_string(), v),
            None if by_marker => {
                let k = i - shared.len();
                (format!("{}.{}", markers[k / per.len()], per[k % per.len()]), v)
            }
            None => (format!("p{:03}", i - shared.len()), v),
        })
        .collect()
}

/// Whole-body cuts (frames) from per-body cuts: every body's cut is a candidate; its support is the number
/// of bodies with a cut within `tol` frames of it. Candidates with support of at least a quarter of the
/// bodies that cut at all (and at least 2) are kept strongest first (ties: earlier frame), each
/// suppressing candidates within `2·tol` of it. Sorted.
fn consensus_cuts(body_cuts: &[Vec<usize>], tol: usize) -> Vec<usize> {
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
fn interval_cuts(intervals: &[[usize; 2]], frames: &[usize]) -> Vec<usize> {
    let mut cuts: Vec<usize> = frames
        .iter()
        .filter_map(|&f| (1..intervals.len()).min_by_key(|&i| intervals[i][0].abs_diff(f)))
        .collect();
    cuts.dedup();
    cuts
}

/// Voting Experts over a symbol sequence whose symbols cover frame `intervals`; episodes in frames.
fn find_episodes(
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
fn episodes_at(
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

/// The peak angular speed (rad/frame) of a newton primitive vector, max(|ω|, |ω + τd|); 0 for other layouts.
fn peak_speed(names: &[&str], values: &[f64]) -> f64 {
    let get = |n: &str| names.iter().position(|&x| x == n).and_then(|i| values.get(i)).copied();
    match (get("omega"), get("tau")) {
        (Some(w), Some(t)) => w.abs().max((w + t * get("duration").unwrap_or(1.0)).abs()),
        _ => 0.0,
    }
}

/// A whole-body episode's label: the bodies that move (a primitive that is not still) over at least half
/// of its frames, fastest first (frame-weighted mean of their segments' peak speed;
/// [`vocabulary::moving_bodies`]; one body alone: its own episode-style summary over those frames).
fn whole_body_episode_label(bodies: &[BodyAnnotation], start: usize, end: usize) -> String {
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
