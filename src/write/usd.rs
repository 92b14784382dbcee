//! USD writer: a [`Take`] as one `.usda` text layer that usd-core opens and validates cleanly.
//!
//! We write the text format ourselves (one pre-sized `String`, no USD library): the Rust USD crates write
//! crate files that usd-core rejects, and `.usda` is diffable and streams fast.
//!
//! What the layer holds:
//! - layer metadata: `defaultPrim`, `upAxis = "Y"`, `metersPerUnit = 1`, `timeCodesPerSecond` =
//!   `framesPerSecond` = the take's frame rate, `startTimeCode = 0`, `endTimeCode = frames - 1`; time code
//!   `f` is frame `f` of the take. `customLayerData.mocapseg` holds the [`Source`](crate::take::Source)
//!   (`source`), the take's own figures (`take`) and its events as parallel arrays (`events`).
//! - one root prim (the `defaultPrim`, named after the source file unless [`UsdOptions::root_name`] says
//!   otherwise): a `SkelRoot` when the take has a skeleton, an `Xform` otherwise.
//! - the skeleton as UsdSkel: `<root>/Skeleton` (a `Skeleton` with `SkelBindingAPI`, joint tokens as paths,
//!   `bindTransforms` = world rest, `restTransforms` = local rest, `skel:animationSource`) and
//!   `<root>/Animation` (a `SkelAnimation` with time-sampled `translations`, `rotations` and constant
//!   `scales`, every array with the joint count). USD joint `i` is Take joint `i`; when
//!   [`UsdOptions::end_sites`] is on (the default, so that viewers draw the last bone of every chain) the
//!   end sites follow all joints, in joint order, with their offsets as constant translations and identity
//!   rotations. `mocapseg:jointNames` keeps the original names (joint tokens must be valid path elements,
//!   see [`usd_identifier`]) and `mocapseg:endSites` says which joints are end sites.
//! - markers as `<root>/Markers`, a `Points` prim: time-sampled `points`, `ids` (the marker's index in the
//!   Take), `extent`; a gap is absent from that time's arrays, so lengths vary over time and `ids` say which
//!   marker is which; `widths` is one constant value. `mocapseg:markerLabels[id]` is the marker's label
//!   (and `mocapseg:markerDescriptions[id]` its description when the take has any). A time with no valid
//!   marker has an empty extent (min > max, as `GfRange3f` writes an empty box).
//!
//! - sparse keys ([`UsdOptions::keys`], `convert --key-error D`): the same attributes, time-sampled only at
//!   the frames [`crate::segment::keys`] chose with [`KeyTimes::Shared`] (one set for `rotations`, one for
//!   `translations`, one for `points`, `ids` and `extent`), each value the dense export's at that frame. A
//!   USD reader's linear interpolation (slerp for quaternions, lerp for vectors, `points` between samples
//!   of one length, `ids` held) then rebuilds every frame within D; an extent lerped between two samples
//!   still bounds the lerped points.
//!
//! A take with no frames, or markers with no marker at all, get default (untimed) values instead of time
//! samples. Note that UsdGeomBBoxCache bounds a `SkelRoot` by its skeleton, so when a take has both a
//! skeleton and markers, the root's bound does not include the markers. Non-finite skeleton values are refused ([`Error::Invalid`]); a marker whose position is not
//! finite is a gap.
//!
//! Floats are written shortest round-trip (f32 for what USD stores as float, f64 for matrices and
//! metadata), so the text gives back exactly the values written.
//!
//! What it does not do: read USD, or decide what an annotation says. Later stages pass extra prim
//! attributes, relationships, API schemas and layer data through [`UsdExtras`], and this module writes them
//! faithfully (the annotation's are built by [`super::usd_annotation`]).

use std::collections::HashSet;
use std::fmt::Write as _;
use std::path::Path;

use nalgebra::{UnitQuaternion, Vector3};

use crate::segment::keys::{KeyFrames, KeyTimes};
use crate::take::{Format, Markers, Skeleton, UpAxis};
use crate::{Error, Result, Take};

/// How to write a take as USD.
#[derive(Debug, Clone, PartialEq)]
pub struct UsdOptions {
    /// Name of the root prim (made a valid identifier); `None`: the source file's stem, or `Take`.
    pub root_name: Option<String>,
    /// Include end sites as joints (after all Take joints).
    pub end_sites: bool,
    /// Marker display width (diameter) in metres.
    pub marker_width: f32,
    /// What later stages add (attributes, API schemas, layer data).
    pub extras: UsdExtras,
    /// Sparse keys ([`KeyTimes::Shared`]: one set of frames for every joint's rotation, one for the
    /// translations, one for the markers): time samples only at those frames. `None`: one per frame.
    pub keys: Option<KeyFrames>,
}

impl Default for UsdOptions {
    fn default() -> Self {
        UsdOptions {
            root_name: None,
            end_sites: true,
            marker_width: 0.014,
            extras: UsdExtras::default(),
            keys: None,
        }
    }
}

/// Content added to the layer by stages after the reader (the annotation), written as given.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UsdExtras {
    /// Entries added to `customLayerData.mocapseg` (beside `source`, `take`, `events`).
    pub layer_data: Vec<(String, Value)>,
    /// Added to the root prim.
    pub root: PrimExtras,
    /// Added to the `Skeleton` prim (ignored when the take has no skeleton).
    pub skeleton: PrimExtras,
    /// Added to the `Points` prim (ignored when the take has no markers).
    pub markers: PrimExtras,
}

/// API schemas, attributes, relationships and custom data added to one prim.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PrimExtras {
    /// Applied API schemas, e.g. `CollectionAPI:body_Hips`, appended to the prim's `apiSchemas`.
    pub api_schemas: Vec<String>,
    pub attributes: Vec<Attribute>,
    pub relationships: Vec<Relationship>,
    /// Entries of the prim's `customData` dictionary.
    pub custom_data: Vec<(String, Value)>,
}

/// A prim attribute: a default value and/or time samples (time codes are frames), all of one type.
/// Tokens, ints and strings are held between samples (a step function), as USD does for them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Attribute {
    /// Namespaced name, e.g. `mocapseg:body:Hips:segment`; every part must be a valid identifier.
    pub name: String,
    pub uniform: bool,
    pub default: Option<Value>,
    pub time_samples: Vec<(f64, Value)>,
    /// Entries of the attribute's `customData` dictionary (a nested `Value::Dictionary` makes the key
    /// path `outer:inner` that `UsdObject::GetCustomDataByKey` reads).
    pub custom_data: Vec<(String, Value)>,
}

/// A relationship; a target that does not start with `/` is relative to the root prim
/// (`Skeleton` becomes `</Root/Skeleton>`).
#[derive(Debug, Clone, PartialEq)]
pub struct Relationship {
    pub name: String,
    pub targets: Vec<String>,
}

/// A value for an attribute or a dictionary entry. `Dictionary` is only allowed in dictionaries.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Bool(bool),
    Int(i32),
    Int64(i64),
    Float(f32),
    Double(f64),
    String(String),
    Token(String),
    BoolArray(Vec<bool>),
    IntArray(Vec<i32>),
    Int64Array(Vec<i64>),
    FloatArray(Vec<f32>),
    DoubleArray(Vec<f64>),
    StringArray(Vec<String>),
    TokenArray(Vec<String>),
    Dictionary(Vec<(String, Value)>),
}

impl Value {
    /// The USD type name (`int`, `token[]`, ...).
    pub fn type_name(&self) -> &'static str {
        match self {
            Value::Bool(_) => "bool",
            Value::Int(_) => "int",
            Value::Int64(_) => "int64",
            Value::Float(_) => "float",
            Value::Double(_) => "double",
            Value::String(_) => "string",
            Value::Token(_) => "token",
            Value::BoolArray(_) => "bool[]",
            Value::IntArray(_) => "int[]",
            Value::Int64Array(_) => "int64[]",
            Value::FloatArray(_) => "float[]",
            Value::DoubleArray(_) => "double[]",
            Value::StringArray(_) => "string[]",
            Value::TokenArray(_) => "token[]",
            Value::Dictionary(_) => "dictionary",
        }
    }
}

/// Writes `take` as a `.usda` file at `path`, atomically.
pub fn write(take: &Take, path: &Path, options: &UsdOptions) -> Result<()> {
    let text = to_string(take, options)?;
    super::atomic_write(path, text.as_bytes())
}

/// The frames of one kind of time samples (rotations, translations or markers).
type Frames = Vec<u32>;

/// The frames of the rotation, translation and marker time samples that `keys` ask for: each kind's
/// frames shared by all its joints or markers, increasing, from the first frame to the last.
fn shared_frames(take: &Take, keys: &KeyFrames) -> std::result::Result<(Frames, Frames, Frames), String> {
    if keys.times != KeyTimes::Shared || keys.frames != take.frames {
        return Err(format!(
            "sparse keys for USD must share their times over the take's {} frames ({:?} over {} frames given)",
            take.frames, keys.times, keys.frames
        ));
    }
    let one = |lists: &[Vec<u32>], count: usize, what: &str| -> std::result::Result<Frames, String> {
        if lists.len() != count || lists.windows(2).any(|w| w[0] != w[1]) {
            return Err(format!(
                "sparse keys: {} {what} lists for {count}, not one shared list",
                lists.len()
            ));
        }
        let list = lists.first().cloned().unwrap_or_else(|| (0..take.frames as u32).collect());
        let spans =
            take.frames == 0 || (list.first() == Some(&0) && list.last() == Some(&(take.frames as u32 - 1)));
        if !spans || list.windows(2).any(|w| w[0] >= w[1]) {
            return Err(format!(
                "sparse keys: the {what} frames do not run from the first frame to the last"
            ));
        }
        Ok(list)
    };
    let joints = take.skeleton.as_ref().map_or(0, |s| s.joints.len());
    let markers = take.markers.as_ref().map_or(0, |m| m.count());
    Ok((
        one(&keys.rotations, joints, "rotation")?,
        one(&keys.translations, joints, "translation")?,
        one(&keys.markers, markers, "marker")?,
    ))
}

/// The `.usda` text of `take`.
pub fn to_string(take: &Take, options: &UsdOptions) -> Result<String> {
    let file = &take.source.file_name;
    let invalid = |message: String| Error::Invalid(format!("{file}: USD: {message}"));
    if !(take.frame_rate.is_finite() && take.frame_rate > 0.0) {
        return Err(invalid(format!("frame rate {} is not a positive number", take.frame_rate)));
    }
    if !(options.marker_width.is_finite() && options.marker_width >= 0.0) {
        return Err(invalid(format!("marker width {} is not a non-negative number", options.marker_width)));
    }
    let skeleton = match &take.skeleton {
        Some(s) => Some(SkelLayout::new(take, s, options.end_sites).map_err(invalid)?),
        None => None,
    };
    if let Some(m) = &take.markers {
        check_markers(take, m).map_err(invalid)?;
    }
    let every: Vec<u32> = (0..take.frames as u32).collect();
    let (rotation_frames, translation_frames, marker_frames) = match &options.keys {
        None => (every.clone(), every.clone(), every),
        Some(k) => shared_frames(take, k).map_err(invalid)?,
    };
    let root = usd_identifier(match &options.root_name {
        Some(name) => name.as_str(),
        None => match Path::new(file).file_stem().and_then(|s| s.to_str()) {
            Some(stem) if !stem.is_empty() => stem,
            _ => "Take",
        },
    });

    let mut w = Usda { out: String::with_capacity(estimate_size(take, skeleton.as_ref())), root };
    w.header(take, &options.extras).map_err(invalid)?;
    let kind = if skeleton.is_some() { "SkelRoot" } else { "Xform" };
    w.open_prim(0, kind, &w.root.clone(), &[], &options.extras.root, Some("component")).map_err(invalid)?;
    w.extras_properties(1, &options.extras.root).map_err(invalid)?;
    if let (Some(layout), Some(s)) = (&skeleton, &take.skeleton) {
        let frames = (rotation_frames.as_slice(), translation_frames.as_slice());
        w.skeleton(take.frames, frames, s, layout, &options.extras.skeleton).map_err(invalid)?;
    }
    if let Some(m) = &take.markers {
        w.markers(take.frames, &marker_frames, m, options.marker_width, &options.extras.markers)
            .map_err(invalid)?;
    }
    w.out.push_str("}\n");
    Ok(w.out)
}

/// A valid USD identifier for `name`: ASCII letters, digits and `_`, not starting with a digit.
/// Other ASCII characters (`:`, space, `-`, ...) become `_`; a non-ASCII character becomes `_uXXXX`
/// (its code point in hex, at least four digits), so distinct names rarely collide; a leading digit gets
/// a `_` before it; an empty name is `_`. Deterministic; uniqueness among siblings is the caller's job.
pub fn usd_identifier(name: &str) -> String {
    let mut out = String::with_capacity(name.len() + 1);
    if name.starts_with(|c: char| c.is_ascii_digit()) {
        out.push('_');
    }
    for c in name.chars() {
        if c.is_ascii_alphanumeric() || c == '_' {
            out.push(c);
        } else if c.is_ascii() {
            out.push('_');
        } else {
            let _ = write!(out, "_u{:04X}", c as u32);
        }
    }
    if out.is_empty() {
        out.push('_');
    }
    out
}

/// Whether `s` is a valid (ASCII) USD identifier.
pub(crate) fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// Whether `s` is a valid namespaced property name (`a:b:c`, each part an identifier).
fn is_property_name(s: &str) -> bool {
    !s.is_empty() && s.split(':').all(is_identifier)
}

/// `base`, or `base_1`, `base_2`, ... : the first not yet in `used`, which then holds it.
pub(crate) fn unique_name(base: String, used: &mut HashSet<String>) -> String {
    let mut name = base.clone();
    let mut n = 1usize;
    while used.contains(&name) {
        name = format!("{base}_{n}");
        n += 1;
    }
    used.insert(name.clone());
    name
}

/// The USD joints of a skeleton: Take joints, then (optionally) end sites.
struct SkelLayout {
    /// Joint paths (`Hips/Spine`), in USD order.
    paths: Vec<String>,
    /// Original names.
    names: Vec<String>,
    /// Parent index in USD order.
    parents: Vec<Option<usize>>,
    /// Local rest translation.
    offsets: Vec<Vector3<f64>>,
    /// How many of the USD joints are Take joints (the rest are end sites).
    take_joints: usize,
}

impl SkelLayout {
    fn new(take: &Take, s: &Skeleton, end_sites: bool) -> std::result::Result<Self, String> {
        let n = s.joints.len();
        let samples = take.frames.checked_mul(n).ok_or("frames × joints overflows")?;
        if s.translations.len() != samples || s.rotations.len() != samples {
            return Err(format!(
                "skeleton has {} translations and {} rotations, expected {} frames × {} joints = {samples}",
                s.translations.len(),
                s.rotations.len(),
                take.frames,
                n
            ));
        }
        let mut layout = SkelLayout {
            paths: Vec::with_capacity(n),
            names: Vec::with_capacity(n),
            parents: Vec::with_capacity(n),
            offsets: Vec::with_capacity(n),
            take_joints: n,
        };
        // Sibling name sets: index 0 for roots, 1 + j for children of joint j.
        let mut used: Vec<HashSet<String>> = vec![HashSet::new(); n + 1];
        for (j, joint) in s.joints.iter().enumerate() {
            if let Some(p) = joint.parent
                && p >= j
            {
                return Err(format!("joint {j} ({:?}) has parent {p}, not before it", joint.name));
            }
            if !finite3(&joint.offset) {
                return Err(format!("joint {:?} has a non-finite offset", joint.name));
            }
            layout.push(&joint.name, joint.parent, joint.offset, &mut used);
        }
        if end_sites {
            for (j, joint) in s.joints.iter().enumerate() {
                for site in &joint.end_sites {
                    if !finite3(&site.offset) {
                        return Err(format!("end site {:?} has a non-finite offset", site.name));
                    }
                    layout.push(&site.name, Some(j), site.offset, &mut used);
                }
            }
        }
        for (i, (t, r)) in s.translations.iter().zip(&s.rotations).enumerate() {
            if !finite3(t) || !r.coords.iter().all(|c| c.is_finite()) {
                let (frame, joint) = (i / n.max(1), i % n.max(1));
                let name = s.joints.get(joint).map(|j| j.name.as_str()).unwrap_or("");
                return Err(format!("joint {name:?} has a non-finite transform at frame {frame}"));
            }
        }
        Ok(layout)
    }

    fn push(
        &mut self,
        name: &str,
        parent: Option<usize>,
        offset: Vector3<f64>,
        used: &mut [HashSet<String>],
    ) {
        let set = parent.map_or(0, |p| p + 1);
        let element = match used.get_mut(set) {
            Some(u) => unique_name(usd_identifier(name), u),
            None => usd_identifier(name),
        };
        let path = match parent.and_then(|p| self.paths.get(p)) {
            Some(pp) => format!("{pp}/{element}"),
            None => element,
        };
        self.paths.push(path);
        self.names.push(name.to_string());
        self.parents.push(parent);
        self.offsets.push(offset);
    }

    fn len(&self) -> usize {
        self.paths.len()
    }
}

fn finite3(v: &Vector3<f64>) -> bool {
    v.iter().all(|c| c.is_finite())
}

fn check_markers(take: &Take, m: &Markers) -> std::result::Result<(), String> {
    let samples = take.frames.checked_mul(m.count()).ok_or("frames × markers overflows")?;
    let (positions, residuals, _) = m.lengths();
    if positions != samples || residuals != samples {
        return Err(format!(
            "markers have {positions} positions and {residuals} residuals, expected {} frames × {} markers = \
             {samples}",
            take.frames,
            m.count()
        ));
    }
    Ok(())
}

/// A rough output size, so the string is allocated once.
fn estimate_size(take: &Take, skeleton: Option<&SkelLayout>) -> usize {
    let joints = skeleton.map_or(0, SkelLayout::len);
    // Gaps write nothing, so count the samples that will be written (files with many all-gap markers).
    let marker_samples = take.markers.as_ref().map_or(0, |m| m.residuals().filter(|r| *r >= 0.0).count());
    let frames = take.frames;
    let skeleton_bytes = frames.saturating_mul(joints).saturating_mul(96);
    let marker_bytes = marker_samples.saturating_mul(48).saturating_add(frames.saturating_mul(96));
    skeleton_bytes
        .saturating_add(marker_bytes)
        .saturating_add(joints.saturating_mul(300))
        .saturating_add(4096)
}

struct Usda {
    out: String,
    root: String,
}

type Res = std::result::Result<(), String>;

impl Usda {
    fn indent(&mut self, level: usize) {
        for _ in 0..level {
            self.out.push_str("    ");
        }
    }

    fn header(&mut self, take: &Take, extras: &UsdExtras) -> Res {
        let src = &take.source;
        let last = take.frames.saturating_sub(1);
        self.out.push_str("#usda 1.0\n(\n    customLayerData = {\n        dictionary mocapseg = {\n");
        let mut source = vec![
            ("format".to_string(), Value::String(format_name(src.format).into())),
            ("file_name".into(), Value::String(src.file_name.clone())),
            ("unit".into(), Value::String(src.unit.clone())),
            ("metres_per_unit".into(), Value::Double(src.metres_per_unit)),
            ("unit_origin".into(), Value::String(src.unit_origin.clone())),
            ("up_axis".into(), Value::String(up_axis_name(src.up_axis).into())),
            ("frame_rate".into(), Value::Double(src.frame_rate)),
            ("first_frame".into(), Value::Int64(src.first_frame)),
        ];
        let optional =
            [("processor", &src.processor), ("software", &src.software), ("storage", &src.storage)];
        for (key, value) in optional {
            if let Some(v) = value {
                source.push((key.into(), Value::String(v.clone())));
            }
        }
        if let Some(scale) = src.point_scale {
            source.push(("point_scale".into(), Value::Double(scale)));
        }
        self.dict_entry(3, "source", &Value::Dictionary(source))?;
        let take_data = vec![
            ("frame_rate".to_string(), Value::Double(take.frame_rate)),
            ("frames".into(), Value::Int64(take.frames as i64)),
            ("first_frame".into(), Value::Int64(take.first_frame)),
            ("writer".into(), Value::String(format!("mocapseg {}", env!("CARGO_PKG_VERSION")))),
        ];
        self.dict_entry(3, "take", &Value::Dictionary(take_data))?;
        if !take.events.is_empty() {
            let ev = &take.events;
            let strings = |f: fn(&crate::take::Event) -> &String| -> Value {
                Value::StringArray(ev.iter().map(|e| f(e).clone()).collect())
            };
            let events = vec![
                ("labels".to_string(), strings(|e| &e.label)),
                ("contexts".into(), strings(|e| &e.context)),
                ("times".into(), Value::DoubleArray(ev.iter().map(|e| e.time).collect())),
                ("descriptions".into(), strings(|e| &e.description)),
                ("origins".into(), strings(|e| &e.origin)),
            ];
            self.dict_entry(3, "events", &Value::Dictionary(events))?;
        }
        for (key, value) in &extras.layer_data {
            self.dict_entry(3, key, value)?;
        }
        self.out.push_str("        }\n    }\n    defaultPrim = ");
        push_string(&mut self.out, &self.root.clone());
        self.out.push_str("\n    doc = ");
        let doc = format!(
            "mocapseg: {} ({}), {} frames at {} Hz",
            src.file_name,
            format_name(src.format),
            take.frames,
            take.frame_rate
        );
        push_string(&mut self.out, &doc);
        let _ = write!(self.out, "\n    endTimeCode = {last}\n    framesPerSecond = ");
        push_f64(&mut self.out, take.frame_rate);
        self.out.push_str("\n    metersPerUnit = 1\n    startTimeCode = 0\n    timeCodesPerSecond = ");
        push_f64(&mut self.out, take.frame_rate);
        self.out.push_str("\n    upAxis = \"Y\"\n)\n\n");
        Ok(())
    }

    /// `def TYPE "name" ( metadata )` and the opening brace.
    fn open_prim(
        &mut self,
        level: usize,
        type_name: &str,
        name: &str,
        api_schemas: &[&str],
        extras: &PrimExtras,
        kind: Option<&str>,
    ) -> Res {
        self.indent(level);
        let _ = write!(self.out, "def {type_name} \"{name}\"");
        let schemas: Vec<&str> =
            api_schemas.iter().copied().chain(extras.api_schemas.iter().map(String::as_str)).collect();
        if !schemas.is_empty() || kind.is_some() || !extras.custom_data.is_empty() {
            self.out.push_str(" (\n");
            if let Some(kind) = kind {
                self.indent(level + 1);
                let _ = writeln!(self.out, "kind = \"{kind}\"");
            }
            if !schemas.is_empty() {
                self.indent(level + 1);
                self.out.push_str("prepend apiSchemas = [");
                for (i, s) in schemas.iter().enumerate() {
                    if !s.split(':').all(is_identifier) {
                        return Err(format!("API schema name {s:?} is not valid"));
                    }
                    if i > 0 {
                        self.out.push_str(", ");
                    }
                    push_string(&mut self.out, s);
                }
                self.out.push_str("]\n");
            }
            if !extras.custom_data.is_empty() {
                self.custom_data(level + 1, &extras.custom_data)?;
            }
            self.indent(level);
            self.out.push_str(")\n");
        } else {
            self.out.push('\n');
        }
        self.indent(level);
        self.out.push_str("{\n");
        Ok(())
    }

    fn close_prim(&mut self, level: usize) {
        self.indent(level);
        self.out.push_str("}\n");
    }

    /// One `TYPE key = value` line of a dictionary.
    /// A `customData = { ... }` metadata block at `level` (of a prim or an attribute).
    fn custom_data(&mut self, level: usize, entries: &[(String, Value)]) -> Res {
        self.indent(level);
        self.out.push_str("customData = {\n");
        for (key, value) in entries {
            self.dict_entry(level + 1, key, value)?;
        }
        self.indent(level);
        self.out.push_str("}\n");
        Ok(())
    }

    fn dict_entry(&mut self, level: usize, key: &str, value: &Value) -> Res {
        self.indent(level);
        self.out.push_str(value.type_name());
        self.out.push(' ');
        if is_identifier(key) {
            self.out.push_str(key);
        } else {
            push_string(&mut self.out, key);
        }
        self.out.push_str(" = ");
        match value {
            Value::Dictionary(entries) => {
                self.out.push_str("{\n");
                for (k, v) in entries {
                    self.dict_entry(level + 1, k, v)?;
                }
                self.indent(level);
                self.out.push_str("}\n");
            }
            v => {
                push_value(&mut self.out, v)?;
                self.out.push('\n');
            }
        }
        Ok(())
    }

    fn extras_properties(&mut self, level: usize, extras: &PrimExtras) -> Res {
        for attr in &extras.attributes {
            self.attribute(level, attr)?;
        }
        for rel in &extras.relationships {
            if !is_property_name(&rel.name) {
                return Err(format!("relationship name {:?} is not valid", rel.name));
            }
            self.indent(level);
            let _ = write!(self.out, "rel {} = [", rel.name);
            for (i, target) in rel.targets.iter().enumerate() {
                let relative = target.trim_start_matches('/');
                if !relative.split('/').all(|e| is_identifier(e) || is_property_name(e)) {
                    return Err(format!("relationship target {target:?} is not a valid path"));
                }
                if i > 0 {
                    self.out.push_str(", ");
                }
                if target.starts_with('/') {
                    let _ = write!(self.out, "<{target}>");
                } else {
                    let _ = write!(self.out, "</{}/{target}>", self.root);
                }
            }
            self.out.push_str("]\n");
        }
        Ok(())
    }

    fn attribute(&mut self, level: usize, attr: &Attribute) -> Res {
        if !is_property_name(&attr.name) {
            return Err(format!("attribute name {:?} is not valid", attr.name));
        }
        let first = attr.default.as_ref().or(attr.time_samples.first().map(|(_, v)| v));
        let Some(first) = first else {
            return Err(format!("attribute {:?} has neither a default nor time samples", attr.name));
        };
        let type_name = first.type_name();
        let all = attr.default.iter().chain(attr.time_samples.iter().map(|(_, v)| v));
        if let Some(other) = all.clone().find(|v| v.type_name() != type_name) {
            return Err(format!("attribute {:?} mixes {type_name} and {}", attr.name, other.type_name()));
        }
        if all.clone().any(|v| matches!(v, Value::Dictionary(_))) {
            return Err(format!("attribute {:?} cannot hold a dictionary", attr.name));
        }
        if let Some((t, _)) = attr.time_samples.iter().find(|(t, _)| !t.is_finite()) {
            return Err(format!("attribute {:?} has a time sample at {t}", attr.name));
        }
        let uniform = if attr.uniform { "uniform " } else { "" };
        // The declaration carries the default and the metadata; time samples follow on their own line.
        if attr.default.is_some() || !attr.custom_data.is_empty() {
            self.indent(level);
            let _ = write!(self.out, "{uniform}{type_name} {}", attr.name);
            if let Some(default) = &attr.default {
                self.out.push_str(" = ");
                push_value(&mut self.out, default)?;
            }
            if !attr.custom_data.is_empty() {
                self.out.push_str(" (\n");
                self.custom_data(level + 1, &attr.custom_data)?;
                self.indent(level);
                self.out.push(')');
            }
            self.out.push('\n');
        }
        if !attr.time_samples.is_empty() {
            self.indent(level);
            let _ = writeln!(self.out, "{uniform}{type_name} {}.timeSamples = {{", attr.name);
            for (t, v) in &attr.time_samples {
                self.indent(level + 1);
                push_f64(&mut self.out, *t);
                self.out.push_str(": ");
                push_value(&mut self.out, v)?;
                self.out.push_str(",\n");
            }
            self.indent(level);
            self.out.push_str("}\n");
        }
        Ok(())
    }

    fn token_array(&mut self, items: &[String]) {
        self.out.push('[');
        for (i, s) in items.iter().enumerate() {
            if i > 0 {
                self.out.push_str(", ");
            }
            push_string(&mut self.out, s);
        }
        self.out.push(']');
    }

    /// `keyed`: the frames of the rotation and of the translation time samples.
    fn skeleton(
        &mut self,
        frames: usize,
        keyed: (&[u32], &[u32]),
        s: &Skeleton,
        layout: &SkelLayout,
        extras: &PrimExtras,
    ) -> Res {
        let n = layout.len();
        self.out.push('\n');
        self.open_prim(1, "Skeleton", "Skeleton", &["SkelBindingAPI"], extras, None)?;
        self.indent(2);
        self.out.push_str("uniform token[] joints = ");
        self.token_array(&layout.paths);
        // World rest: rest rotations are the identity, so world rest translations are summed offsets.
        let mut world: Vec<Vector3<f64>> = Vec::with_capacity(n);
        for (i, offset) in layout.offsets.iter().enumerate() {
            let parent = layout.parents.get(i).copied().flatten().and_then(|p| world.get(p).copied());
            world.push(parent.unwrap_or_else(Vector3::zeros) + offset);
        }
        self.out.push_str("\n        uniform matrix4d[] bindTransforms = ");
        self.matrices(&world);
        self.out.push_str("\n        uniform matrix4d[] restTransforms = ");
        self.matrices(&layout.offsets);
        let root = self.root.clone();
        let _ = write!(self.out, "\n        rel skel:animationSource = </{root}/Animation>\n");
        self.out.push_str("        uniform string[] mocapseg:jointNames = ");
        self.token_array(&layout.names);
        self.out.push_str("\n        uniform bool[] mocapseg:endSites = [");
        for i in 0..n {
            self.out.push_str(if i > 0 { ", " } else { "" });
            self.out.push_str(if i >= layout.take_joints { "true" } else { "false" });
        }
        self.out.push_str("]\n");
        self.extras_properties(2, extras)?;
        self.close_prim(1);

        self.out.push('\n');
        self.open_prim(1, "SkelAnimation", "Animation", &[], &PrimExtras::default(), None)?;
        self.indent(2);
        self.out.push_str("uniform token[] joints = ");
        self.token_array(&layout.paths);
        self.out.push('\n');
        let tj = layout.take_joints;
        let site_offsets = layout.offsets.get(tj..).unwrap_or(&[]);
        if frames == 0 {
            self.out.push_str("        float3[] translations = ");
            self.vec3_row(layout.offsets.iter());
            self.out.push_str("\n        quatf[] rotations = ");
            self.quat_row(n, |_| [1.0, 0.0, 0.0, 0.0]);
            self.out.push('\n');
        } else {
            self.out.push_str("        float3[] translations.timeSamples = {\n");
            for f in keyed.1.iter().map(|&f| f as usize) {
                let row = s.translations.get(f * tj..(f + 1) * tj).unwrap_or(&[]);
                let _ = write!(self.out, "            {f}: ");
                self.vec3_row(row.iter().chain(site_offsets));
                self.out.push_str(",\n");
            }
            self.out.push_str("        }\n        quatf[] rotations.timeSamples = {\n");
            // Keep each joint's quaternion in the hemisphere of its previous sample, so tools that
            // interpolate component-wise take the short way.
            let mut previous: Vec<[f64; 4]> = vec![[1.0, 0.0, 0.0, 0.0]; tj];
            for f in keyed.0.iter().map(|&f| f as usize) {
                let row = s.rotations.get(f * tj..(f + 1) * tj).unwrap_or(&[]);
                let _ = write!(self.out, "            {f}: ");
                self.quat_row(n, |j| match (row.get(j), previous.get_mut(j)) {
                    (Some(q), Some(prev)) => {
                        let q = wxyz(q);
                        let dot: f64 = q.iter().zip(prev.iter()).map(|(a, b)| a * b).sum();
                        *prev = if dot < 0.0 { q.map(|c| -c) } else { q };
                        *prev
                    }
                    _ => [1.0, 0.0, 0.0, 0.0],
                });
                self.out.push_str(",\n");
            }
            self.out.push_str("        }\n");
        }
        self.out.push_str("        half3[] scales = [");
        for i in 0..n {
            self.out.push_str(if i > 0 { ", (1, 1, 1)" } else { "(1, 1, 1)" });
        }
        self.out.push_str("]\n");
        self.close_prim(1);
        Ok(())
    }

    /// Translation-only matrices (row vectors, translation in the last row, as USD writes them).
    fn matrices(&mut self, translations: &[Vector3<f64>]) {
        self.out.push('[');
        for (i, t) in translations.iter().enumerate() {
            if i > 0 {
                self.out.push_str(", ");
            }
            self.out.push_str("( (1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (");
            for c in t.iter() {
                push_f64(&mut self.out, *c);
                self.out.push_str(", ");
            }
            self.out.push_str("1) )");
        }
        self.out.push(']');
    }

    fn vec3_row<'a>(&mut self, items: impl Iterator<Item = &'a Vector3<f64>>) {
        self.out.push('[');
        for (i, t) in items.enumerate() {
            if i > 0 {
                self.out.push_str(", ");
            }
            push_vec3f(&mut self.out, [t.x as f32, t.y as f32, t.z as f32]);
        }
        self.out.push(']');
    }

    fn quat_row(&mut self, n: usize, mut q: impl FnMut(usize) -> [f64; 4]) {
        self.out.push('[');
        for j in 0..n {
            if j > 0 {
                self.out.push_str(", ");
            }
            let [w, x, y, z] = q(j);
            self.out.push('(');
            push_f32(&mut self.out, w as f32);
            self.out.push_str(", ");
            push_f32(&mut self.out, x as f32);
            self.out.push_str(", ");
            push_f32(&mut self.out, y as f32);
            self.out.push_str(", ");
            push_f32(&mut self.out, z as f32);
            self.out.push(')');
        }
        self.out.push(']');
    }

    /// `keyed`: the frames of the time samples.
    fn markers(&mut self, frames: usize, keyed: &[u32], m: &Markers, width: f32, extras: &PrimExtras) -> Res {
        let count = m.count();
        self.out.push('\n');
        self.open_prim(1, "Points", "Markers", &[], extras, None)?;
        let valid = |f: usize, k: usize| -> Option<[f32; 3]> {
            let i = f * count + k;
            let p = m.get_position(i)?;
            let ok = m.get_residual(i)? >= 0.0 && p.iter().all(|c| c.is_finite());
            ok.then_some(p)
        };
        let half = width * 0.5;
        if frames == 0 || count == 0 {
            self.out.push_str("        point3f[] points = []\n        int64[] ids = []\n");
            self.out.push_str("        float3[] extent = ");
            push_extent(&mut self.out, None, half);
            self.out.push('\n');
        } else {
            self.out.push_str("        point3f[] points.timeSamples = {\n");
            for f in keyed.iter().map(|&f| f as usize) {
                let _ = write!(self.out, "            {f}: [");
                let mut first = true;
                for p in (0..count).filter_map(|k| valid(f, k)) {
                    self.out.push_str(if first { "" } else { ", " });
                    first = false;
                    push_vec3f(&mut self.out, p);
                }
                self.out.push_str("],\n");
            }
            self.out.push_str("        }\n        int64[] ids.timeSamples = {\n");
            for f in keyed.iter().map(|&f| f as usize) {
                let _ = write!(self.out, "            {f}: [");
                let mut first = true;
                for k in (0..count).filter(|&k| valid(f, k).is_some()) {
                    self.out.push_str(if first { "" } else { ", " });
                    first = false;
                    let _ = write!(self.out, "{k}");
                }
                self.out.push_str("],\n");
            }
            self.out.push_str("        }\n        float3[] extent.timeSamples = {\n");
            for f in keyed.iter().map(|&f| f as usize) {
                let mut bounds: Option<([f32; 3], [f32; 3])> = None;
                for p in (0..count).filter_map(|k| valid(f, k)) {
                    let (lo, hi) = bounds.get_or_insert((p, p));
                    for c in 0..3 {
                        lo[c] = lo[c].min(p[c]);
                        hi[c] = hi[c].max(p[c]);
                    }
                }
                let _ = write!(self.out, "            {f}: ");
                push_extent(&mut self.out, bounds, half);
                self.out.push_str(",\n");
            }
            self.out.push_str("        }\n");
        }
        self.out.push_str("        float[] widths = [");
        push_f32(&mut self.out, width);
        self.out.push_str("] (\n            interpolation = \"constant\"\n        )\n");
        self.out.push_str("        color3f[] primvars:displayColor = [(1, 0.5, 0)] (\n");
        self.out.push_str("            interpolation = \"constant\"\n        )\n");
        self.out.push_str("        uniform string[] mocapseg:markerLabels = ");
        self.token_array(&m.labels);
        self.out.push('\n');
        if m.descriptions.iter().any(|d| !d.is_empty()) {
            let mut descriptions = m.descriptions.clone();
            descriptions.resize(count, String::new());
            self.out.push_str("        uniform string[] mocapseg:markerDescriptions = ");
            self.token_array(&descriptions);
            self.out.push('\n');
        }
        self.extras_properties(2, extras)?;
        self.close_prim(1);
        Ok(())
    }
}

fn wxyz(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

fn format_name(format: Format) -> &'static str {
    match format {
        Format::Bvh => "bvh",
        Format::C3d => "c3d",
        Format::Trc => "trc",
        Format::Acclaim => "acclaim",
        Format::Gltf => "gltf",
        Format::Fbx => "fbx",
    }
}

fn up_axis_name(axis: UpAxis) -> &'static str {
    match axis {
        UpAxis::Y => "y",
        UpAxis::Z => "z",
    }
}

/// `[(min), (max)]` grown by `half` (half the marker width), or an empty box (min > max) for no points.
fn push_extent(out: &mut String, bounds: Option<([f32; 3], [f32; 3])>, half: f32) {
    let (lo, hi) = match bounds {
        Some((lo, hi)) => (lo.map(|c| c - half), hi.map(|c| c + half)),
        None => ([f32::MAX; 3], [-f32::MAX; 3]),
    };
    out.push('[');
    push_vec3f(out, lo);
    out.push_str(", ");
    push_vec3f(out, hi);
    out.push(']');
}

fn push_vec3f(out: &mut String, v: [f32; 3]) {
    out.push('(');
    push_f32(out, v[0]);
    out.push_str(", ");
    push_f32(out, v[1]);
    out.push_str(", ");
    push_f32(out, v[2]);
    out.push(')');
}

/// Shortest round-trip decimal (zmij: about twice as fast as `{}` here, and it uses exponent form for
/// very small or large magnitudes), `nan`/`inf` as usda spells them.
fn push_f32(out: &mut String, x: f32) {
    if x.is_finite() {
        push_finite(out, zmij::Buffer::new().format_finite(x));
    } else {
        push_f64(out, x as f64); // NaN and ±inf survive the widening
    }
}

/// As [`push_f32`], for doubles.
fn push_f64(out: &mut String, x: f64) {
    if x.is_nan() {
        out.push_str("nan");
    } else if x.is_infinite() {
        out.push_str(if x > 0.0 { "inf" } else { "-inf" });
    } else {
        push_finite(out, zmij::Buffer::new().format_finite(x));
    }
}

/// zmij writes integral values as `1.0`; usda reads `1` as well, and it is shorter.
fn push_finite(out: &mut String, digits: &str) {
    out.push_str(digits.strip_suffix(".0").unwrap_or(digits));
}

/// A double-quoted usda string: `\\`, `\"`, `\n`, `\r`, `\t` and other control characters escaped
/// (`\xHH`); everything else, UTF-8 included, as is.
fn push_string(out: &mut String, s: &str) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if (c as u32) < 0x20 || c as u32 == 0x7f => {
                let _ = write!(out, "\\x{:02x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
}

fn push_value(out: &mut String, value: &Value) -> Res {
    fn list<T>(out: &mut String, items: &[T], mut each: impl FnMut(&mut String, &T)) {
        out.push('[');
        for (i, item) in items.iter().enumerate() {
            if i > 0 {
                out.push_str(", ");
            }
            each(out, item);
        }
        out.push(']');
    }
    let bool_text = |b: bool| if b { "true" } else { "false" };
    match value {
        Value::Bool(b) => out.push_str(bool_text(*b)),
        Value::Int(i) => {
            let _ = write!(out, "{i}");
        }
        Value::Int64(i) => {
            let _ = write!(out, "{i}");
        }
        Value::Float(x) => push_f32(out, *x),
        Value::Double(x) => push_f64(out, *x),
        Value::String(s) | Value::Token(s) => push_string(out, s),
        Value::BoolArray(v) => list(out, v, |o, b| o.push_str(bool_text(*b))),
        Value::IntArray(v) => list(out, v, |o, i| {
            let _ = write!(o, "{i}");
        }),
        Value::Int64Array(v) => list(out, v, |o, i| {
            let _ = write!(o, "{i}");
        }),
        Value::FloatArray(v) => list(out, v, |o, x| push_f32(o, *x)),
        Value::DoubleArray(v) => list(out, v, |o, x| push_f64(o, *x)),
        Value::StringArray(v) | Value::TokenArray(v) => list(out, v, |o, s| push_string(o, s)),
        Value::Dictionary(_) => return Err("a dictionary cannot be written as a value here".into()),
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::take::{EndSite, Joint, Source};

    #[test]
    fn identifiers_are_valid_and_deterministic() {
        let cases = [
            ("Hips", "Hips"),
            ("mixamorig:Hips", "mixamorig_Hips"),
            ("Left Arm", "Left_Arm"),
            ("1st", "_1st"),
            ("", "_"),
            ("Schädel", "Sch_u00E4del"),
            ("頭", "_u982D"),
            ("a-b.c", "a_b_c"),
            ("_x9", "_x9"),
            ("😀", "_u1F600"),
        ];
        for (name, expected) in cases {
            let id = usd_identifier(name);
            assert_eq!(id, expected, "{name:?}");
            assert!(is_identifier(&id), "{id:?}");
        }
        assert!(!is_identifier("9a") && !is_identifier("") && !is_identifier("a:b") && !is_identifier("é"));
    }

    proptest::proptest! {
        #[test]
        fn any_name_gives_a_valid_identifier(name in "\\PC{0,12}") {
            let id = usd_identifier(&name);
            proptest::prop_assert!(is_identifier(&id), "{:?} -> {:?}", name, id);
            proptest::prop_assert_eq!(id, usd_identifier(&name));
        }

        #[test]
        fn never_panics_on_inconsistent_takes(
            parents in proptest::collection::vec(proptest::option::of(0usize..6), 0..6),
            frames in 0usize..4,
            extra in 0usize..2,
            poison in proptest::option::of(0usize..30),
        ) {
            let joints: Vec<Joint> =
                parents.iter().enumerate().map(|(j, p)| joint(&format!("j{}", j % 2), *p, [0.1; 3])).collect();
            let mut t = take(joints, frames);
            if let Some(s) = t.skeleton.as_mut() {
                for _ in 0..extra {
                    s.rotations.push(UnitQuaternion::identity());
                }
                if let Some(v) = poison.and_then(|i| s.translations.get_mut(i)) {
                    v.y = f64::INFINITY;
                }
            }
            let ok_parents = parents.iter().enumerate().all(|(j, p)| p.is_none_or(|p| p < j));
            let result = to_string(&t, &UsdOptions::default());
            let poisoned = poison.is_some_and(|i| i < frames * parents.len());
            proptest::prop_assert_eq!(result.is_ok(), ok_parents && extra == 0 && !poisoned);
        }
    }

    #[test]
    fn unique_names_get_suffixes() {
        let mut used = HashSet::new();
        let names: Vec<String> =
            ["a", "a", "a_1", "a"].iter().map(|n| unique_name(n.to_string(), &mut used)).collect();
        assert_eq!(names, ["a", "a_1", "a_1_1", "a_2"]);
    }

    #[test]
    fn floats_round_trip_and_use_exponents_at_extremes() {
        for x in [0.1f32, -1.5, 1e-7, 3.4028235e38, 123456.79, 1e-5, -0.0, 7e15, 2e16] {
            let mut s = String::new();
            push_f32(&mut s, x);
            assert_eq!(s.parse::<f32>().ok(), Some(x), "{s}");
            assert!(s.len() <= 16, "{s}");
        }
        let mut s = String::new();
        push_f32(&mut s, f32::NAN);
        push_f64(&mut s, f64::NEG_INFINITY);
        assert_eq!(s, "nan-inf");
    }

    #[test]
    fn strings_are_escaped() {
        let mut s = String::new();
        push_string(&mut s, "a\"b\\c\nd\u{1}ä");
        assert_eq!(s, r#""a\"b\\c\nd\x01ä""#);
    }

    fn source() -> Source {
        Source {
            format: Format::Bvh,
            file_name: "01 walk.bvh".into(),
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

    fn joint(name: &str, parent: Option<usize>, offset: [f64; 3]) -> Joint {
        Joint { name: name.into(), parent, offset: offset.into(), channels: vec![], end_sites: vec![] }
    }

    fn take(joints: Vec<Joint>, frames: usize) -> Take {
        let n = joints.len();
        let translations = (0..frames).flat_map(|_| joints.iter().map(|j| j.offset)).collect();
        Take {
            frame_rate: 30.0,
            frames,
            first_frame: 1,
            skeleton: Some(Skeleton {
                joints,
                translations,
                rotations: vec![UnitQuaternion::identity(); n * frames],
            }),
            markers: None,
            events: vec![],
            analog: None,
            source: source(),
            parameters: vec![],
            warnings: vec![],
        }
    }

    #[test]
    fn sparse_keys_write_only_their_frames_and_must_be_shared() {
        let mut t =
            take(vec![joint("Hips", None, [0.0, 1.0, 0.0]), joint("Leg", Some(0), [0.0, -0.5, 0.0])], 30);
        let s = t.skeleton.as_mut().unwrap();
        for f in 0..30 {
            let i = s.index(f, 1);
            // a hinge swinging at a constant rate, turning back at frame 15: keys at 0, 15 and 29
            s.rotations[i] = UnitQuaternion::from_euler_angles(0.01 * (f as f64 - 15.0).abs(), 0.0, 0.0);
        }
        let keys = crate::segment::keys::key_frames_for(&t, 0.001, KeyTimes::Shared).unwrap();
        let rotation = &keys.rotations[0];
        assert_eq!(rotation, &[0, 15, 29]);
        let text = to_string(&t, &UsdOptions { keys: Some(keys.clone()), ..Default::default() }).unwrap();
        let block =
            text.split("quatf[] rotations.timeSamples = {").nth(1).unwrap().split('}').next().unwrap();
        let written: Vec<u32> =
            block.lines().filter_map(|l| l.trim().split(':').next()?.parse().ok()).collect();
        assert_eq!(&written, rotation);
        // the translations do not vary: the first and last frame only
        let block =
            text.split("float3[] translations.timeSamples = {").nth(1).unwrap().split('}').next().unwrap();
        assert_eq!(block.lines().filter(|l| l.contains(": [")).count(), 2, "{block}");
        // per-channel keys are refused, never written as if shared
        let per_channel = crate::segment::keys::key_frames_for(&t, 0.001, KeyTimes::PerChannel).unwrap();
        let e = to_string(&t, &UsdOptions { keys: Some(per_channel), ..Default::default() }).unwrap_err();
        assert!(e.to_string().contains("share their times"), "{e}");
    }

    #[test]
    fn skeleton_text_structure() {
        let mut joints = vec![
            joint("mixamorig:Hips", None, [0.0, 1.0, 0.0]),
            joint("Spine", Some(0), [0.0, 0.1, 0.0]),
            joint("Spine", Some(0), [0.1, 0.0, 0.0]),
        ];
        joints[1].end_sites.push(EndSite {
            name: "Spine_end".into(),
            offset: [0.0, 0.2, 0.0].into(),
            named: false,
        });
        let t = take(joints, 2);
        let text = to_string(&t, &UsdOptions::default()).unwrap();
        assert!(text.starts_with("#usda 1.0\n"));
        assert!(text.contains("defaultPrim = \"_01_walk\""), "{text}");
        assert!(text.contains("def SkelRoot \"_01_walk\""));
        assert!(text.contains("endTimeCode = 1\n"));
        assert!(text.contains("timeCodesPerSecond = 30\n") && text.contains("framesPerSecond = 30\n"));
        let joints_line = "uniform token[] joints = [\"mixamorig_Hips\", \"mixamorig_Hips/Spine\", \
                           \"mixamorig_Hips/Spine_1\", \"mixamorig_Hips/Spine/Spine_end\"]";
        assert_eq!(text.matches(joints_line).count(), 2, "{text}");
        assert!(text.contains(
            "uniform string[] mocapseg:jointNames = [\"mixamorig:Hips\", \"Spine\", \"Spine\", \"Spine_end\"]"
        ));
        assert!(text.contains("uniform bool[] mocapseg:endSites = [false, false, false, true]"));
        assert!(text.contains("rel skel:animationSource = </_01_walk/Animation>"));
        // World rest of the end site: 1 + 0.1 + 0.2 in y (the last bind matrix's translation row).
        let bind = text.lines().find(|l| l.contains("bindTransforms")).unwrap();
        let last_row = bind.rsplit("(0, 0, 1, 0), (").next().unwrap();
        let y: f64 = last_row.split(", ").nth(1).unwrap().parse().unwrap();
        assert!(last_row.starts_with("0, ") && (y - 1.3).abs() < 1e-12, "{bind}");
        assert!(text.contains("            1: [(0, 1, 0), (0, 0.1, 0), (0.1, 0, 0), (0, 0.2, 0)],\n"));
        assert!(text.contains("prepend apiSchemas = [\"SkelBindingAPI\"]"));
        assert!(text.contains("string file_name = \"01 walk.bvh\""));
        assert_eq!(text.matches('{').count(), text.matches('}').count());

        let no_sites = to_string(&t, &UsdOptions { end_sites: false, ..Default::default() }).unwrap();
        assert!(!no_sites.contains("Spine_end"));
    }

    #[test]
    fn refuses_inconsistent_takes() {
        let mut t = take(vec![joint("a", None, [0.0; 3])], 3);
        if let Some(s) = t.skeleton.as_mut() {
            s.rotations.pop();
        }
        assert!(matches!(to_string(&t, &UsdOptions::default()), Err(Error::Invalid(_))));
        let mut t = take(vec![joint("a", Some(0), [0.0; 3])], 1);
        assert!(to_string(&t, &UsdOptions::default()).is_err());
        t = take(vec![joint("a", None, [0.0; 3])], 1);
        if let Some(s) = t.skeleton.as_mut() {
            s.translations[0].x = f64::NAN;
        }
        let e = to_string(&t, &UsdOptions::default()).unwrap_err().to_string();
        assert!(e.contains("01 walk.bvh") && e.contains("frame 0"), "{e}");
        t.frame_rate = 0.0;
        assert!(to_string(&t, &UsdOptions::default()).is_err());
    }

    #[test]
    fn markers_text_structure() {
        let mut t = take(vec![], 3);
        t.skeleton = None;
        let nan = [f32::NAN; 3];
        t.markers = Some(Markers::new(
            vec!["A".into(), "B".into()],
            vec![String::new(), String::new()],
            vec![[0.0, 1.0, 2.0], nan, [1.0, 1.0, 1.0], [2.0, 0.0, 0.0], nan, nan],
            vec![0.0, -1.0, 0.5, 0.0, -1.0, -1.0],
            vec![0; 6],
        ));
        let opts = UsdOptions { root_name: Some("T".into()), marker_width: 0.0, ..Default::default() };
        let text = to_string(&t, &opts).unwrap();
        assert!(text.contains("def Xform \"T\""));
        assert!(text.contains(
            "            0: [(0, 1, 2)],\n            1: [(1, 1, 1), (2, 0, 0)],\n            2: [],\n"
        ));
        assert!(text.contains("            0: [0],\n            1: [0, 1],\n            2: [],\n"));
        assert!(text.contains("            1: [(1, 0, 0), (2, 1, 1)],\n"), "{text}");
        assert!(
            text.contains("            2: [(3.4028235e+38, 3.4028235e+38, 3.4028235e+38), (-3.4028235e+38")
        );
        assert!(text.contains("uniform string[] mocapseg:markerLabels = [\"A\", \"B\"]"));
        assert!(!text.contains("markerDescriptions"));
    }

    #[test]
    fn extras_are_written_and_checked() {
        let t = take(vec![joint("Hips", None, [0.0; 3])], 2);
        let mut opts = UsdOptions::default();
        opts.extras.layer_data.push(("annotation".into(), Value::String("{\"a\": 1}".into())));
        opts.extras.skeleton.api_schemas.push("CollectionAPI:body_Hips".into());
        opts.extras.skeleton.attributes.push(Attribute {
            name: "mocapseg:body:Hips:segment".into(),
            uniform: false,
            default: None,
            time_samples: vec![(0.0, Value::Int(0)), (1.0, Value::Int(1))],
            custom_data: vec![(
                "mocapseg".into(),
                Value::Dictionary(vec![("body".into(), Value::String("Hips".into()))]),
            )],
        });
        opts.extras.skeleton.relationships.push(Relationship {
            name: "collection:body_Hips:includes".into(),
            targets: vec!["Skeleton".into()],
        });
        let text = to_string(&t, &opts).unwrap();
        assert!(text.contains("prepend apiSchemas = [\"SkelBindingAPI\", \"CollectionAPI:body_Hips\"]"));
        assert!(text.contains(
            "        int mocapseg:body:Hips:segment (\n            customData = {\n                \
             dictionary mocapseg = {\n                    string body = \"Hips\"\n                }\n            \
             }\n        )\n        int mocapseg:body:Hips:segment.timeSamples = {\n            0: 0,\n            \
             1: 1,\n"
        ), "{text}");
        assert!(text.contains("rel collection:body_Hips:includes = [</_01_walk/Skeleton>]"));
        assert!(text.contains("string annotation = \"{\\\"a\\\": 1}\""));

        opts.extras.skeleton.attributes[0].time_samples[1].1 = Value::Token("x".into());
        assert!(to_string(&t, &opts).is_err(), "mixed types must be refused");
        opts.extras.skeleton.attributes[0].time_samples.clear();
        opts.extras.skeleton.attributes[0].name = "bad name".into();
        assert!(to_string(&t, &opts).is_err());
    }
}
