//! glTF 2.0 reader (`.glb` binary or `.gltf` JSON with its buffers): one animation of a skinned skeleton
//! into a [`Take`], so that a GLB can be segmented and annotated in place.
//!
//! What is read:
//! - **The take**: the first animation, or the one named with `--take NAME` ([`read`]'s `take`; unnamed
//!   animations are called `animation<i>`). [`takes`] lists them (`mocapseg inspect`). A file with no
//!   animation gives its rest pose as one frame.
//! - **Joints**: the nodes our own writer marked (`extras.mocapseg.joint`, with its end sites from
//!   `extras.mocapseg.end_site`), else the joints of the skin the animation drives most (the first skin on
//!   a tie), else the nodes the animation targets. Each joint's parent is its nearest ancestor node that
//!   is a joint; joints are ordered parent first (depth-first over the node tree, our writer's index
//!   order for our files). A node without a name is `node<i>` (its glTF index).
//! - **Rest offsets** from the nodes' own TRS (or `matrix`, decomposed): each joint's offset is its rest
//!   position in its parent joint's frame, so that nodes between joints (and the transform of every
//!   ancestor above the root joint, such as an armature node or a Z-up root matrix) are folded in.
//! - **Motion**: every node that is a joint or above one is posed per frame from its translation,
//!   rotation and scale channels (STEP holds the key; LINEAR is lerp, slerp for rotations; CUBICSPLINE
//!   is the spec's Hermite spline over its in-tangent, value, out-tangent triples, normalised for
//!   rotations), world transforms follow by forward kinematics, and each joint's local translation and
//!   rotation are read back relative to its parent joint. A uniform scale is exact (it is folded into the
//!   translations, metres); a non-uniform one is replaced by its geometric mean, with a warning.
//! - **Frame rate**: our own files state it (`scenes[0].extras.mocapseg.take`). Otherwise it is inferred
//!   from the animation's keyframe times: `1 / step`, where the step is the mean spacing when the
//!   distinct times (merged within 1 µs) are evenly spaced (every gap within 1 % of the mean), else the
//!   smallest gap; a rate within 0.01 % of a whole number is rounded to it. When some key lies off that
//!   grid (more than 0.001 frame from a frame, and more than f32's precision of its time), the step is
//!   instead the largest whole fraction of a key gap
//!   (a gap / k, k up to 60, within the 100-frames-per-key limit) on whose grid every key lies, so that
//!   every source key is a frame and keeps its value. Frame 0 is the earliest key (its number,
//!   [`Take::first_frame`], is `1 + round(t0 · rate)`), the last frame the latest key, and every frame is
//!   sampled at `t0 + f / rate`. Key times that no such grid holds get a warning (they are interpolated).
//! - **Units and axes**: glTF is metres, +Y up, right-handed, as the Take is. Our own files give back the
//!   original source's unit and up axis in [`Take::source`] (`scenes[0].extras.mocapseg.source`), so a
//!   BVH or C3D writer can restore them.
//!
//! - **Markers** of our own files (nodes marked `extras.mocapseg.marker`, under the `markers` group):
//!   label, description, world position per frame, and a gap wherever the node's scale is 0 (our
//!   writer's STEP visibility channel); a seen sample gets residual 0 (the source's residuals are not in
//!   the file).
//!
//! Not read: meshes, materials, morph weights, cameras, other files' marker-like nodes; sparse accessors are refused (an
//! error, not a silent zero). A damaged file is one error naming the file, the byte offset (in the GLB,
//! or in the external buffer that holds the bytes; problems found in the JSON's meaning name the JSON
//! chunk's start and the JSON path) and what was expected. What it leaves to others: everything after
//! the Take.

use std::borrow::Cow;
use std::path::{Path, PathBuf};

use gltf_json as json;
use json::accessor::{ComponentType, Type};
use json::animation::{Interpolation, Property};
use json::validation::Checked;
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

use crate::take::{EndSite, Format, Joint, Markers, Skeleton, Source, UpAxis};
use crate::{Error, Result, Take};

/// Whether the bytes are glTF: the GLB magic, or a JSON object with an `"asset"` key.
pub fn sniff(bytes: &[u8]) -> bool {
    if bytes.starts_with(b"glTF") {
        return true;
    }
    let text = bytes.strip_prefix(&[0xEF, 0xBB, 0xBF]).unwrap_or(bytes);
    let start = text.iter().position(|c| !c.is_ascii_whitespace()).unwrap_or(text.len());
    text.get(start) == Some(&b'{') && text.windows(7).any(|w| w == b"\"asset\"")
}

/// The animations (takes) of a glTF file, by name (`animation<i>` when unnamed), in file order.
pub fn takes(path: &Path, bytes: &[u8]) -> Result<Vec<String>> {
    let (root, _, _) = parse(path, bytes)?;
    Ok(animation_names(&root))
}

/// Reads the animation named `take` (the first one when `None`) of a glTF file into a Take.
pub fn read(path: &Path, bytes: &[u8], take: Option<&str>) -> Result<Take> {
    let doc = Doc::load(path, bytes)?;
    doc.take(take)
}

fn animation_names(root: &json::Root) -> Vec<String> {
    root.animations
        .iter()
        .enumerate()
        .map(|(i, a)| a.name.clone().unwrap_or_else(|| format!("animation{i}")))
        .collect()
}

/// Where the bytes of one buffer are.
struct Buffer<'a> {
    data: Cow<'a, [u8]>,
    /// The file that holds them, and the offset of the buffer's first byte in it.
    file: PathBuf,
    at: u64,
}

struct Doc<'a> {
    path: &'a Path,
    root: json::Root,
    /// Offset of the JSON text in the file (20 in a GLB, 0 in a .gltf).
    json_at: u64,
    buffers: Vec<Buffer<'a>>,
    /// The file's length (with its external buffers), for the size check of the take.
    file_len: usize,
}

/// The JSON document and, for a GLB, its BIN chunk (offset, bytes).
type Parsed<'a> = (json::Root, u64, Option<(u64, &'a [u8])>);

fn u32_at(bytes: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]])
}

/// Splits a GLB into its chunks (or takes a .gltf as JSON) and parses the JSON.
fn parse<'a>(path: &Path, bytes: &'a [u8]) -> Result<Parsed<'a>> {
    let (json_at, text, bin) = if bytes.starts_with(b"glTF") {
        if bytes.len() < 12 {
            return Err(Error::at_byte(
                path,
                bytes.len() as u64,
                format!(
                    "GLB header: expected 12 bytes (magic, version, length), the file has {}",
                    bytes.len()
                ),
            ));
        }
        let version = u32_at(bytes, 4);
        if version != 2 {
            return Err(Error::at_byte(path, 4, format!("GLB version: expected 2, found {version}")));
        }
        let length = u32_at(bytes, 8) as usize;
        if length > bytes.len() || length < 12 {
            return Err(Error::at_byte(
                path,
                8,
                format!("GLB length: the header says {length} bytes, expected the file's {}", bytes.len()),
            ));
        }
        let mut chunks: Vec<(u32, u64, &[u8])> = Vec::new();
        let mut at = 12usize;
        while at < length {
            if length - at < 8 {
                return Err(Error::at_byte(
                    path,
                    at as u64,
                    format!("GLB chunk header: expected 8 bytes (length, type), {} left", length - at),
                ));
            }
            let size = u32_at(bytes, at) as usize;
            let kind = u32_at(bytes, at + 4);
            if size > length - at - 8 {
                return Err(Error::at_byte(
                    path,
                    at as u64,
                    format!("GLB chunk of {size} bytes: expected at most the {} bytes left", length - at - 8),
                ));
            }
            chunks.push((kind, (at + 8) as u64, &bytes[at + 8..at + 8 + size]));
            at += 8 + size;
        }
        const JSON: u32 = 0x4E4F_534A;
        const BIN: u32 = 0x004E_4942;
        match chunks.first() {
            Some(&(JSON, offset, text)) => {
                let bin = chunks.get(1).filter(|c| c.0 == BIN).map(|c| (c.1, c.2));
                (offset, text, bin)
            }
            Some(&(kind, offset, _)) => {
                return Err(Error::at_byte(
                    path,
                    offset - 4,
                    format!("GLB first chunk: expected type JSON (0x4E4F534A), found 0x{kind:08X}"),
                ));
            }
            None => return Err(Error::at_byte(path, 12, "GLB: expected a JSON chunk, the file ends")),
        }
    } else {
        (0, bytes, None)
    };
    let root: json::Root = serde_json::from_slice(text).map_err(|e| {
        let offset = json_offset(text, e.line(), e.column());
        let message = e.to_string();
        let message = message.rfind(" at line ").map_or(&message[..], |i| &message[..i]).to_string();
        Error::at_byte(path, json_at + offset, format!("glTF JSON: {message}"))
    })?;
    Ok((root, json_at, bin))
}

/// The byte offset of a 1-based line and column in `text`.
fn json_offset(text: &[u8], line: usize, column: usize) -> u64 {
    let mut start = 0usize;
    for _ in 1..line.max(1) {
        match text[start..].iter().position(|&c| c == b'\n') {
            Some(i) => start += i + 1,
            None => break,
        }
    }
    (start + column.saturating_sub(1)).min(text.len()) as u64
}

/// A node's pose: translation, rotation, scale.
#[derive(Debug, Clone, Copy)]
struct Trs {
    t: Vector3<f64>,
    r: UnitQuaternion<f64>,
    s: Vector3<f64>,
}

/// A world transform with uniform scale.
#[derive(Debug, Clone, Copy)]
struct Similarity {
    p: Vector3<f64>,
    r: UnitQuaternion<f64>,
    s: f64,
}

impl Similarity {
    fn then(&self, local: &Trs, scale: f64) -> Similarity {
        Similarity { p: self.p + self.r * (local.t * self.s), r: self.r * local.r, s: self.s * scale }
    }
}

/// One sampler's keys, decoded.
struct Track {
    node: usize,
    property: Property,
    interpolation: Interpolation,
    times: Vec<f64>,
    /// `components` values per key (three per key for CUBICSPLINE: in-tangent, value, out-tangent).
    values: Vec<f64>,
    components: usize,
}

impl Track {
    /// The value at time `t` (seconds); `tol` is the distance within which a key is hit exactly.
    fn sample(&self, t: f64, tol: f64, out: &mut [f64]) {
        let n = self.times.len();
        let c = self.components;
        let cubic = self.interpolation == Interpolation::CubicSpline;
        let value = |k: usize, i: usize| {
            if cubic { self.values[(3 * k + 1) * c + i] } else { self.values[k * c + i] }
        };
        // k: last key at or before t (0 before the first)
        let k = self.times.partition_point(|&x| x <= t + tol).saturating_sub(1);
        let exact = (t - self.times[k]).abs() <= tol || t < self.times[0] || k + 1 >= n;
        if exact || self.interpolation == Interpolation::Step {
            for (i, o) in out.iter_mut().enumerate().take(c) {
                *o = value(k, i);
            }
            return;
        }
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let dt = t1 - t0;
        let u = ((t - t0) / dt).clamp(0.0, 1.0);
        match self.interpolation {
            Interpolation::CubicSpline => {
                let (u2, u3) = (u * u, u * u * u);
                let (h00, h10, h01, h11) =
                    (2.0 * u3 - 3.0 * u2 + 1.0, u3 - 2.0 * u2 + u, -2.0 * u3 + 3.0 * u2, u3 - u2);
                for (i, o) in out.iter_mut().enumerate().take(c) {
                    let b0 = self.values[(3 * k + 2) * c + i];
                    let a1 = self.values[(3 * (k + 1)) * c + i];
                    *o = h00 * value(k, i) + h10 * dt * b0 + h01 * value(k + 1, i) + h11 * dt * a1;
                }
            }
            _ if self.property == Property::Rotation => {
                let q0 = quat(&[value(k, 0), value(k, 1), value(k, 2), value(k, 3)]);
                let q1 = quat(&[value(k + 1, 0), value(k + 1, 1), value(k + 1, 2), value(k + 1, 3)]);
                let q1 = if q0.coords.dot(&q1.coords) < 0.0 {
                    UnitQuaternion::new_unchecked(-q1.into_inner())
                } else {
                    q1
                };
                let q = q0.try_slerp(&q1, u, 1e-9).unwrap_or_else(|| {
                    UnitQuaternion::new_normalize(q0.into_inner().lerp(&q1.into_inner(), u))
                });
                out[..4].copy_from_slice(&[q.i, q.j, q.k, q.w]);
            }
            _ => {
                for (i, o) in out.iter_mut().enumerate().take(c) {
                    *o = value(k, i) + (value(k + 1, i) - value(k, i)) * u;
                }
            }
        }
    }
}

/// A glTF quaternion (x, y, z, w), normalised (identity when zero).
fn quat(v: &[f64]) -> UnitQuaternion<f64> {
    let q = Quaternion::new(v[3], v[0], v[1], v[2]);
    if q.norm() > 1e-12 { UnitQuaternion::new_normalize(q) } else { UnitQuaternion::identity() }
}

impl<'a> Doc<'a> {
    fn load(path: &'a Path, bytes: &'a [u8]) -> Result<Doc<'a>> {
        let (root, json_at, bin) = parse(path, bytes)?;
        let mut buffers = Vec::with_capacity(root.buffers.len());
        for (i, b) in root.buffers.iter().enumerate() {
            let buffer = match b.uri.as_deref() {
                None => match bin {
                    Some((at, data)) if i == 0 => {
                        Buffer { data: Cow::Borrowed(data), file: path.to_path_buf(), at }
                    }
                    _ => {
                        return Err(Error::at_byte(
                            path,
                            json_at,
                            format!(
                                "buffers[{i}]: no uri, expected the GLB's BIN chunk (only buffers[0] may use it)"
                            ),
                        ));
                    }
                },
                Some(uri) if uri.starts_with("data:") => {
                    let Some(comma) = uri.find(";base64,") else {
                        return Err(Error::at_byte(
                            path,
                            json_at,
                            format!("buffers[{i}].uri: expected a base64 data URI (data:...;base64,...)"),
                        ));
                    };
                    let data = base64(&uri.as_bytes()[comma + 8..]).ok_or_else(|| {
                        Error::at_byte(
                            path,
                            json_at,
                            format!("buffers[{i}].uri: expected base64 data, found other characters"),
                        )
                    })?;
                    Buffer { data: Cow::Owned(data), file: path.to_path_buf(), at: json_at }
                }
                Some(uri) => {
                    if uri.contains("://") || uri.starts_with('/') {
                        return Err(Error::Unsupported {
                            file: path.to_path_buf(),
                            message: format!(
                                "buffers[{i}].uri {uri:?}: only relative file paths and data: URIs are read"
                            ),
                        });
                    }
                    let file = path.parent().unwrap_or(Path::new("")).join(percent_decode(uri));
                    let data = std::fs::read(&file).map_err(|e| {
                        Error::at_byte(
                            path,
                            json_at,
                            format!("buffers[{i}].uri {uri:?}: cannot read {file:?}: {e}"),
                        )
                    })?;
                    Buffer { data: Cow::Owned(data), file, at: 0 }
                }
            };
            let want = b.byte_length.0;
            if (buffer.data.len() as u64) < want {
                return Err(Error::at_byte(
                    &buffer.file,
                    buffer.at + buffer.data.len() as u64,
                    format!(
                        "buffers[{i}]: byteLength {want}, expected that many bytes, found {}",
                        buffer.data.len()
                    ),
                ));
            }
            buffers.push(buffer);
        }
        let file_len = bytes.len()
            + buffers.iter().map(|b| if b.file == path { 0 } else { b.data.len() }).sum::<usize>();
        Ok(Doc { path, root, json_at, buffers, file_len })
    }

    /// An error about the JSON's meaning: at the JSON's start, naming the JSON path.
    fn bad(&self, message: String) -> Error {
        Error::at_byte(self.path, self.json_at, message)
    }

    /// The values of an accessor as f64 (normalised integers mapped to [-1, 1] or [0, 1]), with the
    /// number of components per element. `what` names it in messages.
    fn floats(&self, index: usize, what: &str) -> Result<(Vec<f64>, usize)> {
        let a = self.root.accessors.get(index).ok_or_else(|| {
            self.bad(format!(
                "{what}: accessor {index}: expected an index below {}",
                self.root.accessors.len()
            ))
        })?;
        if a.sparse.is_some() {
            return Err(Error::Unsupported {
                file: self.path.to_path_buf(),
                message: format!("{what}: accessors[{index}] is sparse, which this reader does not read"),
            });
        }
        let n = match a.type_ {
            Checked::Valid(Type::Scalar) => 1,
            Checked::Valid(Type::Vec2) => 2,
            Checked::Valid(Type::Vec3) => 3,
            Checked::Valid(Type::Vec4) => 4,
            _ => {
                return Err(self
                    .bad(format!("accessors[{index}] ({what}): expected type SCALAR, VEC2, VEC3 or VEC4")));
            }
        };
        let Checked::Valid(component) = a.component_type else {
            return Err(
                self.bad(format!("accessors[{index}] ({what}): expected a componentType of 5120..5126"))
            );
        };
        let component = component.0;
        let size = component.size() as u64;
        let count = a.count.0;
        let elem = size * n as u64;
        let Some(view_index) = a.buffer_view else {
            // No view: all zeros (glTF 2.0 §3.6.2.2); bounded by the JSON's own size below.
            if count > 1 << 24 {
                return Err(Error::limit(
                    self.path,
                    self.json_at,
                    format!("accessors[{index}]: {count} zero elements without a buffer view"),
                ));
            }
            return Ok((vec![0.0; count as usize * n], n));
        };
        let view = self.root.buffer_views.get(view_index.value()).ok_or_else(|| {
            self.bad(format!(
                "accessors[{index}].bufferView {}: expected an index below {}",
                view_index.value(),
                self.root.buffer_views.len()
            ))
        })?;
        let buffer = self.buffers.get(view.buffer.value()).ok_or_else(|| {
            self.bad(format!(
                "bufferViews[{}].buffer {}: expected an index below {}",
                view_index.value(),
                view.buffer.value(),
                self.buffers.len()
            ))
        })?;
        let view_start = view.byte_offset.map_or(0, |o| o.0);
        let view_len = view.byte_length.0;
        let start = view_start.checked_add(a.byte_offset.map_or(0, |o| o.0));
        let stride = view.byte_stride.map_or(elem, |s| s.0 as u64);
        if stride < elem {
            return Err(self.bad(format!(
                "bufferViews[{}].byteStride {stride}: expected at least the {elem} bytes of an element of accessors[{index}] ({what})",
                view_index.value()
            )));
        }
        let need =
            count.checked_sub(1).map_or(Some(0), |c| c.checked_mul(stride).and_then(|x| x.checked_add(elem)));
        let end = start.zip(need).and_then(|(s, k)| s.checked_add(k));
        let view_end = view_start.checked_add(view_len);
        match (start, end, view_end) {
            (Some(s), Some(e), Some(ve)) if e <= ve && ve <= buffer.data.len() as u64 && s <= e => {
                let data = &buffer.data[..];
                let mut out = Vec::with_capacity(count as usize * n);
                for k in 0..count {
                    let base = (s + k * stride) as usize;
                    for c in 0..n {
                        let at = base + c * size as usize;
                        out.push(component_value(data, at, component, a.normalized));
                    }
                }
                for (k, v) in out.iter().enumerate() {
                    if !v.is_finite() {
                        let at = buffer.at + s + (k / n) as u64 * stride;
                        return Err(Error::at_byte(
                            &buffer.file,
                            at,
                            format!("{what}: element {}: expected finite numbers", k / n),
                        ));
                    }
                }
                Ok((out, n))
            }
            _ => Err(Error::at_byte(
                &buffer.file,
                buffer.at + view_start.min(buffer.data.len() as u64),
                format!(
                    "accessors[{index}] ({what}): {count} elements of {elem} bytes (stride {stride}) from byte {} of bufferViews[{}]: expected them inside its {view_len} bytes and the buffer's {}",
                    a.byte_offset.map_or(0, |o| o.0),
                    view_index.value(),
                    buffer.data.len()
                ),
            )),
        }
    }

    fn node_name(&self, n: usize) -> String {
        self.root.nodes[n].name.clone().unwrap_or_else(|| format!("node{n}"))
    }

    /// The node's own (rest) transform.
    fn rest(&self, n: usize) -> Trs {
        let node = &self.root.nodes[n];
        if let Some(m) = node.matrix {
            let m: Vec<f64> = m.iter().map(|&v| v as f64).collect();
            let col = |c: usize| Vector3::new(m[4 * c], m[4 * c + 1], m[4 * c + 2]);
            let mut s = Vector3::new(col(0).norm(), col(1).norm(), col(2).norm());
            let mut basis = Matrix3::from_columns(&[col(0), col(1), col(2)]);
            if basis.determinant() < 0.0 {
                s.x = -s.x;
            }
            for c in 0..3 {
                if s[c].abs() > 1e-12 {
                    let v = basis.column(c) / s[c];
                    basis.set_column(c, &v);
                }
            }
            let r = crate::read::rotation_of(&basis);
            return Trs { t: Vector3::new(m[12], m[13], m[14]), r, s };
        }
        let t = node
            .translation
            .map_or(Vector3::zeros(), |t| Vector3::new(t[0] as f64, t[1] as f64, t[2] as f64));
        let r = node.rotation.map_or(UnitQuaternion::identity(), |q| quat(&q.0.map(|v| v as f64)));
        let s =
            node.scale.map_or(Vector3::repeat(1.0), |s| Vector3::new(s[0] as f64, s[1] as f64, s[2] as f64));
        Trs { t, r, s }
    }

    fn take(&self, wanted: Option<&str>) -> Result<Take> {
        let root = &self.root;
        let names = animation_names(root);
        let animation = match wanted {
            None => (!root.animations.is_empty()).then_some(0),
            Some(w) => Some(names.iter().position(|n| n == w).ok_or_else(|| Error::Unsupported {
                file: self.path.to_path_buf(),
                message: format!(
                    "no take named {w:?}: the file has {}",
                    if names.is_empty() { "no animation".to_string() } else { names.join(", ") }
                ),
            })?),
        };
        let nodes = root.nodes.len();
        // The node tree: parents, checked (one parent each, no cycle).
        let mut parent: Vec<Option<usize>> = vec![None; nodes];
        for (p, node) in root.nodes.iter().enumerate() {
            for c in node.children.iter().flatten() {
                let c = c.value();
                if c >= nodes {
                    return Err(
                        self.bad(format!("nodes[{p}].children: node {c}: expected an index below {nodes}"))
                    );
                }
                if parent[c].is_some() || c == p {
                    return Err(
                        self.bad(format!("nodes[{c}]: expected one parent, it is a child of nodes[{p}] too"))
                    );
                }
                parent[c] = Some(p);
            }
        }
        let mut depth = vec![0usize; nodes];
        for (n, depth_n) in depth.iter_mut().enumerate() {
            let (mut d, mut at) = (0usize, n);
            while let Some(p) = parent[at] {
                d += 1;
                at = p;
                if d > nodes {
                    return Err(self.bad(format!("nodes[{n}]: expected a tree, its ancestors form a cycle")));
                }
            }
            *depth_n = d;
        }

        // The tracks of the animation.
        let mut tracks: Vec<Track> = Vec::new();
        if let Some(a) = animation {
            let anim = &root.animations[a];
            for (c, channel) in anim.channels.iter().enumerate() {
                let node = channel.target.node.value();
                if node >= nodes {
                    return Err(self.bad(format!(
                        "animations[{a}].channels[{c}].target.node {node}: expected an index below {nodes}"
                    )));
                }
                let property = match channel.target.path {
                    Checked::Valid(p @ (Property::Translation | Property::Rotation | Property::Scale)) => p,
                    _ => continue, // morph weights (or an unknown path): not motion of a joint
                };
                let s = channel.sampler.value();
                let sampler = anim.samplers.get(s).ok_or_else(|| {
                    self.bad(format!(
                        "animations[{a}].channels[{c}].sampler {s}: expected an index below {}",
                        anim.samplers.len()
                    ))
                })?;
                let interpolation = match sampler.interpolation {
                    Checked::Valid(i) => i,
                    Checked::Invalid => {
                        return Err(self.bad(format!("animations[{a}].samplers[{s}].interpolation: expected LINEAR, STEP or CUBICSPLINE")));
                    }
                };
                let what = format!("animations[{a}].samplers[{s}].input");
                let (times, n) = self.floats(sampler.input.value(), &what)?;
                if n != 1 || times.is_empty() {
                    return Err(
                        self.bad(format!("{what}: expected a non-empty SCALAR accessor of key times"))
                    );
                }
                if let Some(k) = times.windows(2).position(|w| w[1] < w[0]) {
                    return Err(self.bad(format!(
                        "{what}: key {} at {} s is before key {k} at {} s: expected increasing times",
                        k + 1,
                        times[k + 1],
                        times[k]
                    )));
                }
                let what = format!("animations[{a}].samplers[{s}].output");
                let (values, components) = self.floats(sampler.output.value(), &what)?;
                let want = if property == Property::Rotation { 4 } else { 3 };
                let per_key = if interpolation == Interpolation::CubicSpline { 3 } else { 1 };
                if components != want || values.len() != times.len() * per_key * want {
                    return Err(self.bad(format!(
                        "{what}: expected {} {} values ({} keys{}), found {} of {components} components",
                        times.len() * per_key,
                        if want == 4 { "VEC4" } else { "VEC3" },
                        times.len(),
                        if per_key == 3 { " × in-tangent, value, out-tangent" } else { "" },
                        values.len() / components.max(1)
                    )));
                }
                tracks.push(Track { node, property, interpolation, times, values, components });
            }
        }

        // Which nodes are joints.
        let ours = self.our_joints();
        let our_markers = self.our_markers();
        let joint_nodes: Vec<usize> = if let Some(ours) = &ours {
            ours.clone()
        } else if our_markers.is_some() {
            Vec::new() // our file of markers alone
        } else if !root.skins.is_empty() {
            let driven = |s: &json::Skin| {
                s.joints.iter().filter(|j| tracks.iter().any(|t| t.node == j.value())).count()
            };
            let best =
                (0..root.skins.len()).max_by_key(|&s| (driven(&root.skins[s]), usize::MAX - s)).unwrap_or(0);
            let mut js = Vec::new();
            for j in &root.skins[best].joints {
                let j = j.value();
                if j >= nodes {
                    return Err(
                        self.bad(format!("skins[{best}].joints: node {j}: expected an index below {nodes}"))
                    );
                }
                if !js.contains(&j) {
                    js.push(j);
                }
            }
            self.depth_first(js, &parent)
        } else {
            let mut js: Vec<usize> = tracks.iter().map(|t| t.node).collect();
            js.sort_unstable();
            js.dedup();
            self.depth_first(js, &parent)
        };
        let marker_nodes = our_markers.unwrap_or_default();
        if joint_nodes.is_empty() && marker_nodes.is_empty() {
            return Err(Error::Unsupported {
                file: self.path.to_path_buf(),
                message: "no skin and no animated node: nothing to read as a skeleton".into(),
            });
        }
        let mut joint_of: Vec<Option<usize>> = vec![None; nodes];
        for (j, &n) in joint_nodes.iter().enumerate() {
            joint_of[n] = Some(j);
        }
        let joint_parent = |n: usize| {
            let mut at = parent[n];
            while let Some(p) = at {
                if joint_of[p].is_some() {
                    return joint_of[p];
                }
                at = parent[p];
            }
            None
        };
        let parents: Vec<Option<usize>> = joint_nodes.iter().map(|&n| joint_parent(n)).collect();
        if parents.iter().enumerate().any(|(j, p)| p.is_some_and(|p| p >= j)) {
            return Err(self.bad(
                "the joints' extras.mocapseg.joint indices: expected a parent before its children".into(),
            ));
        }
        // The nodes to pose: joints and their ancestors, parents first.
        let mut needed = vec![false; nodes];
        for &n in joint_nodes.iter().chain(&marker_nodes) {
            let mut at = Some(n);
            while let Some(a) = at {
                if needed[a] {
                    break;
                }
                needed[a] = true;
                at = parent[a];
            }
        }
        let mut posed: Vec<usize> = (0..nodes).filter(|&n| needed[n]).collect();
        posed.sort_by_key(|&n| depth[n]);

        // Frames.
        let mut warnings = Vec::new();
        let stated = self.stated_take();
        let mut times: Vec<f64> =
            tracks.iter().filter(|t| needed[t.node]).flat_map(|t| t.times.iter().copied()).collect();
        times.sort_by(f64::total_cmp);
        times.dedup_by(|b, a| (*b - *a).abs() < 1e-6);
        let (rate, frames, t0) = match (&stated, times.first(), times.last()) {
            (Some(s), _, _) => (s.frame_rate, s.frames, 0.0),
            (None, Some(&first), Some(&last)) if times.len() >= 2 => {
                let rate = infer_rate(&times);
                let frames = ((last - first) * rate).round() + 1.0;
                let keys = times.len() as f64;
                if frames.is_nan() || frames > 100.0 * keys + 10_000.0 {
                    return Err(Error::limit(
                        self.path,
                        self.json_at,
                        format!(
                            "key times span {:.3} s at an inferred {rate} Hz: {frames} frames from {keys} distinct keys, expected at most 100 per key",
                            last - first
                        ),
                    ));
                }
                let off = times.iter().filter(|&&t| !on_grid(t, first, rate)).count();
                if off > 0 {
                    warnings.push(format!("{off} of {} key times are off the {} Hz grid the reader inferred: those frames are interpolated", times.len(), crate::inspect::rate(rate)));
                }
                (rate, frames as usize, first)
            }
            (None, first, _) => {
                if animation.is_none() {
                    warnings.push("no animation: the rest pose as one frame at 30 Hz".into());
                }
                (30.0, 1, first.copied().unwrap_or(0.0))
            }
        };
        let samples = frames as u64 * (joint_nodes.len() + marker_nodes.len()) as u64;
        if samples > super::sample_limit(self.file_len) {
            return Err(Error::limit(
                self.path,
                self.json_at,
                format!(
                    "{frames} frames × {} joints and markers: expected at most {} samples for a file this size",
                    joint_nodes.len() + marker_nodes.len(),
                    super::sample_limit(self.file_len)
                ),
            ));
        }
        let first_frame = stated.as_ref().map_or(1 + (t0 * rate).round() as i64, |s| s.first_frame);

        // Pose every needed node per frame; read the joints back relative to their parent joints.
        let rests: Vec<Trs> = (0..nodes)
            .map(|n| {
                if needed[n] {
                    self.rest(n)
                } else {
                    Trs { t: Vector3::zeros(), r: UnitQuaternion::identity(), s: Vector3::repeat(1.0) }
                }
            })
            .collect();
        let mut nonuniform: Vec<usize> = Vec::new();
        let mut uniform = |n: usize, s: &Vector3<f64>| -> f64 {
            let spread = s.max() - s.min();
            if spread > 1e-4 * s.abs().max() && !nonuniform.contains(&n) {
                nonuniform.push(n);
            }
            let p = s.x * s.y * s.z;
            p.signum() * p.abs().cbrt()
        };
        let mut node_tracks: Vec<Vec<usize>> = vec![Vec::new(); nodes];
        for (i, t) in tracks.iter().enumerate() {
            if needed[t.node] {
                node_tracks[t.node].push(i);
            }
        }
        // World transforms of the posed nodes, with each node's own pose and uniform scale.
        type Posed = (Vec<Option<Similarity>>, Vec<Option<(Trs, f64)>>);
        let world_of =
            |pose: &dyn Fn(usize) -> Trs, uniform: &mut dyn FnMut(usize, &Vector3<f64>) -> f64| -> Posed {
                let mut world: Vec<Option<Similarity>> = vec![None; nodes];
                let mut own: Vec<Option<(Trs, f64)>> = vec![None; nodes];
                for &n in &posed {
                    let local = pose(n);
                    let s = uniform(n, &local.s);
                    let base = parent[n].and_then(|p| world[p]).unwrap_or(Similarity {
                        p: Vector3::zeros(),
                        r: UnitQuaternion::identity(),
                        s: 1.0,
                    });
                    world[n] = Some(base.then(&local, s));
                    own[n] = Some((local, s));
                }
                (world, own)
            };
        // A joint right below its parent joint (or a root node) under no scale keeps its own TRS exactly;
        // any other is read back from the world transforms.
        let locals = |(world, own): &Posed| -> Vec<(Vector3<f64>, UnitQuaternion<f64>)> {
            joint_nodes
                .iter()
                .zip(&parents)
                .map(|(&n, p)| {
                    let w = world[n].expect("posed");
                    let pn = p.map(|p| joint_nodes[p]);
                    let unscaled = pn.is_none_or(|pn| world[pn].expect("posed").s == 1.0);
                    if parent[n] == pn
                        && unscaled
                        && let Some((trs, s)) = own[n]
                        && s == 1.0
                    {
                        return (trs.t, trs.r);
                    }
                    match pn {
                        None => (w.p, w.r),
                        Some(pn) => {
                            let pw = world[pn].expect("posed");
                            (pw.r.inverse() * (w.p - pw.p), pw.r.inverse() * w.r)
                        }
                    }
                })
                .collect()
        };
        let rest_world = world_of(&|n| rests[n], &mut uniform);
        let rest_local = locals(&rest_world);
        let nj = joint_nodes.len();
        let mut translations = Vec::with_capacity(frames * nj);
        let mut rotations = Vec::with_capacity(frames * nj);
        let tol = KEY_SNAP / rate;
        let mut positions: Vec<[f32; 3]> = Vec::with_capacity(frames * marker_nodes.len());
        let mut residuals: Vec<f32> = Vec::with_capacity(frames * marker_nodes.len());
        for f in 0..frames {
            let t = t0 + f as f64 / rate;
            let pose = |n: usize| {
                let mut trs = rests[n];
                for &i in &node_tracks[n] {
                    let track = &tracks[i];
                    let mut b = [0.0f64; 4];
                    track.sample(t, tol, &mut b);
                    match track.property {
                        Property::Translation => trs.t = Vector3::new(b[0], b[1], b[2]),
                        Property::Rotation => trs.r = quat(&b),
                        _ => trs.s = Vector3::new(b[0], b[1], b[2]),
                    }
                }
                trs
            };
            let world = world_of(&pose, &mut uniform);
            for (t, r) in locals(&world) {
                translations.push(t);
                rotations.push(r);
            }
            // a marker is seen while its node (and every node above it) has a scale above 0
            for &n in &marker_nodes {
                match world.0[n] {
                    Some(w) if w.s > 0.0 => {
                        positions.push([w.p.x as f32, w.p.y as f32, w.p.z as f32]);
                        residuals.push(0.0);
                    }
                    _ => {
                        positions.push([f32::NAN; 3]);
                        residuals.push(-1.0);
                    }
                }
            }
        }
        if !nonuniform.is_empty() {
            let names: Vec<String> = nonuniform.iter().take(5).map(|&n| self.node_name(n)).collect();
            warnings.push(format!(
                "{} node(s) with a non-uniform scale ({}): replaced by its geometric mean, so positions below them are approximate",
                nonuniform.len(),
                names.join(", ")
            ));
        }

        // Joints, with our writer's end sites.
        let mut joints: Vec<Joint> = joint_nodes
            .iter()
            .enumerate()
            .map(|(j, &n)| Joint {
                name: self.node_name(n),
                parent: parents[j],
                offset: rest_local[j].0,
                channels: Vec::new(),
                end_sites: Vec::new(),
            })
            .collect();
        if ours.is_some() {
            let mut sites: Vec<(usize, usize, usize)> = Vec::new();
            for (n, node) in root.nodes.iter().enumerate() {
                if let Some(v) = mocapseg_extras(&node.extras).and_then(|v| v.get("end_site").cloned())
                    && let Some([j, k]) = serde_json::from_value::<[usize; 2]>(v).ok()
                    && j < nj
                {
                    sites.push((j, k, n));
                }
            }
            sites.sort_unstable();
            for (j, _, n) in sites {
                let name = self.node_name(n);
                let named = name != format!("{}_end", joints[j].name);
                let t = self.rest(n).t;
                joints[j].end_sites.push(EndSite { name, offset: t, named });
            }
        }

        let file_name = self.path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let mut source = Source {
            format: Format::Gltf,
            file_name,
            unit: "m".into(),
            metres_per_unit: 1.0,
            unit_origin: "file".into(),
            up_axis: UpAxis::Y,
            frame_rate: rate,
            first_frame,
            processor: None,
            software: root.asset.generator.clone(),
            storage: None,
            point_scale: None,
        };
        if let Some(s) = self.stated_source() {
            source.unit = s.unit;
            source.metres_per_unit = s.metres_per_unit;
            source.unit_origin = s.unit_origin;
            source.up_axis = s.up_axis;
            source.software = s.software.or(source.software);
        }
        let camera_masks = vec![0; positions.len()];
        Ok(Take {
            frame_rate: rate,
            frames,
            first_frame,
            skeleton: (!joints.is_empty()).then_some(Skeleton { joints, translations, rotations }),
            markers: (!marker_nodes.is_empty()).then(|| {
                Markers::new(
                    marker_nodes.iter().map(|&n| self.node_name(n)).collect(),
                    marker_nodes
                        .iter()
                        .map(|&n| {
                            let e = mocapseg_extras(&root.nodes[n].extras);
                            e.and_then(|v| v.get("description").and_then(|d| d.as_str()).map(String::from))
                                .unwrap_or_default()
                        })
                        .collect(),
                    positions,
                    residuals,
                    camera_masks,
                )
            }),
            events: Vec::new(),
            analog: None,
            source,
            parameters: Vec::new(),
            warnings,
        })
    }

    /// Joints in depth-first order over the node tree (children in file order), roots in node order.
    fn depth_first(&self, joints: Vec<usize>, parent: &[Option<usize>]) -> Vec<usize> {
        let mut is_joint = vec![false; self.root.nodes.len()];
        for &j in &joints {
            is_joint[j] = true;
        }
        let mut order = Vec::with_capacity(joints.len());
        let mut stack: Vec<usize> =
            (0..self.root.nodes.len()).filter(|&n| parent[n].is_none()).rev().collect();
        while let Some(n) = stack.pop() {
            if is_joint[n] {
                order.push(n);
            }
            for c in self.root.nodes[n].children.iter().flatten().rev() {
                stack.push(c.value());
            }
        }
        order
    }

    /// The joint nodes our writer marked, in its index order, if every index 0..n is there once.
    fn our_joints(&self) -> Option<Vec<usize>> {
        let mut marked: Vec<(u64, usize)> = Vec::new();
        for (n, node) in self.root.nodes.iter().enumerate() {
            if let Some(j) =
                mocapseg_extras(&node.extras).and_then(|v| v.get("joint").and_then(|j| j.as_u64()))
            {
                marked.push((j, n));
            }
        }
        marked.sort_unstable();
        (!marked.is_empty() && marked.iter().enumerate().all(|(i, m)| m.0 == i as u64))
            .then(|| marked.into_iter().map(|m| m.1).collect())
    }

    /// The marker nodes our writer marked (`extras.mocapseg.marker`), in its index order, if every index
    /// 0..n is there once.
    fn our_markers(&self) -> Option<Vec<usize>> {
        let mut marked: Vec<(u64, usize)> = Vec::new();
        for (n, node) in self.root.nodes.iter().enumerate() {
            if let Some(m) =
                mocapseg_extras(&node.extras).and_then(|v| v.get("marker").and_then(|m| m.as_u64()))
            {
                marked.push((m, n));
            }
        }
        marked.sort_unstable();
        (!marked.is_empty() && marked.iter().enumerate().all(|(i, m)| m.0 == i as u64))
            .then(|| marked.into_iter().map(|m| m.1).collect())
    }

    fn scene_extras(&self, key: &str) -> Option<serde_json::Value> {
        let scene = self.root.scene.map_or(0, |s| s.value());
        self.root.scenes.get(scene).and_then(|s| mocapseg_extras(&s.extras)).and_then(|v| v.get(key).cloned())
    }

    /// The take's rate, frames and first frame as our writer stated them.
    fn stated_take(&self) -> Option<StatedTake> {
        let v = self.scene_extras("take")?;
        let s: StatedTake = serde_json::from_value(v).ok()?;
        (s.frame_rate.is_finite()
            && s.frame_rate > 0.0
            && (self.our_joints().is_some() || self.our_markers().is_some()))
        .then_some(s)
    }

    fn stated_source(&self) -> Option<Source> {
        serde_json::from_value(self.scene_extras("source")?)
            .ok()
            .filter(|s: &Source| s.metres_per_unit.is_finite() && s.metres_per_unit > 0.0)
    }
}

#[derive(serde::Deserialize)]
struct StatedTake {
    frames: usize,
    frame_rate: f64,
    first_frame: i64,
}

fn mocapseg_extras(extras: &json::Extras) -> Option<serde_json::Value> {
    let raw = extras.as_ref()?;
    let v: serde_json::Value = serde_json::from_str(raw.get()).ok()?;
    v.get("mocapseg").cloned()
}

/// The rate of the keyframe times (sorted, distinct): see the module docs.
fn infer_rate(times: &[f64]) -> f64 {
    let n = times.len();
    let (first, last) = (times[0], times[n - 1]);
    let mean = (last - first) / (n - 1) as f64;
    let gaps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    let whole = |rate: f64| if (rate - rate.round()).abs() <= 1e-4 * rate { rate.round() } else { rate };
    let even = gaps.iter().all(|g| (g - mean).abs() <= 0.01 * mean);
    let old = whole(1.0 / if even { mean } else { gaps.iter().copied().fold(f64::INFINITY, f64::min) });
    // Every key on a frame (within the sampler's snap of 1e-3 frames), so that no key's value is lost
    // between frames (issue 25: BrainStem's keys lie off the grid of its smallest gap, and its joints
    // landed 0.6 mm and 0.95 mrad from the source at the source's key times).
    let hits = |rate: f64| times.iter().all(|&t| on_grid(t, first, rate));
    if hits(old) {
        return old;
    }
    // The grid of the largest step that every key lies on: a step is a gap divided by a whole number (the
    // distinct gaps, smallest first, each divided by 1 to MAX_SUBDIVISION), within the reader's frame
    // limit (100 frames per key).
    let mut distinct: Vec<f64> = gaps.clone();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup_by(|b, a| (*b - *a).abs() <= 1e-6);
    let most_frames = 100.0 * n as f64 + 10_000.0;
    let mut steps: Vec<f64> = distinct
        .iter()
        .take(MAX_GAPS)
        .flat_map(|&g| (1..=MAX_SUBDIVISION).map(move |k| g / k as f64))
        .filter(|&step| step > 0.0 && (last - first) / step + 1.0 <= most_frames)
        .collect();
    steps.sort_by(|a, b| b.total_cmp(a));
    for step in steps {
        for rate in [whole(1.0 / step), 1.0 / step] {
            if hits(rate) {
                return rate;
            }
        }
    }
    old // no grid holds every key: those keys are interpolated (the caller warns)
}

/// Whether key time `t` lies on the frame grid of `rate` from `first`: within [`KEY_SNAP`] of a frame (the
/// sampler then takes the key's value), or within two f32 steps of `t` (a time stored as f32 can be no
/// nearer: 30 µs at 256 s, where 0.001 of a 120 Hz frame is 8 µs).
fn on_grid(t: f64, first: f64, rate: f64) -> bool {
    let f = (t - first) * rate;
    let seconds = (f - f.round()).abs() / rate;
    seconds <= KEY_SNAP / rate || seconds <= 2.0 * f64::from(f32::EPSILON) * t.abs().max(first.abs())
}

/// How far (in frames) a key may lie from a frame and still be that frame's value (the sampler snaps it).
const KEY_SNAP: f64 = 1e-3;
/// The distinct key gaps, smallest first, whose whole fractions [`infer_rate`] tries as steps ...
const MAX_GAPS: usize = 16;
/// ... each divided by at most this.
const MAX_SUBDIVISION: usize = 60;

fn component_value(data: &[u8], at: usize, component: ComponentType, normalized: bool) -> f64 {
    let b = |i: usize| data[at + i];
    match component {
        ComponentType::F32 => f32::from_le_bytes([b(0), b(1), b(2), b(3)]) as f64,
        ComponentType::I8 => {
            let v = b(0) as i8 as f64;
            if normalized { (v / 127.0).max(-1.0) } else { v }
        }
        ComponentType::U8 => {
            let v = b(0) as f64;
            if normalized { v / 255.0 } else { v }
        }
        ComponentType::I16 => {
            let v = i16::from_le_bytes([b(0), b(1)]) as f64;
            if normalized { (v / 32767.0).max(-1.0) } else { v }
        }
        ComponentType::U16 => {
            let v = u16::from_le_bytes([b(0), b(1)]) as f64;
            if normalized { v / 65535.0 } else { v }
        }
        ComponentType::U32 => u32::from_le_bytes([b(0), b(1), b(2), b(3)]) as f64,
    }
}

/// Decodes standard base64 (padding optional); `None` on any other character.
fn base64(text: &[u8]) -> Option<Vec<u8>> {
    let mut out = Vec::with_capacity(text.len() / 4 * 3);
    let (mut acc, mut bits) = (0u32, 0u32);
    for &c in text {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            b'=' => break,
            _ => return None,
        };
        acc = (acc << 6) | v as u32;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    Some(out)
}

/// `%20` and friends back to bytes (a relative URI to a file name).
fn percent_decode(uri: &str) -> PathBuf {
    let b = uri.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%'
            && let Some(v) = b
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
        {
            out.push(v);
            i += 3;
            continue;
        }
        out.push(b[i]);
        i += 1;
    }
    PathBuf::from(String::from_utf8_lossy(&out).into_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Key times as a file stores them (f32), merged as the reader merges them.
    fn f32_times(t: impl Iterator<Item = f64>) -> Vec<f64> {
        let mut v: Vec<f64> = t.map(|t| t as f32 as f64).collect();
        v.sort_by(f64::total_cmp);
        v.dedup_by(|b, a| (*b - *a).abs() < 1e-6);
        v
    }

    #[test]
    fn the_rate_puts_every_key_on_a_frame() {
        // uniform 24 Hz: 24
        assert_eq!(infer_rate(&f32_times((0..48).map(|k| k as f64 / 24.0))), 24.0);
        // Fox's Run: 1/24 s apart but for one gap of 0.2 s: 120 Hz holds them all
        let run = (0..17).map(|k| k as f64 / 24.0).chain((0..8).map(|k| 16.0 / 24.0 + 0.2 + k as f64 / 24.0));
        assert_eq!(infer_rate(&f32_times(run)), 120.0);
        // keys at 0, 0.3, 0.5, 1 s: not 5 Hz (the smallest gap), 10
        assert_eq!(infer_rate(&f32_times([0.0, 0.3, 0.5, 1.0].into_iter())), 10.0);
        // ten minutes at 120 Hz stored as f32: its rounding (up to 30 µs) is no reason for a finer grid
        assert_eq!(infer_rate(&f32_times((0..72_000).map(|k| 300.0 + k as f64 / 120.0))), 120.0);
        // keys no grid of a gap's fraction holds (0, 1, 1 + 1/π s): the smallest gap, and the caller warns
        let odd = f32_times([0.0, 1.0, 1.0 + 1.0 / std::f64::consts::PI].into_iter());
        assert!((infer_rate(&odd) - std::f64::consts::PI).abs() < 1e-5, "{}", infer_rate(&odd));
    }

    #[test]
    fn rates_from_key_times() {
        let even: Vec<f64> = (0..100).map(|f| (f as f32 / 120.0) as f64).collect();
        assert_eq!(infer_rate(&even), 120.0);
        let ntsc: Vec<f64> = (0..100).map(|f| f as f64 / 29.97).collect();
        assert!((infer_rate(&ntsc) - 29.97).abs() < 1e-9);
        // key reduction: the smallest gap
        assert_eq!(infer_rate(&[0.0, 0.5, 0.5 + 1.0 / 30.0, 2.0]), 30.0);
    }

    #[test]
    fn base64_and_percent_decoding() {
        assert_eq!(base64(b"TWFu").unwrap(), b"Man");
        assert_eq!(base64(b"TWE=").unwrap(), b"Ma");
        assert!(base64(b"TW!u").is_none());
        assert_eq!(percent_decode("a%20b.bin"), PathBuf::from("a b.bin"));
    }

    #[test]
    fn sniffs_glb_and_gltf_json() {
        assert!(sniff(b"glTF\x02\0\0\0"));
        assert!(sniff(b"  {\"accessors\": [], \"asset\": {\"version\": \"2.0\"}}"));
        assert!(!sniff(b"{\"something\": 1}"));
        assert!(!sniff(b"HIERARCHY"));
    }

    #[test]
    fn json_offsets_count_lines_and_columns() {
        assert_eq!(json_offset(b"{\n  \"a\": x\n}", 2, 8), 9);
        assert_eq!(json_offset(b"{", 1, 1), 0);
    }
}
