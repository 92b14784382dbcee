//! FBX reader (binary 6100..7700 and ASCII), through the ufbx C library (the `ufbx` crate): one animation
//! stack of a skeleton into a [`Take`].
//!
//! What is read:
//! - **The take**: the one named with `--take NAME` ([`read`]'s `take`), else the first animation stack
//!   whose curves move the skeleton (a Mixamo download's `mixamo.com`, not its still `Take 001`), else the
//!   first; [`takes`] lists them and [`take_read`] says which is read and why (`mocapseg inspect`). FBX 6.1 `Takes` are stacks too (ufbx makes them so). The
//!   stack's layers are blended as the file says (ufbx evaluates them with their weights).
//! - **Joints**: the skeleton nodes (`LimbNode`, ufbx's bones), in depth-first order over the node tree;
//!   each joint's parent is its nearest ancestor that is a joint, so the nodes between joints and above
//!   the root joint (an armature `Null`, the axis and unit conversion) are folded in. A leaf bone is a
//!   joint (Blender's `_end` bones are kept as joints, as Blender's importer keeps them).
//! - **Rest offsets** from the bind pose (`Pose` of type `BindPose`: each joint's bone-to-world matrix)
//!   when every joint has one there, else from the nodes' own transforms without animation (`Lcl
//!   Translation/Rotation/Scaling` with pivots, pre/post rotations and offsets resolved by ufbx; a file
//!   without a mesh, like Blender's export of a bare armature, has no bind pose). Each joint's offset is
//!   its rest position in its parent joint's frame.
//! - **Motion**: every node that is a joint or above one is evaluated by ufbx at every frame
//!   (`ufbx_evaluate_transform`: curves interpolated as the file says, layers blended), world transforms
//!   follow by forward kinematics with uniform scale, and each joint's local translation and rotation are
//!   read back relative to its parent joint. A non-uniform scale is replaced by its geometric mean, with a
//!   warning.
//! - **Frame rate** from GlobalSettings (`TimeMode`, or `CustomFrameRate`); frame 0 is the stack's
//!   start, the last frame its end (`LocalStart`/`LocalStop`), [`Take::first_frame`] the source's number
//!   for frame 0 (`round(start · rate)`).
//! - **Units and axes** from GlobalSettings (`UnitScaleFactor`, `UpAxis`, `FrontAxis`, `CoordAxis`): ufbx
//!   converts the scene to metres, right-handed, +Y up (its root transform); the source's unit and up axis
//!   are kept in [`Take::source`].
//!
//! Not read: meshes, skin weights, blend shapes, cameras, markers. Damage is one error: a binary file's
//! broken record (its end offset outside its parent, before its own name and properties, nesting
//! without its null record) by its byte offset, an ASCII file's unbalanced braces by their line, both
//! checked here before ufbx reads the file (ufbx itself says only "Failed to load", for the file as a
//! whole, for what is left: a broken property, a bad value). What it leaves to others: everything after
//! the Take.

use std::path::Path;

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::error::Place;
use crate::take::{Format, Joint, Skeleton, Source, UpAxis};
use crate::{Error, Result, Take};

const BINARY_MAGIC: &[u8] = b"Kaydara FBX Binary  \0";

/// Whether the bytes are FBX: the binary magic, or an ASCII file whose first lines say FBX.
pub fn sniff(bytes: &[u8]) -> bool {
    if bytes.starts_with(BINARY_MAGIC) {
        return true;
    }
    let head = &bytes[..bytes.len().min(1024)];
    let text = head.strip_prefix(&[0xEF, 0xBB, 0xBF]).unwrap_or(head);
    text.starts_with(b"; FBX") || text.windows(18).any(|w| w == b"FBXHeaderExtension")
}

/// The animation stacks (takes) of an FBX file, by name, in file order.
pub fn takes(path: &Path, bytes: &[u8]) -> Result<Vec<String>> {
    let scene = load(path, bytes)?;
    Ok(scene.anim_stacks.iter().map(|s| stack_name(s)).collect())
}

fn stack_name(s: &ufbx::AnimStack) -> String {
    let n: &str = &s.element.name;
    n.strip_prefix("AnimStack::").unwrap_or(n).to_string()
}

/// ufbx may use this many bytes of memory per byte of the file ...
const MEMORY_PER_BYTE: usize = 64;
/// ... and at least this many.
const MEMORY_FLOOR: usize = 16 << 20;

/// Checks the binary container (header, top-level records) so that damage is named by its byte offset,
/// then loads the scene with ufbx, converted to metres, right-handed, +Y up.
fn load(path: &Path, bytes: &[u8]) -> Result<ufbx::SceneRoot> {
    if bytes.starts_with(BINARY_MAGIC) {
        check_binary(path, bytes)?;
    } else {
        check_ascii(path, bytes)?;
    }
    // ufbx allocates what the file's array headers declare; a damaged length asked it for 32 GB (fuzz
    // finding 9). Its memory limit refuses that before the allocation, at a bound that real files stay
    // far under: 64 times the file, and at least 16 MiB.
    let limit = bytes.len().saturating_mul(MEMORY_PER_BYTE).max(MEMORY_FLOOR);
    let allocator = || ufbx::AllocatorOpts { memory_limit: limit, ..Default::default() };
    let opts = ufbx::LoadOpts {
        temp_allocator: allocator(),
        result_allocator: allocator(),
        ignore_geometry: true,
        ignore_embedded: true,
        load_external_files: false,
        target_axes: ufbx::CoordinateAxes::right_handed_y_up(),
        target_unit_meters: 1.0,
        file_format: ufbx::FileFormat::Fbx,
        ..Default::default()
    };
    ufbx::load_memory(bytes, opts).map_err(|e| {
        let info = e.info();
        let description: &str = &e.description;
        let message = if e.type_ == ufbx::ErrorType::MemoryLimit {
            format!(
                "loading it takes more than {} MiB ({MEMORY_PER_BYTE} times the file's size): a damaged array length? ({description})",
                limit >> 20
            )
        } else if info.is_empty() {
            description.to_string()
        } else {
            format!("{description} ({info})")
        };
        Error::Parse {
            file: path.to_path_buf(),
            place: Place::Whole,
            message: format!("FBX: {}", message.replace('\n', " ")),
        }
    })
}

/// The binary header and the tree of records: every record's end offset lies after its header, name and
/// properties and inside its parent (the file for the top level), and its nested records fill it up to
/// the null record that closes them; the top-level list ends with a null record.
fn check_binary(path: &Path, bytes: &[u8]) -> Result<()> {
    if bytes.len() < 27 {
        return Err(Error::at_byte(
            path,
            bytes.len() as u64,
            "FBX header: expected 27 bytes (magic, version)",
        ));
    }
    let version = u32::from_le_bytes([bytes[23], bytes[24], bytes[25], bytes[26]]);
    if !(6000..=8000).contains(&version) {
        return Err(Error::at_byte(path, 23, format!("FBX version: expected 6000..8000, found {version}")));
    }
    let wide = version >= 7500;
    let head = if wide { 25 } else { 13 };
    let word = |at: usize| -> u64 {
        if wide {
            u64::from_le_bytes(bytes[at..at + 8].try_into().expect("8 bytes"))
        } else {
            u32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes")) as u64
        }
    };
    // (list start, list end, depth): the top level runs to the file's end and ends with a null record
    let mut lists: Vec<(usize, usize, usize)> = vec![(27, bytes.len(), 0)];
    while let Some((mut at, end, depth)) = lists.pop() {
        loop {
            let top = depth == 0;
            if !top && at == end {
                break; // a record with properties only: no nested list, no null record
            }
            if end - at < head {
                let what = if top { "the file is cut short?" } else { "inside its parent record" };
                return Err(Error::at_byte(
                    path,
                    at as u64,
                    format!("FBX record header: expected {head} bytes, {} left ({what})", end - at),
                ));
            }
            let record_end = word(at);
            if record_end == 0 {
                if !top && at + head != end {
                    return Err(Error::at_byte(
                        path,
                        at as u64,
                        format!("FBX null record: expected it to end its parent at byte {end}"),
                    ));
                }
                break;
            }
            let props_len = word(at + if wide { 16 } else { 8 });
            let name_len = bytes[at + head - 1] as u64;
            // props_len is the file's word: a sum past u64 is past the record too
            let body = ((at + head) as u64 + name_len).saturating_add(props_len);
            if record_end > end as u64 || body > record_end {
                return Err(Error::at_byte(
                    path,
                    at as u64,
                    format!(
                        "FBX record: end offset {record_end}, expected one at or after its name and properties (byte {body}) and within {}",
                        if top {
                            format!("the file's {} bytes", bytes.len())
                        } else {
                            format!("its parent (byte {end})")
                        }
                    ),
                ));
            }
            if depth >= 64 {
                return Err(Error::at_byte(
                    path,
                    at as u64,
                    "FBX record: expected at most 64 levels of nesting",
                ));
            }
            if body < record_end {
                lists.push((body as usize, record_end as usize, depth + 1));
            }
            at = record_end as usize;
        }
    }
    Ok(())
}

/// An ASCII file's braces: every `}` closes a block, every block is closed (outside quoted strings and
/// `;` comments), so a cut or damaged file is named by its line.
fn check_ascii(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut open: Vec<usize> = Vec::new();
    for (i, line) in bytes.split(|&c| c == b'\n').enumerate() {
        let mut quoted = false;
        for &c in line {
            match c {
                b'"' => quoted = !quoted,
                b';' if !quoted => break,
                b'{' if !quoted => open.push(i + 1),
                b'}' if !quoted => {
                    let Some(_) = open.pop() else {
                        return Err(Error::at_line(path, i + 1, "FBX: a `}` that closes no block"));
                    };
                }
                _ => {}
            }
        }
    }
    match open.last() {
        Some(&line) => Err(Error::at_line(
            path,
            bytes.split(|&c| c == b'\n').count(),
            format!("FBX: the file ends inside the block opened at line {line}: expected `}}` (cut short?)"),
        )),
        None => Ok(()),
    }
}

/// A world transform with uniform scale.
#[derive(Clone, Copy)]
struct Similarity {
    p: Vector3<f64>,
    r: UnitQuaternion<f64>,
    s: f64,
}

/// A 3×4 affine matrix as a rotation, uniform scale (the cube root of the determinant) and translation.
fn similarity(m: &ufbx::Matrix) -> Similarity {
    let basis = nalgebra::Matrix3::new(m.m00, m.m01, m.m02, m.m10, m.m11, m.m12, m.m20, m.m21, m.m22);
    let det = basis.determinant();
    let s = det.signum() * det.abs().cbrt();
    let r = if s.abs() > 1e-12 { crate::read::rotation_of(&(basis / s)) } else { UnitQuaternion::identity() };
    Similarity { p: Vector3::new(m.m03, m.m13, m.m23), r, s }
}

fn v3(v: ufbx::Vec3) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

fn q(v: ufbx::Quat) -> UnitQuaternion<f64> {
    let q = Quaternion::new(v.w, v.x, v.y, v.z);
    if q.norm() > 1e-12 { UnitQuaternion::new_normalize(q) } else { UnitQuaternion::identity() }
}

/// The skeleton's nodes: the joints (skeleton nodes, depth first from the root, children in file order),
/// each joint's parent joint, and which nodes are joints or above one (`needed`, by node index).
struct Bones {
    joint_nodes: Vec<usize>,
    parents: Vec<Option<usize>>,
    needed: Vec<bool>,
}

fn bones(scene: &ufbx::Scene) -> Bones {
    let nodes: &[ufbx::Ref<ufbx::Node>] = &scene.nodes;
    let index_of = |n: &ufbx::Node| n.element.typed_id as usize;
    let mut joint_nodes: Vec<usize> = Vec::new();
    let mut stack_nodes = vec![index_of(&scene.root_node)];
    while let Some(n) = stack_nodes.pop() {
        let node = &nodes[n];
        if node.bone.is_some() {
            joint_nodes.push(n);
        }
        for c in node.children.iter().rev() {
            stack_nodes.push(index_of(c));
        }
    }
    let mut joint_of = vec![None; nodes.len()];
    for (j, &n) in joint_nodes.iter().enumerate() {
        joint_of[n] = Some(j);
    }
    let parent_of = |n: usize| nodes[n].parent.as_ref().map(|p| index_of(p));
    let parents: Vec<Option<usize>> = joint_nodes
        .iter()
        .map(|&n| {
            let mut at = parent_of(n);
            while let Some(p) = at {
                if let Some(j) = joint_of[p] {
                    return Some(j);
                }
                at = parent_of(p);
            }
            None
        })
        .collect();
    let mut needed = vec![false; nodes.len()];
    for &n in &joint_nodes {
        let mut at = Some(n);
        while let Some(a) = at {
            if needed[a] {
                break;
            }
            needed[a] = true;
            at = parent_of(a);
        }
    }
    Bones { joint_nodes, parents, needed }
}

/// How many of a stack's curves move the skeleton: curves of `Lcl Translation`, `Lcl Rotation` or `Lcl
/// Scaling` of a node that is a joint or above one, whose keys do not all hold one value.
fn moving_curves(stack: &ufbx::AnimStack, needed: &[bool]) -> usize {
    let mut count = 0;
    for layer in stack.layers.iter() {
        for prop in layer.anim_props.iter() {
            let e: &ufbx::Element = &prop.element;
            let on_skeleton = e.type_ == ufbx::ElementType::Node
                && needed.get(e.typed_id as usize).copied().unwrap_or(false);
            let name: &str = &prop.prop_name;
            if !on_skeleton || !matches!(name, "Lcl Translation" | "Lcl Rotation" | "Lcl Scaling") {
                continue;
            }
            for curve in prop.anim_value.curves.iter().flatten() {
                // ufbx's bounds of the keys' values; a curve of one key, or of keys at one value, holds still
                if curve.keyframes.len() > 1 && curve.max_value - curve.min_value > 1e-6 {
                    count += 1;
                }
            }
        }
    }
    count
}

/// The stack a read uses, by index, and why: the one named `take`, else the first stack whose curves move
/// the skeleton, else the first. Mixamo's downloads hold `Take 001` (the character holding still) before
/// `mixamo.com` (the motion): the first stack alone gave a user converting one a rest pose, where
/// Blender's import shows the motion (issue 25: `mixamorig:LeftHand` 1.62 m off at 0 s).
fn pick_stack(
    path: &Path,
    scene: &ufbx::Scene,
    needed: &[bool],
    take: Option<&str>,
) -> Result<Option<(usize, String)>> {
    let names: Vec<String> = scene.anim_stacks.iter().map(|s| stack_name(s)).collect();
    if let Some(w) = take {
        let Some(i) = names.iter().position(|n| n == w) else {
            return Err(Error::Unsupported {
                file: path.to_path_buf(),
                message: format!(
                    "no take named {w:?}: the file has {}",
                    if names.is_empty() { "no animation stack".to_string() } else { names.join(", ") }
                ),
            });
        };
        return Ok(Some((i, "named by --take".to_string())));
    }
    if names.is_empty() {
        return Ok(None);
    }
    if names.len() == 1 {
        return Ok(Some((0, "the only animation stack".to_string())));
    }
    let moving: Vec<usize> = scene.anim_stacks.iter().map(|s| moving_curves(s, needed)).collect();
    let still = |upto: usize| -> String {
        (0..upto).map(|i| format!("{} holds still", names[i])).collect::<Vec<_>>().join(", ")
    };
    Ok(Some(match moving.iter().position(|&m| m > 0) {
        Some(0) => (0, format!("the first animation stack, and it moves: {} moving curves", moving[0])),
        Some(i) => (
            i,
            format!(
                "the first animation stack that moves the skeleton: {} moving curves; {}",
                moving[i],
                still(i)
            ),
        ),
        None => (0, "the first animation stack (none moves the skeleton)".to_string()),
    }))
}

/// The animation stack a read with `take` uses (see [`read`]) and why, for `mocapseg inspect`; `None` for
/// a file without one.
pub fn take_read(path: &Path, bytes: &[u8], take: Option<&str>) -> Result<Option<(String, String)>> {
    let scene = load(path, bytes)?;
    let b = bones(&scene);
    Ok(pick_stack(path, &scene, &b.needed, take)?.map(|(i, why)| (stack_name(&scene.anim_stacks[i]), why)))
}

/// Reads an FBX file's animation stack into a Take: the one named `take`, else the first that moves the
/// skeleton (see the module documentation).
pub fn read(path: &Path, bytes: &[u8], take: Option<&str>) -> Result<Take> {
    let scene = load(path, bytes)?;
    let nodes: &[ufbx::Ref<ufbx::Node>] = &scene.nodes;
    let Bones { joint_nodes, parents, needed } = bones(&scene);
    if joint_nodes.is_empty() {
        return Err(Error::Unsupported {
            file: path.to_path_buf(),
            message: "no skeleton (no LimbNode): nothing to read as a take".into(),
        });
    }
    let stack = pick_stack(path, &scene, &needed, take)?.map(|(i, _)| &scene.anim_stacks[i]);
    let index_of = |n: &ufbx::Node| n.element.typed_id as usize;
    let parent_of = |n: usize| nodes[n].parent.as_ref().map(|p| index_of(p));
    let mut posed: Vec<usize> = (0..nodes.len()).filter(|&n| needed[n]).collect();
    posed.sort_by_key(|&n| nodes[n].node_depth);

    let settings = &scene.settings;
    let rate = settings.frames_per_second;
    if !(rate.is_finite() && rate > 0.0) {
        return Err(Error::Parse {
            file: path.to_path_buf(),
            place: Place::Whole,
            message: format!("FBX GlobalSettings: expected a positive frame rate, found {rate}"),
        });
    }
    let (t0, t1) = stack.map_or((0.0, 0.0), |s| (s.time_begin, s.time_end));
    let span = ((t1 - t0) * rate).round();
    let keys: usize = scene.anim_curves.iter().map(|c| c.keyframes.len()).sum();
    if !span.is_finite() || span < 0.0 || span > 100.0 * keys as f64 + 100_000.0 {
        return Err(Error::Limit {
            file: path.to_path_buf(),
            place: Place::Whole,
            message: format!(
                "FBX take from {t0} s to {t1} s at {rate} Hz: {span} frames from {keys} keys, expected at most 100 per key"
            ),
        });
    }
    let frames = span as usize + 1;
    let samples = frames as u64 * joint_nodes.len() as u64;
    if samples > super::sample_limit(bytes.len()) {
        return Err(Error::Limit {
            file: path.to_path_buf(),
            place: Place::Whole,
            message: format!(
                "FBX take of {frames} frames × {} joints: expected at most {} samples for a file of {} bytes",
                joint_nodes.len(),
                super::sample_limit(bytes.len()),
                bytes.len()
            ),
        });
    }
    let mut warnings = Vec::new();
    let mut nonuniform: Vec<usize> = Vec::new();
    let world_of = |local: &dyn Fn(usize) -> ufbx::Transform, nonuniform: &mut Vec<usize>| {
        let mut world: Vec<Option<Similarity>> = vec![None; nodes.len()];
        for &n in &posed {
            let t = local(n);
            let s = v3(t.scale);
            if s.max() - s.min() > 1e-4 * s.abs().max() && !nonuniform.contains(&n) {
                nonuniform.push(n);
            }
            let product = s.x * s.y * s.z;
            let scale = product.signum() * product.abs().cbrt();
            let base = parent_of(n).and_then(|p| world[p]).unwrap_or(Similarity {
                p: Vector3::zeros(),
                r: UnitQuaternion::identity(),
                s: 1.0,
            });
            world[n] = Some(Similarity {
                p: base.p + base.r * (v3(t.translation) * base.s),
                r: base.r * q(t.rotation),
                s: base.s * scale,
            });
        }
        world
    };
    let locals = |world: &[Option<Similarity>]| -> Vec<(Vector3<f64>, UnitQuaternion<f64>)> {
        joint_nodes
            .iter()
            .zip(&parents)
            .map(|(&n, p)| {
                let w = world[n].expect("posed");
                match p {
                    None => (w.p, w.r),
                    Some(p) => {
                        let pw = world[joint_nodes[*p]].expect("posed");
                        (pw.r.inverse() * (w.p - pw.p), pw.r.inverse() * w.r)
                    }
                }
            })
            .collect()
    };
    // The rest pose: the bind pose where every joint has one (bone-to-world matrices, converted to the
    // Take's space by ufbx), else the nodes' own transforms.
    let bind: Option<Vec<Option<Similarity>>> = joint_nodes
        .iter()
        .map(|&n| {
            let node = &nodes[n];
            let pose = node.bind_pose.as_ref()?;
            ufbx::get_bone_pose(pose, node).map(|b| (n, similarity(&b.bone_to_world)))
        })
        .collect::<Option<Vec<_>>>()
        .map(|poses| {
            let mut world = vec![None; nodes.len()];
            for (n, w) in poses {
                world[n] = Some(w);
            }
            world
        });
    let rest = match &bind {
        Some(world) => locals(world),
        None => locals(&world_of(&|n| nodes[n].local_transform, &mut nonuniform)),
    };
    let nj = joint_nodes.len();
    let mut translations = Vec::with_capacity(frames * nj);
    let mut rotations = Vec::with_capacity(frames * nj);
    for f in 0..frames {
        let t = t0 + f as f64 / rate;
        let world = match stack {
            Some(s) => world_of(
                &|n| {
                    if nodes[n].is_root {
                        nodes[n].local_transform
                    } else {
                        ufbx::evaluate_transform(&s.anim, &nodes[n], t)
                    }
                },
                &mut nonuniform,
            ),
            None => world_of(&|n| nodes[n].local_transform, &mut nonuniform),
        };
        for (p, r) in locals(&world) {
            translations.push(p);
            rotations.push(r);
        }
    }
    if stack.is_none() {
        warnings.push("no animation stack: the rest pose as one frame".to_string());
    }
    if !nonuniform.is_empty() {
        let names: Vec<String> = nonuniform
            .iter()
            .take(5)
            .map(|&n| match &*nodes[n].element.name {
                "" if nodes[n].is_root => "the scene's root".to_string(),
                "" => "a node without a name".to_string(),
                name => name.to_string(),
            })
            .collect();
        warnings.push(format!(
            "{} node(s) with a non-uniform scale ({}): replaced by its geometric mean, so positions below them are approximate",
            nonuniform.len(),
            names.join(", ")
        ));
    }
    let joints: Vec<Joint> = joint_nodes
        .iter()
        .enumerate()
        .map(|(j, &n)| Joint {
            name: nodes[n].element.name.to_string(),
            parent: parents[j],
            offset: rest[j].0,
            channels: Vec::new(),
            end_sites: Vec::new(),
        })
        .collect();
    let unit_m = settings.original_unit_meters;
    let unit = match unit_m {
        u if (u - 0.01).abs() < 1e-9 => "cm".to_string(),
        u if (u - 1.0).abs() < 1e-9 => "m".to_string(),
        u if (u - 0.001).abs() < 1e-12 => "mm".to_string(),
        u if (u - 0.0254).abs() < 1e-9 => "in".to_string(),
        u => format!("{u} m"),
    };
    let up_axis = match settings.original_axis_up {
        ufbx::CoordinateAxis::PositiveZ | ufbx::CoordinateAxis::NegativeZ => UpAxis::Z,
        _ => UpAxis::Y,
    };
    let first_frame = (t0 * rate).round() as i64;
    let software = {
        let s: &str = &scene.metadata.creator;
        (!s.is_empty()).then(|| s.to_string())
    };
    let source = Source {
        format: Format::Fbx,
        file_name: path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(),
        unit,
        metres_per_unit: if unit_m.is_finite() && unit_m > 0.0 { unit_m } else { 1.0 },
        unit_origin: "file".into(),
        up_axis,
        frame_rate: rate,
        first_frame,
        processor: None,
        software,
        storage: None,
        point_scale: None,
    };
    Ok(Take {
        frame_rate: rate,
        frames,
        first_frame,
        skeleton: Some(Skeleton { joints, translations, rotations }),
        markers: None,
        events: Vec::new(),
        analog: None,
        source,
        parameters: Vec::new(),
        warnings,
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn sniffs_binary_and_ascii_fbx() {
        assert!(super::sniff(b"Kaydara FBX Binary  \0\x1a\0"));
        assert!(super::sniff(b"; FBX 7.5.0 project file\n"));
        assert!(!super::sniff(b"HIERARCHY\nROOT Hips"));
    }
}
