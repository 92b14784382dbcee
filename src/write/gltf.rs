//! glTF 2.0 writer: a [`Take`] out as `.gltf` + `.bin` or as one binary `.glb`, the document built with
//! `gltf-json`.
//!
//! What the file holds (metres, +Y up, right-handed: the Take's conventions are glTF's, so nothing is
//! converted):
//! - **Skeleton** ([`Take::skeleton`]): one node per joint, named exactly as in the source (duplicates
//!   kept), and one leaf node per end site, in the joint hierarchy. A node's static TRS is the **rest pose
//!   the offsets define** (not frame 0): translation = the joint's offset, or, for a joint whose
//!   translation never changes (f32-equal at every frame), that constant value; rotation identity. A skin
//!   over every joint and end-site node whose inverse bind matrices invert that pose's world transforms,
//!   and a skinned mesh of octahedral bones (one per parent → child segment: head and ring weighted 1.0
//!   to the parent, tip weighted 1.0 to the child) so every viewer shows a figure. A skeleton with
//!   several roots gets a `skeleton` group node above them (a skin needs one common root).
//! - **Markers** ([`Take::markers`]): one node per marker (named with its label) under a `markers` group,
//!   all instancing one small octahedron, with a LINEAR translation channel and, when the marker has gaps,
//!   a STEP scale channel: 0 while missing, 1 while seen. During a gap the translation holds the last
//!   valid position (the first valid one before the marker is first seen). A sample counts as valid when
//!   its residual is ≥ 0 *and* its position is finite. A marker never seen is still a node, with scale 0
//!   and no channels.
//! - **Animation**: one animation (named after the source file's stem) keyed at every frame, frame `f` at
//!   `f / frame_rate` s: every joint's rotation (LINEAR, normalised, each key sign-aligned with the one
//!   before so interpolation takes the short way; q and -q are the same rotation, so the pose is
//!   unchanged) and every translation that changes. A 1-frame take has one key; a 0-frame take has no
//!   animation (a glTF animation cannot be empty).
//! - The scene's `extras.mocapseg`: `source` (the serialized [`crate::take::Source`] plus `frames`) and
//!   `take` (frames, frame_rate, first_frame as the Take has them). Each joint, end-site and marker node
//!   carries `extras.mocapseg` with its index in the Take, so a reader can map nodes back even when names
//!   repeat. `asset.generator` is `mocapseg <version>`. A take with neither skeleton nor markers is a
//!   scene with one empty node (named after the source), no buffer and no animation.
//!
//! Buffer layout: one buffer; each channel's keys are contiguous in time inside its buffer view, so a clip
//! of frames `[start, end)` is an accessor window (byteOffset + count) into the same bytes.
//! [`GltfDocument::add_clip`] adds such an animation without copying a key.
//!
//! - **Annotation** ([`GltfOptions::annotation`], [`write_annotated`]): the document in
//!   `animations[0].extras.mocapseg`, timeline markers in `animations[0].extras.markers`, one clip per
//!   episode (and per whole-body interval with [`ClipMode::EpisodesAndSegments`]), each body's segments
//!   on its node; the exact places are in [`GltfDocument::annotate`]. The whole take's animation is the
//!   same with or without it, and clips add no byte to the buffer.
//!
//!   Not written: a per-body "label channel" (the primitive index as a STEP scalar animated with
//!   `KHR_animation_pointer` on `/nodes/N/extras/...`). The extension's spec allows pointers into
//!   `extras` ("validity and interpretation ... entirely application specific"), and glTF-Validator
//!   2.0.0-dev.3.10 reports 0 errors, 0 warnings for it, but only because it does not check such channels:
//!   its one message is the info `INCOMPLETE_EXTENSION_SUPPORT` ("Validation support for this extension is
//!   incomplete; the asset may have undetected issues."), and a bogus pointer (`/nodes/0/nonsense/zzz`)
//!   gets the very same verdict. And a pointer channel has no `target.node` and path `"pointer"`, which
//!   `gltf-json` 1.4 (our writer's types, and the `gltf` crate readers use) cannot represent: `Target.node`
//!   is required and `Property` has only the four core paths. The labels are in the node extras instead.
//!
//! What it leaves to others: finding the annotation (segmentation, primitives, episodes). Reading glTF
//! is not done here.

use std::io::Write;
use std::path::Path;

use gltf_json as json;
use json::validation::{Checked::Valid, USize64};
use json::{Index, accessor, animation, buffer, mesh};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde_json::json as value;

use crate::annotation::{Annotation, EpisodeAnnotation};
use crate::segment::keys::KeyFrames;
use crate::take::{Markers, Skeleton};
use crate::write::{atomic_write, atomic_write_with};
use crate::{Error, Result, Take};

/// Choices for the glTF output.
#[derive(Debug, Clone, PartialEq)]
pub struct GltfOptions {
    /// Distance from centre to tip of the octahedron shown at every marker, metres (default 0.007: a
    /// marker about 1.4 cm across).
    pub marker_radius: f32,
    /// Write the skinned bone mesh over the skeleton (default true). Without it the skin and joint nodes
    /// are still written.
    pub skeleton_mesh: bool,
    /// Indent the JSON (default false).
    pub pretty: bool,
    /// The analysis to carry (default none): see [`GltfDocument::annotate`] for where each part goes.
    pub annotation: Option<Annotation>,
    /// Which clips an annotation adds besides the whole take (default episodes only).
    pub clips: ClipMode,
    /// Sparse keys (default none: a key at every frame): the frames each channel keeps, as
    /// [`crate::segment::keys`] chose them. Each channel then has its own key times.
    pub keys: Option<KeyFrames>,
}

impl Default for GltfOptions {
    fn default() -> Self {
        GltfOptions {
            marker_radius: 0.007,
            skeleton_mesh: true,
            pretty: false,
            annotation: None,
            clips: ClipMode::Episodes,
            keys: None,
        }
    }
}

/// The clips an annotated file gets after the whole take (`animations[0]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ClipMode {
    /// One clip per episode occurrence.
    #[default]
    Episodes,
    /// The episodes, then one clip per whole-body interval.
    EpisodesAndSegments,
}

/// Writes `take` to `path`: a `.glb` as one binary file, a `.gltf` as JSON beside a `.bin` named after the
/// `.gltf`'s stem (`walk.gltf` + `walk.bin`). Each file is written atomically; the `.bin` first, so a
/// `.gltf` never points at a missing buffer. A take with no data at all writes no `.bin`.
pub fn write(take: &Take, path: &Path, options: &GltfOptions) -> Result<()> {
    let extension = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match extension.as_deref() {
        Some("glb") => {
            let (head, bin) = build(take, options)?.into_glb_parts()?;
            atomic_write_with(path, |w| {
                w.write_all(&head)?;
                w.write_all(&bin)
            })
        }
        Some("gltf") => {
            let bin_path = path.with_extension("bin");
            let bin_name = bin_path.file_name().unwrap_or_default();
            let uri = percent_encode(bin_name.as_encoded_bytes());
            let (json, bin) = to_gltf(take, options, &uri)?;
            if !bin.is_empty() {
                atomic_write(&bin_path, &bin)?;
            }
            atomic_write(path, json.as_bytes())
        }
        _ => Err(Error::Unsupported {
            file: path.to_path_buf(),
            message: "a glTF output's name must end in .gltf or .glb".into(),
        }),
    }
}

/// Writes `take` with `annotation` (or none) to `path`, like [`write()`] with `options.annotation` replaced.
pub fn write_annotated(
    take: &Take,
    annotation: Option<&Annotation>,
    path: &Path,
    options: &GltfOptions,
) -> Result<()> {
    let options = GltfOptions { annotation: annotation.cloned(), ..options.clone() };
    write(take, path, &options)
}

/// The take as GLB bytes.
pub fn to_glb(take: &Take, options: &GltfOptions) -> Result<Vec<u8>> {
    build(take, options)?.into_glb()
}

/// The document for `take`, annotated when `options.annotation` is set.
fn build(take: &Take, options: &GltfOptions) -> Result<GltfDocument> {
    let mut doc = GltfDocument::new(take, options)?;
    if let Some(annotation) = &options.annotation {
        doc.annotate(take, annotation, options.clips)?;
    }
    Ok(doc)
}

/// The take as glTF JSON text and the bytes of its external buffer, which the JSON names `bin_uri` (a
/// URI reference: percent-encode a file name, see [`percent_encode`]). The buffer is empty, and the JSON
/// names none, when the take has no data.
pub fn to_gltf(take: &Take, options: &GltfOptions, bin_uri: &str) -> Result<(String, Vec<u8>)> {
    build(take, options)?.into_gltf(bin_uri)
}

/// Percent-encodes every byte of a file name outside RFC 3986's unreserved set, so that names with
/// spaces, colons or non-ASCII letters make a valid relative URI.
pub fn percent_encode(bytes: &[u8]) -> String {
    let mut out = String::with_capacity(bytes.len());
    for &b in bytes {
        if b.is_ascii_alphanumeric() || matches!(b, b'-' | b'.' | b'_' | b'~') {
            out.push(char::from(b));
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}

/// One animated property whose keys, one per frame, lie contiguous in a buffer view.
#[derive(Debug, Clone, Copy)]
struct Track {
    node: Index<json::Node>,
    path: animation::Property,
    interpolation: animation::Interpolation,
    view: Index<buffer::View>,
    /// Byte offset of frame 0's key inside the view.
    offset: u64,
    type_: accessor::Type,
    /// Sparse keys: the index of the track's key frames in [`GltfDocument::key_sets`]; `None`: a key at
    /// every frame.
    keys: Option<usize>,
}

impl Track {
    fn key_size(&self) -> u64 {
        match self.type_ {
            accessor::Type::Vec4 => 16,
            _ => 12,
        }
    }
}

/// A glTF document being built from a Take: the JSON root, the one binary buffer, and where every
/// channel's keys are, so that later stages can add clips and extras before it is serialized.
#[derive(Debug)]
pub struct GltfDocument {
    root: json::Root,
    bin: Vec<u8>,
    pretty: bool,
    frames: usize,
    frame_rate: f64,
    /// Key times of every frame, seconds as stored (f32), and the view that holds them.
    times: Vec<f32>,
    times_view: Option<Index<buffer::View>>,
    tracks: Vec<Track>,
    joint_nodes: Vec<u32>,
    marker_nodes: Vec<u32>,
    /// The sparse keys asked for, if any.
    keys: Option<std::sync::Arc<KeyFrames>>,
    /// Distinct key frame sets of the sparse tracks, and where each one's times start in
    /// `key_times_view` (bytes).
    key_sets: Vec<(Vec<u32>, u64)>,
    key_set_index: std::collections::HashMap<Vec<u32>, usize>,
    key_times_view: Option<Index<buffer::View>>,
}

impl GltfDocument {
    /// Builds the document for a take: nodes, skin, meshes and the whole-take animation.
    pub fn new(take: &Take, options: &GltfOptions) -> Result<GltfDocument> {
        let frames = take.frames;
        let skeleton = take.skeleton.as_ref().filter(|s| !s.joints.is_empty());
        let markers = take.markers.as_ref().filter(|m| m.count() > 0);
        if let Some(s) = skeleton {
            check_skeleton(take, s)?;
        }
        if let Some(m) = markers {
            check_markers(take, m)?;
        }
        if frames >= 2 && !(take.frame_rate.is_finite() && take.frame_rate > 0.0) {
            return Err(invalid(take, format!("frame rate {} is not a positive number", take.frame_rate)));
        }
        let estimate = estimate_bin_size(frames, skeleton, markers)
            .filter(|&n| n < u64::from(u32::MAX))
            .ok_or_else(|| invalid(take, "the take is too large for a glTF buffer (4 GiB)".to_string()))?;

        let mut doc = GltfDocument {
            root: json::Root::default(),
            bin: Vec::with_capacity(usize::try_from(estimate).unwrap_or(0)),
            pretty: options.pretty,
            frames,
            frame_rate: take.frame_rate,
            times: Vec::new(),
            times_view: None,
            tracks: Vec::new(),
            joint_nodes: Vec::new(),
            marker_nodes: Vec::new(),
            keys: options.keys.clone().map(std::sync::Arc::new),
            key_sets: Vec::new(),
            key_set_index: std::collections::HashMap::new(),
            key_times_view: None,
        };
        if let Some(keys) = &doc.keys {
            check_keys(take, skeleton, markers, keys)?;
        }
        doc.root.asset.generator = Some(format!("mocapseg {}", env!("CARGO_PKG_VERSION")));
        if frames > 0 && (skeleton.is_some() || markers.is_some()) {
            doc.add_times(take)?;
        }

        let mut scene_nodes = Vec::new();
        if let Some(s) = skeleton {
            scene_nodes.extend(doc.add_skeleton(take, s, options)?);
        }
        if let Some(m) = markers {
            scene_nodes.push(doc.add_markers(take, m, options));
        }

        let mut source = serde_json::to_value(&take.source).unwrap_or(serde_json::Value::Null);
        if let Some(object) = source.as_object_mut() {
            object.insert("frames".into(), value!(frames));
        }
        let stem = Path::new(&take.source.file_name)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .filter(|s| !s.is_empty())
            .unwrap_or_else(|| "take".to_string());
        if scene_nodes.is_empty() {
            // Readers (the gltf crate among them) want a scene to list a node: an empty take gets one.
            scene_nodes.push(Index::new(doc.root.nodes.len() as u32));
            doc.root.nodes.push(json::Node { name: Some(stem.clone()), ..Default::default() });
        }
        doc.root.scenes.push(json::Scene {
            extensions: None,
            extras: extras(value!({ "mocapseg": {
                "source": source,
                "take": {
                    "frames": frames,
                    "frame_rate": take.frame_rate,
                    "first_frame": take.first_frame,
                },
            }})),
            name: Some(stem.clone()),
            nodes: scene_nodes,
        });
        doc.root.scene = Some(Index::new(0));

        doc.add_key_times();
        if frames > 0 && !doc.tracks.is_empty() {
            doc.add_clip(&stem, 0, frames)?;
        }
        Ok(doc)
    }

    /// Adds an animation over frames `[start_frame, end_frame)` (end exclusive) of every channel of the
    /// take, made of accessor windows into the keys already in the buffer (nothing is copied). Its input
    /// times stay on the take's clock (the clip starts at `start_frame / frame_rate` s). Returns the index
    /// of the new animation in the document.
    pub fn add_clip(&mut self, name: &str, start_frame: usize, end_frame: usize) -> Result<usize> {
        let times_view = match self.times_view.or(self.key_times_view) {
            Some(v) if start_frame < end_frame && end_frame <= self.frames && !self.tracks.is_empty() => v,
            _ => {
                return Err(Error::Invalid(format!(
                    "clip '{name}': frames {start_frame}..{end_frame} are not a non-empty range of the \
                     take's {} frames with animated channels",
                    self.frames
                )));
            }
        };
        let count = end_frame - start_frame;
        let (first, last) = match (self.times.get(start_frame), self.times.get(end_frame - 1)) {
            (Some(&a), Some(&b)) => (a, b),
            _ => return Err(Error::Invalid(format!("clip '{name}': frames past the take's end"))),
        };
        let dense_input = self.tracks.iter().any(|t| t.keys.is_none()).then(|| {
            self.push_accessor(Window {
                view: times_view,
                byte_offset: 4 * start_frame as u64,
                count,
                component: accessor::ComponentType::F32,
                type_: accessor::Type::Scalar,
                min_max: Some((value!([first]), value!([last]))),
                normalized: false,
            })
        });
        // Sparse tracks: the keys from the last one at or before the clip's first frame to the first one
        // at or after its last, one input accessor per distinct window.
        let mut sparse_inputs: std::collections::HashMap<(usize, usize, usize), Index<json::Accessor>> =
            std::collections::HashMap::new();
        let mut samplers = Vec::with_capacity(self.tracks.len());
        let mut channels = Vec::with_capacity(self.tracks.len());
        for k in 0..self.tracks.len() {
            let track = self.tracks[k];
            let (input, first_key, key_count) = match (track.keys, dense_input) {
                (None, Some(input)) => (input, start_frame, count),
                (Some(set), _) => {
                    let frames = &self.key_sets[set].0;
                    let k0 = frames.partition_point(|&f| f as usize <= start_frame).saturating_sub(1);
                    let k1 = frames.partition_point(|&f| (f as usize) < end_frame - 1).min(frames.len() - 1);
                    let input = match sparse_inputs.get(&(set, k0, k1)) {
                        Some(&input) => input,
                        None => {
                            let (a, b) = (self.times[frames[k0] as usize], self.times[frames[k1] as usize]);
                            let input = self.push_accessor(Window {
                                view: self.key_times_view.unwrap_or(times_view),
                                byte_offset: self.key_sets[set].1 + 4 * k0 as u64,
                                count: k1 - k0 + 1,
                                component: accessor::ComponentType::F32,
                                type_: accessor::Type::Scalar,
                                min_max: Some((value!([a]), value!([b]))),
                                normalized: false,
                            });
                            sparse_inputs.insert((set, k0, k1), input);
                            input
                        }
                    };
                    (input, k0, k1 - k0 + 1)
                }
                (None, None) => {
                    return Err(Error::Invalid(format!("clip '{name}': a dense track without key times")));
                }
            };
            let output = self.push_accessor(Window {
                view: track.view,
                byte_offset: track.offset + track.key_size() * first_key as u64,
                count: key_count,
                component: accessor::ComponentType::F32,
                type_: track.type_,
                min_max: None,
                normalized: false,
            });
            let sampler = Index::new(samplers.len() as u32);
            samplers.push(animation::Sampler {
                extensions: None,
                extras: None,
                input,
                interpolation: Valid(track.interpolation),
                output,
            });
            channels.push(animation::Channel {
                sampler,
                target: animation::Target {
                    extensions: None,
                    extras: None,
                    node: track.node,
                    path: Valid(track.path),
                },
                extensions: None,
                extras: None,
            });
        }
        let index = self.root.animations.len();
        self.root.animations.push(json::Animation {
            extensions: None,
            extras: extras(value!({ "mocapseg": {
                "start_frame": start_frame,
                "end_frame": end_frame,
                "frame_rate": self.frame_rate,
            }})),
            channels,
            name: Some(name.to_string()),
            samplers,
        });
        Ok(index)
    }

    /// Adds `annotation` (the analysis of this very take) to the document:
    /// - `animations[0]` (the whole take, unchanged) gets `extras.mocapseg` = the whole [`Annotation`] and
    ///   `extras.markers` = `{name: seconds}` on its own timeline: one at the start of every whole-body
    ///   activity and one at the start of every whole-body episode occurrence, named like its clip (below),
    ///   and one per take event, `<context> <label> <n>` (`n` counts repeats of that context and label
    ///   from 1, in time order; the context is left out when empty) at the event's time less
    ///   `(first_frame - 1) / frame_rate`; `extras.marker_kinds` = `{name: "activity" | "episode" |
    ///   "event"}` says which is which. Names are unique (a clash gets ` #2`, ` #3`).
    /// - One clip ([`GltfDocument::add_clip`], accessor windows, every channel of the take) per activity
    ///   occurrence (`whole_body.activities`), then one per episode occurrence, in the annotation's order:
    ///   the whole-body sequence's episodes when it has any, else every body's. Named `<id>:<label>` (a
    ///   body's episode: `<id>:<label> [<body>]`), a repeat of a name `<name> #2`, `#3`… With
    ///   [`ClipMode::EpisodesAndSegments`], then one clip per whole-body interval, named `seg <k>
    ///   <label>` (`<label>` is the symbol's label, else `s<symbol>`). Each clip's `extras.mocapseg.clip`
    ///   = `{kind ("activity" | "episode" | "segment"), id (activity or episode id, or symbol), label,
    ///   start_frame, end_frame (exclusive), start_time, end_time}` (times `frame / frame_rate`), plus
    ///   `body` for a body's episode and `episodes` (ids) for an activity. Every clip and marker name is
    ///   at most [`NAME_BYTES`] UTF-8 bytes (cut on a character boundary before the ` #n`), so that
    ///   tools with Blender's 63-byte names keep them whole and distinct.
    /// - Each body's segments go to `extras.mocapseg.{body, segments, episodes, contacts}` of the joint node named
    ///   like the body (BVH bodies are joints); a body with no such joint (marker-set bodies) gets an empty
    ///   node of its own at the scene's root, named `body:<name>`, whose extras also list its `markers`
    ///   and their `marker_nodes` (node indices; a label not found is left out). The body's segment
    ///   boundaries are that node's markers, in the style of the take's: `extras.markers` = `{"<k>
    ///   <label>": seconds}` at the start of every segment `k` (`<label>` the segment's label, else
    ///   `s<symbol>`, else nothing), unique and cut like the clip names.
    ///
    /// A take without an animation (no frames or nothing that moves) keeps the annotation in
    /// `scenes[0].extras.mocapseg.annotation` and gets no clip or marker. An annotation whose frame count
    /// or rate is not the take's, or whose frame ranges are empty or past the take's end, is refused.
    pub fn annotate(&mut self, take: &Take, annotation: &Annotation, clips: ClipMode) -> Result<()> {
        check_annotation(take, annotation)?;
        let document = serde_json::to_value(annotation)
            .map_err(|e| invalid(take, format!("annotation does not serialize: {e}")))?;
        self.annotate_bodies(take, annotation);
        if self.root.animations.is_empty() {
            if let Some(scene) = self.root.scenes.first_mut() {
                let mut value = raw_to_value(&scene.extras);
                if let Some(meta) = value.get_mut("mocapseg").and_then(|m| m.as_object_mut()) {
                    meta.insert("annotation".into(), document);
                }
                scene.extras = extras(value);
            }
            return Ok(());
        }

        let rate = take.frame_rate;
        let mut taken: std::collections::HashSet<String> =
            self.root.animations.iter().filter_map(|a| a.name.clone()).collect();
        let whole = annotation.whole_body.as_ref();
        let mut markers = serde_json::Map::new();
        let mut kinds = serde_json::Map::new();
        let mut marker_names = std::collections::HashSet::new();
        let mut mark = |base: &str, kind: &str, seconds: f64| {
            let name = unique(&mut marker_names, base);
            markers.insert(name.clone(), value!(seconds));
            kinds.insert(name, value!(kind));
        };

        // Activity clips.
        for a in whole.map(|w| w.activities.as_slice()).unwrap_or(&[]) {
            // A library's export names the clip after its motion (`label` is the motion's name).
            let base = match a.motion {
                Some(_) => a.label.clone(),
                None => format!("{}:{}", a.id, a.label),
            };
            let name = unique(&mut taken, &base);
            let index = self.add_clip(&name, a.start, a.end)?;
            let mut clip = value!({
                "kind": "activity", "id": a.id, "label": a.label, "episodes": a.episodes,
                "start_frame": a.start, "end_frame": a.end,
                "start_time": a.start as f64 / rate, "end_time": a.end as f64 / rate,
            });
            if let (Some(m), Some(o)) = (a.motion, clip.as_object_mut()) {
                o.insert("motion".into(), value!(m));
            }
            self.root.animations[index].extras = extras(value!({ "mocapseg": { "clip": clip } }));
            mark(&base, "activity", a.start as f64 / rate);
        }
        let interval_label = |k: usize| -> (Option<u32>, String) {
            let symbol = whole.and_then(|w| w.symbols.get(k).copied());
            let label = symbol
                .and_then(|s| whole.and_then(|w| w.labels.get(&s)).cloned())
                .or_else(|| symbol.map(|s| format!("s{s}")))
                .unwrap_or_default();
            (symbol, label)
        };

        // Episode clips.
        let mut episodes: Vec<(Option<&str>, &EpisodeAnnotation)> = Vec::new();
        match whole.filter(|w| !w.episodes.is_empty()) {
            Some(w) => episodes.extend(w.episodes.iter().map(|e| (None, e))),
            None => {
                for body in &annotation.bodies {
                    episodes.extend(body.episodes.iter().map(|e| (Some(body.name.as_str()), e)));
                }
            }
        }
        for (body, e) in episodes {
            let base = match body {
                Some(b) => format!("{}:{} [{b}]", e.id, e.label),
                None => format!("{}:{}", e.id, e.label),
            };
            let name = unique(&mut taken, &base);
            let index = self.add_clip(&name, e.start, e.end)?;
            let mut clip = value!({
                "kind": "episode", "id": e.id, "label": e.label,
                "start_frame": e.start, "end_frame": e.end,
                "start_time": e.start as f64 / rate, "end_time": e.end as f64 / rate,
            });
            if let (Some(b), Some(object)) = (body, clip.as_object_mut()) {
                object.insert("body".into(), value!(b));
            }
            self.root.animations[index].extras = extras(value!({ "mocapseg": { "clip": clip } }));
            if body.is_none() {
                mark(&base, "episode", e.start as f64 / rate);
            }
        }

        // Segment clips, from the whole-body intervals.
        for (k, &[start, end]) in whole.map(|w| w.intervals.as_slice()).unwrap_or(&[]).iter().enumerate() {
            let (symbol, label) = interval_label(k);
            if clips == ClipMode::EpisodesAndSegments {
                let clip_name = unique(&mut taken, &format!("seg {k} {label}"));
                let index = self.add_clip(&clip_name, start, end)?;
                let clip = value!({
                    "kind": "segment", "id": symbol, "label": label,
                    "start_frame": start, "end_frame": end,
                    "start_time": start as f64 / rate, "end_time": end as f64 / rate,
                });
                self.root.animations[index].extras = extras(value!({ "mocapseg": { "clip": clip } }));
            }
        }
        let shift = (take.first_frame - 1) as f64 / rate;
        let mut events: Vec<&crate::take::Event> =
            take.events.iter().filter(|e| e.time.is_finite()).collect();
        events.sort_by(|a, b| a.time.total_cmp(&b.time));
        let mut repeats: std::collections::HashMap<(String, String, bool), usize> = Default::default();
        for e in events {
            // a detected gait event is told from the lab's by its name, and numbered apart from them
            let detected = crate::gait::is_detected(e);
            let n = repeats.entry((e.context.clone(), e.label.clone(), detected)).or_insert(0);
            *n += 1;
            let base =
                [e.context.trim(), e.label.trim(), &n.to_string(), if detected { "(detected)" } else { "" }]
                    .into_iter()
                    .filter(|p| !p.is_empty())
                    .collect::<Vec<_>>()
                    .join(" ");
            mark(&base, "event", e.time - shift);
        }

        let mut first = value!({ "mocapseg": document });
        if !markers.is_empty()
            && let Some(object) = first.as_object_mut()
        {
            object.insert("markers".into(), serde_json::Value::Object(markers));
            object.insert("marker_kinds".into(), serde_json::Value::Object(kinds));
        }
        if let Some(animation) = self.root.animations.first_mut() {
            animation.extras = extras(first);
        }
        Ok(())
    }

    /// Puts every body's segments on its joint node, or on a node of its own (see [`Self::annotate`]).
    fn annotate_bodies(&mut self, take: &Take, annotation: &Annotation) {
        let joint_names: Vec<&str> = take
            .skeleton
            .as_ref()
            .map(|s| s.joints.iter().map(|j| j.name.as_str()).collect())
            .unwrap_or_default();
        let labels: Vec<&str> =
            take.markers.as_ref().map(|m| m.labels.iter().map(String::as_str).collect()).unwrap_or_default();
        let mut used = vec![false; self.joint_nodes.len()];
        let rate = take.frame_rate;
        for body in &annotation.bodies {
            let payload = value!({
                "body": body.name,
                "segments": body.segments,
                "episodes": body.episodes,
                "contacts": body.contacts,
            });
            let mut names = std::collections::HashSet::new();
            let boundaries: serde_json::Map<String, serde_json::Value> = body
                .segments
                .iter()
                .enumerate()
                .map(|(k, g)| {
                    let label =
                        g.label.clone().or_else(|| g.symbol.map(|s| format!("s{s}"))).unwrap_or_default();
                    let base = format!("{k} {label}");
                    (unique(&mut names, base.trim_end()), value!(g.start as f64 / rate))
                })
                .collect();
            let joint = joint_names.iter().position(|&n| n == body.name).filter(|&j| !used[j]);
            if let Some((j, &node)) = joint.and_then(|j| self.joint_nodes.get(j).map(|n| (j, n))) {
                used[j] = true;
                let node = &mut self.root.nodes[node as usize];
                let mut value = raw_to_value(&node.extras);
                if let (Some(meta), Some(add)) =
                    (value.get_mut("mocapseg").and_then(|m| m.as_object_mut()), payload.as_object())
                {
                    meta.extend(add.clone());
                }
                if let Some(object) = value.as_object_mut() {
                    object.insert("markers".into(), serde_json::Value::Object(boundaries));
                }
                node.extras = extras(value);
                continue;
            }
            let marker_nodes: Vec<u32> = body
                .markers
                .iter()
                .filter_map(|m| labels.iter().position(|l| l == m))
                .filter_map(|m| self.marker_nodes.get(m).copied())
                .collect();
            let mut value = payload;
            if let Some(object) = value.as_object_mut() {
                object.insert("markers".into(), value!(body.markers));
                object.insert("marker_nodes".into(), value!(marker_nodes));
            }
            let index = Index::new(self.root.nodes.len() as u32);
            self.root.nodes.push(json::Node {
                name: Some(format!("body:{}", body.name)),
                extras: extras(value!({ "mocapseg": value, "markers": boundaries })),
                ..Default::default()
            });
            if let Some(scene) = self.root.scenes.first_mut() {
                scene.nodes.push(index);
            }
        }
    }

    /// The node index of joint `joint` of the take's skeleton.
    pub fn joint_node(&self, joint: usize) -> Option<usize> {
        self.joint_nodes.get(joint).map(|&n| n as usize)
    }

    /// The node index of marker `marker` of the take's markers.
    pub fn marker_node(&self, marker: usize) -> Option<usize> {
        self.marker_nodes.get(marker).map(|&n| n as usize)
    }

    /// The JSON document as built so far.
    pub fn root(&self) -> &json::Root {
        &self.root
    }

    /// The JSON document, to add extras or names. Buffers, views and accessors belong to the builder:
    /// changing them breaks the file.
    pub fn root_mut(&mut self) -> &mut json::Root {
        &mut self.root
    }

    /// Serializes to GLB: header, JSON chunk (space-padded), BIN chunk (zero-padded; omitted when empty).
    pub fn into_glb(self) -> Result<Vec<u8>> {
        let (mut out, bin) = self.into_glb_parts()?;
        out.extend_from_slice(&bin);
        Ok(out)
    }

    /// The GLB in two pieces whose concatenation is [`GltfDocument::into_glb`]: the header, the JSON
    /// chunk and the binary chunk's header; then the binary chunk's data. A writer sends them one after
    /// the other, without copying the (large) binary data into one more buffer.
    fn into_glb_parts(mut self) -> Result<(Vec<u8>, Vec<u8>)> {
        self.finish_buffer(None);
        let json = self.json_bytes()?;
        let json_len = pad4(json.len());
        let bin_len = pad4(self.bin.len());
        let total = 12 + 8 + json_len + if self.bin.is_empty() { 0 } else { 8 + bin_len };
        let total32 = u32::try_from(total)
            .map_err(|_| Error::Invalid(format!("GLB of {total} bytes exceeds the format's 4 GiB")))?;
        let mut out = Vec::with_capacity(20 + json_len + 8);
        out.extend_from_slice(b"glTF");
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&total32.to_le_bytes());
        out.extend_from_slice(&(json_len as u32).to_le_bytes());
        out.extend_from_slice(b"JSON");
        out.extend_from_slice(&json);
        out.resize(20 + json_len, b' ');
        if !self.bin.is_empty() {
            out.extend_from_slice(&(bin_len as u32).to_le_bytes());
            out.extend_from_slice(b"BIN\0");
            self.bin.resize(bin_len, 0);
        }
        Ok((out, self.bin))
    }

    /// Serializes to glTF JSON text plus the external buffer's bytes, which the JSON names `bin_uri`.
    pub fn into_gltf(mut self, bin_uri: &str) -> Result<(String, Vec<u8>)> {
        self.finish_buffer(Some(bin_uri.to_string()));
        let json = self.json_bytes()?;
        let text = String::from_utf8(json).map_err(|e| Error::Invalid(format!("glTF JSON: {e}")))?;
        Ok((text, self.bin))
    }

    fn finish_buffer(&mut self, uri: Option<String>) {
        self.align4();
        if !self.bin.is_empty() {
            self.root.buffers.push(json::Buffer {
                byte_length: USize64::from(self.bin.len()),
                name: None,
                uri,
                extensions: None,
                extras: None,
            });
        }
    }

    fn json_bytes(&self) -> Result<Vec<u8>> {
        let result =
            if self.pretty { serde_json::to_vec_pretty(&self.root) } else { serde_json::to_vec(&self.root) };
        result.map_err(|e| Error::Invalid(format!("glTF JSON: {e}")))
    }

    // ----- buffer views and accessors -----

    fn align4(&mut self) {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
    }

    /// Starts a view: aligns the buffer and returns the offset its bytes will start at.
    fn begin_view(&mut self) -> usize {
        self.align4();
        self.bin.len()
    }

    /// Ends a view begun at `start`, covering every byte written since.
    fn end_view(&mut self, start: usize, name: &str, target: Option<buffer::Target>) -> Index<buffer::View> {
        let index = Index::new(self.root.buffer_views.len() as u32);
        self.root.buffer_views.push(buffer::View {
            buffer: Index::new(0),
            byte_length: USize64::from(self.bin.len() - start),
            byte_offset: Some(USize64::from(start)),
            byte_stride: None,
            name: Some(name.to_string()),
            target: target.map(Valid),
            extensions: None,
            extras: None,
        });
        index
    }

    fn push_accessor(&mut self, w: Window) -> Index<json::Accessor> {
        let index = Index::new(self.root.accessors.len() as u32);
        let (min, max) = match w.min_max {
            Some((a, b)) => (Some(a), Some(b)),
            None => (None, None),
        };
        self.root.accessors.push(json::Accessor {
            buffer_view: Some(w.view),
            byte_offset: Some(USize64(w.byte_offset)),
            count: USize64::from(w.count),
            component_type: Valid(accessor::GenericComponentType(w.component)),
            extensions: None,
            extras: None,
            type_: Valid(w.type_),
            min,
            max,
            name: None,
            normalized: w.normalized,
            sparse: None,
        });
        index
    }

    fn put_f32(&mut self, v: f32) {
        self.bin.extend_from_slice(&v.to_le_bytes());
    }

    fn put_vec3(&mut self, v: [f32; 3]) {
        let mut bytes = [0u8; 12];
        for (dst, c) in bytes.chunks_exact_mut(4).zip(v) {
            dst.copy_from_slice(&c.to_le_bytes());
        }
        self.bin.extend_from_slice(&bytes);
    }

    // ----- the take's parts -----

    fn add_times(&mut self, take: &Take) -> Result<()> {
        let mut times = Vec::with_capacity(take.frames);
        let start = self.begin_view();
        for f in 0..take.frames {
            let t = if f == 0 { 0.0 } else { (f as f64 / take.frame_rate) as f32 };
            if let Some(&previous) = times.last()
                && t <= previous
            {
                return Err(invalid(
                    take,
                    format!("frame {f} at {t} s does not follow frame {} in f32 seconds", f - 1),
                ));
            }
            times.push(t);
            if self.keys.is_none() {
                self.put_f32(t);
            }
        }
        if self.keys.is_none() {
            self.times_view = Some(self.end_view(start, "times", None));
        }
        self.times = times;
        Ok(())
    }

    /// The index of a sparse track's key frames among the document's distinct sets.
    fn key_set(&mut self, frames: &[u32]) -> usize {
        if let Some(&k) = self.key_set_index.get(frames) {
            return k;
        }
        self.key_sets.push((frames.to_vec(), 0));
        self.key_set_index.insert(frames.to_vec(), self.key_sets.len() - 1);
        self.key_sets.len() - 1
    }

    /// The times of every distinct set of sparse key frames, one after the other in one view.
    fn add_key_times(&mut self) {
        if self.key_sets.is_empty() {
            return;
        }
        let start = self.begin_view();
        for k in 0..self.key_sets.len() {
            self.key_sets[k].1 = (self.bin.len() - start) as u64;
            for i in 0..self.key_sets[k].0.len() {
                let t = self.times[self.key_sets[k].0[i] as usize];
                self.put_f32(t);
            }
        }
        self.key_times_view = Some(self.end_view(start, "key times", None));
    }

    /// Joint and end-site nodes, the skin, the bone mesh, and the joints' tracks. Returns the nodes to
    /// put at the scene's root.
    fn add_skeleton(
        &mut self,
        take: &Take,
        skeleton: &Skeleton,
        options: &GltfOptions,
    ) -> Result<Vec<Index<json::Node>>> {
        let joints = &skeleton.joints;
        let frames = take.frames;
        let tf = |f: usize, j: usize| to_f32(skeleton.translations[skeleton.index(f, j)]);

        // Static (rest) translation of every joint, and which joints need a translation channel.
        let mut animated = vec![false; joints.len()];
        let mut rest: Vec<[f32; 3]> = Vec::with_capacity(joints.len());
        for (j, joint) in joints.iter().enumerate() {
            if frames == 0 {
                rest.push(to_f32(joint.offset));
                continue;
            }
            let t0 = tf(0, j);
            animated[j] = (1..frames).any(|f| tf(f, j) != t0);
            rest.push(if animated[j] { to_f32(joint.offset) } else { t0 });
        }

        // Nodes: joints first (node index = joint index + base), then end sites.
        let base = self.root.nodes.len() as u32;
        let mut children: Vec<Vec<Index<json::Node>>> = vec![Vec::new(); joints.len()];
        for (j, joint) in joints.iter().enumerate() {
            if let Some(p) = joint.parent {
                children[p].push(Index::new(base + j as u32));
            }
        }
        for (j, joint) in joints.iter().enumerate() {
            self.root.nodes.push(json::Node {
                name: Some(joint.name.clone()),
                translation: Some(rest[j]),
                extras: extras(value!({ "mocapseg": { "joint": j } })),
                ..Default::default()
            });
        }
        self.joint_nodes = (0..joints.len() as u32).map(|j| base + j).collect();
        // Skin joints: every joint and end-site node; bind pose world transforms alongside.
        let mut skin_nodes: Vec<Index<json::Node>> =
            (0..joints.len() as u32).map(|j| Index::new(base + j)).collect();
        let mut bind: Vec<Isometry3<f64>> = Vec::with_capacity(joints.len());
        for (j, joint) in joints.iter().enumerate() {
            let local =
                Isometry3::from_parts(Translation3::from(to_f64(rest[j])), UnitQuaternion::identity());
            let world = match joint.parent.and_then(|p| bind.get(p)) {
                Some(parent) => parent * local,
                None => local,
            };
            bind.push(world);
        }
        // Bones: (head skin index, tail skin index).
        let mut bones: Vec<(usize, usize)> = Vec::new();
        for (j, joint) in joints.iter().enumerate() {
            if let Some(p) = joint.parent {
                bones.push((p, j));
            }
        }
        for (j, joint) in joints.iter().enumerate() {
            for (k, site) in joint.end_sites.iter().enumerate() {
                let node = Index::new(self.root.nodes.len() as u32);
                let offset = to_f32(site.offset);
                self.root.nodes.push(json::Node {
                    name: Some(site.name.clone()),
                    translation: Some(offset),
                    extras: extras(value!({ "mocapseg": { "end_site": [j, k] } })),
                    ..Default::default()
                });
                children[j].push(node);
                bones.push((j, skin_nodes.len()));
                skin_nodes.push(node);
                bind.push(bind[j] * Translation3::from(to_f64(offset)));
            }
        }
        for (j, list) in children.into_iter().enumerate() {
            if !list.is_empty() {
                self.root.nodes[base as usize + j].children = Some(list);
            }
        }
        if skin_nodes.len() > 65536 {
            return Err(invalid(
                take,
                format!("{} joints and end sites exceed glTF's 65536", skin_nodes.len()),
            ));
        }

        // Roots: one, or a group above several (a skin's joints need a common root).
        let roots: Vec<Index<json::Node>> = joints
            .iter()
            .enumerate()
            .filter(|(_, joint)| joint.parent.is_none())
            .map(|(j, _)| Index::new(base + j as u32))
            .collect();
        let (scene_root, skeleton_root) = if roots.len() == 1 {
            (roots[0], roots[0])
        } else {
            let group = Index::new(self.root.nodes.len() as u32);
            self.root.nodes.push(json::Node {
                name: Some("skeleton".into()),
                children: Some(roots),
                ..Default::default()
            });
            (group, group)
        };
        let mut scene_nodes = vec![scene_root];

        // Inverse bind matrices, column-major.
        let start = self.begin_view();
        for world in &bind {
            let m = world.inverse().to_homogeneous();
            for c in m.as_slice() {
                self.put_f32(*c as f32);
            }
        }
        let view = self.end_view(start, "inverse bind matrices", None);
        let ibm = self.push_accessor(Window {
            view,
            byte_offset: 0,
            count: bind.len(),
            component: accessor::ComponentType::F32,
            type_: accessor::Type::Mat4,
            min_max: None,
            normalized: false,
        });
        let skin = Index::new(self.root.skins.len() as u32);
        self.root.skins.push(json::Skin {
            extensions: None,
            extras: None,
            inverse_bind_matrices: Some(ibm),
            joints: skin_nodes.clone(),
            name: Some("skeleton".into()),
            skeleton: Some(skeleton_root),
        });

        if options.skeleton_mesh {
            let mut mesh = MeshData::default();
            let position = |i: usize| bind[i].translation.vector;
            for &(head, tail) in &bones {
                mesh.bone(position(head), position(tail), head as u16, tail as u16);
            }
            if mesh.positions.is_empty() {
                // No bone has a length: a small octahedron at every joint, so the mesh is not empty.
                for (i, _) in skin_nodes.iter().enumerate() {
                    mesh.octahedron(position(i), 0.01, i as u16);
                }
            }
            let material = self.push_material("bone", [0.75, 0.78, 0.85, 1.0]);
            let primitive = self.push_primitive(&mesh, Some(skin_nodes.len()), material);
            let mesh_index = Index::new(self.root.meshes.len() as u32);
            self.root.meshes.push(json::Mesh {
                extensions: None,
                extras: None,
                name: Some("bones".into()),
                primitives: vec![primitive],
                weights: None,
            });
            let node = Index::new(self.root.nodes.len() as u32);
            self.root.nodes.push(json::Node {
                name: Some("skeleton_mesh".into()),
                mesh: Some(mesh_index),
                skin: Some(skin),
                ..Default::default()
            });
            scene_nodes.push(node);
        }

        if frames > 0 {
            // Rotations of every joint, contiguous in time per joint.
            let start = self.begin_view();
            self.bin.resize(start + joints.len() * frames * 16, 0);
            // One joint's keys: normalized, and each in the hemisphere of the one before, so that linear
            // interpolation takes the short way.
            let encode = |j: usize, out: &mut [u8]| {
                let mut previous: Option<[f64; 4]> = None;
                for (f, key) in out.chunks_exact_mut(16).enumerate() {
                    let q = skeleton.rotations[skeleton.index(f, j)].coords;
                    let mut q = [q.x, q.y, q.z, q.w];
                    let norm = q.iter().map(|c| c * c).sum::<f64>().sqrt();
                    q.iter_mut().for_each(|c| *c /= norm);
                    if let Some(p) = previous
                        && p.iter().zip(&q).map(|(a, b)| a * b).sum::<f64>() < 0.0
                    {
                        q.iter_mut().for_each(|c| *c = -*c);
                    }
                    previous = Some(q);
                    for (dst, c) in key.chunks_exact_mut(4).zip(q) {
                        dst.copy_from_slice(&(c as f32).to_le_bytes());
                    }
                }
            };
            // The joints are independent: on several threads when there are enough keys to pay for them.
            if joints.len() * frames >= PARALLEL_KEYS {
                use rayon::prelude::*;
                self.bin[start..]
                    .par_chunks_exact_mut(frames * 16)
                    .enumerate()
                    .for_each(|(j, out)| encode(j, out));
            } else {
                self.bin[start..]
                    .chunks_exact_mut(frames * 16)
                    .enumerate()
                    .for_each(|(j, out)| encode(j, out));
            }
            // Sparse keys: each joint's kept keys moved down over the dense ones (a kept key never lies
            // after its dense place, so the copy never overwrites a key still to be moved).
            let mut offsets: Vec<(u64, Option<usize>)> =
                (0..joints.len()).map(|j| ((j * frames * 16) as u64, None)).collect();
            if let Some(keys) = self.keys.clone() {
                let mut w = start;
                for (j, kept) in keys.rotations.iter().enumerate() {
                    offsets[j] = ((w - start) as u64, Some(self.key_set(kept)));
                    for &f in kept {
                        let src = start + (j * frames + f as usize) * 16;
                        self.bin.copy_within(src..src + 16, w);
                        w += 16;
                    }
                }
                self.bin.truncate(w);
            }
            let view = self.end_view(start, "joint rotations", None);
            for (j, (offset, keys)) in offsets.into_iter().enumerate() {
                self.tracks.push(Track {
                    node: Index::new(base + j as u32),
                    path: animation::Property::Rotation,
                    interpolation: animation::Interpolation::Linear,
                    view,
                    offset,
                    type_: accessor::Type::Vec4,
                    keys,
                });
            }
            // Translations of the joints whose translation changes.
            if animated.iter().any(|&a| a) {
                let start = self.begin_view();
                self.bin.reserve(animated.iter().filter(|&&a| a).count() * frames * 12);
                let mut offsets = Vec::new();
                let keys = self.keys.clone();
                for j in (0..joints.len()).filter(|&j| animated[j]) {
                    let offset = (self.bin.len() - start) as u64;
                    match keys.as_ref().map(|k| &k.translations[j]) {
                        Some(kept) => {
                            offsets.push((j, offset, Some(self.key_set(kept))));
                            for &f in kept {
                                self.put_vec3(tf(f as usize, j));
                            }
                        }
                        None => {
                            offsets.push((j, offset, None));
                            for f in 0..frames {
                                self.put_vec3(tf(f, j));
                            }
                        }
                    }
                }
                let view = self.end_view(start, "joint translations", None);
                for (j, offset, keys) in offsets {
                    self.tracks.push(Track {
                        node: Index::new(base + j as u32),
                        path: animation::Property::Translation,
                        interpolation: animation::Interpolation::Linear,
                        view,
                        offset,
                        type_: accessor::Type::Vec3,
                        keys,
                    });
                }
            }
        }
        Ok(scene_nodes)
    }

    /// Marker nodes under a `markers` group, their shared mesh, and their tracks. Returns the group.
    fn add_markers(&mut self, take: &Take, markers: &Markers, options: &GltfOptions) -> Index<json::Node> {
        let frames = take.frames;
        let count = markers.count();
        let valid = |f: usize, m: usize| {
            let i = markers.index(f, m);
            markers.residual(i) >= 0.0 && markers.position(i).iter().all(|c| c.is_finite())
        };

        let mut mesh = MeshData::default();
        mesh.octahedron(Vector3::zeros(), f64::from(options.marker_radius.abs().max(1e-4)), 0);
        let material = self.push_material("marker", [1.0, 0.55, 0.1, 1.0]);
        let primitive = self.push_primitive(&mesh, None, material);
        let mesh_index = Index::new(self.root.meshes.len() as u32);
        self.root.meshes.push(json::Mesh {
            extensions: None,
            extras: None,
            name: Some("marker".into()),
            primitives: vec![primitive],
            weights: None,
        });

        // Per marker: held positions (one reused buffer), then its keys appended to the two views' byte
        // runs. The two views are built in separate passes so each stays contiguous.
        let mut held: Vec<[f32; 3]> = Vec::with_capacity(frames);
        let mut translation_tracks: Vec<(usize, u64, Option<usize>)> = Vec::new();
        let keys = self.keys.clone();
        let mut gappy: Vec<usize> = Vec::new();
        let base = self.root.nodes.len() as u32;
        let translation_start = self.begin_view();
        for m in 0..count {
            let seen = (0..frames).filter(|&f| valid(f, m)).count();
            let label = markers.labels.get(m).cloned().unwrap_or_default();
            let description = markers.descriptions.get(m).cloned().unwrap_or_default();
            let mut node = json::Node {
                name: Some(label),
                mesh: Some(mesh_index),
                extras: extras(value!({ "mocapseg": {
                    "marker": m,
                    "description": description,
                    "valid_frames": seen,
                }})),
                ..Default::default()
            };
            if seen == 0 {
                node.scale = Some([0.0; 3]);
                self.root.nodes.push(node);
                continue;
            }
            held.clear();
            let first = (0..frames).find(|&f| valid(f, m)).map(|f| markers.position(markers.index(f, m)));
            let mut last = first.unwrap_or([0.0; 3]);
            for f in 0..frames {
                if valid(f, m) {
                    last = markers.position(markers.index(f, m));
                }
                held.push(last);
            }
            node.translation = held.first().copied();
            if !valid(0, m) {
                node.scale = Some([0.0; 3]);
            }
            if held.iter().any(|p| *p != held[0]) {
                let offset = (self.bin.len() - translation_start) as u64;
                match keys.as_ref().map(|k| &k.markers[m]) {
                    Some(kept) => {
                        translation_tracks.push((m, offset, Some(self.key_set(kept))));
                        for &f in kept {
                            self.put_vec3(held[f as usize]);
                        }
                    }
                    None => {
                        translation_tracks.push((m, offset, None));
                        for &p in &held {
                            self.put_vec3(p);
                        }
                    }
                }
            }
            if seen < frames {
                gappy.push(m);
            }
            self.root.nodes.push(node);
        }
        self.marker_nodes = (0..count as u32).map(|m| base + m).collect();
        if !translation_tracks.is_empty() {
            let view = self.end_view(translation_start, "marker translations", None);
            for (m, offset, keys) in translation_tracks {
                self.tracks.push(Track {
                    node: Index::new(base + m as u32),
                    path: animation::Property::Translation,
                    interpolation: animation::Interpolation::Linear,
                    view,
                    offset,
                    type_: accessor::Type::Vec3,
                    keys,
                });
            }
        }
        if !gappy.is_empty() {
            let start = self.begin_view();
            let mut offsets = Vec::with_capacity(gappy.len());
            for &m in &gappy {
                let offset = (self.bin.len() - start) as u64;
                if keys.is_some() {
                    // STEP holds a key until the next: with sparse keys only the first frame, every
                    // change and the last frame are kept, which loses nothing.
                    let kept: Vec<u32> = (0..frames)
                        .filter(|&f| f == 0 || f + 1 == frames || valid(f, m) != valid(f - 1, m))
                        .map(|f| f as u32)
                        .collect();
                    offsets.push((offset, Some(self.key_set(&kept))));
                    for &f in &kept {
                        let s = if valid(f as usize, m) { 1.0 } else { 0.0 };
                        self.put_vec3([s; 3]);
                    }
                } else {
                    offsets.push((offset, None));
                    for f in 0..frames {
                        let s = if valid(f, m) { 1.0 } else { 0.0 };
                        self.put_vec3([s; 3]);
                    }
                }
            }
            let view = self.end_view(start, "marker visibility", None);
            for (&m, (offset, keys)) in gappy.iter().zip(offsets) {
                self.tracks.push(Track {
                    node: Index::new(base + m as u32),
                    path: animation::Property::Scale,
                    interpolation: animation::Interpolation::Step,
                    view,
                    offset,
                    type_: accessor::Type::Vec3,
                    keys,
                });
            }
        }

        let group = Index::new(self.root.nodes.len() as u32);
        self.root.nodes.push(json::Node {
            name: Some("markers".into()),
            children: Some(self.marker_nodes.iter().map(|&n| Index::new(n)).collect()),
            ..Default::default()
        });
        group
    }

    fn push_material(&mut self, name: &str, color: [f32; 4]) -> Index<json::Material> {
        let index = Index::new(self.root.materials.len() as u32);
        self.root.materials.push(json::Material {
            name: Some(name.into()),
            pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                base_color_factor: json::material::PbrBaseColorFactor(color),
                metallic_factor: json::material::StrengthFactor(0.0),
                roughness_factor: json::material::StrengthFactor(0.8),
                ..Default::default()
            },
            ..Default::default()
        });
        index
    }

    /// Writes a triangle mesh's views and accessors; with `skin_joints`, also JOINTS_0 / WEIGHTS_0 (one
    /// joint per vertex, weight 1).
    fn push_primitive(
        &mut self,
        mesh: &MeshData,
        skin_joints: Option<usize>,
        material: Index<json::Material>,
    ) -> mesh::Primitive {
        let mut min = [f32::INFINITY; 3];
        let mut max = [f32::NEG_INFINITY; 3];
        let start = self.begin_view();
        for p in &mesh.positions {
            let p = to_f32(*p);
            for c in 0..3 {
                min[c] = min[c].min(p[c]);
                max[c] = max[c].max(p[c]);
            }
            self.put_vec3(p);
        }
        let view = self.end_view(start, "positions", Some(buffer::Target::ArrayBuffer));
        let positions = self.push_accessor(Window {
            view,
            byte_offset: 0,
            count: mesh.positions.len(),
            component: accessor::ComponentType::F32,
            type_: accessor::Type::Vec3,
            min_max: Some((value!(min), value!(max))),
            normalized: false,
        });
        let mut attributes = std::collections::BTreeMap::new();
        attributes.insert(Valid(mesh::Semantic::Positions), positions);

        if let Some(joint_count) = skin_joints {
            let small = joint_count <= 256;
            let start = self.begin_view();
            for &j in &mesh.joints {
                if small {
                    self.bin.extend_from_slice(&[j as u8, 0, 0, 0]);
                } else {
                    for v in [j, 0, 0, 0] {
                        self.bin.extend_from_slice(&v.to_le_bytes());
                    }
                }
            }
            let view = self.end_view(start, "joints", Some(buffer::Target::ArrayBuffer));
            let joints = self.push_accessor(Window {
                view,
                byte_offset: 0,
                count: mesh.joints.len(),
                component: if small { accessor::ComponentType::U8 } else { accessor::ComponentType::U16 },
                type_: accessor::Type::Vec4,
                min_max: None,
                normalized: false,
            });
            let start = self.begin_view();
            for _ in &mesh.joints {
                for w in [1.0, 0.0, 0.0, 0.0] {
                    self.put_f32(w);
                }
            }
            let view = self.end_view(start, "weights", Some(buffer::Target::ArrayBuffer));
            let weights = self.push_accessor(Window {
                view,
                byte_offset: 0,
                count: mesh.joints.len(),
                component: accessor::ComponentType::F32,
                type_: accessor::Type::Vec4,
                min_max: None,
                normalized: false,
            });
            attributes.insert(Valid(mesh::Semantic::Joints(0)), joints);
            attributes.insert(Valid(mesh::Semantic::Weights(0)), weights);
        }

        // u16 indices unless a vertex index would reach 65535 (the primitive-restart value).
        let wide = mesh.positions.len() >= 65535;
        let start = self.begin_view();
        for &i in &mesh.indices {
            if wide {
                self.bin.extend_from_slice(&i.to_le_bytes());
            } else {
                self.bin.extend_from_slice(&(i as u16).to_le_bytes());
            }
        }
        let view = self.end_view(start, "indices", Some(buffer::Target::ElementArrayBuffer));
        let indices = self.push_accessor(Window {
            view,
            byte_offset: 0,
            count: mesh.indices.len(),
            component: if wide { accessor::ComponentType::U32 } else { accessor::ComponentType::U16 },
            type_: accessor::Type::Scalar,
            min_max: None,
            normalized: false,
        });
        mesh::Primitive {
            attributes,
            extensions: None,
            extras: None,
            indices: Some(indices),
            material: Some(material),
            mode: Valid(mesh::Mode::Triangles),
            targets: None,
        }
    }
}

/// What an accessor sees of a view.
struct Window {
    view: Index<buffer::View>,
    byte_offset: u64,
    count: usize,
    component: accessor::ComponentType,
    type_: accessor::Type,
    min_max: Option<(serde_json::Value, serde_json::Value)>,
    normalized: bool,
}

/// A triangle mesh under construction: positions (f64 until written), one joint per vertex, indices.
#[derive(Debug, Default)]
struct MeshData {
    positions: Vec<Vector3<f64>>,
    joints: Vec<u16>,
    indices: Vec<u32>,
}

impl MeshData {
    fn vertex(&mut self, p: Vector3<f64>, joint: u16) -> u32 {
        self.positions.push(p);
        self.joints.push(joint);
        (self.positions.len() - 1) as u32
    }

    /// A triangle wound counter-clockwise seen from outside: `inside` is a point inside the (convex)
    /// solid the triangle bounds.
    fn triangle(&mut self, a: u32, b: u32, c: u32, inside: Vector3<f64>) {
        let p = |i: u32| self.positions[i as usize];
        let normal = (p(b) - p(a)).cross(&(p(c) - p(a)));
        let centroid = (p(a) + p(b) + p(c)) / 3.0;
        if normal.dot(&(centroid - inside)) >= 0.0 {
            self.indices.extend_from_slice(&[a, b, c]);
        } else {
            self.indices.extend_from_slice(&[a, c, b]);
        }
    }

    /// An octahedron of tip distance `radius` about `centre`, every vertex on `joint`.
    fn octahedron(&mut self, centre: Vector3<f64>, radius: f64, joint: u16) {
        let tips: Vec<u32> =
            [Vector3::x(), -Vector3::x(), Vector3::y(), -Vector3::y(), Vector3::z(), -Vector3::z()]
                .into_iter()
                .map(|d| self.vertex(centre + d * radius, joint))
                .collect();
        for &x in &tips[0..2] {
            for &y in &tips[2..4] {
                for &z in &tips[4..6] {
                    self.triangle(x, y, z, centre);
                }
            }
        }
    }

    /// An octahedral bone (Blender's shape) from `head` to `tail`: the head and a square ring at a tenth
    /// of the length on `head_joint`, the tip on `tail_joint`. Bones shorter than 1 µm are skipped.
    fn bone(&mut self, head: Vector3<f64>, tail: Vector3<f64>, head_joint: u16, tail_joint: u16) {
        let d = tail - head;
        let length = d.norm();
        if length.is_nan() || length <= 1e-6 {
            return;
        }
        let axis = d / length;
        let least = if axis.x.abs() <= axis.y.abs() && axis.x.abs() <= axis.z.abs() {
            Vector3::x()
        } else if axis.y.abs() <= axis.z.abs() {
            Vector3::y()
        } else {
            Vector3::z()
        };
        let u = axis.cross(&least).normalize();
        let v = axis.cross(&u);
        let centre = head + d * 0.1;
        let radius = 0.1 * length;
        let h = self.vertex(head, head_joint);
        let ring: Vec<u32> =
            [u, v, -u, -v].into_iter().map(|e| self.vertex(centre + e * radius, head_joint)).collect();
        let t = self.vertex(tail, tail_joint);
        let inside = head + d * 0.3;
        for i in 0..4 {
            let (a, b) = (ring[i], ring[(i + 1) % 4]);
            self.triangle(h, a, b, inside);
            self.triangle(t, b, a, inside);
        }
    }
}

/// Whether a value survives conversion to the file's f32.
fn fits_f32(c: f64) -> bool {
    (c as f32).is_finite()
}

fn to_f32(v: Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn to_f64(v: [f32; 3]) -> Vector3<f64> {
    Vector3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2]))
}

fn pad4(n: usize) -> usize {
    n.div_ceil(4) * 4
}

fn extras(v: serde_json::Value) -> json::Extras {
    serde_json::value::to_raw_value(&v).ok()
}

fn invalid(take: &Take, message: String) -> Error {
    Error::Invalid(format!("{}: {message}", take.source.file_name))
}

/// `base` if unused, else `base #2`, `base #3`…; the name returned is marked used.
/// The longest clip or marker name the annotation writes, in UTF-8 bytes (Blender's name limit).
pub const NAME_BYTES: usize = 63;

/// The rotation keys (joints × frames) from which a skeleton's keys are encoded on several threads.
const PARALLEL_KEYS: usize = 50_000;

/// `text` cut to at most `bytes` UTF-8 bytes on a character boundary.
fn cut_bytes(text: &str, bytes: usize) -> &str {
    let mut end = text.len().min(bytes);
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    &text[..end]
}

/// `base` cut to [`NAME_BYTES`], or, when taken, cut shorter and followed by ` #2`, ` #3`…
fn unique(taken: &mut std::collections::HashSet<String>, base: &str) -> String {
    let mut name = cut_bytes(base, NAME_BYTES).to_string();
    let mut n = 1;
    while taken.contains(&name) {
        n += 1;
        let suffix = format!(" #{n}");
        name = format!("{}{suffix}", cut_bytes(base, NAME_BYTES - suffix.len()));
    }
    taken.insert(name.clone());
    name
}

fn raw_to_value(raw: &json::Extras) -> serde_json::Value {
    raw.as_ref().and_then(|r| serde_json::from_str(r.get()).ok()).unwrap_or_else(|| value!({}))
}

/// Checks that an annotation describes this take: its frame count and rate, and frame ranges inside it.
fn check_annotation(take: &Take, a: &Annotation) -> Result<()> {
    if a.frames != take.frames {
        return Err(invalid(
            take,
            format!("annotation is of {} frames, the take has {}", a.frames, take.frames),
        ));
    }
    let rate_differs = (a.frame_rate - take.frame_rate).abs() > 1e-9 * take.frame_rate.abs();
    if take.frames >= 2 && (rate_differs || !a.frame_rate.is_finite()) {
        return Err(invalid(
            take,
            format!("annotation is at {} Hz, the take at {} Hz", a.frame_rate, take.frame_rate),
        ));
    }
    let range = |what: String, start: usize, end: usize| -> Result<()> {
        if start < end && end <= take.frames {
            Ok(())
        } else {
            Err(invalid(
                take,
                format!(
                    "annotation: {what} covers frames {start}..{end}, not inside the take's {}",
                    take.frames
                ),
            ))
        }
    };
    for body in &a.bodies {
        for (k, s) in body.segments.iter().enumerate() {
            range(format!("body '{}' segment {k}", body.name), s.start, s.end)?;
        }
        for (k, e) in body.episodes.iter().enumerate() {
            range(format!("body '{}' episode {k}", body.name), e.start, e.end)?;
        }
    }
    if let Some(w) = &a.whole_body {
        for (k, &[s, e]) in w.intervals.iter().enumerate() {
            range(format!("whole-body interval {k}"), s, e)?;
        }
        for (k, e) in w.episodes.iter().enumerate() {
            range(format!("whole-body episode {k}"), e.start, e.end)?;
        }
    }
    Ok(())
}

/// Checks what the writer relies on: array lengths, topological parents, finite numbers.
fn check_skeleton(take: &Take, s: &Skeleton) -> Result<()> {
    let samples = take.frames.checked_mul(s.joints.len());
    if samples != Some(s.translations.len()) || samples != Some(s.rotations.len()) {
        return Err(invalid(
            take,
            format!(
                "skeleton has {} translations and {} rotations, expected {} frames × {} joints",
                s.translations.len(),
                s.rotations.len(),
                take.frames,
                s.joints.len()
            ),
        ));
    }
    for (j, joint) in s.joints.iter().enumerate() {
        if joint.parent.is_some_and(|p| p >= j) {
            return Err(invalid(take, format!("joint {j} '{}' comes before its parent", joint.name)));
        }
        let finite = joint.offset.iter().all(|&c| fits_f32(c))
            && joint.end_sites.iter().all(|e| e.offset.iter().all(|&c| fits_f32(c)));
        if !finite {
            return Err(invalid(
                take,
                format!("joint '{}' has an offset that is not a finite f32", joint.name),
            ));
        }
    }
    let joints = s.joints.len();
    for (i, (t, q)) in s.translations.iter().zip(&s.rotations).enumerate() {
        let norm = q.coords.norm();
        if !(t.iter().all(|&c| fits_f32(c)) && norm.is_finite() && norm > 1e-9) {
            let name = s.joints.get(i % joints).map(|j| j.name.as_str()).unwrap_or("");
            return Err(invalid(
                take,
                format!(
                    "joint '{name}' at frame {}: translation or rotation not finite in f32 (or a zero quaternion)",
                    i / joints
                ),
            ));
        }
    }
    Ok(())
}

/// Sparse keys must name, for every joint and marker of this take, increasing frames from the first to the
/// last.
fn check_keys(
    take: &Take,
    skeleton: Option<&Skeleton>,
    markers: Option<&Markers>,
    keys: &KeyFrames,
) -> Result<()> {
    let frames = take.frames;
    let joints = skeleton.map_or(0, |s| s.joints.len());
    let count = markers.map_or(0, |m| m.count());
    let sets = [
        ("rotation", &keys.rotations, joints),
        ("translation", &keys.translations, joints),
        ("marker", &keys.markers, count),
    ];
    if keys.frames != frames {
        return Err(invalid(take, format!("sparse keys for {} frames, the take has {frames}", keys.frames)));
    }
    for (what, lists, expected) in sets {
        if lists.len() != expected {
            return Err(invalid(
                take,
                format!("sparse {what} keys for {} channels, the take has {expected}", lists.len()),
            ));
        }
        for (i, kept) in lists.iter().enumerate() {
            let ordered = kept.windows(2).all(|w| w[0] < w[1]);
            let ends = frames == 0
                || (kept.first() == Some(&0) && kept.last().map(|&f| f as usize + 1) == Some(frames));
            if !ordered || !ends {
                return Err(invalid(
                    take,
                    format!(
                        "sparse {what} keys of channel {i} are not increasing frames from 0 to {}",
                        frames.saturating_sub(1)
                    ),
                ));
            }
        }
    }
    Ok(())
}

fn check_markers(take: &Take, m: &Markers) -> Result<()> {
    let samples = take.frames.checked_mul(m.count());
    let (positions, residuals, _) = m.lengths();
    if samples != Some(positions) || samples != Some(residuals) {
        return Err(invalid(
            take,
            format!(
                "markers have {positions} positions and {residuals} residuals, expected {} frames × {} markers",
                take.frames,
                m.count()
            ),
        ));
    }
    Ok(())
}

/// An upper bound on the buffer's size, None on overflow.
fn estimate_bin_size(frames: usize, skeleton: Option<&Skeleton>, markers: Option<&Markers>) -> Option<u64> {
    let f = frames as u64;
    let mut total = f.checked_mul(4)?;
    if let Some(s) = skeleton {
        let nodes = s.joints.len() as u64 + s.joints.iter().map(|j| j.end_sites.len() as u64).sum::<u64>();
        // Rotations and (at most) translations per joint, IBMs, bone mesh (6 vertices × 36 bytes +
        // 24 indices × 4 bytes per bone), padding.
        total = total.checked_add(f.checked_mul(s.joints.len() as u64)?.checked_mul(28)?)?;
        total = total.checked_add(nodes.checked_mul(64 + 6 * 36 + 24 * 4 + 16)?)?;
    }
    if let Some(m) = markers {
        total = total.checked_add(f.checked_mul(m.count() as u64)?.checked_mul(24)?)?;
        total = total.checked_add(1024)?;
    }
    total.checked_add(64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::take::{Format, Joint, Source, UpAxis};
    use nalgebra::Point3;

    fn source() -> Source {
        Source {
            format: Format::Bvh,
            file_name: "unit test.bvh".into(),
            unit: "cm".into(),
            metres_per_unit: 0.01,
            unit_origin: "file".into(),
            up_axis: UpAxis::Y,
            frame_rate: 30.0,
            first_frame: 1,
            processor: None,
            software: None,
            storage: None,
            point_scale: None,
        }
    }

    fn take(frames: usize, skeleton: Option<Skeleton>, markers: Option<Markers>) -> Take {
        Take {
            frame_rate: 30.0,
            frames,
            first_frame: 1,
            skeleton,
            markers,
            events: Vec::new(),
            analog: None,
            source: source(),
            parameters: Vec::new(),
            warnings: Vec::new(),
        }
    }

    fn joint(name: &str, parent: Option<usize>, offset: [f64; 3]) -> Joint {
        Joint {
            name: name.into(),
            parent,
            offset: Vector3::from(offset),
            channels: Vec::new(),
            end_sites: Vec::new(),
        }
    }

    /// A chain of two joints; rotations about Z growing with the frame, the second one given as -q on
    /// odd frames.
    fn chain(frames: usize) -> Skeleton {
        let joints = vec![joint("a", None, [0.0, 1.0, 0.0]), joint("b", Some(0), [0.0, 0.5, 0.0])];
        let mut translations = Vec::new();
        let mut rotations = Vec::new();
        for f in 0..frames {
            for (j, jt) in joints.iter().enumerate() {
                translations.push(jt.offset);
                let q = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.3 * f as f64 + j as f64);
                let q = if j == 1 && f % 2 == 1 { UnitQuaternion::new_unchecked(-q.into_inner()) } else { q };
                rotations.push(q);
            }
        }
        Skeleton { joints, translations, rotations }
    }

    fn json_of(take: &Take) -> serde_json::Value {
        let (text, _) = to_gltf(take, &GltfOptions::default(), "x.bin").unwrap();
        serde_json::from_str(&text).unwrap()
    }

    #[test]
    fn written_glb_is_to_glb_byte_for_byte() {
        // The file is sent in two pieces (header and JSON, then the binary chunk): the same bytes as the
        // one-buffer GLB, with and without binary data.
        let dir = std::env::temp_dir().join(format!("mocapseg-glb-parts-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.glb");
        for t in [take(5, Some(chain(5)), None), take(0, None, None)] {
            write(&t, &path, &GltfOptions::default()).unwrap();
            let want = to_glb(&t, &GltfOptions::default()).unwrap();
            assert_eq!(std::fs::read(&path).unwrap(), want);
            assert_eq!(u32::from_le_bytes(want[8..12].try_into().unwrap()) as usize, want.len());
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A skeleton of at least PARALLEL_KEYS keys is encoded on several threads into the same bytes as on
    /// one (hemisphere flips included: the chain's second joint alternates sign).
    #[test]
    fn rotation_keys_on_several_threads_are_the_serial_bytes() {
        let frames = PARALLEL_KEYS / 2 + 7;
        let t = take(frames, Some(chain(frames)), None);
        let glb = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| to_glb(&t, &GltfOptions::default()).unwrap())
        };
        assert!(2 * frames >= PARALLEL_KEYS);
        let one = glb(1);
        assert!(one.len() > 32 * frames);
        assert!(one == glb(4), "one thread and four encode different bytes");
    }

    #[test]
    fn percent_encoding_keeps_unreserved_and_escapes_the_rest() {
        assert_eq!(percent_encode(b"walk_01-a.~bin"), "walk_01-a.~bin");
        assert_eq!(percent_encode("a b:ü.bin".as_bytes()), "a%20b%3A%C3%BC.bin");
    }

    #[test]
    fn empty_take_is_a_scene_without_buffer_or_animation() {
        let t = take(0, None, None);
        let j = json_of(&t);
        assert!(j.get("buffers").is_none());
        assert!(j.get("animations").is_none());
        assert_eq!(j["scenes"][0]["extras"]["mocapseg"]["source"]["frames"], 0);
        assert_eq!(j["asset"]["generator"], format!("mocapseg {}", env!("CARGO_PKG_VERSION")));
        let glb = to_glb(&t, &GltfOptions::default()).unwrap();
        assert_eq!(&glb[0..4], b"glTF");
        assert_eq!(u32::from_le_bytes(glb[8..12].try_into().unwrap()) as usize, glb.len());
        // One chunk only: header 12 + chunk header 8 + padded JSON.
        let json_len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
        assert_eq!(12 + 8 + json_len, glb.len());
    }

    #[test]
    fn glb_chunks_are_aligned_and_sized() {
        let t = take(5, Some(chain(5)), None);
        let glb = to_glb(&t, &GltfOptions::default()).unwrap();
        let json_len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
        assert_eq!(json_len % 4, 0);
        assert_eq!(&glb[16..20], b"JSON");
        let bin_at = 20 + json_len;
        let bin_len = u32::from_le_bytes(glb[bin_at..bin_at + 4].try_into().unwrap()) as usize;
        assert_eq!(&glb[bin_at + 4..bin_at + 8], b"BIN\0");
        assert_eq!(bin_at + 8 + bin_len, glb.len());
        let j: serde_json::Value = serde_json::from_slice(&glb[20..20 + json_len]).unwrap();
        assert_eq!(j["buffers"][0]["byteLength"], bin_len);
        assert!(j["buffers"][0].get("uri").is_none());
    }

    #[test]
    fn rotations_are_sign_aligned_without_changing_the_rotation() {
        let frames = 6;
        let skeleton = chain(frames);
        let t = take(frames, Some(skeleton.clone()), None);
        let (text, bin) = to_gltf(&t, &GltfOptions::default(), "x.bin").unwrap();
        let j: serde_json::Value = serde_json::from_str(&text).unwrap();
        let views = j["bufferViews"].as_array().unwrap();
        let view = views.iter().find(|v| v["name"] == "joint rotations").unwrap();
        let start = view["byteOffset"].as_u64().unwrap() as usize;
        let read = |k: usize| -> [f64; 4] {
            let mut q = [0.0; 4];
            for (c, v) in q.iter_mut().enumerate() {
                let at = start + 16 * k + 4 * c;
                *v = f64::from(f32::from_le_bytes(bin[at..at + 4].try_into().unwrap()));
            }
            q
        };
        for jt in 0..2 {
            for f in 0..frames {
                let q = read(jt * frames + f);
                let expected = skeleton.rotations[skeleton.index(f, jt)].coords;
                let dot: f64 = q.iter().zip(expected.iter()).map(|(a, b)| a * b).sum();
                assert!((dot.abs() - 1.0).abs() < 1e-6, "joint {jt} frame {f}: not the same rotation");
                if f > 0 {
                    let p = read(jt * frames + f - 1);
                    assert!(p.iter().zip(&q).map(|(a, b)| a * b).sum::<f64>() >= 0.0);
                }
            }
        }
        // Joint b's input alternates sign, so some of its keys must have been flipped.
        let flipped = (0..frames)
            .filter(|&f| read(frames + f)[3] * skeleton.rotations[skeleton.index(f, 1)].coords.w < 0.0)
            .count();
        assert!(flipped > 0);
    }

    #[test]
    fn constant_translations_have_no_channel_and_the_node_holds_them() {
        let frames = 4;
        let mut skeleton = chain(frames);
        // Joint a: constant translation different from its offset; joint b: moving.
        for f in 0..frames {
            let i = skeleton.index(f, 0);
            skeleton.translations[i] = Vector3::new(0.25, 2.0, -1.0);
            let i = skeleton.index(f, 1);
            skeleton.translations[i] = Vector3::new(0.0, 0.5 + 0.1 * f as f64, 0.0);
        }
        let j = json_of(&take(frames, Some(skeleton), None));
        assert_eq!(j["nodes"][0]["translation"], value!([0.25, 2.0, -1.0]));
        assert_eq!(j["nodes"][1]["translation"], value!([0.0, 0.5, 0.0]));
        let channels = j["animations"][0]["channels"].as_array().unwrap();
        let translated: Vec<u64> = channels
            .iter()
            .filter(|c| c["target"]["path"] == "translation")
            .map(|c| c["target"]["node"].as_u64().unwrap())
            .collect();
        assert_eq!(translated, vec![1]);
        assert_eq!(channels.iter().filter(|c| c["target"]["path"] == "rotation").count(), 2);
    }

    #[test]
    fn one_frame_take_has_one_key() {
        let j = json_of(&take(1, Some(chain(1)), None));
        let input = j["animations"][0]["samplers"][0]["input"].as_u64().unwrap() as usize;
        assert_eq!(j["accessors"][input]["count"], 1);
        assert_eq!(j["accessors"][input]["min"], value!([0.0]));
    }

    #[test]
    fn inverse_bind_matrices_undo_the_rest_pose() {
        let mut skeleton = chain(2);
        skeleton.joints[1].end_sites.push(crate::take::EndSite {
            name: "b_end".into(),
            offset: Vector3::new(0.0, 0.2, 0.1),
            named: false,
        });
        let t = take(2, Some(skeleton), None);
        let (text, bin) = to_gltf(&t, &GltfOptions::default(), "x.bin").unwrap();
        let j: serde_json::Value = serde_json::from_str(&text).unwrap();
        let ibm = j["skins"][0]["inverseBindMatrices"].as_u64().unwrap() as usize;
        let view = &j["bufferViews"][j["accessors"][ibm]["bufferView"].as_u64().unwrap() as usize];
        let start = view["byteOffset"].as_u64().unwrap() as usize;
        // Rest world positions: a at (0,1,0), b at (0,1.5,0), end at (0,1.7,0.1).
        let rest = [[0.0, 1.0, 0.0], [0.0, 1.5, 0.0], [0.0, 1.7, 0.1]];
        for (k, p) in rest.iter().enumerate() {
            let m: Vec<f64> = (0..16)
                .map(|c| {
                    let at = start + 64 * k + 4 * c;
                    f64::from(f32::from_le_bytes(bin[at..at + 4].try_into().unwrap()))
                })
                .collect();
            let m = nalgebra::Matrix4::from_column_slice(&m);
            let moved = m.transform_point(&Point3::new(p[0], p[1], p[2]));
            assert!(moved.coords.norm() < 1e-6, "joint {k}: IBM does not take its rest position to 0");
        }
        assert_eq!(j["skins"][0]["joints"].as_array().unwrap().len(), 3);
    }

    #[test]
    fn bone_triangles_face_outwards() {
        let mut mesh = MeshData::default();
        let (head, tail) = (Vector3::new(0.1, 0.2, 0.3), Vector3::new(0.5, -0.1, 0.9));
        mesh.bone(head, tail, 0, 1);
        assert_eq!(mesh.positions.len(), 6);
        assert_eq!(mesh.indices.len(), 24);
        // Divergence theorem: the signed volume of an outward-wound closed mesh is positive.
        let volume: f64 = mesh
            .indices
            .chunks(3)
            .map(|t| {
                let p = |i: u32| mesh.positions[i as usize];
                p(t[0]).dot(&p(t[1]).cross(&p(t[2]))) / 6.0
            })
            .sum();
        assert!(volume > 0.0);
        assert_eq!(mesh.joints, vec![0, 0, 0, 0, 0, 1]);
    }

    #[test]
    fn marker_gaps_hold_positions_and_never_seen_markers_are_scaled_to_zero() {
        let frames = 4;
        let nan = [f32::NAN; 3];
        // Marker 0: missing at frames 0-1, then seen. Marker 1: never seen. Marker 2: seen at 0 and 2;
        // at frame 1 its residual says valid but its position is NaN.
        let per_marker: [[([f32; 3], f32); 4]; 3] = [
            [(nan, -1.0), (nan, -1.0), ([1.0, 1.0, 1.0], 0.0), ([1.0, 2.0, 3.0], 0.0)],
            [(nan, -1.0); 4],
            [([2.0, 2.0, 2.0], 0.0), (nan, 0.0), ([3.0, 2.0, 1.0], 0.0), (nan, -1.0)],
        ];
        let mut positions = Vec::new();
        let mut residuals = Vec::new();
        for f in 0..frames {
            for samples in &per_marker {
                positions.push(samples[f].0);
                residuals.push(samples[f].1);
            }
        }
        let markers = Markers::new(
            vec!["A22:LASI".into(), "never".into(), "nan".into()],
            Vec::new(),
            positions,
            residuals,
            vec![0; 12],
        );
        let j = json_of(&take(frames, None, Some(markers)));
        let nodes = j["nodes"].as_array().unwrap();
        let by_name = |n: &str| nodes.iter().find(|x| x["name"] == n).unwrap();
        assert_eq!(by_name("A22:LASI")["translation"], value!([1.0, 1.0, 1.0]));
        assert!(by_name("nan").get("scale").is_none());
        assert_eq!(by_name("A22:LASI")["scale"], value!([0.0, 0.0, 0.0]));
        assert_eq!(by_name("never")["scale"], value!([0.0, 0.0, 0.0]));
        assert_eq!(by_name("never")["extras"]["mocapseg"]["valid_frames"], 0);
        assert_eq!(by_name("nan")["extras"]["mocapseg"]["valid_frames"], 2);
        let channels = j["animations"][0]["channels"].as_array().unwrap();
        let scaled = channels.iter().filter(|c| c["target"]["path"] == "scale").count();
        assert_eq!(scaled, 2);
        assert!(by_name("markers")["children"].as_array().unwrap().len() == 3);
    }

    #[test]
    fn bad_takes_are_refused_not_panicked_on() {
        let mut s = chain(3);
        s.translations.pop();
        assert!(matches!(to_glb(&take(3, Some(s), None), &GltfOptions::default()), Err(Error::Invalid(_))));
        let mut s = chain(3);
        s.joints[0].parent = Some(1);
        assert!(to_glb(&take(3, Some(s), None), &GltfOptions::default()).is_err());
        let mut s = chain(3);
        s.translations[2].x = f64::NAN;
        assert!(to_glb(&take(3, Some(s), None), &GltfOptions::default()).is_err());
        let mut s = chain(3);
        s.translations[3].y = 1e300; // finite in f64, infinite in the file's f32
        assert!(to_glb(&take(3, Some(s), None), &GltfOptions::default()).is_err());
        let mut s = chain(3);
        s.rotations[1] = UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(0.0, 0.0, 0.0, 0.0));
        assert!(to_glb(&take(3, Some(s), None), &GltfOptions::default()).is_err());
        let mut t = take(3, Some(chain(3)), None);
        t.frame_rate = 0.0;
        assert!(to_glb(&t, &GltfOptions::default()).is_err());
        let e = write(&take(0, None, None), Path::new("out.obj"), &GltfOptions::default());
        assert!(matches!(e, Err(Error::Unsupported { .. })));
    }

    #[test]
    fn clips_are_windows_into_the_same_views() {
        let frames = 10;
        let t = take(frames, Some(chain(frames)), None);
        let mut doc = GltfDocument::new(&t, &GltfOptions::default()).unwrap();
        let views_before = doc.root().buffer_views.len();
        let clip = doc.add_clip("middle", 3, 7).unwrap();
        assert_eq!(clip, 1);
        assert_eq!(doc.root().buffer_views.len(), views_before);
        let animation = &doc.root().animations[clip];
        let input = &doc.root().accessors[animation.samplers[0].input.value()];
        assert_eq!(input.count.0, 4);
        assert_eq!(input.byte_offset.map(|o| o.0), Some(12));
        let output = &doc.root().accessors[animation.samplers[1].output.value()];
        assert_eq!(output.byte_offset.map(|o| o.0), Some(16 * (frames as u64 + 3)));
        assert!(doc.add_clip("empty", 4, 4).is_err());
        assert!(doc.add_clip("past", 8, 11).is_err());
    }

    fn small_annotation(frames: usize) -> Annotation {
        use crate::annotation::{SequenceAnnotation, Settings};
        let episode = |id: u32, start: usize, end: usize, label: &str| EpisodeAnnotation {
            id,
            start,
            end,
            start_time: start as f64 / 30.0,
            end_time: end as f64 / 30.0,
            symbols: vec![1, 2],
            label: label.into(),
        };
        Annotation {
            version: crate::annotation::VERSION,
            frame_rate: 30.0,
            frames,
            settings: Settings {
                model: "linear".into(),
                degree: None,
                solver: "segments".into(),
                segments: Some(3),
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
            whole_body: Some(SequenceAnnotation {
                intervals: vec![[0, 3], [3, 6], [6, frames]],
                symbols: vec![1, 2, 1],
                labels: std::collections::BTreeMap::from([(1, "up".to_string())]),
                episodes: vec![episode(3, 0, 6, "walk"), episode(3, 3, 9, "walk"), episode(4, 2, 5, "walk")],
                activities: vec![crate::annotation::ActivityAnnotation {
                    id: 0,
                    start: 0,
                    end: frames,
                    start_time: 0.0,
                    end_time: frames as f64 / 30.0,
                    label: "walk".into(),
                    episodes: vec![3, 4],
                    motion: None,
                }],
            }),
            warnings: Vec::new(),
            filled: Vec::new(),
            gait_events: Vec::new(),
        }
    }

    #[test]
    fn unique_names_count_repeats_from_two() {
        let mut taken = std::collections::HashSet::from(["take".to_string()]);
        assert_eq!(unique(&mut taken, "a"), "a");
        assert_eq!(unique(&mut taken, "a"), "a #2");
        assert_eq!(unique(&mut taken, "a"), "a #3");
        assert_eq!(unique(&mut taken, "take"), "take #2");
        // Names stay within 63 bytes, cut on a character boundary, the number kept whole.
        let long = "é".repeat(40);
        let first = unique(&mut taken, &long);
        assert_eq!(first, "é".repeat(31));
        let second = unique(&mut taken, &long);
        assert_eq!(second, format!("{} #2", "é".repeat(30)));
        assert!(second.len() <= NAME_BYTES);
    }

    #[test]
    fn annotated_clips_and_markers_follow_the_naming_rules() {
        let frames = 10;
        let mut t = take(frames, Some(chain(frames)), None);
        t.first_frame = 11; // the C3D clock is 10 frames (1/3 s) ahead of the animation's
        let event = |context: &str, label: &str, time: f64| crate::take::Event {
            label: label.into(),
            context: context.into(),
            time,
            description: String::new(),
            origin: "parameters".into(),
        };
        t.events = vec![
            event("Left", "Foot Strike", 0.6),
            event("", "Go", 0.4),
            event("Left", "Foot Strike", 0.5),
            event("Left", "Foot Strike", f64::NAN),
        ];
        let options = GltfOptions {
            annotation: Some(small_annotation(frames)),
            clips: ClipMode::EpisodesAndSegments,
            ..GltfOptions::default()
        };
        let (text, _) = to_gltf(&t, &options, "x.bin").unwrap();
        let j: serde_json::Value = serde_json::from_str(&text).unwrap();
        let names: Vec<&str> =
            j["animations"].as_array().unwrap().iter().map(|a| a["name"].as_str().unwrap()).collect();
        assert_eq!(
            names,
            ["unit test", "0:walk", "3:walk", "3:walk #2", "4:walk", "seg 0 up", "seg 1 s2", "seg 2 up"]
        );
        let activity = &j["animations"][1]["extras"]["mocapseg"]["clip"];
        assert_eq!(
            (activity["kind"].as_str(), activity["episodes"].clone()),
            (Some("activity"), value!([3, 4]))
        );
        let clip = &j["animations"][3]["extras"]["mocapseg"]["clip"];
        assert_eq!(clip["start_frame"], 3);
        assert_eq!(clip["end_frame"], 9);
        assert_eq!(clip["kind"], "episode");
        assert_eq!(clip["start_time"].as_f64().unwrap(), 0.1);
        assert_eq!(j["animations"][6]["extras"]["mocapseg"]["clip"]["id"], 2);
        // Markers: the activity, each whole-body episode occurrence, the events; never the intervals.
        let markers = j["animations"][0]["extras"]["markers"].as_object().unwrap();
        let kinds = &j["animations"][0]["extras"]["marker_kinds"];
        assert_eq!(markers.len(), 7);
        let at = |name: &str| markers[name].as_f64().unwrap();
        assert_eq!((at("0:walk"), kinds["0:walk"].as_str()), (0.0, Some("activity")));
        assert_eq!((at("3:walk #2"), kinds["3:walk #2"].as_str()), (0.1, Some("episode")));
        assert_eq!(kinds["Go 1"], "event");
        // Events: 1/3 s earlier on the animation's clock, counted per context and label in time order.
        assert!((at("Left Foot Strike 1") - (0.5 - 1.0 / 3.0)).abs() < 1e-12);
        assert!((at("Left Foot Strike 2") - (0.6 - 1.0 / 3.0)).abs() < 1e-12);
        assert!((at("Go 1") - (0.4 - 1.0 / 3.0)).abs() < 1e-12);
    }

    #[test]
    fn annotation_without_animation_goes_to_the_scene_and_a_mismatch_is_refused() {
        let t = take(0, None, None);
        let mut a = small_annotation(0);
        a.whole_body = None;
        let options = GltfOptions { annotation: Some(a.clone()), ..GltfOptions::default() };
        let j: serde_json::Value = serde_json::from_str(&to_gltf(&t, &options, "x.bin").unwrap().0).unwrap();
        let back: Annotation =
            serde_json::from_value(j["scenes"][0]["extras"]["mocapseg"]["annotation"].clone()).unwrap();
        assert_eq!(back, a);
        let t = take(10, Some(chain(10)), None);
        let mut a = small_annotation(10);
        a.frame_rate = 29.97;
        let options = GltfOptions { annotation: Some(a), ..GltfOptions::default() };
        assert!(matches!(to_glb(&t, &options), Err(Error::Invalid(_))));
        let mut a = small_annotation(10);
        a.whole_body.as_mut().unwrap().intervals[0] = [4, 4];
        let options = GltfOptions { annotation: Some(a), ..GltfOptions::default() };
        assert!(to_glb(&t, &options).is_err());
    }
}
