//! The library: one vocabulary of motions across many takes. It sees per-take summaries
//! ([`summary::TakeSummary`]) and never a `Take`, so that it grows by adding takes (`--base`) and merges
//! shards (`library merge`) from the summaries alone, as an index grows by segments.
//!
//! - [`humanoid`] (`crate::humanoid`, shared with the body builder that names marker groups): every take's
//!   bodies named as the parts of one canonical humanoid, so that different skeletons and marker sets
//!   compare part by part.
//! - [`summary`]: what is kept of a take: its map, and a descriptor per activity and for the whole take,
//!   read off the analysis (segments' fitted speeds, key poses at the segments' key frames, the pelvis's
//!   translation segments, floor contacts).
//! - here: motions. Every activity of every take is a clip; clips whose descriptors lie within
//!   [`Params::threshold`] of a motion's centre join it (leader clustering in a fixed order, then two
//!   passes that move every clip to its nearest centre), so that the same movement gets the same
//!   library-wide id in every take. Distances weigh each canonical part, the path and the contacts
//!   equally, each feature divided by its spread over the library's clips ([`Library::settings`]'s
//!   `scale`, fitted once and kept by `--base`). A motion says which parts and primitives define it
//!   (`defined_by`), carries a label made of them, and a name when `--names` ties one to an exemplar clip.
//!   Takes list their most similar takes by the distance of their whole-take descriptors.
//!
//! What it leaves to others: the analysis (`analysis`, `understand`), reading and writing files (`read`,
//! `write`), and the command line.

pub use crate::humanoid;
pub mod summary;

use std::collections::BTreeMap;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use summary::{Descriptor, PartPrimitives, TakeSummary};

/// The current `library.json` shape.
pub const VERSION: u32 = 1;

/// How the vocabulary is built; [`Default`] is what the command line uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// A clip joins a motion whose centre is within this distance (scaled units, see
    /// [`summary::Descriptor::distance`]). The default, 0.8, was chosen on the Bandai Namco library (the
    /// NMI of each take's dominant motion against its content, swept from 0.3 to 1.0: 0.646 at 0.3, 0.691
    /// at 0.7 and 0.8, 0.675 at 1.0; the tie broken toward the coarser vocabulary); the CMU exercise takes
    /// were not used to choose it (`scripts/measure_library.py`).
    pub threshold: f64,
    /// The penalty of a feature group one side lacks.
    pub missing: f64,
    /// How many similar takes each take lists.
    pub similar: usize,
}

impl Default for Params {
    fn default() -> Self {
        Params { threshold: 0.8, missing: 4.0, similar: 100 }
    }
}

/// What a library was built with, kept so that `--base` assigns new takes the same way.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct LibrarySettings {
    pub threshold: f64,
    pub missing: f64,
    /// The descriptor's features, by name.
    pub features: Vec<String>,
    /// Each feature's scale: its spread over the clips the library was first built from.
    pub scale: Vec<f32>,
}

/// A stretch of one take.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Clip {
    /// The take's input path, as it was given.
    pub input: String,
    /// Frames `[start, end)`, 0-based, half-open.
    pub start: usize,
    pub end: usize,
}

/// A name a person gave to the motion of an exemplar clip.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct NamedClip {
    pub name: String,
    #[serde(flatten)]
    pub clip: Clip,
}

/// One motion of the vocabulary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Motion {
    /// Library-wide id, stable across `--base` runs.
    pub id: u32,
    /// The name a person gave it (`--names`), else its label.
    pub name: String,
    /// Whether `name` was given by a person.
    pub named: bool,
    /// What it is, in words made from what defines it (at most 64 characters).
    #[schemars(length(max = 64))]
    pub label: String,
    /// The takes that hold it, in library order.
    pub takes: Vec<String>,
    /// How many clips it has.
    pub clips: usize,
    /// Their total length, seconds.
    pub seconds: f64,
    /// The clip nearest its centre.
    pub exemplar: Clip,
    /// The parts that move most in it, with their main primitives (over its clips).
    pub defined_by: Vec<PartPrimitives>,
    /// The centre of its clips' descriptors (what `--base` compares new clips with).
    pub centre: Descriptor,
}

/// One activity of a take, with its library-wide motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct TakeActivity {
    pub start: usize,
    pub end: usize,
    pub start_time: f64,
    pub end_time: f64,
    /// The motion's id.
    pub motion: u32,
    /// The motion's name.
    pub label: String,
    /// The take's own label of the activity.
    pub take_label: String,
    /// How near the clip is to its motion's centre: 1/(1 + distance).
    pub score: f64,
}

/// A take and how alike it is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Similar {
    pub input: String,
    /// 1/(1 + distance of the whole-take descriptors).
    pub score: f64,
}

/// One take of the library.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct LibraryTake {
    pub input: String,
    pub frame_rate: f64,
    pub frames: usize,
    /// `ok`, `empty` or `failed`.
    pub status: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
    /// Body → canonical part.
    #[serde(default)]
    pub map: BTreeMap<String, String>,
    /// Bodies that map to no part.
    #[serde(default)]
    pub unmapped: Vec<String>,
    pub activities: Vec<TakeActivity>,
    /// The most similar takes, most similar first.
    pub similar: Vec<Similar>,
    /// The export written for it (`--to`), relative to the library's folder.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output: Option<String>,
    /// Its report page, relative to the library's folder.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub report: Option<String>,
}

/// `library.json`: the vocabulary and the takes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Library {
    pub version: u32,
    pub settings: LibrarySettings,
    pub motions: Vec<Motion>,
    pub takes: Vec<LibraryTake>,
    /// The names given to motions, by exemplar clip.
    #[serde(default)]
    pub names: Vec<NamedClip>,
    /// What the build could not do as asked (a name whose clip is not in the library, ...).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

/// The JSON Schema of [`Library`], as checked in at `schemas/library.schema.json`.
pub fn schema_json() -> String {
    let schema = schemars::schema_for!(Library);
    let mut s = serde_json::to_string_pretty(&schema).unwrap_or_default();
    s.push('\n');
    s
}

/// A motion while it is being built.
struct Centre {
    id: u32,
    sum: Vec<f64>,
    count: Vec<u32>,
    /// From `--base`: its centre stays as it was.
    fixed: bool,
    fixed_centre: Descriptor,
}

impl Centre {
    fn descriptor(&self) -> Descriptor {
        if self.fixed {
            return self.fixed_centre.clone();
        }
        Descriptor(
            self.sum.iter().zip(&self.count).map(|(s, &c)| (c > 0).then(|| (*s / c as f64) as f32)).collect(),
        )
    }
    fn add(&mut self, d: &Descriptor) {
        for (i, v) in d.0.iter().enumerate() {
            if let Some(v) = v {
                self.sum[i] += *v as f64;
                self.count[i] += 1;
            }
        }
    }
}

/// Each feature's scale: its standard deviation over `descriptors`, floored per kind of feature (a
/// feature nearly constant over the library must not make noise count).
pub fn fit_scale(descriptors: &[&Descriptor]) -> Vec<f32> {
    let names = summary::feature_names();
    names
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let vals: Vec<f64> =
                descriptors.iter().filter_map(|d| d.0.get(i).copied().flatten()).map(f64::from).collect();
            let rate = name.ends_with(".rate") || name == "contacts.strikes";
            let floor = if rate || (name.ends_with(".speed") && !name.starts_with("path")) {
                0.2
            } else if name.starts_with("path.") {
                0.1
            } else if name.starts_with("contacts.") {
                0.05
            } else {
                0.02
            };
            if vals.len() < 2 {
                return floor as f32;
            }
            let m = vals.iter().sum::<f64>() / vals.len() as f64;
            let sd = (vals.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (vals.len() - 1) as f64).sqrt();
            sd.max(floor) as f32
        })
        .collect()
}

/// Builds the library from take summaries; with `base`, its motions keep their ids and centres, and the
/// takes it already holds keep their motions (their summaries are not needed again).
pub fn build(
    summaries: &[TakeSummary],
    base: Option<&Library>,
    names: &[NamedClip],
    params: &Params,
) -> Library {
    let mut warnings = Vec::new();
    let new_takes: Vec<&TakeSummary> = summaries
        .iter()
        .filter(|s| base.is_none_or(|b| !b.takes.iter().any(|t| t.input == s.input)))
        .collect();
    let clips: Vec<(usize, usize)> = new_takes
        .iter()
        .enumerate()
        .flat_map(|(t, s)| (0..s.activities.len()).map(move |a| (t, a)))
        .collect();
    let settings = match base {
        Some(b) => b.settings.clone(),
        None => {
            let ds: Vec<&Descriptor> =
                clips.iter().map(|&(t, a)| &new_takes[t].activities[a].descriptor).collect();
            LibrarySettings {
                threshold: params.threshold,
                missing: params.missing,
                features: summary::feature_names(),
                scale: fit_scale(&ds),
            }
        }
    };
    let scale = settings.scale.clone();
    let dist = |a: &Descriptor, b: &Descriptor| a.distance(b, &scale, settings.missing);
    let n = summary::descriptor_len();
    let mut centres: Vec<Centre> = base
        .map(|b| {
            b.motions
                .iter()
                .map(|m| Centre {
                    id: m.id,
                    sum: vec![0.0; n],
                    count: vec![0; n],
                    fixed: true,
                    fixed_centre: m.centre.clone(),
                })
                .collect()
        })
        .unwrap_or_default();
    let mut next_id = centres.iter().map(|c| c.id + 1).max().unwrap_or(0);
    // Leader pass: each clip joins the nearest centre within the threshold, else starts a motion.
    let mut assigned: Vec<usize> = Vec::with_capacity(clips.len());
    for &(t, a) in &clips {
        let d = &new_takes[t].activities[a].descriptor;
        let near = nearest(&centres, d, &dist);
        match near {
            Some((k, dd)) if dd <= settings.threshold => {
                centres[k].add(d);
                assigned.push(k);
            }
            _ => {
                let mut c = Centre {
                    id: next_id,
                    sum: vec![0.0; n],
                    count: vec![0; n],
                    fixed: false,
                    fixed_centre: Descriptor(Vec::new()),
                };
                next_id += 1;
                c.add(d);
                centres.push(c);
                assigned.push(centres.len() - 1);
            }
        }
    }
    // Two passes moving every clip to its nearest centre (the new motions' centres recomputed).
    for _ in 0..2 {
        let current: Vec<Descriptor> = centres.iter().map(Centre::descriptor).collect();
        for (k, &(t, a)) in clips.iter().enumerate() {
            let d = &new_takes[t].activities[a].descriptor;
            if let Some((best, _)) = current
                .iter()
                .enumerate()
                .filter(|(i, c)| centres[*i].fixed || !c.0.iter().all(Option::is_none))
                .filter_map(|(i, c)| dist(d, c).map(|x| (i, x)))
                .min_by(|x, y| x.1.total_cmp(&y.1))
            {
                assigned[k] = best;
            }
        }
        for c in centres.iter_mut().filter(|c| !c.fixed) {
            c.sum.iter_mut().for_each(|s| *s = 0.0);
            c.count.iter_mut().for_each(|s| *s = 0);
        }
        for (k, &(t, a)) in clips.iter().enumerate() {
            let i = assigned[k];
            if !centres[i].fixed {
                centres[i].add(&new_takes[t].activities[a].descriptor);
            }
        }
    }
    // New motions numbered in order of first appearance, after the base's.
    let first_new = base.map(|b| b.motions.iter().map(|m| m.id + 1).max().unwrap_or(0)).unwrap_or(0);
    let mut renumber: BTreeMap<usize, u32> = BTreeMap::new();
    let mut next = first_new;
    for &i in &assigned {
        if !centres[i].fixed && !renumber.contains_key(&i) {
            renumber.insert(i, next);
            next += 1;
        }
    }
    for (i, c) in centres.iter_mut().enumerate() {
        if let Some(&id) = renumber.get(&i) {
            c.id = id;
        }
    }
    let centre_desc: Vec<Descriptor> = centres.iter().map(Centre::descriptor).collect();
    // Takes: the base's as they were, then the new ones.
    let mut takes: Vec<LibraryTake> = base.map(|b| b.takes.clone()).unwrap_or_default();
    let mut k = 0;
    let mut take_descriptors: Vec<(String, Option<Descriptor>)> = Vec::new();
    for s in &new_takes {
        let mut acts = Vec::with_capacity(s.activities.len());
        for a in &s.activities {
            let i = assigned[k];
            k += 1;
            let score = dist(&a.descriptor, &centre_desc[i]).map_or(0.0, |d| 1.0 / (1.0 + d));
            let secs = |f: usize| if s.frame_rate > 0.0 { f as f64 / s.frame_rate } else { 0.0 };
            acts.push(TakeActivity {
                start: a.start,
                end: a.end,
                start_time: secs(a.start),
                end_time: secs(a.end),
                motion: centres[i].id,
                label: String::new(),
                take_label: a.label.clone(),
                score,
            });
        }
        takes.push(LibraryTake {
            input: s.input.clone(),
            frame_rate: s.frame_rate,
            frames: s.frames,
            status: s.status.clone(),
            message: s.message.clone(),
            map: s.map.iter().filter_map(|m| m.part.clone().map(|p| (m.body.clone(), p))).collect(),
            unmapped: s.unmapped().into_iter().map(String::from).collect(),
            activities: acts,
            similar: Vec::new(),
            output: s.output.clone(),
            report: None,
        });
        take_descriptors.push((s.input.clone(), s.descriptor.clone()));
    }
    // Motions: the base's (with their members updated), then the new ones.
    let mut motions: Vec<Motion> = Vec::new();
    let ids: Vec<u32> = {
        let mut v: Vec<u32> = centres.iter().map(|c| c.id).collect();
        v.sort_unstable();
        v.dedup();
        v
    };
    for id in ids {
        let Some(ci) = centres.iter().position(|c| c.id == id) else { continue };
        let members: Vec<(&LibraryTake, &TakeActivity)> = takes
            .iter()
            .flat_map(|t| t.activities.iter().filter(|a| a.motion == id).map(move |a| (t, a)))
            .collect();
        let old = base.and_then(|b| b.motions.iter().find(|m| m.id == id));
        if members.is_empty() && old.is_none() {
            continue;
        }
        let mut take_names: Vec<String> = Vec::new();
        for (t, _) in &members {
            if !take_names.contains(&t.input) {
                take_names.push(t.input.clone());
            }
        }
        let seconds = members.iter().map(|(_, a)| a.end_time - a.start_time).sum();
        // the exemplar: the best-scoring new clip, else the base's exemplar
        let exemplar = old.map(|m| m.exemplar.clone()).unwrap_or_else(|| {
            members
                .iter()
                .max_by(|x, y| x.1.score.total_cmp(&y.1.score))
                .map(|(t, a)| Clip { input: t.input.clone(), start: a.start, end: a.end })
                .unwrap_or(Clip { input: String::new(), start: 0, end: 0 })
        });
        let defined_by = old.map(|m| m.defined_by.clone()).unwrap_or_else(|| {
            let parts: Vec<&[PartPrimitives]> = clips
                .iter()
                .zip(&assigned)
                .filter(|(_, i)| **i == ci)
                .map(|(&(t, a), _)| new_takes[t].activities[a].parts.as_slice())
                .collect();
            defining_parts(&parts)
        });
        let label =
            old.map(|m| m.label.clone()).unwrap_or_else(|| motion_label(&centre_desc[ci], &defined_by));
        motions.push(Motion {
            id,
            name: label.clone(),
            named: false,
            label,
            takes: take_names,
            clips: members.len(),
            seconds,
            exemplar,
            defined_by,
            centre: centre_desc[ci].clone(),
        });
    }
    // Names: tied to clips, so that they survive a rebuild; the base's first, then the new file's.
    let mut all_names: Vec<NamedClip> = base.map(|b| b.names.clone()).unwrap_or_default();
    for n in names {
        all_names.retain(|m| m.clip != n.clip);
        all_names.push(n.clone());
    }
    for n in &all_names {
        let hit = takes.iter().find(|t| t.input == n.clip.input).and_then(|t| {
            t.activities
                .iter()
                .map(|a| (a.end.min(n.clip.end).saturating_sub(a.start.max(n.clip.start)), a.motion))
                .filter(|(o, _)| *o > 0)
                .max_by_key(|(o, _)| *o)
        });
        match hit {
            Some((_, id)) => {
                if let Some(m) = motions.iter_mut().find(|m| m.id == id) {
                    if m.named && m.name != n.name {
                        warnings.push(format!(
                            "--names: \"{}\" and \"{}\" name the same motion {id}; keeping \"{}\"",
                            m.name, n.name, m.name
                        ));
                    } else {
                        m.name = n.name.clone();
                        m.named = true;
                    }
                }
            }
            None => warnings.push(format!(
                "--names: \"{}\": no clip of the library overlaps {}:{}-{}",
                n.name, n.clip.input, n.clip.start, n.clip.end
            )),
        }
    }
    let name_of: BTreeMap<u32, String> = motions.iter().map(|m| (m.id, m.name.clone())).collect();
    for t in &mut takes {
        for a in &mut t.activities {
            a.label = name_of.get(&a.motion).cloned().unwrap_or_default();
        }
    }
    // Similar takes: every new take against every take with a descriptor (the base's takes keep their
    // lists; a base take is not compared again, as its descriptor is not kept).
    let all: Vec<(String, Option<Descriptor>)> = take_descriptors;
    let sims: Vec<Vec<Similar>> = {
        use rayon::prelude::*;
        all.par_iter()
            .map(|(input, d)| {
                let Some(d) = d else { return Vec::new() };
                let mut v: Vec<Similar> = all
                    .iter()
                    .filter(|(o, _)| o != input)
                    .filter_map(|(o, e)| {
                        let e = e.as_ref()?;
                        dist(d, e).map(|x| Similar { input: o.clone(), score: 1.0 / (1.0 + x) })
                    })
                    .collect();
                v.sort_by(|a, b| b.score.total_cmp(&a.score).then(a.input.cmp(&b.input)));
                v.truncate(params.similar);
                v
            })
            .collect()
    };
    let first = takes.len() - all.len();
    for (t, s) in takes[first..].iter_mut().zip(sims) {
        t.similar = s;
    }
    Library { version: VERSION, settings, motions, takes, names: all_names, warnings }
}

fn nearest(
    centres: &[Centre],
    d: &Descriptor,
    dist: &dyn Fn(&Descriptor, &Descriptor) -> Option<f64>,
) -> Option<(usize, f64)> {
    centres
        .iter()
        .enumerate()
        .filter_map(|(i, c)| dist(d, &c.descriptor()).map(|x| (i, x)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
}

/// The parts that define a motion: over its clips, the parts most often among the fastest, with their
/// mean speed and their most frequent primitives.
fn defining_parts(clips: &[&[PartPrimitives]]) -> Vec<PartPrimitives> {
    let mut by_part: Vec<(String, f64, usize, BTreeMap<String, usize>)> = Vec::new();
    for parts in clips {
        for p in parts.iter() {
            let e = match by_part.iter_mut().position(|e| e.0 == p.part) {
                Some(i) => &mut by_part[i],
                None => {
                    by_part.push((p.part.clone(), 0.0, 0, BTreeMap::new()));
                    by_part.last_mut().expect("just pushed")
                }
            };
            e.1 += p.speed as f64;
            e.2 += 1;
            for w in &p.primitives {
                *e.3.entry(w.clone()).or_default() += 1;
            }
        }
    }
    by_part.sort_by(|a, b| b.2.cmp(&a.2).then(b.1.total_cmp(&a.1)));
    by_part
        .into_iter()
        .take(4)
        .map(|(part, speed, n, words)| {
            let mut w: Vec<(String, usize)> = words.into_iter().collect();
            w.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
            PartPrimitives {
                part,
                speed: (speed / n.max(1) as f64) as f32,
                primitives: w.into_iter().take(2).map(|x| x.0).collect(),
            }
        })
        .collect()
}

/// A motion's label from its centre and defining parts: where the pelvis goes (`walks forward`,
/// `runs left`, `in place`) and the parts that move most, a left/right pair named once
/// (`walks forward; both thighs, left forearm move`), or `holds still`; at most 64 characters.
pub fn motion_label(centre: &Descriptor, defined_by: &[PartPrimitives]) -> String {
    use humanoid::Part;
    let names = summary::feature_names();
    let get = |n: &str| names.iter().position(|x| x == n).and_then(|i| centre.0.get(i).copied().flatten());
    let path = match (get("path.forward"), get("path.left"), get("path.speed")) {
        (Some(f), Some(l), Some(s)) => {
            let horizontal = (f * f + l * l).sqrt();
            if horizontal < 0.15 {
                if s > 0.3 { "moves in place".to_string() } else { "in place".to_string() }
            } else {
                let gait = if horizontal < 0.6 {
                    "steps"
                } else if horizontal < 2.2 {
                    "walks"
                } else {
                    "runs"
                };
                let dir = if f.abs() >= l.abs() {
                    if f > 0.0 { "forward" } else { "back" }
                } else if l > 0.0 {
                    "left"
                } else {
                    "right"
                };
                format!("{gait} {dir}")
            }
        }
        _ => String::new(),
    };
    let moving: Vec<&PartPrimitives> = defined_by.iter().filter(|p| p.speed > 0.3).collect();
    let mut words: Vec<String> = Vec::new();
    let mut used: Vec<String> = Vec::new();
    for p in &moving {
        if used.contains(&p.part) {
            continue;
        }
        let Some(part) = Part::from_key(&p.part) else { continue };
        let mirror = part.mirror().key();
        let pair = part.side.is_some() && moving.iter().any(|q| q.part == mirror);
        used.push(p.part.clone());
        if pair {
            used.push(mirror);
            let w = part.words();
            let plain = w.split_once(' ').map_or(w.as_str(), |x| x.1);
            let plural = match plain {
                "foot" => "feet".to_string(),
                "toes" => "toes".to_string(),
                other => format!("{other}s"),
            };
            words.push(format!("both {plural}"));
        } else {
            words.push(part.words());
        }
    }
    let verb = if words.len() == 1 && !words[0].starts_with("both ") { "moves" } else { "move" };
    let body =
        if words.is_empty() { "holds still".to_string() } else { format!("{} {verb}", words.join(", ")) };
    let mut label = if path.is_empty() { body } else { format!("{path}; {body}") };
    if label.chars().count() > 64 {
        label = label.chars().take(63).collect::<String>() + "…";
    }
    label
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn motion_labels_say_where_the_body_goes_and_what_moves() {
        let names = summary::feature_names();
        let mut c = vec![None; names.len()];
        let set = |c: &mut Vec<Option<f32>>, n: &str, v: f32| {
            let i = names.iter().position(|x| x == n).unwrap();
            c[i] = Some(v);
        };
        set(&mut c, "path.forward", 1.2);
        set(&mut c, "path.left", 0.1);
        set(&mut c, "path.speed", 1.3);
        let p = |part: &str, speed: f32| PartPrimitives { part: part.into(), speed, primitives: vec![] };
        let parts = [p("foot_l", 2.0), p("foot_r", 1.9), p("upper_arm_l", 1.0), p("head", 0.1)];
        assert_eq!(
            motion_label(&Descriptor(c.clone()), &parts),
            "walks forward; both feet, left upper arm move"
        );
        set(&mut c, "path.forward", -0.05);
        set(&mut c, "path.left", 0.0);
        set(&mut c, "path.speed", 0.1);
        assert_eq!(motion_label(&Descriptor(c.clone()), &[p("head", 0.1)]), "in place; holds still");
        set(&mut c, "path.left", -2.5);
        set(&mut c, "path.speed", 2.6);
        assert_eq!(motion_label(&Descriptor(c), &[p("upper_leg_r", 3.0)]), "runs right; right thigh moves");
    }
}
