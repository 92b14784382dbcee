//! Acclaim ASF/AMC reader (the native format of CMU and HDM05): an `.asf` skeleton and an `.amc` motion in,
//! a [`Take`] with a [`Skeleton`] out.
//!
//! The ASF gives `:units` (`length`, `angle`, `mass`), the `:root` (`order` of its AMC values, `axis`
//! rotation order, rest `position` and `orientation`), per bone its `direction` (a unit vector in the global
//! frame at rest), `length`, `axis` (the bone's local frame: three angles and their order), `dof` (which of
//! `rx ry rz` the AMC gives, in that order) and `limits` (parsed, not enforced), and the `:hierarchy`. The
//! AMC gives, after `:FULLY-SPECIFIED` / `:DEGREES` (or `:RADIANS`), one block per frame: its number, then
//! one line per bone with dof (`<bone> <values>`), the root's in its `order`.
//!
//! How the Take is filled, as the Acclaim definition and the CMU viewer compute it: a rotation order `XYZ`
//! means `R = Rz * Ry * Rx`; a bone's axis frame is `C = R(axis)`, its motion `M` the rotation of its dof
//! values in the axis order; its world rotation is `W = W_parent * C * M * C^-1` and its end point is its
//! start plus `length * W * direction`. The Take has a joint `root` and one joint per bone, in hierarchy
//! order, placed at the bone's start (its parent's end); every joint's rest frame is the global one, so a
//! joint's local rotation is `C * M * C^-1`, its offset its parent bone's `length * direction`, and a leaf
//! bone's end is an end site `<bone>_end`. The root's translation is its `TX TY TZ` (else `position`), its
//! rotation `R(orientation) * M_root`. Lengths: CMU and HDM05 write `length 0.45`, meaning lengths in
//! inches / 0.45, so a file unit is `0.0254 / length` metres (`unit` is `in/<length>`). Acclaim is +Y up, as the
//! Take is. The AMC states no frame rate: 120 per second (CMU's and HDM05's) is assumed, with a warning;
//! `first_frame` is the first frame's number.
//!
//! What it accepts, because real files do it: comments (`#`) anywhere, CRLF, non-UTF-8 bytes in comments
//! and header lines (HDM05's `#!OML:ASF X:\für Bonn...`), `:version` or `:ASF-version`, bones without `dof`
//! (they follow their parent; the AMC has no line for them), scientific notation, keywords in any case.
//!
//! What it refuses, with the line and what was expected: a bone line with more or fewer values than its dof,
//! an unknown bone in the AMC, a value that is not a finite number, a frame number that is not an integer,
//! a bone line before the first frame number, a bone twice in the hierarchy or missing from it, an
//! unknown dof token; translation dofs (`tx ty tz l`) on bones other than the root are
//! [`Error::Unsupported`]. Counts all come from what is read: nothing is allocated from a header.
//!
//! What it leaves to others: finding the ASF for an AMC given alone ([`crate::read::open`] with
//! [`crate::read::ReadOptions::asf`]), anything past the Take.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Unit, UnitQuaternion, Vector3};

use crate::take::{EndSite, Format, Joint, Skeleton, Source, UpAxis};
use crate::{Error, Result, Take};

/// Frames per second assumed for an AMC (it states none): CMU's and HDM05's rate.
pub const DEFAULT_RATE: f64 = 120.0;

/// What a file's content says it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Asf,
    Amc,
}

/// The first lines that are not comments tell an ASF (`:version`, `:name`, `:units`, `:root`, ...) from an
/// AMC (`:FULLY-SPECIFIED`, `:DEGREES`, or a frame number followed by `root`).
pub fn sniff(bytes: &[u8]) -> Option<Kind> {
    let mut lines = bytes
        .split(|&c| c == b'\n')
        .map(|l| l.trim_ascii())
        .filter(|l| !l.is_empty() && !l.starts_with(b"#"))
        .take(4);
    let first = lines.next()?;
    let lower = first.to_ascii_lowercase();
    let starts = |w: &[u8]| lower.starts_with(w);
    if starts(b":version")
        || starts(b":asf-version")
        || starts(b":name")
        || starts(b":units")
        || starts(b":root")
        || starts(b":bonedata")
        || starts(b":documentation")
    {
        return Some(Kind::Asf);
    }
    if starts(b":fully-specified") || starts(b":degrees") || starts(b":radians") {
        return Some(Kind::Amc);
    }
    if first.iter().all(u8::is_ascii_digit)
        && lines.next().is_some_and(|l| l.to_ascii_lowercase().starts_with(b"root"))
    {
        return Some(Kind::Amc);
    }
    None
}

/// A rotation axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    fn unit(self) -> Unit<Vector3<f64>> {
        match self {
            Axis::X => Vector3::x_axis(),
            Axis::Y => Vector3::y_axis(),
            Axis::Z => Vector3::z_axis(),
        }
    }
    fn index(self) -> usize {
        self as usize
    }
}

/// `R = R_{order[2]} * R_{order[1]} * R_{order[0]}` for angles (radians) indexed by axis.
fn rotation(order: &[Axis; 3], angles: [f64; 3]) -> UnitQuaternion<f64> {
    order.iter().fold(UnitQuaternion::identity(), |r, a| {
        UnitQuaternion::from_axis_angle(&a.unit(), angles[a.index()]) * r
    })
}

/// One value of the AMC: a root translation or a rotation about an axis.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Dof {
    T(Axis),
    R(Axis),
}

/// A bone of the ASF.
#[derive(Debug, Clone)]
struct Bone {
    name: String,
    /// The bone vector at rest, file units: `length * direction`.
    vector: Vector3<f64>,
    /// `C`, the bone's axis frame.
    axis: UnitQuaternion<f64>,
    order: [Axis; 3],
    dof: Vec<Dof>,
    line: usize,
}

/// The skeleton an ASF describes.
#[derive(Debug, Clone)]
pub struct Asf {
    /// Bone 0 is the root (its `vector` zero).
    bones: Vec<Bone>,
    /// Parent bone of each bone, in `order`.
    parent: Vec<Option<usize>>,
    /// Bones in hierarchy order (parents first).
    order: Vec<usize>,
    root_position: Vector3<f64>,
    root_orientation: UnitQuaternion<f64>,
    /// Metres per file length unit.
    metres_per_unit: f64,
    /// The `length` value as written.
    length: f64,
    degrees: bool,
    warnings: Vec<String>,
}

fn lines(bytes: &[u8]) -> impl Iterator<Item = (usize, String)> + '_ {
    bytes.split(|&c| c == b'\n').enumerate().map(|(i, l)| {
        let l = l.strip_suffix(b"\r").unwrap_or(l);
        let l = match l.iter().position(|&c| c == b'#') {
            Some(p) => &l[..p],
            None => l,
        };
        (i + 1, String::from_utf8_lossy(l).trim().to_string())
    })
}

fn number(path: &Path, line: usize, s: &str, what: &str) -> Result<f64> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(Error::at_line(path, line, format!("'{s}': expected {what} (a finite number)"))),
    }
}

fn order_of(path: &Path, line: usize, s: &str) -> Result<[Axis; 3]> {
    let mut out = [Axis::X; 3];
    let b = s.as_bytes();
    let ok = b.len() == 3
        && b.iter().enumerate().all(|(i, c)| {
            out[i] = match c.to_ascii_uppercase() {
                b'X' => Axis::X,
                b'Y' => Axis::Y,
                b'Z' => Axis::Z,
                _ => return false,
            };
            true
        })
        && out[0] != out[1]
        && out[1] != out[2]
        && out[0] != out[2];
    if ok {
        Ok(out)
    } else {
        Err(Error::at_line(path, line, format!("'{s}': expected a rotation order such as XYZ")))
    }
}

fn dof_of(path: &Path, line: usize, s: &str, root: bool) -> Result<Dof> {
    let d = match s.to_ascii_lowercase().as_str() {
        "rx" => Dof::R(Axis::X),
        "ry" => Dof::R(Axis::Y),
        "rz" => Dof::R(Axis::Z),
        "tx" => Dof::T(Axis::X),
        "ty" => Dof::T(Axis::Y),
        "tz" => Dof::T(Axis::Z),
        "l" => {
            return Err(Error::Unsupported {
                file: path.to_path_buf(),
                message: format!("line {line}: the length dof 'l' is not read"),
            });
        }
        _ => {
            return Err(Error::at_line(
                path,
                line,
                format!("'{s}': expected a dof (rx, ry, rz, tx, ty, tz)"),
            ));
        }
    };
    if !root && matches!(d, Dof::T(_)) {
        return Err(Error::Unsupported {
            file: path.to_path_buf(),
            message: format!("line {line}: translation dof '{s}' on a bone other than the root is not read"),
        });
    }
    Ok(d)
}

/// Parses an ASF file.
pub fn parse_asf(path: &Path, bytes: &[u8]) -> Result<Asf> {
    let err = |line: usize, m: String| Error::at_line(path, line, m);
    let mut warnings = Vec::new();
    if bytes
        .split(|&c| c == b'\n')
        .any(|l| l.iter().position(|&c| c == b'#').map_or(l, |p| &l[..p]).utf8_chunks().count() > 1)
    {
        warnings.push("some lines are not UTF-8: invalid bytes read as U+FFFD".into());
    }
    let mut section = String::new();
    let mut length = 1.0;
    let mut degrees = true;
    let mut root = Bone {
        name: "root".into(),
        vector: Vector3::zeros(),
        axis: UnitQuaternion::identity(),
        order: [Axis::X, Axis::Y, Axis::Z],
        dof: Vec::new(),
        line: 0,
    };
    let mut root_position = Vector3::zeros();
    let mut root_orientation = [0.0; 3];
    let mut bones: Vec<Bone> = Vec::new();
    let mut current: Option<(Bone, Vector3<f64>, f64, [f64; 3])> = None;
    let mut in_limits = false;
    let mut children: Vec<(usize, String, Vec<String>)> = Vec::new();
    let mut last_line = 0;
    for (n, l) in lines(bytes) {
        last_line = n;
        if l.is_empty() {
            continue;
        }
        let mut words = l.split_whitespace();
        let key = words.next().unwrap_or("").to_ascii_lowercase();
        let rest: Vec<&str> = words.collect();
        if let Some(s) = key.strip_prefix(':') {
            if current.is_some() {
                return Err(err(n, format!("'{key}' inside a bone: expected 'end' first")));
            }
            section = s.to_string();
            if section == "name" || section == "version" || section == "asf-version" {
                section.clear();
            }
            continue;
        }
        match section.as_str() {
            "units" => match key.as_str() {
                "length" => {
                    length = number(path, n, rest.first().copied().unwrap_or(""), "the length unit")?;
                    if length <= 0.0 {
                        return Err(err(n, format!("length {length}: expected a positive number")));
                    }
                }
                "angle" => {
                    degrees = match rest.first().map(|s| s.to_ascii_lowercase()).as_deref() {
                        Some("deg" | "degree" | "degrees") => true,
                        Some("rad" | "radian" | "radians") => false,
                        _ => return Err(err(n, "expected 'angle deg' or 'angle rad'".into())),
                    }
                }
                _ => {} // mass, and anything else: not needed for motion
            },
            "root" => match key.as_str() {
                "order" => {
                    root.dof = rest.iter().map(|s| dof_of(path, n, s, true)).collect::<Result<_>>()?;
                }
                "axis" => root.order = order_of(path, n, rest.first().copied().unwrap_or(""))?,
                "position" | "orientation" => {
                    if rest.len() != 3 {
                        return Err(err(n, format!("{key}: expected three numbers")));
                    }
                    let v: Vec<f64> = rest.iter().map(|s| number(path, n, s, &key)).collect::<Result<_>>()?;
                    if key == "position" {
                        root_position = Vector3::new(v[0], v[1], v[2]);
                    } else {
                        root_orientation = [v[0], v[1], v[2]];
                    }
                }
                _ => {
                    return Err(err(
                        n,
                        format!("'{key}': expected order, axis, position or orientation in :root"),
                    ));
                }
            },
            "bonedata" => {
                if key == "begin" {
                    if current.is_some() {
                        return Err(err(n, "'begin' inside a bone: expected 'end' first".into()));
                    }
                    let bone = Bone {
                        name: String::new(),
                        vector: Vector3::zeros(),
                        axis: UnitQuaternion::identity(),
                        order: [Axis::X, Axis::Y, Axis::Z],
                        dof: Vec::new(),
                        line: n,
                    };
                    current = Some((bone, Vector3::zeros(), f64::NAN, [0.0; 3]));
                    in_limits = false;
                    continue;
                }
                let Some((bone, direction, len, axis)) = current.as_mut() else {
                    return Err(err(n, format!("'{key}' outside a bone: expected 'begin'")));
                };
                if in_limits && key.starts_with('(') {
                    continue;
                }
                in_limits = false;
                match key.as_str() {
                    "id" | "bodymass" | "cofmass" => {}
                    "name" => bone.name = rest.join(" "),
                    "direction" => {
                        if rest.len() != 3 {
                            return Err(err(n, "direction: expected three numbers".into()));
                        }
                        for (i, s) in rest.iter().enumerate() {
                            direction[i] = number(path, n, s, "a direction component")?;
                        }
                    }
                    "length" => {
                        *len = number(path, n, rest.first().copied().unwrap_or(""), "the bone length")?
                    }
                    "axis" => {
                        if rest.len() != 4 {
                            return Err(err(
                                n,
                                "axis: expected three angles and an order (axis 0 0 20 XYZ)".into(),
                            ));
                        }
                        for (i, s) in rest[..3].iter().enumerate() {
                            axis[i] = number(path, n, s, "an axis angle")?;
                        }
                        bone.order = order_of(path, n, rest[3])?;
                    }
                    "dof" => {
                        bone.dof = rest.iter().map(|s| dof_of(path, n, s, false)).collect::<Result<_>>()?
                    }
                    "limits" => in_limits = true,
                    "end" => {
                        let (mut bone, direction, len, axis) =
                            current.take().unwrap_or_else(|| unreachable!());
                        if bone.name.is_empty() {
                            return Err(err(bone.line, "bone without a name: expected 'name <bone>'".into()));
                        }
                        if len.is_nan() {
                            return Err(err(bone.line, format!("bone {}: expected 'length'", bone.name)));
                        }
                        bone.vector = direction * len;
                        let scale = if degrees { std::f64::consts::PI / 180.0 } else { 1.0 };
                        bone.axis = rotation(&bone.order, axis.map(|a| a * scale));
                        if bones.iter().any(|b| b.name == bone.name) || bone.name == "root" {
                            return Err(err(bone.line, format!("bone {} defined twice", bone.name)));
                        }
                        bones.push(bone);
                    }
                    _ => {
                        return Err(err(
                            n,
                            format!(
                                "'{key}': expected a bone field (name, direction, length, axis, dof, limits, end)"
                            ),
                        ));
                    }
                }
            }
            "hierarchy" => match key.as_str() {
                "begin" | "end" => {}
                _ => children.push((n, key.clone(), rest.iter().map(|s| s.to_ascii_lowercase()).collect())),
            },
            _ => {} // :documentation and unknown sections: free text
        }
    }
    if current.is_some() {
        return Err(err(last_line + 1, "file ends inside a bone: expected 'end'".into()));
    }
    if root.dof.is_empty() {
        return Err(err(last_line + 1, "no ':root' with an 'order': expected the root's AMC values".into()));
    }
    let scale = if degrees { std::f64::consts::PI / 180.0 } else { 1.0 };
    let root_orientation = rotation(&root.order, root_orientation.map(|a| a * scale));
    let mut all = vec![root];
    all.extend(bones);
    let index: HashMap<String, usize> =
        all.iter().enumerate().map(|(i, b)| (b.name.to_ascii_lowercase(), i)).collect();
    let mut parent = vec![None; all.len()];
    let mut has_parent = vec![false; all.len()];
    let mut kids: Vec<Vec<usize>> = vec![Vec::new(); all.len()];
    for (n, p, cs) in &children {
        let Some(&pi) = index.get(p) else { return Err(err(*n, format!("'{p}': not a bone of this file"))) };
        for c in cs {
            let Some(&ci) = index.get(c) else {
                return Err(err(*n, format!("'{c}': not a bone of this file")));
            };
            if ci == 0 || has_parent[ci] {
                return Err(err(
                    *n,
                    format!("'{c}' has a parent already: a bone appears once in the hierarchy"),
                ));
            }
            has_parent[ci] = true;
            parent[ci] = Some(pi);
            kids[pi].push(ci);
        }
    }
    // Hierarchy order: depth first from the root.
    let mut order = Vec::with_capacity(all.len());
    let mut stack = vec![0usize];
    while let Some(b) = stack.pop() {
        order.push(b);
        stack.extend(kids[b].iter().rev());
    }
    if order.len() != all.len() {
        let lost: Vec<&str> =
            (0..all.len()).filter(|i| !order.contains(i)).map(|i| all[i].name.as_str()).collect();
        return Err(err(
            last_line + 1,
            format!("bones not reached from the root in :hierarchy: {}", lost.join(", ")),
        ));
    }
    Ok(Asf {
        bones: all,
        parent,
        order,
        root_position,
        root_orientation,
        metres_per_unit: 0.0254 / length,
        length,
        degrees,
        warnings,
    })
}

/// The motion of an AMC: frame numbers and, per frame, the dof values of every bone (by ASF index).
struct Amc {
    numbers: Vec<i64>,
    /// `values[frame][bone]`: that bone's values, in its dof order.
    values: Vec<Vec<Vec<f64>>>,
    degrees: bool,
    warnings: Vec<String>,
}

fn parse_amc(path: &Path, bytes: &[u8], asf: &Asf) -> Result<Amc> {
    let err = |line: usize, m: String| Error::at_line(path, line, m);
    let index: HashMap<String, usize> =
        asf.bones.iter().enumerate().map(|(i, b)| (b.name.to_ascii_lowercase(), i)).collect();
    let mut degrees = asf.degrees;
    let mut fully = false;
    let mut numbers = Vec::new();
    let mut values: Vec<Vec<Vec<f64>>> = Vec::new();
    let mut warnings = Vec::new();
    let mut missing_frames = 0usize;
    let mut last_line = 0;
    let total_dof = asf.bones.iter().map(|b| b.dof.len() as u64).sum::<u64>().max(1);
    let close =
        |values: &mut Vec<Vec<Vec<f64>>>, missing: &mut usize, fully: bool, line: usize| -> Result<()> {
            let n = values.len();
            if n == 0 {
                return Ok(());
            }
            let absent: Vec<usize> = (0..asf.bones.len())
                .filter(|&b| !asf.bones[b].dof.is_empty() && values[n - 1][b].is_empty())
                .collect();
            if absent.is_empty() {
                return Ok(());
            }
            if fully {
                return Err(err(
                    line,
                    format!(
                        "frame without a line for bone {}: the file says :FULLY-SPECIFIED",
                        asf.bones[absent[0]].name
                    ),
                ));
            }
            *missing += 1;
            for b in absent {
                values[n - 1][b] =
                    if n > 1 { values[n - 2][b].clone() } else { vec![0.0; asf.bones[b].dof.len()] };
            }
            Ok(())
        };
    for (n, l) in lines(bytes) {
        last_line = n;
        if l.is_empty() {
            continue;
        }
        if let Some(k) = l.strip_prefix(':') {
            match k.to_ascii_lowercase().as_str() {
                "fully-specified" => fully = true,
                "degrees" => degrees = true,
                "radians" => degrees = false,
                _ => warnings.push(format!("line {n}: keyword ':{k}' ignored")),
            }
            continue;
        }
        let mut words = l.split_whitespace();
        let first = words.next().unwrap_or("");
        if first.bytes().all(|c| c.is_ascii_digit() || c == b'-') && words.clone().next().is_none() {
            let f =
                first.parse::<i64>().map_err(|_| err(n, format!("'{first}': expected a frame number")))?;
            close(&mut values, &mut missing_frames, fully, n)?;
            // Every frame holds every dof value, and each needs two bytes of file at least.
            if (values.len() as u64 + 1).saturating_mul(total_dof) > bytes.len() as u64 {
                return Err(Error::limit(
                    path,
                    0,
                    format!(
                        "line {n}: frame {f}: {} frames of {total_dof} values is more than {} bytes can hold",
                        values.len() + 1,
                        bytes.len()
                    ),
                ));
            }
            numbers.push(f);
            values.push(vec![Vec::new(); asf.bones.len()]);
            continue;
        }
        let Some(&b) = index.get(&first.to_ascii_lowercase()) else {
            return Err(err(n, format!("'{first}': expected a frame number or a bone of the ASF")));
        };
        let Some(frame) = values.last_mut() else {
            return Err(err(n, format!("bone '{first}' before the first frame number")));
        };
        let want = asf.bones[b].dof.len();
        let v: Vec<f64> = words.map(|s| number(path, n, s, "a dof value")).collect::<Result<_>>()?;
        if v.len() != want {
            return Err(err(
                n,
                format!("bone '{first}': {} values, its dof in the ASF needs {want}", v.len()),
            ));
        }
        frame[b] = v;
    }
    close(&mut values, &mut missing_frames, fully, last_line + 1)?;
    if missing_frames > 0 {
        warnings.push(format!("{missing_frames} frames leave some bones out: they keep their last values"));
    }
    if let Some(w) = numbers.windows(2).position(|w| w[0].checked_add(1) != Some(w[1])) {
        warnings.push(format!(
            "frame numbers jump from {} to {}: the take is the frames in order at {DEFAULT_RATE} per second",
            numbers[w],
            numbers[w + 1]
        ));
    }
    Ok(Amc { numbers, values, degrees, warnings })
}

/// The rotation of a bone's dof values (in its dof order), composed in its axis order.
fn motion(bone: &Bone, values: &[f64], scale: f64) -> (UnitQuaternion<f64>, Option<Vector3<f64>>) {
    let mut angles = [0.0; 3];
    let mut t: Option<Vector3<f64>> = None;
    for (d, v) in bone.dof.iter().zip(values) {
        match d {
            Dof::R(a) => angles[a.index()] = v * scale,
            Dof::T(a) => t.get_or_insert_with(Vector3::zeros)[a.index()] = *v,
        }
    }
    (rotation(&bone.order, angles), t)
}

/// Builds the Take from a parsed ASF and the AMC's frames (none: the rest pose, one frame).
fn take_of(asf: &Asf, amc: Option<&Amc>, path: &Path) -> Take {
    let mpu = asf.metres_per_unit;
    let m = |v: Vector3<f64>| v * mpu;
    // Joint i of the Take is bone order[i].
    let mut joint_of = vec![0usize; asf.bones.len()];
    for (j, &b) in asf.order.iter().enumerate() {
        joint_of[b] = j;
    }
    let joints: Vec<Joint> = asf
        .order
        .iter()
        .map(|&b| {
            let bone = &asf.bones[b];
            let (parent, offset) = match asf.parent[b] {
                None => (None, m(asf.root_position)),
                Some(p) => (Some(joint_of[p]), m(asf.bones[p].vector)),
            };
            let leaf = !asf.parent.contains(&Some(b));
            let end_sites = if leaf && b != 0 {
                vec![EndSite { name: format!("{}_end", bone.name), offset: m(bone.vector), named: false }]
            } else {
                Vec::new()
            };
            Joint { name: bone.name.clone(), parent, offset, channels: Vec::new(), end_sites }
        })
        .collect();
    let frames = amc.map_or(1, |a| a.values.len());
    let degrees = amc.map_or(asf.degrees, |a| a.degrees);
    let scale = if degrees { std::f64::consts::PI / 180.0 } else { 1.0 };
    let nj = joints.len();
    let mut translations = Vec::with_capacity(frames * nj);
    let mut rotations = Vec::with_capacity(frames * nj);
    for f in 0..frames {
        for (j, &b) in asf.order.iter().enumerate() {
            let bone = &asf.bones[b];
            let values = amc.map_or(&[][..], |a| &a.values[f][b][..]);
            let (mo, t) = if values.is_empty() {
                (UnitQuaternion::identity(), None)
            } else {
                motion(bone, values, scale)
            };
            if b == 0 {
                let base = asf.root_position;
                let t = t.map_or(base, |t| {
                    // Axes the order leaves out keep their rest position.
                    let mut p = base;
                    for d in &bone.dof {
                        if let Dof::T(a) = d {
                            p[a.index()] = t[a.index()];
                        }
                    }
                    p
                });
                translations.push(m(t));
                rotations.push(asf.root_orientation * mo);
            } else {
                translations.push(joints[j].offset);
                rotations.push(bone.axis * mo * bone.axis.inverse());
            }
        }
    }
    let mut warnings = asf.warnings.clone();
    let first_frame = amc.and_then(|a| a.numbers.first().copied()).unwrap_or(1);
    if let Some(a) = amc {
        warnings.extend(a.warnings.iter().cloned());
        warnings.push(format!(
            "the AMC states no frame rate: {DEFAULT_RATE} per second assumed (use --fps to resample)"
        ));
    }
    let unit = format!("in/{}", asf.length);
    Take {
        frame_rate: DEFAULT_RATE,
        frames,
        first_frame,
        skeleton: Some(Skeleton { joints, translations, rotations }),
        markers: None,
        events: Vec::new(),
        analog: None,
        source: Source {
            format: Format::Acclaim,
            file_name: path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(),
            unit,
            metres_per_unit: mpu,
            unit_origin: "file".into(),
            up_axis: UpAxis::Y,
            frame_rate: DEFAULT_RATE,
            first_frame,
            processor: None,
            software: None,
            storage: None,
            point_scale: None,
        },
        parameters: Vec::new(),
        warnings,
    }
}

/// Reads an ASF alone: the skeleton in its rest pose, one frame.
pub fn read_asf(path: &Path, bytes: &[u8]) -> Result<Take> {
    let asf = parse_asf(path, bytes)?;
    Ok(take_of(&asf, None, path))
}

/// Reads an AMC with its ASF (both in memory; each path names its file in messages).
pub fn read_amc(asf_path: &Path, asf_bytes: &[u8], amc_path: &Path, amc_bytes: &[u8]) -> Result<Take> {
    let asf = parse_asf(asf_path, asf_bytes)?;
    let amc = parse_amc(amc_path, amc_bytes, &asf)?;
    if amc.values.is_empty() {
        return Err(Error::at_line(amc_path, 1, "no frame: expected a frame number and its bone lines"));
    }
    Ok(take_of(&asf, Some(&amc), amc_path))
}

/// The ASF beside an AMC: the longest prefix of its name, cut at `_`, that names an `.asf` in the same
/// folder (`cmu_01_01.amc` → `cmu_01.asf`, `hdm05_bd_squat1Reps_001_120.amc` → `hdm05_bd.asf`), else the
/// folder's only `.asf`.
pub fn asf_beside(amc: &Path) -> Option<std::path::PathBuf> {
    let dir = amc.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let stem = amc.file_stem()?.to_string_lossy().into_owned();
    let parts: Vec<&str> = stem.split('_').collect();
    for k in (1..=parts.len()).rev() {
        for ext in ["asf", "ASF"] {
            let p = dir.join(format!("{}.{ext}", parts[..k].join("_")));
            if p.is_file() {
                return Some(p);
            }
        }
    }
    let mut asfs = std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("asf")));
    let one = asfs.next()?;
    asfs.next().is_none().then_some(one)
}

#[cfg(test)]
mod tests {
    use super::*;

    const ASF: &str = ":version 1.10\n:units\n  length 0.45\n  angle deg\n:root\n  order TX TY TZ RX RY RZ\n  axis XYZ\n  position 0 0 0\n  orientation 0 0 0\n:bonedata\n begin\n  id 1\n  name a\n  direction 0 1 0\n  length 2\n  axis 0 0 90 XYZ\n  dof rx\n  limits (-10 10)\n end\n begin\n  name b\n  direction 1 0 0\n  length 1\n  axis 0 0 0 XYZ\n end\n:hierarchy\n begin\n  root a\n  a b\n end\n";

    #[test]
    fn forward_kinematics_follow_the_axis_frame() {
        let amc = ":FULLY-SPECIFIED\r\n:DEGREES\r\n1\r\nroot 1 2 3 0 0 0\r\na 90\r\n2\r\nroot 0 0 0 0 90 0\r\na 0\r\n";
        let t = read_amc(Path::new("s.asf"), ASF.as_bytes(), Path::new("s_1.amc"), amc.as_bytes()).unwrap();
        let sk = t.skeleton.as_ref().unwrap();
        assert_eq!(sk.joints.iter().map(|j| j.name.as_str()).collect::<Vec<_>>(), ["root", "a", "b"]);
        let u = 0.0254 / 0.45;
        // Frame 0: a's axis frame C = Rz(90°) maps local X to global Y, so its rx of 90° turns it about global
        // Y. b's start is a's end, (0, 2, 0) from the root (a points along Y, which that turn leaves); b's end
        // is (1, 0, 0) turned 90° about Y: (0, 0, -1).
        let p = sk.world_positions(0);
        let root = nalgebra::Point3::new(1.0, 2.0, 3.0) * u;
        assert!((p[2] - (root + Vector3::new(0.0, 2.0, 0.0) * u)).norm() < 1e-12);
        let w = sk.world_at(0);
        let end = w[2].1 + w[2].0 * sk.joints[2].end_sites[0].offset;
        assert!((end - (p[2] + Vector3::new(0.0, 0.0, -1.0) * u)).norm() < 1e-12, "{end:?}");
        // Frame 1: the root turns 90° about Y: a still points up, b's end along -Z.
        let w = sk.world_at(1);
        let end = w[2].1 + w[2].0 * sk.joints[2].end_sites[0].offset;
        assert!((end - (w[2].1 + Vector3::new(0.0, 0.0, -1.0) * u)).norm() < 1e-12, "{end:?}");
        assert_eq!((t.frames, t.first_frame, t.source.format), (2, 1, Format::Acclaim));
    }

    #[test]
    fn refuses_with_the_line() {
        let asf = Path::new("s.asf");
        let cases = [
            ("1\nroot 0 0 0 0 0 0\na 1 2\n", "line 3", "needs 1"),
            ("1\nroot 0 0 0 0 0 0\nzz 1\n", "line 3", "bone of the ASF"),
            ("a 1\n", "line 1", "before the first frame"),
            ("1\nroot 0 0 0 0 0 nan\na 1\n", "line 2", "finite"),
            (":FULLY-SPECIFIED\n1\nroot 0 0 0 0 0 0\n2\n", "line 4", "FULLY-SPECIFIED"),
        ];
        for (amc, line, what) in cases {
            let e =
                read_amc(asf, ASF.as_bytes(), Path::new("m.amc"), amc.as_bytes()).unwrap_err().to_string();
            assert!(e.starts_with("m.amc: ") && e.contains(line) && e.contains(what), "{e}");
        }
        let bad = ASF.replace("axis 0 0 90 XYZ", "axis 0 0 90 XXZ");
        let e = read_asf(asf, bad.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("line 16") && e.contains("rotation order"), "{e}");
        let bad = ASF.replace("  a b\n", "");
        let e = read_asf(asf, bad.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("not reached") && e.contains('b'), "{e}");
        let bad = ASF.replace("dof rx", "dof tx");
        assert!(matches!(read_asf(asf, bad.as_bytes()), Err(Error::Unsupported { .. })));
    }

    #[test]
    fn sniffs_both_files() {
        assert_eq!(sniff(ASF.as_bytes()), Some(Kind::Asf));
        assert_eq!(sniff(b"# c\n:FULLY-SPECIFIED\n:DEGREES\n1\n"), Some(Kind::Amc));
        assert_eq!(sniff(b"1\nroot 0 0 0 0 0 0\n"), Some(Kind::Amc));
        assert_eq!(sniff(b"HIERARCHY\n"), None);
    }
}
