//! BVH (Biovision Hierarchy) reader: a `.bvh` file's bytes in, a [`Take`] with a [`Skeleton`] out.
//!
//! What it accepts, because real files do it: any channel order per joint; any subset of the six channel
//! kinds on any joint (Bandai files put 6 channels on every joint); `End Site` and the `End <name>`
//! variant; leaf `JOINT`s without end sites; tabs, CRLF, lone CR and mixed line endings; trailing spaces;
//! a UTF-8 byte-order mark; scientific notation, `-0`, `.5`; `Frames:`/`Frame Time:` with or without
//! spaces around the colon; keywords and channel names in any letter case; a `{` on the line of its
//! `ROOT`/`JOINT`/`End`.
//!
//! What it refuses, with the line and what was expected: a motion row with too few or too many values
//! (never realigned), NaN or infinite values, a second `ROOT` or `HIERARCHY` (one skeleton per file), a file
//! that ends before `Frames:` rows, a `Frame Time` that is not a positive finite number, unbalanced braces,
//! unknown keywords, a joint without `OFFSET`, a channel kind twice on one joint. A `Frames:` count that the
//! rest of the file cannot hold (a row of `c` values needs at least `2c - 1` bytes plus a line end) is a
//! [`Error::Limit`] checked before anything is allocated, and so is a take whose `frames * joints` would
//! exceed four samples per byte of file.
//!
//! What it keeps going with, noted in [`Take::warnings`]: joint names that are not UTF-8 (invalid bytes
//! become U+FFFD), duplicate joint names (kept as they are: BVH addresses joints by position, not name;
//! a writer that needs unique names must make them so), and content after the declared frames (ignored:
//! `Frames:` is what the file promises, and a longer tail is more often an editing slip than data).
//!
//! How the Take is filled: joints in file order (pre-order, so topological); offsets and position channels
//! scaled to metres; `channels` as in the file; per frame, a joint's local translation is its offset with
//! the components its position channels give replaced, and its local rotation is the product of its
//! rotation channels in file order (for `Zrotation Xrotation Yrotation`, `R = Rz * Rx * Ry`, intrinsic,
//! acting on column vectors, angles in degrees). `frame_rate = 1 / Frame Time` exactly, so a writer gets
//! the frame time back by inverting it. `first_frame` is 1. BVH is right-handed and +Y up, as the Take is:
//! only the unit scales.
//!
//! The unit: BVH does not state one. [`ReadOptions::bvh_unit`] names it (`m`, `cm`, `mm`, `in`, `cmu`, or a
//! number of metres per unit; `unit_origin` "option"), else it is guessed from the skeleton's **span**: the
//! longest path between two points of the skeleton (joints and end sites) walked along its bones, the sum
//! of offset lengths on that path. The span does not depend on the pose (Bandai rest poses lie on their
//! side). A person spans about 2-2.6 m (foot to hand, hand to hand); the guess picks the unit that makes the
//! span closest to 2.4 m, the boundaries being the geometric means between units:
//!
//! | span in file units | unit | figures in the 14 test files |
//! | --- | --- | --- |
//! | below 10 | `m` | |
//! | 10 to 63 | `cmu`: CMU/ASF units, 0.0254/0.45 m (the ASF `length 0.45`: 1/0.45 inch) | CMU MB/bvh11/Xia: 39.2-41.6 |
//! | 63 to 150 | `in` | PyMO Meredith: 93.8 |
//! | 150 to 760 | `cm` | Mixamo 258-357, Bandai 197-207, MocapBank 240, ACCAD 211, CMU Daz 236 |
//! | 760 and above | `mm` | |
//!
//! A skeleton with a zero span (a lone joint) gets `cm` with `unit_origin` "default".
//!
//! Speed: a motion value is parsed on a fast path that is exact (Clinger's case) and composed into a
//! quaternion from a table of half-angle sines; a take of at least 100,000 values is parsed in one piece
//! per rayon thread, cut at line ends, each row into its own frame, when the rows are plain (otherwise
//! the serial pass reads them, for its messages): the same take bit for bit either way.
//!
//! What it leaves to others: the format sniffing ([`crate::read::read_bytes`]), anything past the Take.

use std::path::Path;

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::read::ReadOptions;
use crate::take::{Channel, EndSite, Format, Joint, Skeleton, Source, UpAxis};
use crate::{Error, Result, Take};

/// Metres per CMU/ASF length unit: the ASF files say `length 0.45`, meaning lengths are inches / 0.45.
pub const CMU_METRES_PER_UNIT: f64 = 0.0254 / 0.45;

/// Most take samples (`frames * joints`) per byte of file before a header counts as absurd.
const SAMPLES_PER_BYTE: u64 = 4;

/// Reads a BVH file already in memory. `path` names it in messages.
pub fn read(path: &Path, bytes: &[u8], options: &ReadOptions) -> Result<Take> {
    let mut p = Parser::new(path, bytes);
    let hierarchy = p.hierarchy()?;
    let header = p.motion_header(&hierarchy)?;
    let (unit, metres_per_unit, unit_origin) = decide_unit(&hierarchy, options)?;
    let skeleton = p.motion(&hierarchy, &header, metres_per_unit)?;
    let mut warnings = hierarchy.warnings;
    warnings.extend(p.trailing(header.frames));
    let frame_rate = 1.0 / header.frame_time;
    Ok(Take {
        frame_rate,
        frames: header.frames,
        first_frame: 1,
        skeleton: Some(skeleton),
        markers: None,
        events: Vec::new(),
        analog: None,
        source: Source {
            format: Format::Bvh,
            file_name: path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(),
            unit,
            metres_per_unit,
            unit_origin,
            up_axis: UpAxis::Y,
            frame_rate,
            first_frame: 1,
            processor: None,
            software: None,
            storage: None,
            point_scale: None,
        },
        parameters: Vec::new(),
        warnings,
    })
}

/// Metres per unit for a unit name the user may give: `m`, `cm`, `mm`, `in`, `cmu`, or a positive number.
pub fn metres_per_unit(unit: &str) -> Option<f64> {
    match unit.trim().to_ascii_lowercase().as_str() {
        "m" => Some(1.0),
        "cm" => Some(0.01),
        "mm" => Some(0.001),
        "in" | "inch" => Some(0.0254),
        "cmu" => Some(CMU_METRES_PER_UNIT),
        other => other.parse::<f64>().ok().filter(|v| v.is_finite() && *v > 0.0),
    }
}

/// The span used by the unit guess: the longest bone path between two points of the skeleton, in file
/// units (see the module docs).
pub fn span(offsets: &[(Option<usize>, Vector3<f64>)]) -> f64 {
    // Nodes are in pre-order, so walking backwards sees every child before its parent.
    let mut deepest = vec![0.0f64; offsets.len()];
    let mut best: f64 = 0.0;
    for i in (0..offsets.len()).rev() {
        if let Some(p) = offsets[i].0 {
            let reach = deepest[i] + offsets[i].1.norm();
            if let Some(d) = deepest.get_mut(p) {
                best = best.max(*d + reach);
                *d = d.max(reach);
            }
        }
    }
    best.max(deepest.first().copied().unwrap_or(0.0))
}

fn decide_unit(h: &Hierarchy, options: &ReadOptions) -> Result<(String, f64, String)> {
    if let Some(u) = &options.bvh_unit {
        let m = metres_per_unit(u).ok_or_else(|| {
            Error::Invalid(format!(
                "unknown BVH unit '{u}': expected m, cm, mm, in, cmu or a number of metres per unit"
            ))
        })?;
        return Ok((u.trim().to_string(), m, "option".into()));
    }
    let mut nodes: Vec<(Option<usize>, Vector3<f64>)> = Vec::new();
    let mut node_of_joint = Vec::with_capacity(h.joints.len());
    for j in &h.joints {
        let parent = j.parent.and_then(|p| node_of_joint.get(p).copied());
        node_of_joint.push(nodes.len());
        nodes.push((parent, j.offset));
        // End sites come right after their joint; pre-order is kept because span() only needs children
        // after parents.
        let me = nodes.len() - 1;
        for e in &j.end_sites {
            nodes.push((Some(me), e.offset));
        }
    }
    let s = span(&nodes);
    let (unit, m) = guess_unit(s);
    let origin = if s > 0.0 && s.is_finite() { "guess" } else { "default" };
    Ok((unit.into(), m, origin.into()))
}

/// The unit a skeleton of this span (file units) is most likely in; see the table in the module docs.
pub fn guess_unit(span: f64) -> (&'static str, f64) {
    if span.is_nan() || span <= 0.0 || span.is_infinite() {
        ("cm", 0.01)
    } else if span < 10.0 {
        ("m", 1.0)
    } else if span < 63.0 {
        ("cmu", CMU_METRES_PER_UNIT)
    } else if span < 150.0 {
        ("in", 0.0254)
    } else if span < 760.0 {
        ("cm", 0.01)
    } else {
        ("mm", 0.001)
    }
}

/// The skeleton as the file declares it, in file units.
struct Hierarchy {
    joints: Vec<Joint>,
    /// Total values per motion row.
    channels: usize,
    warnings: Vec<String>,
}

struct Header {
    frames: usize,
    frame_time: f64,
}

/// How a motion row becomes joint samples.
struct Conv {
    /// Per joint, in joint order.
    plan: Vec<JointPlan>,
    /// The rotation channels' places in a row.
    rot_at: Vec<usize>,
    channels: usize,
    mpu: f64,
    joints: usize,
}

/// The take's size from which motion rows are parsed on several threads (values: frames × channels).
/// Below it, the threads cost more than they save: about 100,000 values take a few milliseconds.
const PARALLEL_VALUES: usize = 100_000;

/// One motion row as parsed, and the buffers that turn it into joint samples.
struct RowScratch {
    /// Each value as an exact mantissa, and the power of ten that divides it.
    row: Vec<f64>,
    pows: Vec<u8>,
    /// Half-angle sines and cosines for the whole row in one branch-free loop of their own (from the
    /// table: fewer operations than the full kernel), then composed per joint.
    angles: Vec<f64>,
    sines: Vec<f64>,
    cosines: Vec<f64>,
    table: HalfAngles,
}

impl RowScratch {
    fn new(conv: &Conv) -> Self {
        RowScratch {
            row: vec![0.0; conv.channels],
            pows: vec![0; conv.channels],
            angles: vec![0.0; conv.rot_at.len()],
            sines: vec![0.0; conv.rot_at.len()],
            cosines: vec![0.0; conv.rot_at.len()],
            table: HalfAngles::new(),
        }
    }

    /// Writes the joint samples of the row last parsed into `self.row` into `translations` and
    /// `rotations`, one per joint.
    #[inline]
    fn convert(
        &mut self,
        conv: &Conv,
        translations: &mut [Vector3<f64>],
        rotations: &mut [UnitQuaternion<f64>],
    ) {
        let RowScratch { row, pows, angles, sines, cosines, table } = self;
        let value = |k: usize| -> (f64, usize) {
            (row.get(k).copied().unwrap_or(0.0), pows.get(k).map_or(0, |&p| p as usize))
        };
        for (a, &k) in angles.iter_mut().zip(&conv.rot_at) {
            // An angle only feeds a sine and a cosine: the reciprocal power of ten (a product, not a
            // division; within an ulp of the exact quotient) is plenty.
            let (m, p) = value(k);
            let v = m * RECIP10[p.min(RECIP10.len() - 1)];
            *a = if v.abs() > 2.0e9 { v % 720.0 } else { v };
        }
        for ((a, s), c) in angles.iter().zip(sines.iter_mut()).zip(cosines.iter_mut()) {
            (*s, *c) = table.sin_cos(*a);
        }
        for ((p, t_out), r_out) in conv.plan.iter().zip(translations).zip(rotations) {
            let mut t = p.offset;
            for &(k, a) in &p.positions {
                // Positions are exact: the correctly rounded quotient, then the unit.
                let (m, p) = value(k);
                t[a] = m / POW10.get(p).copied().unwrap_or(1.0) * conv.mpu;
            }
            let half = |i: usize| {
                let i = p.first_angle + i;
                (cosines.get(i).copied().unwrap_or(1.0), sines.get(i).copied().unwrap_or(0.0))
            };
            let q = match *p.axes.as_slice() {
                // Three rotations, nearly every joint of every file: the first axis quaternion as it
                // is, then two products, no branch on the angles.
                [a, b, c] => {
                    let (c0, s0) = half(0);
                    let mut q = [c0, 0.0, 0.0, 0.0];
                    if let Some(v) = q.get_mut(a + 1) {
                        *v = s0;
                    }
                    let (c1, s1) = half(1);
                    let q = mul_axis(q, b, c1, s1);
                    let (c2, s2) = half(2);
                    mul_axis(q, c, c2, s2)
                }
                _ => {
                    // w, x, y, z
                    let mut q = [1.0f64, 0.0, 0.0, 0.0];
                    for (i, &a) in p.axes.iter().enumerate() {
                        let (cs, sn) = half(i);
                        // Zero angles are common (fingers, the T-pose frame): skip the product.
                        if sn != 0.0 {
                            q = mul_axis(q, a, cs, sn);
                        }
                    }
                    q
                }
            };
            *t_out = t;
            *r_out = UnitQuaternion::new_unchecked(Quaternion::new(q[0], q[1], q[2], q[3]));
        }
    }
}

/// How one joint's sample is made from a motion row, decided once per file rather than per channel per
/// frame.
struct JointPlan {
    /// Rest offset in metres.
    offset: Vector3<f64>,
    /// Per position channel: its place in the row and the axis (0 = x) it replaces.
    positions: Vec<(usize, usize)>,
    /// The rotation channels' axes (0 = X) in file order. Their angles are consecutive in the row's
    /// angle list, from `first_angle`.
    axes: Vec<usize>,
    first_angle: usize,
}

struct Parser<'a> {
    path: &'a Path,
    b: &'a [u8],
    pos: usize,
    /// 1-based line of `pos`.
    line: usize,
}

#[inline]
fn is_inline_ws(c: u8) -> bool {
    c == b' ' || c == b'\t' || c == 0x0b || c == 0x0c
}

#[inline]
fn is_delim(c: u8) -> bool {
    // One bit test instead of six comparisons: the set is space and 0x09 to 0x0d.
    const SET: u64 = 1 << b' ' | 1 << b'\t' | 1 << b'\n' | 1 << 0x0b | 1 << 0x0c | 1 << b'\r';
    c < 64 && (SET >> c) & 1 == 1
}

fn show(tok: &[u8]) -> String {
    let s = String::from_utf8_lossy(tok);
    if s.chars().count() > 40 { format!("{}...", s.chars().take(40).collect::<String>()) } else { s.into() }
}

fn channel_from(tok: &[u8]) -> Option<Channel> {
    const NAMES: [(&[u8], Channel); 6] = [
        (b"xposition", Channel::Xposition),
        (b"yposition", Channel::Yposition),
        (b"zposition", Channel::Zposition),
        (b"xrotation", Channel::Xrotation),
        (b"yrotation", Channel::Yrotation),
        (b"zrotation", Channel::Zrotation),
    ];
    NAMES.iter().find(|(n, _)| tok.eq_ignore_ascii_case(n)).map(|&(_, c)| c)
}

impl<'a> Parser<'a> {
    fn new(path: &'a Path, bytes: &'a [u8]) -> Self {
        let pos = if bytes.starts_with(&[0xEF, 0xBB, 0xBF]) { 3 } else { 0 };
        Parser { path, b: bytes, pos, line: 1 }
    }

    fn err(&self, line: usize, message: impl Into<String>) -> Error {
        Error::at_line(self.path, line, message)
    }

    #[inline]
    fn skip_inline_ws(&mut self) {
        while let Some(&c) = self.b.get(self.pos) {
            if !is_inline_ws(c) {
                break;
            }
            self.pos += 1;
        }
    }

    #[inline]
    fn at_eol(&self) -> bool {
        matches!(self.b.get(self.pos), None | Some(b'\n') | Some(b'\r'))
    }

    /// Consumes one line ending (`\n`, `\r\n` or a lone `\r`) if there is one.
    #[inline]
    fn eat_eol(&mut self) {
        match self.b.get(self.pos) {
            Some(b'\n') => {
                self.pos += 1;
                self.line += 1;
            }
            Some(b'\r') => {
                self.pos += 1;
                if self.b.get(self.pos) == Some(&b'\n') {
                    self.pos += 1;
                }
                self.line += 1;
            }
            _ => {}
        }
    }

    /// Skips all whitespace, line ends included.
    fn skip_ws(&mut self) {
        loop {
            self.skip_inline_ws();
            if self.pos < self.b.len() && self.at_eol() {
                self.eat_eol();
            } else {
                return;
            }
        }
    }

    /// The next whitespace-delimited token and its line, or None at the end of the file.
    fn token(&mut self) -> Option<(&'a [u8], usize)> {
        self.skip_ws();
        let start = self.pos;
        while self.b.get(self.pos).is_some_and(|&c| !is_delim(c)) {
            self.pos += 1;
        }
        if start == self.pos { None } else { Some((&self.b[start..self.pos], self.line)) }
    }

    /// The tokens left on this line, joined by single spaces, stopping before a `{` token.
    fn rest_of_line(&mut self) -> Vec<u8> {
        let mut out = Vec::new();
        loop {
            self.skip_inline_ws();
            if self.at_eol() {
                return out;
            }
            let start = self.pos;
            while self.b.get(self.pos).is_some_and(|&c| !is_delim(c)) {
                self.pos += 1;
            }
            let tok = &self.b[start..self.pos];
            if tok == b"{" {
                self.pos = start;
                return out;
            }
            if !out.is_empty() {
                out.push(b' ');
            }
            out.extend_from_slice(tok);
        }
    }

    fn expect_token(&mut self, what: &str) -> Result<(&'a [u8], usize)> {
        let line = self.line;
        self.token().ok_or_else(|| self.err(line, format!("file ends where {what} was expected")))
    }

    fn number_token(&mut self, what: &str) -> Result<f64> {
        let (tok, line) = self.expect_token(what)?;
        number(tok).map_err(|m| self.err(line, format!("{m} for {what}")))
    }

    fn hierarchy(&mut self) -> Result<Hierarchy> {
        match self.token() {
            Some((t, _)) if t.eq_ignore_ascii_case(b"HIERARCHY") => {}
            Some((t, line)) => {
                return Err(self.err(
                    line,
                    format!("expected HIERARCHY at the start of a BVH file, found '{}'", show(t)),
                ));
            }
            None => return Err(self.err(self.line, "empty file: expected HIERARCHY")),
        }
        match self.token() {
            Some((t, _)) if t.eq_ignore_ascii_case(b"ROOT") => {}
            Some((t, line)) => {
                return Err(self.err(line, format!("expected ROOT after HIERARCHY, found '{}'", show(t))));
            }
            None => return Err(self.err(self.line, "file ends where ROOT was expected")),
        }
        let mut warnings = Vec::new();
        let mut joints: Vec<Joint> = Vec::new();
        let mut lines: Vec<usize> = Vec::new();
        let mut channels = 0usize;
        // Open blocks: the joint index, or None for an end site, and the line it was opened on.
        let mut stack: Vec<(Option<usize>, usize)> = Vec::new();
        // A joint or end site has been named and waits for its `{`.
        let mut pending = Some(self.joint_header(None, &mut warnings)?);
        let mut pending_end: Option<(EndSite, usize)> = None;
        // Per open block: whether OFFSET / CHANNELS have been seen.
        let mut seen: Vec<(bool, bool)> = Vec::new();
        loop {
            if let Some((joint, line)) = pending.take() {
                self.open_brace(&format!("JOINT '{}'", joint.name))?;
                joints.push(joint);
                lines.push(line);
                stack.push((Some(joints.len() - 1), line));
                seen.push((false, false));
                continue;
            }
            if let Some((end, line)) = pending_end.take() {
                self.open_brace("End Site")?;
                let Some(&(Some(owner), _)) = stack.last() else {
                    return Err(self.err(line, "End Site outside a joint"));
                };
                if let Some(j) = joints.get_mut(owner) {
                    j.end_sites.push(end);
                }
                stack.push((None, line));
                seen.push((false, false));
                continue;
            }
            let Some(&(current, opened)) = stack.last() else { break };
            let Some((tok, line)) = self.token() else {
                let what = match current.and_then(|j| joints.get(j)) {
                    Some(j) => format!("joint '{}'", j.name),
                    None => "an End Site".into(),
                };
                return Err(self.err(
                    self.line,
                    format!("unbalanced braces: the file ends inside {what} opened at line {opened}, expected '}}'"),
                ));
            };
            let kw = tok.to_ascii_uppercase();
            match kw.as_slice() {
                b"OFFSET" => {
                    let o = Vector3::new(
                        self.number_token("OFFSET x")?,
                        self.number_token("OFFSET y")?,
                        self.number_token("OFFSET z")?,
                    );
                    if let Some(s) = seen.last_mut() {
                        if s.0 {
                            return Err(self.err(line, "a second OFFSET in one block"));
                        }
                        s.0 = true;
                    }
                    match current {
                        Some(j) => {
                            if let Some(j) = joints.get_mut(j) {
                                j.offset = o;
                            }
                        }
                        None => {
                            let owner = stack.iter().rev().find_map(|(j, _)| *j);
                            if let Some(e) =
                                owner.and_then(|j| joints.get_mut(j)).and_then(|j| j.end_sites.last_mut())
                            {
                                e.offset = o;
                            }
                        }
                    }
                }
                b"CHANNELS" => {
                    let Some(j) = current else {
                        return Err(self.err(line, "CHANNELS in an End Site: an end site has no channels"));
                    };
                    if let Some(s) = seen.last_mut() {
                        if s.1 {
                            return Err(self.err(line, "a second CHANNELS in one joint"));
                        }
                        s.1 = true;
                    }
                    let (ntok, nline) = self.expect_token("the CHANNELS count")?;
                    let n = std::str::from_utf8(ntok)
                        .ok()
                        .and_then(|s| s.parse::<usize>().ok())
                        .filter(|&n| n <= 6);
                    let Some(n) = n else {
                        return Err(self.err(
                            nline,
                            format!("expected a CHANNELS count from 0 to 6 (each channel kind at most once), found '{}'", show(ntok)),
                        ));
                    };
                    let mut list = Vec::with_capacity(n);
                    for _ in 0..n {
                        let (ctok, cline) = self.expect_token("a channel name")?;
                        let Some(c) = channel_from(ctok) else {
                            return Err(self.err(
                                cline,
                                format!(
                                    "expected a channel name (Xposition, Yposition, Zposition, Xrotation, Yrotation, Zrotation), found '{}' ({} of {n} declared)",
                                    show(ctok),
                                    list.len() + 1
                                ),
                            ));
                        };
                        if list.contains(&c) {
                            return Err(self.err(cline, format!("channel {c:?} twice on one joint")));
                        }
                        list.push(c);
                    }
                    channels += n;
                    if let Some(j) = joints.get_mut(j) {
                        j.channels = list;
                    }
                }
                b"JOINT" => {
                    if current.is_none() {
                        return Err(self.err(line, "JOINT inside an End Site"));
                    }
                    pending = Some(self.joint_header(current, &mut warnings)?);
                }
                b"END" => {
                    let Some(owner) = current else {
                        return Err(self.err(line, "End Site inside an End Site"));
                    };
                    let name = self.rest_of_line();
                    let owner_name = joints.get(owner).map(|j| j.name.clone()).unwrap_or_default();
                    let (name, named) = if name.is_empty() || name.eq_ignore_ascii_case(b"site") {
                        (format!("{owner_name}_end"), false)
                    } else {
                        (self.name_text(&name, line, &mut warnings), true)
                    };
                    pending_end = Some((EndSite { name, offset: Vector3::zeros(), named }, line));
                }
                b"}" => {
                    let has_offset = seen.last().is_some_and(|s| s.0);
                    if !has_offset {
                        let what = match current.and_then(|j| joints.get(j)) {
                            Some(j) => format!("joint '{}'", j.name),
                            None => "End Site".into(),
                        };
                        return Err(self.err(line, format!("{what} (opened at line {opened}) has no OFFSET")));
                    }
                    stack.pop();
                    seen.pop();
                }
                b"ROOT" => {
                    return Err(self.err(
                        line,
                        "a second ROOT inside a joint: expected OFFSET, CHANNELS, JOINT, End or '}'",
                    ));
                }
                b"MOTION" => {
                    return Err(self.err(
                        line,
                        format!("unbalanced braces: MOTION while joint blocks are still open (innermost opened at line {opened}), expected '}}'"),
                    ));
                }
                _ => {
                    return Err(self.err(
                        line,
                        format!(
                            "unknown keyword '{}': expected OFFSET, CHANNELS, JOINT, End or '}}'",
                            show(tok)
                        ),
                    ));
                }
            }
        }
        // Duplicate names: allowed, noted once per name.
        let mut order: Vec<usize> = (0..joints.len()).collect();
        order.sort_by(|&a, &b| joints[a].name.cmp(&joints[b].name).then(a.cmp(&b)));
        let mut i = 0;
        while i < order.len() {
            let mut k = i + 1;
            while k < order.len() && joints[order[k]].name == joints[order[i]].name {
                k += 1;
            }
            if k - i > 1 {
                let at: Vec<String> =
                    order[i..k].iter().map(|&j| lines.get(j).copied().unwrap_or(0).to_string()).collect();
                warnings.push(format!(
                    "joint name '{}' is used by {} joints (lines {}); kept as is",
                    joints[order[i]].name,
                    k - i,
                    at.join(", ")
                ));
            }
            i = k;
        }
        Ok(Hierarchy { joints, channels, warnings })
    }

    /// A joint's name after `ROOT`/`JOINT`, as a joint with no offset or channels yet.
    fn joint_header(&mut self, parent: Option<usize>, warnings: &mut Vec<String>) -> Result<(Joint, usize)> {
        let line = self.line;
        let raw = self.rest_of_line();
        if raw.is_empty() {
            return Err(self.err(line, "expected a joint name after ROOT/JOINT"));
        }
        let name = self.name_text(&raw, line, warnings);
        Ok((
            Joint { name, parent, offset: Vector3::zeros(), channels: Vec::new(), end_sites: Vec::new() },
            line,
        ))
    }

    fn name_text(&self, raw: &[u8], line: usize, warnings: &mut Vec<String>) -> String {
        match std::str::from_utf8(raw) {
            Ok(s) => s.to_string(),
            Err(_) => {
                let s = String::from_utf8_lossy(raw).into_owned();
                warnings.push(format!("line {line}: name is not UTF-8; invalid bytes replaced: '{s}'"));
                s
            }
        }
    }

    fn open_brace(&mut self, what: &str) -> Result<()> {
        match self.token() {
            Some((b"{", _)) => Ok(()),
            Some((t, line)) => {
                Err(self.err(line, format!("expected '{{' to open {what}, found '{}'", show(t))))
            }
            None => Err(self.err(self.line, format!("file ends where '{{' to open {what} was expected"))),
        }
    }

    fn motion_header(&mut self, h: &Hierarchy) -> Result<Header> {
        match self.token() {
            Some((t, _)) if t.eq_ignore_ascii_case(b"MOTION") => {}
            Some((t, line)) if t.eq_ignore_ascii_case(b"ROOT") => {
                return Err(
                    self.err(line, "a second ROOT: only one skeleton per file is supported, expected MOTION")
                );
            }
            Some((t, line)) if t.eq_ignore_ascii_case(b"HIERARCHY") => {
                return Err(self.err(
                    line,
                    "a second HIERARCHY: only one skeleton per file is supported, expected MOTION",
                ));
            }
            Some((b"}", line)) => {
                return Err(
                    self.err(line, "unbalanced braces: a '}' after the root joint closed, expected MOTION")
                );
            }
            Some((t, line)) => {
                return Err(self.err(
                    line,
                    format!("expected MOTION after the root joint's closing brace, found '{}'", show(t)),
                ));
            }
            None => return Err(self.err(self.line, "file ends where MOTION was expected")),
        }
        // Frames: N
        self.skip_ws();
        let frames_line = self.line;
        let line = frames_line;
        if !self.eat_word(b"Frames") {
            return Err(self
                .err(line, format!("expected 'Frames:' after MOTION, found '{}'", show(self.peek_token()))));
        }
        let tok = self.after_colon(line, "Frames")?;
        let frames: u64 = match std::str::from_utf8(tok)
            .ok()
            .filter(|s| s.bytes().all(|c| c.is_ascii_digit()))
        {
            Some(s) if !s.is_empty() => s.parse::<u64>().map_err(|_| {
                Error::limit(
                    self.path,
                    self.pos as u64,
                    format!("line {line}: Frames: {s} is past any file this could be"),
                )
            })?,
            _ => {
                return Err(self.err(
                    line,
                    format!("expected a frame count (a whole number) after 'Frames:', found '{}'", show(tok)),
                ));
            }
        };
        self.end_of_header_line("Frames: count")?;
        // Frame Time: t
        self.skip_ws();
        let line = self.line;
        let ok = self.eat_word(b"Frame") && {
            self.skip_inline_ws();
            self.eat_word(b"Time")
        };
        if !ok {
            return Err(self.err(
                line,
                format!("expected 'Frame Time:' after Frames, found '{}'", show(self.peek_token())),
            ));
        }
        let tok = self.after_colon(line, "Frame Time")?;
        let frame_time = number(tok).map_err(|m| self.err(line, format!("{m} for Frame Time")))?;
        if frame_time <= 0.0 {
            return Err(self
                .err(line, format!("Frame Time must be a positive number of seconds, found {frame_time}")));
        }
        self.end_of_header_line("Frame Time")?;

        // Check the count against what the file can hold, before allocating anything.
        let c = h.channels as u64;
        let left = (self.b.len() - self.pos.min(self.b.len())) as u64;
        let need = if c == 0 { 0 } else { frames.saturating_mul(2 * c).saturating_sub(1) };
        if need > left {
            return Err(Error::limit(
                self.path,
                self.pos as u64,
                format!(
                    "line {frames_line}: Frames: {frames} needs at least {need} bytes of motion rows ({c} values each), the file has {left} left (truncated, or a wrong count)"
                ),
            ));
        }
        let samples = frames.saturating_mul(h.joints.len() as u64);
        let budget = (self.b.len() as u64).saturating_mul(SAMPLES_PER_BYTE).saturating_add(1 << 16);
        if samples > budget {
            return Err(Error::limit(
                self.path,
                self.pos as u64,
                format!(
                    "line {frames_line}: Frames: {frames} x {} joints = {samples} joint samples, more than {SAMPLES_PER_BYTE} per byte of this {}-byte file",
                    h.joints.len(),
                    self.b.len()
                ),
            ));
        }
        let frames = usize::try_from(frames).map_err(|_| {
            Error::limit(self.path, self.pos as u64, format!("line {line}: Frames: {frames} too large"))
        })?;
        Ok(Header { frames, frame_time })
    }

    fn peek_token(&self) -> &'a [u8] {
        let mut e = self.pos;
        while self.b.get(e).is_some_and(|&c| !is_delim(c)) {
            e += 1;
        }
        &self.b[self.pos.min(e)..e]
    }

    /// Consumes `word` (any case) if the input continues with it, followed by a non-letter.
    fn eat_word(&mut self, word: &[u8]) -> bool {
        let end = self.pos + word.len();
        match self.b.get(self.pos..end) {
            Some(s)
                if s.eq_ignore_ascii_case(word)
                    && !self.b.get(end).is_some_and(|c| c.is_ascii_alphabetic()) =>
            {
                self.pos = end;
                true
            }
            _ => false,
        }
    }

    /// After a header word: optional blanks, ':', optional blanks, and the value token.
    fn after_colon(&mut self, line: usize, what: &str) -> Result<&'a [u8]> {
        self.skip_inline_ws();
        if self.b.get(self.pos) != Some(&b':') {
            return Err(self.err(line, format!("expected ':' after '{what}'")));
        }
        self.pos += 1;
        self.skip_inline_ws();
        let tok = self.peek_token();
        if tok.is_empty() {
            return Err(self.err(line, format!("expected a value after '{what}:'")));
        }
        self.pos += tok.len();
        Ok(tok)
    }

    fn end_of_header_line(&mut self, what: &str) -> Result<()> {
        self.skip_inline_ws();
        if !self.at_eol() {
            return Err(
                self.err(self.line, format!("unexpected '{}' after the {what}", show(self.peek_token())))
            );
        }
        self.eat_eol();
        Ok(())
    }

    fn motion(&mut self, h: &Hierarchy, header: &Header, mpu: f64) -> Result<Skeleton> {
        let nj = h.joints.len();
        let frames = header.frames;
        // Per joint: scaled offset, and where each of its channels' values goes.
        let mut plan: Vec<JointPlan> = Vec::with_capacity(nj);
        // The rotation channels' places in a row, in row order.
        let mut rot_at: Vec<usize> = Vec::new();
        let mut k = 0;
        for j in &h.joints {
            let mut p = JointPlan {
                offset: j.offset * mpu,
                positions: Vec::new(),
                axes: Vec::new(),
                first_angle: rot_at.len(),
            };
            for c in &j.channels {
                match c {
                    Channel::Xposition => p.positions.push((k, 0)),
                    Channel::Yposition => p.positions.push((k, 1)),
                    Channel::Zposition => p.positions.push((k, 2)),
                    Channel::Xrotation => p.axes.push(0),
                    Channel::Yrotation => p.axes.push(1),
                    Channel::Zrotation => p.axes.push(2),
                }
                if matches!(c, Channel::Xrotation | Channel::Yrotation | Channel::Zrotation) {
                    rot_at.push(k);
                }
                k += 1;
            }
            plan.push(p);
        }
        let conv = Conv { plan, rot_at, channels: h.channels, mpu, joints: nj };
        let (translations, rotations) = self.rows(&conv, frames)?;
        let mut joints = Vec::with_capacity(nj);
        for j in &h.joints {
            let mut j = j.clone();
            j.offset *= mpu;
            for e in &mut j.end_sites {
                e.offset *= mpu;
            }
            joints.push(j);
        }
        Ok(Skeleton { joints, translations, rotations })
    }

    /// Parses and converts `frames` motion rows into local translations and rotations: split among
    /// threads when the take is large ([`Parser::rows_parallel`]), else in one pass.
    #[allow(clippy::type_complexity)]
    fn rows(&mut self, conv: &Conv, frames: usize) -> Result<(Vec<Vector3<f64>>, Vec<UnitQuaternion<f64>>)> {
        if let Some(out) = self.rows_parallel(conv, frames) {
            return Ok(out);
        }
        let nj = conv.joints;
        let mut translations = Vec::with_capacity(frames * nj);
        let mut rotations = Vec::with_capacity(frames * nj);
        // One row's samples, appended to the take (no pass over the whole take to fill it first).
        let mut t = vec![Vector3::zeros(); nj];
        let mut r = vec![UnitQuaternion::identity(); nj];
        let mut scratch = RowScratch::new(conv);
        for f in 0..frames {
            if conv.channels > 0 {
                self.row(&mut scratch.row, &mut scratch.pows, f, frames)?;
            }
            scratch.convert(conv, &mut t, &mut r);
            translations.extend_from_slice(&t);
            rotations.extend_from_slice(&r);
        }
        Ok((translations, rotations))
    }

    /// The motion rows parsed in a few pieces at once, for takes of at least [`PARALLEL_VALUES`] values
    /// when more than one thread is free: the rest of the file is cut at line ends into one piece per
    /// thread, each piece's rows are counted (its line ends) and parsed into their own frames of the
    /// take. This takes only the plain case: every piece but the last holds exactly as many rows as
    /// lines, and the last the remaining rows of `frames` and then nothing but blank lines. Then the
    /// result is the serial pass's, value for value (the same row parser and converter, each row into
    /// its own frame). Anything else (a bad row, rows missing or extra, a blank line between rows, line
    /// ends of `\r` alone that cannot be cut) returns None, and the serial pass reads the rows again to
    /// say what and where, with its line.
    #[allow(clippy::type_complexity)]
    fn rows_parallel(
        &mut self,
        conv: &Conv,
        frames: usize,
    ) -> Option<(Vec<Vector3<f64>>, Vec<UnitQuaternion<f64>>)> {
        use rayon::prelude::*;
        let threads = rayon::current_num_threads().min(8);
        let nj = conv.joints;
        if threads < 2
            || nj == 0
            || conv.channels == 0
            || frames.saturating_mul(conv.channels) < PARALLEL_VALUES
        {
            return None;
        }
        let mut translations = vec![Vector3::zeros(); frames * nj];
        let mut rotations = vec![UnitQuaternion::identity(); frames * nj];
        let b = self.b;
        let start = self.pos;
        let len = b.len() - start;
        // Piece k ends just after the first line end at or past start + len * (k + 1) / threads; it
        // holds as many rows as line ends, the last piece the rest.
        let mut pieces = Vec::with_capacity(threads);
        let (mut from, mut first_row) = (start, 0usize);
        let (mut t_rest, mut r_rest) = (&mut translations[..], &mut rotations[..]);
        for k in 1..=threads {
            let (end, rows) = if k == threads {
                (b.len(), frames - first_row)
            } else {
                let at = (start + len / threads * k).max(from);
                let end = b[at..].iter().position(|&c| c == b'\n').map_or(b.len(), |i| at + i + 1);
                (end, b[from..end].iter().filter(|&&c| c == b'\n').count())
            };
            if first_row + rows > frames {
                return None;
            }
            let (t, t_next) = std::mem::take(&mut t_rest).split_at_mut(rows * nj);
            let (r, r_next) = std::mem::take(&mut r_rest).split_at_mut(rows * nj);
            (t_rest, r_rest) = (t_next, r_next);
            pieces.push((from, end, first_row, t, r));
            (from, first_row) = (end, first_row + rows);
        }
        let path = self.path;
        let ok = pieces.into_par_iter().all(|(from, end, first_row, t, r)| {
            let mut sub = Parser { path, b: &b[..end], pos: from, line: 1 };
            let mut scratch = RowScratch::new(conv);
            for (f, (t, r)) in t.chunks_exact_mut(nj).zip(r.chunks_exact_mut(nj)).enumerate() {
                if sub.row(&mut scratch.row, &mut scratch.pows, first_row + f, frames).is_err() {
                    return false;
                }
                scratch.convert(conv, t, r);
            }
            sub.skip_ws();
            sub.pos == end
        });
        if !ok {
            return None;
        }
        // What follows the rows is blank: the serial pass would leave the parser at the end too. Its
        // line is not counted on: past the end, `trailing` has nothing to name.
        self.pos = b.len();
        #[cfg(test)]
        tests::PARALLEL_READS.with(|n| n.set(n.get() + 1));
        Some((translations, rotations))
    }

    /// Parses one motion row of exactly `row.len()` values, skipping blank lines before it.
    #[inline]
    /// Each value is left as its exact mantissa in `row` and the power of ten dividing it in `pows`.
    fn row(&mut self, row: &mut [f64], pows: &mut [u8], f: usize, frames: usize) -> Result<()> {
        self.skip_ws();
        if self.pos >= self.b.len() {
            return Err(self.err(
                self.line,
                format!("the file ends after {f} motion rows, but Frames: says {frames} (truncated file?)"),
            ));
        }
        let n = row.len();
        let b = self.b;
        let mut i = self.pos;
        for (k, (slot, pow)) in row.iter_mut().zip(pows.iter_mut()).enumerate() {
            while i < b.len() && is_inline_ws(b[i]) {
                i += 1;
            }
            if i >= b.len() || b[i] == b'\n' || b[i] == b'\r' {
                self.pos = i;
                return Err(self.err(
                    self.line,
                    format!(
                        "motion row for frame {} has {k} values, expected {n} (the CHANNELS total)",
                        f + 1
                    ),
                ));
            }
            let (v, end) = parse_ratio(b, i);
            match v {
                // The fast path is finite by construction; the slow one may overflow.
                Some((v, p)) if v.is_finite() => (*slot, *pow) = (v, p),
                _ => {
                    let tok = &b[i..end];
                    let msg = number(tok).err().unwrap_or_else(|| "expected a number".into());
                    return Err(self.err(
                        self.line,
                        format!("{msg} (value {} of {n} in the motion row for frame {})", k + 1, f + 1),
                    ));
                }
            }
            i = end;
        }
        self.pos = i;
        self.skip_inline_ws();
        if !self.at_eol() {
            let mut extra = 0;
            while !self.at_eol() {
                let t = self.peek_token();
                self.pos += t.len();
                extra += 1;
                self.skip_inline_ws();
            }
            return Err(self.err(
                self.line,
                format!(
                    "motion row for frame {} has {} values, expected {n} (the CHANNELS total)",
                    f + 1,
                    n + extra
                ),
            ));
        }
        self.eat_eol();
        Ok(())
    }

    /// Warnings for anything after the declared frames.
    fn trailing(&mut self, frames: usize) -> Vec<String> {
        self.skip_ws();
        if self.pos >= self.b.len() {
            return Vec::new();
        }
        let first = self.line;
        let mut rows = 0usize;
        while self.pos < self.b.len() {
            while !self.at_eol() {
                self.pos += 1;
            }
            rows += 1;
            self.skip_ws();
        }
        vec![format!("line {first}: {rows} line(s) after the {frames} frames that Frames: declares; ignored")]
    }
}

/// `q * R(axis, angle)` for the unit quaternion of a rotation about X (0), Y (1) or Z (2) with half-angle
/// cosine `c` and sine `s`.
#[inline]
fn mul_axis(q: [f64; 4], axis: usize, c: f64, s: f64) -> [f64; 4] {
    let [w, x, y, z] = q;
    match axis {
        0 => [w * c - x * s, x * c + w * s, y * c + z * s, z * c - y * s],
        1 => [w * c - y * s, x * c - z * s, y * c + w * s, z * c + x * s],
        _ => [w * c - z * s, x * c + y * s, y * c - x * s, z * c + w * s],
    }
}

/// Sine and cosine of half of `deg` degrees, to about one ulp, exact at multiples of 180 degrees.
/// Several times faster than `f64::sin_cos`; the reader itself goes faster still through `HalfAngles`,
/// which this builds.
#[inline]
pub fn sin_cos_half_degrees(deg: f64) -> (f64, f64) {
    sin_cos_kernel(if deg.abs() > 2.0e9 { deg % 720.0 } else { deg })
}

/// [`sin_cos_half_degrees`] for `|deg| <= 2e9`, branch-free so that a loop over it vectorizes: a quadrant
/// reduction that is exact (Sterbenz), minimax polynomials on [-pi/4, pi/4] (sine to x^13, cosine to
/// x^14) in Estrin's scheme, and the quadrant applied with bit selects.
#[inline(always)]
fn sin_cos_kernel(deg: f64) -> (f64, f64) {
    // Round to nearest by the 1.5 * 2^52 trick (no libm call on baseline x86-64, exact for |t| < 2^51);
    // the low bits of t's mantissa are then k mod 4.
    const SHIFT: f64 = 6755399441055744.0;
    // Minimax coefficients on [-pi/4, pi/4] (fdlibm's __kernel_sin and __kernel_cos, error below 2^-58),
    // one term shorter each than Taylor polynomials of the same accuracy.
    const S: [f64; 7] = [
        1.0,
        -0.16666666666666632,
        0.00833333333332249,
        -0.0001984126982985795,
        2.7557313707070068e-06,
        -2.5050760253406863e-08,
        1.58969099521155e-10,
    ];
    const C: [f64; 8] = [
        1.0,
        -0.5,
        0.0416666666666666,
        -0.001388888888887411,
        2.480158728947673e-05,
        -2.7557314351390663e-07,
        2.087572321298175e-09,
        -1.1359647557788195e-11,
    ];
    let h = deg * 0.5;
    let t = h * (1.0 / 90.0) + SHIFT;
    let quadrant = t.to_bits();
    let k = t - SHIFT;
    let r = h - k * 90.0;
    let x = r * (std::f64::consts::PI / 180.0);
    let x2 = x * x;
    let x4 = x2 * x2;
    let x8 = x4 * x4;
    let s_lo = (S[0] + S[1] * x2) + (S[2] + S[3] * x2) * x4;
    let s_hi = (S[4] + S[5] * x2) + S[6] * x4;
    let s = x * (s_lo + s_hi * x8);
    let c_lo = (C[0] + C[1] * x2) + (C[2] + C[3] * x2) * x4;
    let c_hi = (C[4] + C[5] * x2) + (C[6] + C[7] * x2) * x4;
    let c = c_lo + c_hi * x8;
    // Quadrant q: 0 (s, c), 1 (c, -s), 2 (-s, -c), 3 (-c, s).
    let swap = 0u64.wrapping_sub(quadrant & 1);
    let (sb, cb) = (s.to_bits(), c.to_bits());
    let s_out = (sb & !swap) | (cb & swap);
    let c_out = (cb & !swap) | (sb & swap);
    let s_sign = (quadrant & 2) << 62;
    let c_sign = (quadrant.wrapping_add(1) & 2) << 62;
    (f64::from_bits(s_out ^ s_sign), f64::from_bits(c_out ^ c_sign))
}

/// Sines and cosines of half-angles at the table's steps, for [`HalfAngles::sin_cos`].
struct HalfAngles {
    sin: [f64; HalfAngles::SIZE],
    cos: [f64; HalfAngles::SIZE],
}

impl HalfAngles {
    const SIZE: usize = 512;
    /// Degrees of half-angle between entries: 360 / 512, exact in binary.
    const STEP: f64 = 0.703125;

    /// The table from [`sin_cos_kernel`]: to about one ulp, exact at multiples of 90 degrees.
    fn new() -> Self {
        let mut t = HalfAngles { sin: [0.0; Self::SIZE], cos: [0.0; Self::SIZE] };
        for (k, (s, c)) in t.sin.iter_mut().zip(t.cos.iter_mut()).enumerate() {
            (*s, *c) = sin_cos_kernel(2.0 * Self::STEP * k as f64);
        }
        t
    }

    /// [`sin_cos_half_degrees`] for `|deg| <= 2e9`, in fewer operations than [`sin_cos_kernel`]: the
    /// half-angle is the nearest table step plus a remainder of at most 0.36 degrees (the subtraction is
    /// exact), whose sine and cosine minus one short polynomials give to far below an ulp (the first terms
    /// left out are under 1e-19), then the angle-sum formulas.
    #[inline(always)]
    fn sin_cos(&self, deg: f64) -> (f64, f64) {
        const SHIFT: f64 = 6755399441055744.0;
        let h = deg * 0.5;
        let t = h * (1.0 / Self::STEP) + SHIFT;
        // The low bits of t's mantissa are the step number modulo 512 (as in sin_cos_kernel).
        let k = (t.to_bits() as usize) & (Self::SIZE - 1);
        let r = h - (t - SHIFT) * Self::STEP;
        let x = r * (std::f64::consts::PI / 180.0);
        let x2 = x * x;
        let sr = x + x * x2 * (-1.0 / 6.0 + x2 * (1.0 / 120.0));
        let cm1 = x2 * (-0.5 + x2 * (1.0 / 24.0 + x2 * (-1.0 / 720.0)));
        let (sk, ck) = (self.sin.get(k).copied().unwrap_or(0.0), self.cos.get(k).copied().unwrap_or(1.0));
        (sk + (sk * cm1 + ck * sr), ck + (ck * cm1 - sk * sr))
    }
}

/// Parses a whole token as a finite number, or says what is wrong with it.
fn number(tok: &[u8]) -> std::result::Result<f64, String> {
    let lower = tok.to_ascii_lowercase();
    let bare = lower.strip_prefix(b"-").or_else(|| lower.strip_prefix(b"+")).unwrap_or(&lower);
    if matches!(bare, b"nan" | b"inf" | b"infinity" | b"1.#inf" | b"1.#qnan" | b"1.#ind") {
        return Err(format!("'{}' is not a finite number (NaN and infinity are not allowed)", show(tok)));
    }
    let (v, end) = parse_f64(tok, 0);
    match v {
        Some(v) if end == tok.len() && v.is_finite() => Ok(v),
        Some(_) if end == tok.len() => Err(format!("'{}' is out of range (not a finite number)", show(tok))),
        _ => Err(format!("expected a number, found '{}'", show(tok))),
    }
}

/// Appends the run of ASCII digits at `s[*i..]` to `mant` (wrapping: callers check the digit count) and
/// returns its length.
#[inline(always)]
fn digit_run(s: &[u8], i: &mut usize, mant: &mut u64) -> usize {
    let start = *i;
    while let Some(&c) = s.get(*i) {
        let d = c.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        *mant = mant.wrapping_mul(10).wrapping_add(d as u64);
        *i += 1;
    }
    *i - start
}

/// `10^-i`, correctly rounded.
const RECIP10: [f64; 23] = [
    1e0, 1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13, 1e-14, 1e-15,
    1e-16, 1e-17, 1e-18, 1e-19, 1e-20, 1e-21, 1e-22,
];

const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18,
    1e19, 1e20, 1e21, 1e22,
];

/// Parses a decimal number starting at `b[start]`, returning it (None if the token is not a number) and
/// the end of the token (the next delimiter). Correctly rounded: the fast path (at most 19 digits whose
/// integer is at most 2^53, a power of ten up to 22) is exact by Clinger's argument; everything else goes
/// to the standard library's parser.
#[inline]
fn parse_f64(b: &[u8], start: usize) -> (Option<f64>, usize) {
    let (v, end) = parse_ratio(b, start);
    (v.map(|(n, p)| n / POW10.get(p as usize).copied().unwrap_or(1.0)), end)
}

/// [`parse_f64`] with the final division left to the caller: the value is `num / 10^pow`, both exact,
/// so the quotient is correctly rounded. A motion row's positions divide later, off the parser's
/// dependency chain, and its angles multiply by the reciprocal instead.
#[inline(always)]
fn parse_ratio(b: &[u8], start: usize) -> (Option<(f64, u8)>, usize) {
    let s = b.get(start..).unwrap_or(&[]);
    // Branch-free sign: in motion rows it is a coin toss, which a branch would mispredict half the time.
    let first = s.first().copied().unwrap_or(0);
    let neg = first == b'-';
    let mut i = (neg || first == b'+') as usize;
    let mut mant: u64 = 0;
    let mut ndigits = digit_run(s, &mut i, &mut mant);
    let mut frac = 0;
    if s.get(i) == Some(&b'.') {
        i += 1;
        frac = digit_run(s, &mut i, &mut mant);
        ndigits += frac;
    }
    // The common case, decided first: no exponent, a delimiter (or the end) next, an exact mantissa.
    // It is the general path's Clinger case below with an exponent of `-frac`.
    if s.get(i).is_none_or(|&c| is_delim(c)) && (1..=19).contains(&ndigits) && mant <= (1u64 << 53) {
        // A product by -1 or 1 (exact, and -0 for a negative zero) keeps the sign off the integer unit.
        let m = mant as i64 as f64 * [1.0, -1.0][neg as usize];
        return (Some((m, frac as u8)), start + i);
    }
    let mut exp = -(frac as i64);
    let mut ok = ndigits > 0;
    if ok && matches!(s.get(i), Some(b'e') | Some(b'E')) {
        i += 1;
        let eneg = match s.get(i) {
            Some(b'-') => {
                i += 1;
                true
            }
            Some(b'+') => {
                i += 1;
                false
            }
            _ => false,
        };
        let mut e: i64 = 0;
        let e_start = i;
        while let Some(&c) = s.get(i) {
            let d = c.wrapping_sub(b'0');
            if d > 9 {
                break;
            }
            e = (e * 10 + d as i64).min(1_000_000);
            i += 1;
        }
        ok = i > e_start;
        exp += if eneg { -e } else { e };
    }
    if s.get(i).is_some_and(|&c| !is_delim(c)) {
        while s.get(i).is_some_and(|&c| !is_delim(c)) {
            i += 1;
        }
        return (None, start + i);
    }
    if !ok {
        return (None, start + i);
    }
    if ndigits <= 19 && mant <= (1u64 << 53) && (-22..=22).contains(&exp) {
        let m = if neg { -(mant as i64 as f64) } else { mant as i64 as f64 };
        let r = if exp < 0 { (m, (-exp) as u8) } else { (m * POW10[exp as usize], 0) };
        return (Some(r), start + i);
    }
    let v = std::str::from_utf8(&s[..i]).ok().and_then(|t| t.parse::<f64>().ok());
    (v.map(|v| (v, 0)), start + i)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Place;
    use nalgebra::Vector3;

    fn opts(unit: &str) -> ReadOptions {
        ReadOptions { bvh_unit: Some(unit.into()), ..Default::default() }
    }

    fn ok(text: &str) -> Take {
        match read(Path::new("t.bvh"), text.as_bytes(), &opts("m")) {
            Ok(t) => t,
            Err(e) => panic!("expected Ok, got {e}"),
        }
    }

    /// The error's line and message.
    fn bad(bytes: &[u8]) -> (usize, String) {
        match read(Path::new("t.bvh"), bytes, &opts("m")) {
            Ok(_) => panic!("expected an error for {:?}", String::from_utf8_lossy(bytes)),
            Err(Error::Parse { place: Place::Line(l), message, .. }) => (l, message),
            Err(e) => panic!("expected a parse error with a line, got {e:?}"),
        }
    }

    const TWO: &str = "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n\tJOINT Spine\n\t{\n\t\tOFFSET 0 10 0\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 5 0\n\t\t}\n\t}\n}\nMOTION\nFrames: 2\nFrame Time: 0.5\n1 2 3 0 0 0 0 0 0\n4 5 6 90 0 0 0 90 0\n";

    fn axis_q(axis: usize, deg: f64) -> UnitQuaternion<f64> {
        let v = [Vector3::x_axis(), Vector3::y_axis(), Vector3::z_axis()][axis];
        UnitQuaternion::from_axis_angle(&v, deg.to_radians())
    }

    #[test]
    fn reads_a_small_file() {
        let t = ok(TWO);
        let sk = t.skeleton.as_ref().unwrap();
        assert_eq!(t.frames, 2);
        assert_eq!(t.frame_rate, 2.0);
        assert_eq!(t.first_frame, 1);
        assert_eq!(sk.joints.len(), 2);
        assert_eq!(sk.joints[1].parent, Some(0));
        assert_eq!(sk.joints[1].offset, Vector3::new(0.0, 10.0, 0.0));
        assert_eq!(sk.joints[1].end_sites.len(), 1);
        assert_eq!(sk.joints[1].end_sites[0].name, "Spine_end");
        assert!(!sk.joints[1].end_sites[0].named);
        assert_eq!(sk.joints[0].channels.len(), 6);
        assert_eq!(sk.translations[sk.index(1, 0)], Vector3::new(4.0, 5.0, 6.0));
        assert_eq!(sk.translations[sk.index(1, 1)], Vector3::new(0.0, 10.0, 0.0));
        // Frame 2: root Z 90 degrees, spine X 90: the spine's end site direction is irrelevant here; the
        // spine joint sits at root + Rz(90) * (0, 10, 0) = (4 - 10, 5, 6).
        let w = sk.world_positions(1);
        assert!((w[1] - nalgebra::Point3::new(-6.0, 5.0, 6.0)).norm() < 1e-12, "{:?}", w[1]);
        assert!(t.warnings.is_empty(), "{:?}", t.warnings);
        assert_eq!(t.source.unit_origin, "option");
    }

    #[test]
    fn rotation_order_is_the_file_order_intrinsic() {
        let orders: [(&str, [usize; 3]); 6] = [
            ("Xrotation Yrotation Zrotation", [0, 1, 2]),
            ("Xrotation Zrotation Yrotation", [0, 2, 1]),
            ("Yrotation Xrotation Zrotation", [1, 0, 2]),
            ("Yrotation Zrotation Xrotation", [1, 2, 0]),
            ("Zrotation Xrotation Yrotation", [2, 0, 1]),
            ("Zrotation Yrotation Xrotation", [2, 1, 0]),
        ];
        for (names, axes) in orders {
            let text = format!(
                "HIERARCHY\nROOT r\n{{\nOFFSET 0 0 0\nCHANNELS 3 {names}\n}}\nMOTION\nFrames: 1\nFrame Time: 0.1\n10 -35 123.5\n"
            );
            let t = ok(&text);
            let q = t.skeleton.unwrap().rotations[0];
            let want = axis_q(axes[0], 10.0) * axis_q(axes[1], -35.0) * axis_q(axes[2], 123.5);
            assert!(q.angle_to(&want) < 1e-14, "{names}: {q:?} vs {want:?}");
        }
    }

    #[test]
    fn joint_rotations_match_axis_angle_products_for_every_order_and_count() {
        // Every order of one, two and three rotation channels (three takes the unrolled path, the others
        // the general one), angles from a fixed pseudo-random walk plus zeros and multiples of 90.
        let names = ["Xrotation", "Yrotation", "Zrotation"];
        let mut orders: Vec<Vec<usize>> = Vec::new();
        for a in 0..3 {
            orders.push(vec![a]);
            for b in (0..3).filter(|&b| b != a) {
                orders.push(vec![a, b]);
                orders.push(vec![a, b, 3 - a - b]);
            }
        }
        let mut x: u64 = 0x2545F4914F6CDD1D;
        let mut angle = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            match x % 8 {
                0 => 0.0,
                1 => 90.0 * ((x >> 8) % 9) as f64 - 360.0,
                _ => ((x >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 1440.0,
            }
        };
        let mut worst: f64 = 0.0;
        for axes in &orders {
            let list: Vec<&str> = axes.iter().map(|&a| names[a]).collect();
            let mut text = format!(
                "HIERARCHY\nROOT r\n{{\nOFFSET 0 0 0\nCHANNELS {} {}\n}}\nMOTION\nFrames: 200\nFrame Time: 0.1\n",
                axes.len(),
                list.join(" ")
            );
            let mut want = Vec::new();
            for _ in 0..200 {
                let v: Vec<f64> = axes.iter().map(|_| angle()).collect();
                let row: Vec<String> = v.iter().map(|a| format!("{a}")).collect();
                text.push_str(&row.join(" "));
                text.push('\n');
                want.push(
                    axes.iter().zip(&v).fold(UnitQuaternion::identity(), |q, (&a, &d)| q * axis_q(a, d)),
                );
            }
            let sk = ok(&text).skeleton.unwrap();
            for (q, w) in sk.rotations.iter().zip(&want) {
                assert!((q.norm() - 1.0).abs() < 1e-15, "{axes:?}: {q:?}");
                worst = worst.max(q.angle_to(w));
            }
        }
        assert!(worst < 1e-12, "worst {worst}");
    }

    #[test]
    fn any_channel_subset_on_any_joint() {
        // Position channels on a child joint override the offset's components they give; the others stay.
        let text = "HIERARCHY\nROOT r\n{\nOFFSET 1 2 3\nCHANNELS 1 Yrotation\nJOINT c\n{\nOFFSET 4 5 6\nCHANNELS 2 Zposition Xposition\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n90 7 8\n";
        let sk = ok(text).skeleton.unwrap();
        assert_eq!(sk.translations[0], Vector3::new(1.0, 2.0, 3.0));
        assert_eq!(sk.translations[1], Vector3::new(8.0, 5.0, 7.0));
        assert!(sk.rotations[0].angle_to(&axis_q(1, 90.0)) < 1e-15);
        assert_eq!(sk.rotations[1], UnitQuaternion::identity());
    }

    #[test]
    fn quirks_tabs_crlf_cr_trailing_spaces_sci_bom_case() {
        let text = "\u{feff}  HIERARCHY \r\nroot Hips {\r\n\tOFFSET\t0\t0\t0  \n\tchannels 3 XPOSITION Yposition zposition \r\tJOINT Leg\r\n\t{\r\n\t\tOFFSET -0 -1.5e1 +.5\r\n\t\tCHANNELS 0\r\n\t\tEnd Toe {\r\n\t\t\tOFFSET 0 -2 5.\r\n\t\t}\r\n\t}\r\n}\r\nMOTION\r\nFrames:3\r\nFrame Time:.25  \r\n1E2\t-0 \t 3.5e-3  \r\n\r\n4 5 6\n7 8 9";
        let t = ok(text);
        let sk = t.skeleton.unwrap();
        assert_eq!(t.frames, 3);
        assert_eq!(t.frame_rate, 4.0);
        assert_eq!(sk.joints[1].offset, Vector3::new(0.0, -15.0, 0.5));
        assert_eq!(sk.joints[1].end_sites[0].name, "Toe");
        assert!(sk.joints[1].end_sites[0].named);
        assert_eq!(sk.joints[1].end_sites[0].offset, Vector3::new(0.0, -2.0, 5.0));
        assert_eq!(sk.translations[0], Vector3::new(100.0, 0.0, 0.0035));
        assert_eq!(sk.translations[4], Vector3::new(7.0, 8.0, 9.0));
    }

    #[test]
    fn leaf_joint_without_end_site_and_names_with_colons_and_spaces() {
        let text = "HIERARCHY\nROOT mixamorig:Hips\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\nJOINT Left Hand\n{\nOFFSET 1 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.0333333\n0 0 0 0 0 0\n";
        let sk = ok(text).skeleton.unwrap();
        assert_eq!(sk.joints[0].name, "mixamorig:Hips");
        assert_eq!(sk.joints[1].name, "Left Hand");
        assert!(sk.joints[1].end_sites.is_empty());
    }

    #[test]
    fn zero_frames_and_one_frame() {
        let head = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xposition\n}\nMOTION\n";
        let t = ok(&format!("{head}Frames: 0\nFrame Time: 0.01\n"));
        assert_eq!(t.frames, 0);
        assert!(t.skeleton.unwrap().translations.is_empty());
        let t = ok(&format!("{head}Frames: 1\nFrame Time: 0.01\n-0"));
        assert_eq!(t.frames, 1);
        let x = t.skeleton.unwrap().translations[0].x;
        assert!(x == 0.0 && x.is_sign_negative());
    }

    #[test]
    fn duplicate_names_are_kept_with_a_warning() {
        let text = "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nJOINT a\n{\nOFFSET 0 1 0\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n\n";
        let t = ok(text);
        assert_eq!(t.skeleton.as_ref().unwrap().joints.len(), 2);
        assert_eq!(t.warnings.len(), 1);
        assert!(t.warnings[0].contains("'a' is used by 2 joints (lines 2, 5)"), "{:?}", t.warnings);
    }

    #[test]
    fn extra_rows_are_ignored_with_a_warning() {
        let t = ok(
            "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xposition\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n1\n2\n3\n",
        );
        assert_eq!(t.frames, 1);
        assert_eq!(t.warnings.len(), 1);
        assert!(t.warnings[0].starts_with("line 11: 2 line(s) after the 1 frames"), "{:?}", t.warnings);
    }

    #[test]
    fn non_utf8_names_are_replaced_with_a_warning() {
        let mut b =
            b"HIERARCHY\nROOT h\xffp\n{\nOFFSET 0 0 0\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n\n".to_vec();
        let t = read(Path::new("t.bvh"), &b, &opts("cm")).unwrap();
        assert_eq!(t.skeleton.unwrap().joints[0].name, "h\u{fffd}p");
        assert!(t.warnings[0].contains("line 2: name is not UTF-8"), "{:?}", t.warnings);
        b[16] = 0x80; // another invalid byte: still read
        assert!(read(Path::new("t.bvh"), &b, &opts("cm")).is_ok());
    }

    const H1: &str =
        "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\n}\nMOTION\n";

    #[test]
    fn motion_row_errors_name_the_line_and_counts() {
        let (l, m) = bad(format!("{H1}Frames: 2\nFrame Time: 0.1\n1.0 2.0 3.0\n1.0 2.0\n").as_bytes());
        assert_eq!(l, 11);
        assert!(m.contains("frame 2 has 2 values, expected 3"), "{m}");
        let (l, m) = bad(format!("{H1}Frames: 2\nFrame Time: 0.1\n1 2 3 4 5\n1 2 3\n").as_bytes());
        assert_eq!(l, 10);
        assert!(m.contains("frame 1 has 5 values, expected 3"), "{m}");
        // A row split over two lines is not realigned.
        let (l, m) = bad(format!("{H1}Frames: 2\nFrame Time: 0.1\n1 2\n3\n1 2 3\n0000000").as_bytes());
        assert_eq!(l, 10);
        assert!(m.contains("has 2 values"), "{m}");
        for v in ["nan", "NaN", "inf", "-inf", "Infinity", "1e999"] {
            let (l, m) = bad(format!("{H1}Frames: 1\nFrame Time: 0.1\n1 {v} 3\n").as_bytes());
            assert_eq!(l, 10, "{v}");
            assert!(m.contains("not a finite number") || m.contains("out of range"), "{v}: {m}");
            assert!(m.contains("value 2 of 3"), "{m}");
        }
        let (l, m) = bad(format!("{H1}Frames: 1\nFrame Time: 0.1\n1 2,5 3\n").as_bytes());
        assert_eq!(l, 10);
        assert!(m.contains("expected a number, found '2,5'"), "{m}");
    }

    /// A take past [`PARALLEL_VALUES`]: 21 joints of 3 rotations (and the root's position), `frames`
    /// rows of varied numbers, with `eol` line ends.
    fn big_take(frames: usize, eol: &str) -> String {
        let mut s = format!(
            "HIERARCHY{eol}ROOT j0{eol}{{{eol}OFFSET 0 0 0{eol}CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation{eol}"
        );
        for j in 1..21 {
            s += &format!(
                "JOINT j{j}{eol}{{{eol}OFFSET 0 1.5 0{eol}CHANNELS 3 Zrotation Xrotation Yrotation{eol}"
            );
        }
        s += &format!("End Site{eol}{{{eol}OFFSET 0 1 0{eol}}}{eol}");
        for _ in 0..21 {
            s += &format!("}}{eol}");
        }
        s += &format!("MOTION{eol}Frames: {frames}{eol}Frame Time: 0.008333{eol}");
        for f in 0..frames {
            let row: Vec<String> =
                (0..66).map(|k| format!("{:.4}", ((f * 66 + k) as f64 * 0.7361).sin() * 170.0)).collect();
            s += &row.join(" ");
            s += eol;
        }
        s
    }

    thread_local! {
        /// How many reads on this thread took the parallel path to its end.
        pub static PARALLEL_READS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
    }

    /// Whatever `read` gives, as comparable text: the take's every bit and its warnings, or the error;
    /// and whether the parallel path gave it.
    fn outcome(bytes: &[u8], threads: usize) -> (String, bool) {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let before = PARALLEL_READS.with(|n| n.get());
            let text = outcome_text(bytes);
            (text, PARALLEL_READS.with(|n| n.get()) > before)
        })
    }

    fn outcome_text(bytes: &[u8]) -> String {
        match read(Path::new("t.bvh"), bytes, &opts("cm")) {
            Ok(t) => {
                let sk = t.skeleton.unwrap();
                let mut h = format!("{} frames, {:?}; ", t.frames, t.warnings);
                for (v, q) in sk.translations.iter().zip(&sk.rotations) {
                    for c in v.iter().chain(q.coords.iter()) {
                        h += &format!("{:x} ", c.to_bits());
                    }
                }
                h
            }
            Err(e) => format!("error: {e}"),
        }
    }

    /// The motion rows parsed on several threads give the one-thread result bit for bit, and every
    /// damage (a bad value far into the file, a short or long row, rows missing, rows extra, blank lines,
    /// CRLF) the same take or the same error, with the same line.
    #[test]
    fn rows_on_several_threads_are_the_serial_rows() {
        let frames = 1600; // 1600 x 66 values: past PARALLEL_VALUES
        assert!(frames * 66 >= PARALLEL_VALUES);
        let lf = big_take(frames, "\n");
        let lines: Vec<&str> = lf.split('\n').collect();
        let motion = lines.iter().position(|l| l.starts_with("Frame Time")).unwrap() + 1;
        let with_line = |at: usize, f: &dyn Fn(&str) -> String| -> String {
            let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
            l[at] = f(&l[at]);
            l.join("\n")
        };
        let late = motion + frames * 3 / 4;
        let cases: Vec<(&str, String)> = vec![
            ("plain", lf.clone()),
            ("crlf", big_take(frames, "\r\n")),
            ("no final line end", lf.trim_end().to_string()),
            ("blank lines between rows", with_line(motion + frames / 2, &|l| format!("{l}\n\n  \t\n"))),
            ("trailing blank lines", format!("{lf}\n\n   \n")),
            ("a bad value late", with_line(late, &|l| l.replacen(' ', " 1,5 ", 1))),
            ("a short row late", with_line(late, &|l| l.rsplit_once(' ').unwrap().0.to_string())),
            ("a long row late", with_line(late, &|l| format!("{l} 7"))),
            ("NaN late", with_line(late, &|l| l.replacen(' ', " nan ", 1).replacen(' ', "", 1))),
            ("rows missing", lines[..motion + frames - 5].join("\n")),
            ("rows extra", format!("{lf}1 2 3\n4 5 6\n")),
            ("a row split in two", with_line(motion + frames / 3, &|l| l.replacen(' ', "\n", 1))),
        ];
        let mut read_ok = 0;
        for (k, (what, text)) in cases.iter().enumerate() {
            let (one, serial) = outcome(text.as_bytes(), 1);
            let (four, parallel) = outcome(text.as_bytes(), 4);
            assert!(!serial, "{what}: one thread never takes the parallel path");
            // The plain cases are read in parallel; a blank line between rows (which throws the line
            // count off) and every damaged case fall back to the serial pass.
            assert_eq!(parallel, [0, 1, 2, 4].contains(&k), "{what}: parallel path taken: {parallel}");
            assert_eq!(one.len(), four.len(), "{what}: {}", &four[..four.len().min(300)]);
            assert!(
                one == four,
                "{what}: one thread and four differ:\n{}\n{}",
                &one[..300.min(one.len())],
                &four[..300.min(four.len())]
            );
            read_ok += !one.starts_with("error") as usize;
        }
        // The damaged cases do fail, and with a line (so the comparison above compared errors).
        assert_eq!(read_ok, 6, "plain, crlf, no final line end, two blank-line cases, rows extra read");
        let (e, _) = outcome(cases[5].1.as_bytes(), 4);
        assert!(e.contains(&format!("line {}:", late + 1)) && e.contains("'1,5'"), "{e}");
    }

    #[test]
    fn truncated_file_names_the_row_count() {
        let (l, m) = bad(format!("{H1}Frames: 3\nFrame Time: 0.1\n1.0 2.0 3.0\n4.0 5.0 6.0\n").as_bytes());
        assert_eq!(l, 12);
        assert!(m.contains("ends after 2 motion rows, but Frames: says 3"), "{m}");
    }

    #[test]
    fn frame_time_must_be_positive_and_finite() {
        for (v, want) in
            [("0", "positive"), ("-0.1", "positive"), ("nan", "finite"), ("abc", "expected a number")]
        {
            let (l, m) = bad(format!("{H1}Frames: 1\nFrame Time: {v}\n1 2 3\n").as_bytes());
            assert_eq!(l, 9, "{v}");
            assert!(m.contains(want) && m.contains("Frame Time"), "{v}: {m}");
        }
        let (l, m) = bad(format!("{H1}Frames: -1\nFrame Time: 0.1\n").as_bytes());
        assert_eq!(l, 8);
        assert!(m.contains("expected a frame count"), "{m}");
    }

    #[test]
    fn absurd_frame_count_is_a_limit_before_allocating() {
        let text = format!("{H1}Frames: 4000000000\nFrame Time: 0.1\n1 2 3\n");
        match read(Path::new("t.bvh"), text.as_bytes(), &opts("m")) {
            Err(Error::Limit { message, .. }) => {
                assert!(
                    message.contains("line 8: Frames: 4000000000 needs at least 23999999999 bytes"),
                    "{message}"
                )
            }
            other => panic!("expected a limit error, got {other:?}"),
        }
        let text = format!("{H1}Frames: 99999999999999999999999\nFrame Time: 0.1\n");
        assert!(matches!(read(Path::new("t.bvh"), text.as_bytes(), &opts("m")), Err(Error::Limit { .. })));
        // Joints without channels cost memory but no bytes: bounded by samples per byte.
        let text = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\n}\nMOTION\nFrames: 900000000\nFrame Time: 0.1\n";
        match read(Path::new("t.bvh"), text.as_bytes(), &opts("m")) {
            Err(Error::Limit { message, .. }) => assert!(message.contains("joint samples"), "{message}"),
            other => panic!("expected a limit error, got {other:?}"),
        }
    }

    #[test]
    fn hierarchy_errors_name_the_line() {
        let cases: &[(&str, usize, &str)] = &[
            ("ROOT r\n", 1, "expected HIERARCHY"),
            ("HIERARCHY\nJOINT r\n", 2, "expected ROOT"),
            ("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\n}\nROOT s\n{\n}\n", 6, "a second ROOT"),
            ("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\n}\nHIERARCHY\n", 6, "a second HIERARCHY"),
            ("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nROOT s\n", 5, "a second ROOT"),
            ("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\n}\n}\nMOTION\n", 6, "unbalanced braces"),
            (
                "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nJOINT s\n{\nOFFSET 0 0 0\n}\n",
                9,
                "unbalanced braces: the file ends inside joint 'r' opened at line 2",
            ),
            ("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nMOTION\n", 5, "unbalanced braces: MOTION"),
            ("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nSCALE 1 1 1\n}\n", 5, "unknown keyword 'SCALE'"),
            ("HIERARCHY\nROOT r\nOFFSET 0 0 0\n", 3, "expected '{' to open JOINT 'r'"),
            ("HIERARCHY\nROOT r\n{\nCHANNELS 0\n}\n", 5, "joint 'r' (opened at line 2) has no OFFSET"),
            ("HIERARCHY\nROOT r\n{\nOFFSET 0 x 0\n}\n", 4, "expected a number, found 'x' for OFFSET y"),
            ("HIERARCHY\nROOT r\n{\nOFFSET 0 nan 0\n}\n", 4, "not a finite number"),
            ("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 7\n}\n", 5, "CHANNELS count from 0 to 6"),
            ("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 2 Xrotation\n}\n", 6, "expected a channel name"),
            ("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 2 Xrotation Xrotation\n}\n", 5, "twice"),
            ("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Wrotation\n}\n", 5, "found 'Wrotation'"),
            (
                "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nEnd Site\n{\nCHANNELS 0\n}\n}\n",
                7,
                "an end site has no channels",
            ),
            (
                "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nEnd Site\n{\n}\n}\n",
                7,
                "End Site (opened at line 5) has no OFFSET",
            ),
            ("HIERARCHY\nROOT\n{\n", 2, "expected a joint name"),
            ("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\n}\nMOTION\nFrame Time: 0.1\n", 7, "expected 'Frames:'"),
            ("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\n}\nMOTION\nFrames 3\n", 7, "expected ':' after 'Frames'"),
            ("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\n}\nMOTION\nFrames: 1\n1 2\n", 8, "expected 'Frame Time:'"),
            (
                "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\n}\nMOTION\nFrames: 1 2\n",
                7,
                "unexpected '2' after the Frames: count",
            ),
            ("", 1, "empty file"),
        ];
        for (text, line, want) in cases {
            let (l, m) = bad(text.as_bytes());
            assert!(m.contains(want), "{text:?}: message {m:?} lacks {want:?}");
            assert_eq!(l, *line, "{text:?}: {m}");
        }
    }

    #[test]
    fn deep_nesting_does_not_overflow_the_stack() {
        let mut s = String::from("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\n");
        for _ in 0..200_000 {
            s.push_str("JOINT j\n{\nOFFSET 0 1 0\n");
        }
        // Unbalanced: an error, not a crash.
        let (_, m) = bad(s.as_bytes());
        assert!(m.contains("unbalanced braces"), "{m}");
    }

    #[test]
    fn unit_option_and_guess() {
        let t = read(Path::new("t.bvh"), TWO.as_bytes(), &opts("cm")).unwrap();
        assert_eq!(t.source.metres_per_unit, 0.01);
        assert_eq!(t.skeleton.unwrap().joints[1].offset, Vector3::new(0.0, 0.1, 0.0));
        assert!(read(Path::new("t.bvh"), TWO.as_bytes(), &opts("furlong")).is_err());
        let t = read(Path::new("t.bvh"), TWO.as_bytes(), &opts("0.5")).unwrap();
        assert_eq!(t.source.metres_per_unit, 0.5);
        // TWO spans 15 units: CMU-sized.
        let t = read(Path::new("t.bvh"), TWO.as_bytes(), &ReadOptions::default()).unwrap();
        assert_eq!((t.source.unit.as_str(), t.source.unit_origin.as_str()), ("cmu", "guess"));
        assert_eq!(guess_unit(2.4).0, "m");
        assert_eq!(guess_unit(40.0).0, "cmu");
        assert_eq!(guess_unit(94.0).0, "in");
        assert_eq!(guess_unit(240.0).0, "cm");
        assert_eq!(guess_unit(2400.0).0, "mm");
        assert_eq!(guess_unit(0.0).0, "cm");
    }

    #[test]
    fn span_is_the_longest_bone_path() {
        // A Y: root with two arms of 3 and 4 and a stem of 10 above the root's child.
        let o = |x: f64| Vector3::new(x, 0.0, 0.0);
        let nodes = vec![(None, o(100.0)), (Some(0), o(10.0)), (Some(1), o(3.0)), (Some(1), o(4.0))];
        assert_eq!(span(&nodes), 14.0);
        let nodes = vec![(None, o(0.0)), (Some(0), o(10.0)), (Some(0), o(2.0))];
        assert_eq!(span(&nodes), 12.0);
    }

    #[test]
    fn fast_number_path_matches_std() {
        let samples = [
            "0",
            "-0",
            "1",
            "-1.5",
            "0.1",
            ".5",
            "5.",
            "1e5",
            "1E-5",
            "2.5e+3",
            "-3.88251e-18",
            "1.00586e-15",
            "123456789012345678",
            "0.000000000000000000001234",
            "9007199254740993",
            "1.7976931348623157e308",
            "4.9e-324",
            "93.9241",
            "0.0333333",
            "-200.7184",
            "12345678901234567890123",
            "1.0000000000000002",
        ];
        for s in samples {
            let (v, end) = parse_f64(s.as_bytes(), 0);
            assert_eq!(end, s.len());
            assert_eq!(v.map(f64::to_bits), Some(s.parse::<f64>().unwrap().to_bits()), "{s}");
        }
        // Pseudo-random decimals of up to 9 digits and exponents.
        let mut x: u64 = 0x9E3779B97F4A7C15;
        for _ in 0..20_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let m = x % 1_000_000_000;
            let d = (x >> 32) % 10;
            let s = format!(
                "{}{}e{}",
                if x & 1 == 0 { "-" } else { "" },
                m as f64 / 10f64.powi(d as i32),
                (x >> 40) % 30
            );
            let (v, _) = parse_f64(s.as_bytes(), 0);
            assert_eq!(v.map(f64::to_bits), Some(s.parse::<f64>().unwrap().to_bits()), "{s}");
        }
        for s in ["", "-", ".", "e5", "1e", "1.2.3", "1-2", "--1", "0x10", "nan", "inf"] {
            assert_eq!(parse_f64(s.as_bytes(), 0).0, None, "{s}");
        }
    }

    proptest::proptest! {
        /// The number parser gives exactly `str::parse`'s bits for any decimal: signs, leading zeros,
        /// up to 30 digits in each part, a missing part, exponents of any sign and size; whatever follows
        /// the delimiter does not matter.
        #[test]
        fn number_parser_is_bit_identical_to_std(
            sign in proptest::sample::select(vec!["", "-", "+"]),
            int in "[0-9]{0,30}",
            frac in proptest::option::of("[0-9]{0,30}"),
            exp in proptest::option::of(("[eE]", proptest::sample::select(vec!["", "-", "+"]), "[0-9]{1,4}")),
            after in proptest::sample::select(vec!["", " ", "\t", "\n", "\r\n", " 12.5 -3"]),
        ) {
            let mut tok = format!("{sign}{int}");
            if let Some(f) = &frac {
                tok.push('.');
                tok.push_str(f);
            }
            if let Some((e, es, ed)) = &exp {
                tok.push_str(&format!("{e}{es}{ed}"));
            }
            let digits = int.len() + frac.as_ref().map_or(0, |f| f.len());
            proptest::prop_assume!(digits > 0);
            let want = tok.parse::<f64>().expect("a decimal std parses");
            let text = format!("{tok}{after}");
            let (got, end) = parse_f64(text.as_bytes(), 0);
            proptest::prop_assert_eq!(end, tok.len());
            proptest::prop_assert_eq!(got.map(f64::to_bits), Some(want.to_bits()), "{}", tok);
            if want.is_finite() {
                proptest::prop_assert_eq!(number(tok.as_bytes()).map(f64::to_bits), Ok(want.to_bits()));
            }
        }
    }

    proptest::proptest! {
        /// A whole motion row read by [`Parser::row`]: every value `str::parse`'s bits (as the mantissa and
        /// power of ten it leaves, divided), whatever the separators, line endings and number forms (short
        /// decimals, long ones, exponents); a row with a value too many or too few is an error naming the
        /// count, and after a good row the parser stands at the next.
        #[test]
        fn motion_row_values_are_std_bits(
            toks in proptest::collection::vec(
                proptest::prop_oneof![
                    "-?[0-9]{1,3}\\.[0-9]{1,6}",
                    "-?[0-9]{1,7}",
                    "-?[0-9]{0,12}\\.[0-9]{1,12}",
                    "-?[0-9]\\.[0-9]{1,5}[eE][-+]?[0-9]{1,2}",
                ],
                1..90,
            ),
            seps in proptest::collection::vec(proptest::sample::select(vec![" ", "\t", "  ", " \t "]), 90),
            lead in proptest::sample::select(vec!["", " ", "\t"]),
            end in proptest::sample::select(vec!["\n", "\r\n", "\r", " \n", " \t\r\n"]),
            last in proptest::bool::ANY,
            expect_delta in proptest::sample::select(vec![0i32, 0, 0, -1, 1]),
        ) {
            let mut line = lead.to_string();
            for (i, t) in toks.iter().enumerate() {
                if i > 0 {
                    line.push_str(seps[i]);
                }
                line.push_str(t);
            }
            let n = (toks.len() as i32 + expect_delta).max(1) as usize;
            // The file's last row (no line end), or a row with another after it.
            let next: &[u8] = if last { b"" } else { b"1 2 3\n" };
            let text = if last { line } else { format!("{line}{end}1 2 3\n") };
            let mut p = Parser::new(Path::new("t.bvh"), text.as_bytes());
            let (mut row, mut pows) = (vec![0.0; n], vec![0u8; n]);
            let r = p.row(&mut row, &mut pows, 0, 2);
            if n != toks.len() {
                let e = r.expect_err("a row with the wrong count is refused").to_string();
                proptest::prop_assert!(e.contains(&format!("expected {n}")), "{}", e);
            } else {
                r.expect("the row reads");
                for (k, t) in toks.iter().enumerate() {
                    let got = row[k] / POW10[pows[k] as usize];
                    proptest::prop_assert_eq!(got.to_bits(), t.parse::<f64>().unwrap().to_bits(), "{}", t);
                }
                // The parser stands at the next row.
                proptest::prop_assert_eq!(&text.as_bytes()[p.pos..], next);
            }
        }
    }

    /// Every number of every motion row of every real BVH file (../shared/data/bvh) through the reader's
    /// row parser: `str::parse`'s exact bits for each (the reader's positions divide exactly so; its
    /// angles use the reciprocal, tested with the sines). Skips when ../shared is absent.
    #[test]
    fn real_files_motion_values_are_std_bits() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/bvh");
        let Ok(entries) = std::fs::read_dir(&dir) else {
            eprintln!("skipped: {} absent", dir.display());
            return;
        };
        let mut files = 0;
        let mut values = 0usize;
        for e in entries.flatten() {
            let path = e.path();
            let bytes = std::fs::read(&path).unwrap();
            let mut p = Parser::new(&path, &bytes);
            let h = p.hierarchy().unwrap();
            let header = p.motion_header(&h).unwrap();
            let (mut row, mut pows) = (vec![0.0; h.channels], vec![0u8; h.channels]);
            for f in 0..header.frames {
                p.skip_ws();
                let text = std::str::from_utf8(&bytes[p.pos..]).unwrap();
                let want: Vec<u64> = text
                    .split(['\n', '\r'])
                    .next()
                    .unwrap()
                    .split_ascii_whitespace()
                    .map(|t| t.parse::<f64>().unwrap().to_bits())
                    .collect();
                p.row(&mut row, &mut pows, f, header.frames).unwrap();
                let got: Vec<u64> =
                    row.iter().zip(&pows).map(|(m, &k)| (m / POW10[k as usize]).to_bits()).collect();
                assert_eq!(got, want, "{} frame {}", path.display(), f + 1);
                values += got.len();
            }
            files += 1;
        }
        assert!(files >= 10, "{files} BVH files in {}", dir.display());
        eprintln!("{files} files, {values} values, every one std's bits");
    }

    #[test]
    fn fast_sin_cos_matches_std() {
        // std's argument deg * pi / 360 carries its own rounding (about 1e-16 of its size), so the bound
        // grows with the angle.
        let mut worst: f64 = 0.0;
        for i in -200_000..=200_000 {
            let deg = i as f64 * 0.0137;
            let (s, c) = sin_cos_half_degrees(deg);
            let h = deg.to_radians() * 0.5;
            let (s0, c0) = h.sin_cos();
            worst = worst.max((s - s0).abs().max((c - c0).abs()) / (1.0 + h.abs()));
        }
        assert!(worst < 4e-16, "worst {worst}");
        assert_eq!(sin_cos_half_degrees(0.0), (0.0, 1.0));
        assert_eq!(sin_cos_half_degrees(180.0), (1.0, 0.0));
        assert_eq!(sin_cos_half_degrees(-180.0), (-1.0, 0.0));
        assert_eq!(sin_cos_half_degrees(360.0), (0.0, -1.0));
        let (s, c) = sin_cos_half_degrees(1e300);
        assert!(s.is_finite() && c.is_finite() && (s * s + c * c - 1.0).abs() < 1e-15);
    }

    #[test]
    fn half_angle_table_matches_std() {
        let table = HalfAngles::new();
        let mut worst: f64 = 0.0;
        let mut x: u64 = 0x9E3779B97F4A7C15;
        for i in -200_000..=200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            // A regular sweep, and the decimals of motion rows (4 places) from pseudo-random mantissas.
            for deg in [i as f64 * 0.0137, (x % 7_200_000) as f64 / 1e4 - 360.0] {
                let (s, c) = table.sin_cos(deg);
                let h = deg.to_radians() * 0.5;
                let (s0, c0) = h.sin_cos();
                worst = worst.max((s - s0).abs().max((c - c0).abs()) / (1.0 + h.abs()));
            }
        }
        assert!(worst < 4e-16, "worst {worst}");
        for k in -8..=8 {
            let deg = 180.0 * k as f64;
            assert_eq!(table.sin_cos(deg), sin_cos_half_degrees(deg), "{deg}");
        }
        assert_eq!(table.sin_cos(180.0), (1.0, 0.0));
        assert_eq!(table.sin_cos(-180.0), (-1.0, 0.0));
        let (s, c) = table.sin_cos(2e9);
        assert!((s * s + c * c - 1.0).abs() < 1e-15);
    }

    #[test]
    fn read_bytes_dispatches_by_content_and_extension() {
        let t =
            crate::read::read_bytes(Path::new("x.txt"), format!("\n  {TWO}").as_bytes(), &opts("m")).unwrap();
        assert_eq!(t.frames, 2);
        let e = crate::read::read_bytes(Path::new("x.bvh"), b"garbage", &opts("m")).unwrap_err();
        assert!(matches!(e, Error::Parse { place: Place::Line(1), .. }), "{e}");
        let e = crate::read::read_bytes(Path::new("x.txt"), b"garbage", &opts("m")).unwrap_err();
        assert!(matches!(e, Error::Unsupported { .. }), "{e}");
    }
}
