//! The analysis pipeline, end to end: a Take (or a plain signal) → rigid bodies (`bodies`) → optimal
//! segmentation per body (`segment`, bodies in parallel) → each body's primitives
//! (`understand::body_primitives`) → the whole body's activities and episodes (`understand::whole_body`)
//! and floor contacts (`understand::contacts`) → the [`Annotation`] document; and, for a library, the
//! take's summary ([`summarise`], `library::summary`). This is the one module that knows every stage; each
//! stage knows only the one before it, and the understanding itself lives in `understand`. No file formats
//! here: readers made the Take, writers take the Annotation.

use std::time::Instant;

use crate::annotation::{
    AnalysisWarning, Annotation, BodyAnnotation, ContactAnnotation, SegmentAnnotation, Settings, VERSION,
};
use crate::bodies::{self, BodyKind, MarkerSet, RigidBody};
use crate::library::summary::TakeSummary;
use crate::segment::cost::{Constraints, Cost};
use crate::segment::signal::{L2, Poly, Signal};
use crate::segment::{self, Model, Request, Segmentation, Solver};
use crate::understand::body_primitives::{
    Layout, PlainLabeller, by_words, fit_quantizer, peak_speed, primitive_vector, stroke_primitives,
};
use crate::understand::contacts;
use crate::understand::episodes::VotingExperts;
use crate::understand::primitives::{self, Labeller, Quantizer};
use crate::understand::strokes;
use crate::understand::vocabulary::{self, RotationLabeller};
use crate::understand::whole_body;
pub use crate::understand::whole_body::{CONSENSUS_SECONDS, WholeBodyEpisodes};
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
                    // The pelvis's path: a skeleton root's or pelvis joint's translation (Bandai's Hips
                    // translates below a root that holds still), or the centroid path of a marker group of
                    // the trunk; a lone marker's path (a point body) is no part's.
                    let path = match (b.joint, take.skeleton.as_ref()) {
                        (Some(j), Some(sk)) => {
                            sk.joints.get(j).is_some_and(|x| x.parent.is_none())
                                || own.is_some_and(|p| p.segment == Segment::Pelvis)
                        }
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

/// Adds to every body of `annotation` the sparse keys that `keys` (from [`segment::keys`]) keep on the
/// channels that move it ([`crate::annotation::BodyKeys`]): a skeleton joint's body its rotation's, its
/// translation body (`NAME translation`) its translation's, a marker body its markers' (a marker body's
/// translation body those of the body it is named after). A body whose channels are not found (a signal's)
/// is left without.
pub fn annotate_keys(take: &Take, annotation: &mut Annotation, keys: &segment::keys::KeyFrames) {
    use crate::annotation::BodyKeys;
    let reached = |kind: &str, index: usize| {
        keys.channels.iter().find(|c| c.kind == kind && c.index == index).map_or(0.0, |c| c.reached)
    };
    let joint =
        |name: &str| take.skeleton.as_ref().and_then(|s| s.joints.iter().position(|j| j.name == name));
    let labels: Vec<&str> =
        take.markers.as_ref().map(|m| m.labels.iter().map(String::as_str).collect()).unwrap_or_default();
    let markers_of = |b: &BodyAnnotation| -> Vec<usize> {
        b.markers.iter().filter_map(|n| labels.iter().position(|l| l == n)).collect()
    };
    let by_name: std::collections::HashMap<String, Vec<usize>> =
        annotation.bodies.iter().map(|b| (b.name.clone(), markers_of(b))).collect();
    for body in &mut annotation.bodies {
        let base = body.name.strip_suffix(" translation");
        // (kind, index, frames) of each channel that moves the body
        let mut channels: Vec<(&str, usize, &[u32])> = Vec::new();
        match (body.frame.as_deref(), base) {
            (Some("world"), Some(base)) if joint(base).is_some() => {
                let j = joint(base).unwrap();
                channels.push(("translation", j, &keys.translations[j]));
            }
            (Some("skeleton"), _) if joint(&body.name).is_some() => {
                let j = joint(&body.name).unwrap();
                channels.push(("rotation", j, &keys.rotations[j]));
            }
            _ => {
                let mut ms = markers_of(body);
                if ms.is_empty()
                    && let Some(base) = base
                {
                    ms = by_name.get(base).cloned().unwrap_or_default();
                }
                for k in ms {
                    if let Some(f) = keys.markers.get(k) {
                        channels.push(("marker", k, f));
                    }
                }
            }
        }
        if channels.is_empty() {
            continue;
        }
        let mut frames: Vec<usize> = channels.iter().flat_map(|c| c.2.iter().map(|&f| f as usize)).collect();
        frames.sort_unstable();
        frames.dedup();
        body.keys = Some(BodyKeys {
            bound: keys.bound,
            keys: channels.iter().map(|c| c.2.len()).sum(),
            frames,
            error: channels.iter().map(|c| reached(c.0, c.1)).fold(0.0, f64::max),
        });
    }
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

/// The parameter layout of a model's segments.
fn layout(model: ModelChoice) -> Layout {
    match model {
        ModelChoice::Newton | ModelChoice::NewtonDirect => Layout::Newton,
        ModelChoice::Translation => Layout::Translation,
        ModelChoice::Linear => Layout::Linear,
        _ => Layout::Other,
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
        gait_events: Vec::new(),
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
            keys: None,
            frame: None,
            bound: None,
            bound_reason: None,
        };
        if let Some(q) = &options.primitives {
            let mut vectors = Vec::with_capacity(s.segments.len());
            let mut dims: Vec<&str> = Vec::new();
            for g in &s.segments {
                let (v, n) = primitive_vector(layout(body_model), &g.params, g.end - g.start);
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
        let levels = whole_body::BodyLevels {
            symbols: &body_symbols,
            labels: &body_labels,
            speeds: &body_speeds,
            movement_classes: &movement_classes,
            stroke_motion: &stroke_motion,
        };
        let by_strokes = matches!(options.primitives, Some(Quantizer::Strokes));
        let found = whole_body::understand(
            &mut out.bodies,
            &levels,
            voting,
            options.whole_body,
            by_strokes,
            frames,
            frame_rate,
        )?;
        out.settings.window = found.window;
        out.settings.threshold = found.threshold;
        out.whole_body = Some(found.sequence);
    }
    Ok(out)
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
