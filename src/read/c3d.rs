//! C3D reader: a C3D file (Intel, DEC or MIPS; integer or float storage) into a [`Take`].
//!
//! Follows the C3D user guide (c3d.org). What it resolves, so nothing downstream sees it:
//! - processor types 84 (Intel, little-endian IEEE), 85 (DEC: little-endian words, VAX F-floats) and
//!   86 (MIPS/SGI: big-endian IEEE);
//! - integer storage (positions × `POINT:SCALE`) and float storage (negative scale);
//! - the residual word (4th value of a point; for float files the 4th float's integer value): negative
//!   means the point is invalid, a gap (position NaN, residual −1). Otherwise the low byte × |scale| is the
//!   residual and the high byte the camera mask. A valid point with a large residual byte stays valid.
//!   A point at exactly (0, 0, 0) with a non-negative residual is **kept valid**, as the spec says (some
//!   writers mark gaps that way; we say how many such samples a file has in a warning, never guess);
//! - frame counts past the header's 16-bit words (`POINT:FRAMES` as float or int, `POINT:LONG_FRAMES`,
//!   `TRIAL:ACTUAL_START_FIELD`/`ACTUAL_END_FIELD`, and the data length of the file);
//! - `POINT:LABELS`, `LABELS2`, ... and `DESCRIPTIONS`, `DESCRIPTIONS2`, ...; default labels `M001`, ...;
//! - `POINT:UNITS` (guessed from the data's range, with a warning, when absent) and `POINT:Y_SCREEN`
//!   for the up axis (default +Z), converted to the Take's metres and +Y up;
//! - events from the `EVENT` group (origin "parameters") and the header event table (origin "header");
//! - analog channels decoded as `(raw − OFFSET) × SCALE × GEN_SCALE` (`ANALOG:FORMAT` "UNSIGNED" or signed);
//! - every parameter kept raw in [`Take::parameters`] so the writer can give them back;
//! - the first frame from header word 4, or from `TRIAL:ACTUAL_START_FIELD` when the file has it (the
//!   header word is 16-bit), with a warning when they differ.
//!
//! Not kept: the header event table's display flags, and a float file's residual word beyond its
//! integer value (the spec's reading; some writers store a float residual there, which reads as 0).
//!
//! The parameter walk is bounded by the section's block count: records may lack a terminator or be
//! followed by stale records; corrupt records are skipped with a warning. Where the header and the
//! parameters disagree (rate, frame count, scale, data start, ...) the parameters win and a warning names
//! the disagreement. A file that cannot be read is an error naming the byte offset and what was expected;
//! counts are checked against the file length before anything is allocated.
//!
//! Rotation data (the `ROTATION` group of Theia3D and Visual3D) becomes the Take's skeleton
//! ([`crate::read::c3d_rotation`]). What it does not do: no segmentation, no writing (see
//! `crate::write::c3d`).

use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use crate::take::{
    Analog, Event, FloatSamples, Format, IntSamples, Markers, Parameter, ParameterGroup, ParameterValue,
    Samples as TakeSamples, Source, Take, UpAxis,
};
use crate::{Error, Result};

/// One C3D block: the unit of the header, parameter and data sections.
pub const BLOCK: usize = 512;

/// The most points, analog channels or rotation segments a C3D counts: what its 16-bit words hold.
pub const MAX_COUNT: usize = 65535;

/// What the reader may be told.
#[derive(Debug, Clone, Copy, Default)]
pub struct Options {
    /// Read the coordinates of samples flagged invalid (residual word < 0) as valid points, with residual
    /// 0, for writers that flag every sample although their coordinates are real; said in a warning.
    pub ignore_residual: bool,
}

/// How the warning of a file cut short begins (the take holds the frames before the cut): a caller that
/// must tell a partial take from a whole one (`batch`'s status) looks for it with [`is_truncation`].
pub const TRUNCATED: &str = "the file ends after";

/// How the warning of a file whose every sample is flagged invalid begins (see [`is_truncation`]).
pub const ALL_INVALID: &str = "no motion:";

/// Whether a reader warning says the file was cut short.
pub fn is_truncation(warning: &str) -> bool {
    warning.starts_with(TRUNCATED)
}

/// The processor type of a C3D file: how its numbers are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Processor {
    /// 84: little-endian, IEEE floats.
    Intel,
    /// 85: little-endian 16-bit words, VAX F-floats.
    Dec,
    /// 86: big-endian, IEEE floats (SGI/MIPS).
    Mips,
}

impl Processor {
    /// The processor from the parameter section's 4th byte.
    pub fn from_code(code: u8) -> Option<Processor> {
        match code {
            84 => Some(Processor::Intel),
            85 => Some(Processor::Dec),
            86 => Some(Processor::Mips),
            _ => None,
        }
    }

    /// The name recorded in [`Source::processor`].
    pub fn name(self) -> &'static str {
        match self {
            Processor::Intel => "intel",
            Processor::Dec => "dec",
            Processor::Mips => "mips",
        }
    }

    #[inline]
    fn i16(self, b: [u8; 2]) -> i16 {
        match self {
            Processor::Mips => i16::from_be_bytes(b),
            _ => i16::from_le_bytes(b),
        }
    }

    #[inline]
    fn u16(self, b: [u8; 2]) -> u16 {
        self.i16(b) as u16
    }

    #[inline]
    pub(crate) fn f32(self, b: [u8; 4]) -> f32 {
        match self {
            Processor::Intel => f32::from_le_bytes(b),
            Processor::Mips => f32::from_be_bytes(b),
            Processor::Dec => dec_f32(b),
        }
    }
}

/// A VAX F-float (as DEC C3D files store it) to IEEE. The two 16-bit words are little-endian and the high
/// word comes first; with them swapped the bit layout is IEEE's, but the exponent bias is 128 (not 127)
/// and the hidden bit is 0.5 (not 1), hence the division by 4. Exponent 0 is zero in VAX.
fn dec_f32(b: [u8; 4]) -> f32 {
    let bits = u32::from_le_bytes([b[2], b[3], b[0], b[1]]);
    let exponent = (bits >> 23) & 0xff;
    match exponent {
        0 => 0.0,
        // IEEE would read exponent 255 as inf/NaN; VAX it is a number: build it from exponent 254.
        255 => f32::from_bits((bits & !(0xff << 23)) | (254 << 23)) / 2.0,
        _ => f32::from_bits(bits) / 4.0,
    }
}

#[inline]
fn arr<const N: usize>(bytes: &[u8], offset: usize) -> Option<[u8; N]> {
    bytes.get(offset..offset.checked_add(N)?)?.first_chunk::<N>().copied()
}

/// A key that marks the header's event table as carrying 4-character labels.
const EVENT_KEY: u16 = 12345;
/// Header byte offsets (word `w`, 1-based, is at byte `2 (w − 1)`).
const H_EVENT_KEY: usize = 298;
const H_EVENT_COUNT: usize = 300;
const H_EVENT_TIMES: usize = 304;
const H_EVENT_FLAGS: usize = 376;
const H_EVENT_LABELS: usize = 396;
/// The header event table holds at most 18 events.
pub const HEADER_EVENTS_MAX: usize = 18;

/// The header as read (16-bit fields as unsigned).
#[derive(Debug, Clone)]
struct Header {
    points: u16,
    analog_words: u16,
    first_frame: u16,
    last_frame: u16,
    scale: f32,
    data_start: u16,
    analog_per_frame: u16,
    rate: f32,
    events: Vec<Event>,
}

fn parse_header(path: &Path, head: &[u8], proc: Processor) -> Result<Header> {
    let word = |w: usize| arr::<2>(head, 2 * (w - 1)).map(|b| proc.u16(b));
    let float = |w: usize| arr::<4>(head, 2 * (w - 1)).map(|b| proc.f32(b));
    let short = |what: &str| {
        Error::at_byte(path, head.len() as u64, format!("file ends inside the header, reading {what}"))
    };
    let mut header = Header {
        points: word(2).ok_or_else(|| short("the point count"))?,
        analog_words: word(3).ok_or_else(|| short("the analog count"))?,
        first_frame: word(4).ok_or_else(|| short("the first frame"))?,
        last_frame: word(5).ok_or_else(|| short("the last frame"))?,
        scale: float(7).ok_or_else(|| short("the scale"))?,
        data_start: word(9).ok_or_else(|| short("the data start"))?,
        analog_per_frame: word(10).ok_or_else(|| short("the analog samples per frame"))?,
        rate: float(11).ok_or_else(|| short("the frame rate"))?,
        events: Vec::new(),
    };
    let count = arr::<2>(head, H_EVENT_COUNT).map(|b| proc.u16(b)).unwrap_or(0) as usize;
    let key = arr::<2>(head, H_EVENT_KEY).map(|b| proc.u16(b)).unwrap_or(0);
    if count > 0 && count <= HEADER_EVENTS_MAX && head.len() >= BLOCK {
        for i in 0..count {
            let time = arr::<4>(head, H_EVENT_TIMES + 4 * i).map(|b| proc.f32(b)).unwrap_or(f32::NAN);
            let label = if key == EVENT_KEY {
                head.get(H_EVENT_LABELS + 4 * i..H_EVENT_LABELS + 4 * i + 4).map(text).unwrap_or_default()
            } else {
                String::new()
            };
            let _flag = head.get(H_EVENT_FLAGS + i);
            header.events.push(Event {
                label,
                context: String::new(),
                time: time as f64,
                description: String::new(),
                origin: "header".into(),
            });
        }
    }
    Ok(header)
}

/// Bytes as text: UTF-8 when valid, else Latin-1 (every byte a char, so nothing is lost), trimmed of
/// spaces and NULs at both ends.
fn text(bytes: &[u8]) -> String {
    let s = match std::str::from_utf8(bytes) {
        Ok(s) => s.to_string(),
        Err(_) => bytes.iter().map(|&b| b as char).collect(),
    };
    s.trim_matches(|c: char| c == ' ' || c == '\0').to_string()
}

/// Walks the parameter section at `start` (byte offset), bounded by `end`. Returns the groups in file
/// order; corrupt or stale records end the walk or are skipped, each with a warning.
fn parse_parameters(
    head: &[u8],
    start: usize,
    end: usize,
    proc: Processor,
    warnings: &mut Vec<String>,
) -> Vec<ParameterGroup> {
    // (group id, group) in file order, and parameters by group id.
    let mut groups: Vec<(i8, ParameterGroup)> = Vec::new();
    let mut params: Vec<(i8, usize, Parameter)> = Vec::new();
    let end = end.min(head.len());
    let mut pos = start + 4;
    let mut records = 0usize;
    while pos + 2 <= end {
        let Some(&len_byte) = head.get(pos) else { break };
        let name_len = (len_byte as i8).unsigned_abs() as usize;
        let locked = (len_byte as i8) < 0;
        if name_len == 0 {
            break;
        }
        let gid = head.get(pos + 1).copied().unwrap_or(0) as i8;
        let record = parse_record(head, pos, end, name_len, gid, proc);
        records += 1;
        let next = match record {
            Ok(rec) => {
                match rec.body {
                    Body::Group { description } => {
                        if groups.iter().any(|(g, _)| *g == gid) {
                            warnings.push(format!(
                                "parameter section: duplicate group id {} ({}) at byte {pos} ignored",
                                -(gid as i16),
                                rec.name
                            ));
                        } else {
                            groups.push((
                                gid,
                                ParameterGroup { name: rec.name, description, parameters: Vec::new() },
                            ));
                        }
                    }
                    Body::Parameter { dimensions, value, description } => {
                        params.push((
                            gid,
                            pos,
                            Parameter { name: rec.name, description, dimensions, value, locked },
                        ));
                    }
                }
                rec.next
            }
            Err((message, next)) => {
                warnings.push(format!("parameter section: record at byte {pos} skipped: {message}"));
                next
            }
        };
        match next {
            Some(n) if n > pos && n < end => pos = n,
            Some(n) if n > end => {
                // A next-offset past the section: either the last record (some writers) or a stale one.
                if n > end + BLOCK {
                    warnings.push(format!(
                        "parameter section: record at byte {pos} points to byte {n}, past the section's end \
                         at byte {end}; walk stopped there"
                    ));
                }
                break;
            }
            _ => break,
        }
        if records > 1 << 16 {
            break;
        }
    }
    // Attach parameters to their groups; keep the first of duplicate names.
    for (gid, pos, p) in params {
        match groups.iter_mut().find(|(g, _)| *g == -gid) {
            Some((_, group)) => {
                if group.parameters.iter().any(|q| q.name.eq_ignore_ascii_case(&p.name)) {
                    warnings.push(format!(
                        "parameter section: duplicate parameter {}:{} at byte {pos} ignored",
                        group.name, p.name
                    ));
                } else {
                    group.parameters.push(p);
                }
            }
            None => warnings.push(format!(
                "parameter section: parameter {} at byte {pos} belongs to group id {gid}, which the file does not \
                 define; dropped",
                p.name
            )),
        }
    }
    groups.into_iter().map(|(_, g)| g).collect()
}

struct Record {
    name: String,
    next: Option<usize>,
    body: Body,
}

enum Body {
    Group { description: String },
    Parameter { dimensions: Vec<usize>, value: ParameterValue, description: String },
}

/// One record at `pos`. On error, returns the message and the next-offset if it could be read, so the walk
/// can skip the record.
fn parse_record(
    head: &[u8],
    pos: usize,
    end: usize,
    name_len: usize,
    gid: i8,
    proc: Processor,
) -> std::result::Result<Record, (String, Option<usize>)> {
    let get = |a: usize, n: usize| if a + n <= end { head.get(a..a + n) } else { None };
    let name_bytes = get(pos + 2, name_len).ok_or(("name runs past the section".to_string(), None))?;
    let name = text(name_bytes);
    let off_pos = pos + 2 + name_len;
    let next_raw = get(off_pos, 2)
        .and_then(|b| b.first_chunk::<2>().copied())
        .map(|b| proc.u16(b))
        .ok_or(("next-offset runs past the section".to_string(), None))?;
    let next = if next_raw == 0 { None } else { Some(off_pos + next_raw as usize) };
    let fail = |m: String| (m, next);
    if gid == 0 {
        return Err(fail(format!("group id 0 for {name:?}")));
    }
    if !name_bytes.iter().all(|b| b.is_ascii_graphic()) {
        return Err(fail(format!("name {name:?} is not printable ASCII")));
    }
    if gid < 0 {
        let dlen = *get(off_pos + 2, 1)
            .and_then(|b| b.first())
            .ok_or_else(|| fail("group description length past the section".into()))?
            as usize;
        let description = get(off_pos + 3, dlen).map(text).unwrap_or_default();
        return Ok(Record { name, next, body: Body::Group { description } });
    }
    let header = get(off_pos + 2, 2).ok_or_else(|| fail("parameter type past the section".into()))?;
    let (kind, ndims) = (header[0] as i8, header[1] as usize);
    let elem = match kind {
        -1 | 1 => 1,
        2 => 2,
        4 => 4,
        k => return Err(fail(format!("parameter {name}: type {k} (expected -1, 1, 2 or 4)"))),
    };
    let dims_bytes = get(off_pos + 4, ndims)
        .ok_or_else(|| fail(format!("parameter {name}: dimensions past the section")))?;
    let dimensions: Vec<usize> = dims_bytes.iter().map(|&d| d as usize).collect();
    let count = dimensions
        .iter()
        .try_fold(1usize, |a, &d| a.checked_mul(d))
        .filter(|&c| c <= end)
        .ok_or_else(|| fail(format!("parameter {name}: dimensions {dimensions:?} overflow")))?;
    let data_pos = off_pos + 4 + ndims;
    let data = get(data_pos, count * elem).ok_or_else(|| {
        fail(format!("parameter {name}: {count} values of {elem} bytes run past the section"))
    })?;
    let value = match kind {
        -1 => ParameterValue::Char(data.to_vec()),
        1 => ParameterValue::Byte(data.to_vec()),
        2 => ParameterValue::Int16(
            data.chunks_exact(2).filter_map(|c| c.first_chunk::<2>()).map(|&b| proc.i16(b)).collect(),
        ),
        _ => ParameterValue::Float(
            data.chunks_exact(4).filter_map(|c| c.first_chunk::<4>()).map(|&b| proc.f32(b)).collect(),
        ),
    };
    let dpos = data_pos + count * elem;
    let description = match get(dpos, 1).and_then(|b| b.first()) {
        Some(&dlen) => get(dpos + 1, dlen as usize).map(text).unwrap_or_default(),
        None => String::new(),
    };
    Ok(Record { name, next, body: Body::Parameter { dimensions, value, description } })
}

/// Finds a parameter by group and name (case-insensitive).
pub fn find<'a>(groups: &'a [ParameterGroup], group: &str, name: &str) -> Option<&'a Parameter> {
    groups
        .iter()
        .filter(|g| g.name.eq_ignore_ascii_case(group))
        .flat_map(|g| g.parameters.iter())
        .find(|p| p.name.eq_ignore_ascii_case(name))
}

/// Finds a parameter of one group by name (case-insensitive).
pub fn find_in<'a>(group: &'a ParameterGroup, name: &str) -> Option<&'a Parameter> {
    group.parameters.iter().find(|p| p.name.eq_ignore_ascii_case(name))
}

/// The first string of a group's char parameter.
pub fn strings_of(group: &ParameterGroup, name: &str) -> Option<String> {
    find_in(group, name).map(strings).and_then(|s| s.into_iter().next())
}

/// Numbers of a parameter (int16 as signed), empty for text.
pub fn numbers(p: &Parameter) -> Vec<f64> {
    match &p.value {
        ParameterValue::Int16(v) => v.iter().map(|&x| x as f64).collect(),
        ParameterValue::Float(v) => v.iter().map(|&x| x as f64).collect(),
        ParameterValue::Byte(v) => v.iter().map(|&x| x as f64).collect(),
        ParameterValue::Char(_) => Vec::new(),
    }
}

/// The first number of a parameter, int16 read as unsigned (counts and block numbers past 32767).
fn first_unsigned(p: &Parameter) -> Option<f64> {
    match &p.value {
        ParameterValue::Int16(v) => v.first().map(|&x| x as u16 as f64),
        ParameterValue::Float(v) => v.first().map(|&x| x as f64),
        ParameterValue::Byte(v) => v.first().map(|&x| x as f64),
        ParameterValue::Char(_) => None,
    }
}

/// The strings of a char parameter: the first dimension is the length, the rest the count.
pub fn strings(p: &Parameter) -> Vec<String> {
    let ParameterValue::Char(bytes) = &p.value else { return Vec::new() };
    match p.dimensions.first() {
        None => vec![text(bytes)],
        Some(0) => Vec::new(),
        Some(&len) => bytes.chunks(len).map(text).collect(),
    }
}

/// `NAME`, `NAME2`, `NAME3`, ... of a group, concatenated (labels past 255 continue that way).
fn strings_multi(groups: &[ParameterGroup], group: &str, name: &str) -> Option<Vec<String>> {
    let mut out = strings(find(groups, group, name)?);
    for k in 2.. {
        match find(groups, group, &format!("{name}{k}")) {
            Some(p) => out.extend(strings(p)),
            None => break,
        }
    }
    Some(out)
}

fn numbers_multi(groups: &[ParameterGroup], group: &str, name: &str) -> Option<Vec<f64>> {
    let mut out = numbers(find(groups, group, name)?);
    for k in 2.. {
        match find(groups, group, &format!("{name}{k}")) {
            Some(p) => out.extend(numbers(p)),
            None => break,
        }
    }
    Some(out)
}

/// A TRIAL field: two int16 words, low then high.
fn trial_field(groups: &[ParameterGroup], name: &str) -> Option<u64> {
    let p = find(groups, "TRIAL", name)?;
    match &p.value {
        ParameterValue::Int16(v) if !v.is_empty() => {
            let lo = v[0] as u16 as u64;
            let hi = v.get(1).map(|&h| h as u16 as u64).unwrap_or(0);
            Some(lo + (hi << 16))
        }
        ParameterValue::Float(v) => v.first().filter(|x| x.is_finite() && **x >= 0.0).map(|&x| x as u64),
        _ => None,
    }
}

/// Metres per unit for a C3D unit name.
pub fn metres_per_unit(unit: &str) -> Option<f64> {
    match unit.trim().to_ascii_lowercase().as_str() {
        "mm" | "millimeter" | "millimeters" | "millimetre" | "millimetres" => Some(0.001),
        "cm" | "centimeter" | "centimeters" | "centimetre" | "centimetres" => Some(0.01),
        "m" | "meter" | "meters" | "metre" | "metres" => Some(1.0),
        "in" | "inch" | "inches" => Some(0.0254),
        "ft" | "feet" => Some(0.3048),
        _ => None,
    }
}

/// Everything known before the data: where it is, how it is laid out, and the metadata.
#[derive(Debug, Clone)]
pub struct Layout {
    pub processor: Processor,
    pub float: bool,
    /// POINT:SCALE as chosen (negative for float storage).
    pub scale: f64,
    pub points: usize,
    pub analog_channels: usize,
    pub analog_per_frame: usize,
    pub analog_unsigned: bool,
    /// Byte offset of the first frame.
    pub data_offset: usize,
    pub frames: usize,
    pub frame_bytes: usize,
    pub rate: f64,
    pub first_frame: i64,
}

/// The header and parameters, resolved; the data comes after.
struct Head {
    layout: Layout,
    groups: Vec<ParameterGroup>,
    warnings: Vec<String>,
    labels: Vec<String>,
    descriptions: Vec<String>,
    unit: Option<String>,
    up_axis: UpAxis,
    events: Vec<Event>,
    analog: Option<Analog>,
    software: Option<String>,
}

/// How many bytes of the file [`parse_head`] needs: the header and the parameter section (and, when the
/// section is not where we expect, everything up to the data).
fn head_len(first_block: &[u8], second: Option<&[u8]>, file_len: usize) -> usize {
    let pblock = first_block.first().copied().unwrap_or(0) as usize;
    let mut need = BLOCK;
    if pblock >= 1 {
        let start = (pblock - 1) * BLOCK;
        let nblocks = second.and_then(|s| s.get(2)).copied().unwrap_or(0).max(1) as usize;
        need = need.max(start + nblocks * BLOCK);
    }
    need.min(file_len)
}

fn parse_head(path: &Path, head: &[u8], file_len: usize) -> Result<Head> {
    let mut warnings = Vec::new();
    if head.len() < BLOCK {
        return Err(Error::at_byte(
            path,
            head.len() as u64,
            format!("file ends inside the 512-byte header ({} bytes)", head.len()),
        ));
    }
    if head.get(1) != Some(&0x50) {
        return Err(Error::at_byte(
            path,
            1,
            format!("expected the C3D key 0x50, found {:#04x}", head.get(1).copied().unwrap_or(0)),
        ));
    }
    let pblock = head[0] as usize;
    // The processor type is in the parameter section's 4th byte.
    let pstart = pblock.saturating_sub(1) * BLOCK;
    let mut proc = Processor::Intel;
    let mut groups = Vec::new();
    let psection = if pblock >= 2 { head.get(pstart..pstart + 4) } else { None };
    if pblock >= 2 && psection.is_none() && pstart + 4 > file_len {
        // The header points past the end of the file: nothing after it can be read as the header says
        // (its point and frame counts are unverifiable), so the file is refused, not read from the
        // header alone (a 3-KB file then claimed 60,453 markers).
        return Err(Error::at_byte(
            path,
            0,
            format!(
                "the parameter section cannot be found: the header names block {pblock} (byte {pstart}), \
                 past the end of the file ({file_len} bytes, {} blocks)",
                file_len.div_ceil(BLOCK)
            ),
        ));
    }
    match psection {
        None => warnings.push(format!(
            "no parameter section (header names block {pblock}, file has {} blocks); read from the header \
             alone, as Intel",
            file_len.div_ceil(BLOCK)
        )),
        Some(ps) => {
            match Processor::from_code(ps[3]) {
                Some(p) => proc = p,
                None => warnings.push(format!(
                    "byte {}: processor type {} is not 84, 85 or 86; read as Intel",
                    pstart + 3,
                    ps[3]
                )),
            }
            let nblocks = ps[2] as usize;
            let end = if nblocks > 0 { pstart + nblocks * BLOCK } else { pstart + BLOCK };
            let mut walk = Vec::new();
            groups = parse_parameters(head, pstart, end, proc, &mut walk);
            if groups.is_empty() && Processor::from_code(ps[3]).is_none() {
                // Neither a processor type nor one readable record: the header points at something else.
                // Refused in one line; the walk's complaints about the garbage it found are not the cause.
                return Err(Error::at_byte(
                    path,
                    0,
                    format!(
                        "the parameter section cannot be found: the header names block {pblock} (byte {pstart}), \
                         which holds no parameter record and processor type {} (expected 84, 85 or 86)",
                        ps[3]
                    ),
                ));
            }
            warnings.append(&mut walk);
            if groups.is_empty() {
                warnings.push(format!("the parameter section at byte {pstart} holds no parameters"));
            }
        }
    }
    let header = parse_header(path, head, proc)?;

    // Point count, scale, rate: the parameters win.
    let pick = |warnings: &mut Vec<String>, what: &str, h: f64, p: Option<f64>| -> f64 {
        match p {
            Some(p) if p.is_finite() => {
                let same = if h == 0.0 { p == 0.0 } else { ((p - h) / h).abs() < 1e-5 };
                if !same {
                    warnings.push(format!(
                        "header and parameters disagree on {what}: header {h}, parameter {p}; used {p}"
                    ));
                }
                p
            }
            _ => h,
        }
    };
    let has_params = !groups.is_empty();
    let points_f = pick(
        &mut warnings,
        "the point count (POINT:USED)",
        header.points as f64,
        find(&groups, "POINT", "USED").and_then(first_unsigned),
    );
    // A count past 16 bits is in no C3D (the header's word and an int16 parameter hold at most 65535), and a
    // take of no frames cannot bound it by the file's length: a float POINT:USED of 3e7 would name 30
    // million markers.
    if points_f > MAX_COUNT as f64 {
        return Err(Error::limit(
            path,
            2,
            format!("POINT:USED {points_f} is not a point count (at most {MAX_COUNT}, the 16-bit limit)"),
        ));
    }
    let mut points = points_f.max(0.0) as usize;
    let mut scale = pick(
        &mut warnings,
        "the point scale (POINT:SCALE)",
        header.scale as f64,
        find(&groups, "POINT", "SCALE").and_then(|p| numbers(p).first().copied()),
    );
    if !scale.is_finite() || scale == 0.0 {
        let fallback =
            if header.scale.is_finite() && header.scale != 0.0 { header.scale as f64 } else { -1.0 };
        warnings.push(format!("point scale {scale} is unusable; used {fallback}"));
        scale = fallback;
    }
    let float = scale < 0.0;
    if has_params && (header.scale < 0.0) != float && header.scale.is_finite() {
        warnings.push(format!(
            "header scale {} and POINT:SCALE {scale} disagree on the storage; read as {}",
            header.scale,
            if float { "float" } else { "int" }
        ));
    }
    let mut rate = pick(
        &mut warnings,
        "the frame rate (POINT:RATE)",
        header.rate as f64,
        find(&groups, "POINT", "RATE").and_then(|p| numbers(p).first().copied()),
    );
    if !(rate.is_finite() && rate > 0.0) {
        if header.rate.is_finite() && header.rate > 0.0 {
            warnings.push(format!("POINT:RATE {rate} is unusable; used the header's {}", header.rate));
            rate = header.rate as f64;
        } else {
            return Err(Error::at_byte(path, 20, format!("expected a positive frame rate, found {rate}")));
        }
    }

    // Analog layout.
    let word = if float { 4 } else { 2 };
    let analog_used = find(&groups, "ANALOG", "USED").and_then(first_unsigned);
    let analog_rate_p = find(&groups, "ANALOG", "RATE").and_then(|p| numbers(p).first().copied());
    let (mut channels, mut per_frame) = match (analog_used, header.analog_per_frame) {
        (Some(c), _) => {
            if c > MAX_COUNT as f64 {
                return Err(Error::limit(
                    path,
                    2,
                    format!("ANALOG:USED {c} is not a channel count (at most {MAX_COUNT}, the 16-bit limit)"),
                ));
            }
            let c = c.max(0.0) as usize;
            let spf = match analog_rate_p {
                Some(r) if c > 0 && r.is_finite() && r > 0.0 => (r / rate).round().max(1.0) as usize,
                _ if c > 0 && header.analog_per_frame > 0 => header.analog_per_frame as usize,
                _ if c > 0 => (header.analog_words as usize / c).max(1),
                _ => 0,
            };
            (c, spf)
        }
        (None, spf) if spf > 0 => (header.analog_words as usize / spf as usize, spf as usize),
        _ => (0, 0),
    };
    if channels.saturating_mul(per_frame) != header.analog_words as usize && has_params {
        warnings.push(format!(
            "header says {} analog samples per frame, parameters say {channels} channels × {per_frame}; used \
             the parameters",
            header.analog_words
        ));
    }
    if channels == 0 {
        per_frame = 0;
    }
    if per_frame == 0 {
        channels = 0;
    }
    let analog_unsigned = find(&groups, "ANALOG", "FORMAT")
        .map(strings)
        .and_then(|s| s.first().map(|f| f.eq_ignore_ascii_case("UNSIGNED")))
        .unwrap_or(false);

    // Data start.
    let data_block_p = find(&groups, "POINT", "DATA_START").and_then(first_unsigned).map(|b| b as usize);
    let mut data_block = header.data_start as usize;
    if let Some(b) = data_block_p
        && b != data_block
    {
        if b >= 1 && (b - 1) * BLOCK <= file_len {
            warnings.push(format!(
                "header and parameters disagree on the data start: header block {}, POINT:DATA_START {b}; \
                 used {b}",
                header.data_start
            ));
            data_block = b;
        } else {
            warnings.push(format!(
                "POINT:DATA_START {b} is outside the file; used the header's block {}",
                header.data_start
            ));
        }
    }
    if data_block == 0 {
        return Err(Error::at_byte(path, 16, "expected a data start block ≥ 1, found 0"));
    }
    let data_offset = (data_block - 1) * BLOCK;
    if data_offset > file_len {
        return Err(Error::at_byte(
            path,
            16,
            format!(
                "data start block {data_block} (byte {data_offset}) is past the end of the file ({file_len} bytes)"
            ),
        ));
    }
    // Frame count.
    let frame_bytes = points
        .checked_mul(4 * word)
        .and_then(|p| channels.checked_mul(per_frame)?.checked_mul(word)?.checked_add(p))
        .ok_or_else(|| {
            Error::limit(path, 2, format!("{points} points and {channels} analog channels overflow"))
        })?;
    let available = (file_len - data_offset).checked_div(frame_bytes).unwrap_or(usize::MAX);
    let header_frames = if header.last_frame >= header.first_frame {
        (header.last_frame - header.first_frame) as u64 + 1
    } else {
        0
    };
    let trial_start = trial_field(&groups, "ACTUAL_START_FIELD");
    let trial_end = trial_field(&groups, "ACTUAL_END_FIELD");
    let trial_frames = match (trial_start, trial_end) {
        (Some(s), Some(e)) if e >= s => Some(e - s + 1),
        _ => None,
    };
    let long_frames = find(&groups, "POINT", "LONG_FRAMES")
        .and_then(first_unsigned)
        .filter(|x| x.is_finite() && *x >= 0.0)
        .map(|x| x as u64);
    let point_frames = find(&groups, "POINT", "FRAMES")
        .and_then(first_unsigned)
        .filter(|x| x.is_finite() && *x >= 0.0)
        .map(|x| x as u64);
    let big = long_frames.or(trial_frames).filter(|&n| n > 65535);
    let mut frames: u64 = match (big, point_frames) {
        (Some(n), _) => n,
        (None, Some(n)) => n,
        (None, None) => header_frames,
    };
    if frames != header_frames && frames <= 65535 {
        warnings.push(format!(
            "header and parameters disagree on the frame count: header {header_frames} (frames {}..{}), \
             parameters {frames}; used {frames}",
            header.first_frame, header.last_frame
        ));
    }
    if frames == 65535 && available != usize::MAX && available as u64 > frames {
        warnings.push(format!(
            "frame count 65535 is the 16-bit limit and the file holds {available} frames; read {available}"
        ));
        frames = available as u64;
    }
    if frame_bytes > 0 && frames > available as u64 {
        let claimed = frames as u128 * frame_bytes as u128;
        if claimed > 2 * file_len as u128 + (1 << 20) {
            return Err(Error::limit(
                path,
                data_offset as u64,
                format!(
                    "{frames} frames of {frame_bytes} bytes ({claimed} bytes) from byte {data_offset} do not fit \
                     a {file_len}-byte file"
                ),
            ));
        }
        warnings.push(format!(
            "{TRUNCATED} {available} of {frames} frames (at byte {}); read {available}",
            data_offset + available * frame_bytes
        ));
        frames = available as u64;
    }
    if frame_bytes == 0 && frames > 10_000_000 {
        return Err(Error::limit(path, 8, format!("{frames} frames without data is not plausible")));
    }
    let frames = frames as usize;

    let first_frame = match trial_start {
        Some(s) if s != header.first_frame as u64 && has_params => {
            if s <= 65535 || header.first_frame != 65535 {
                warnings.push(format!(
                    "header and parameters disagree on the first frame: header {}, TRIAL:ACTUAL_START_FIELD {s}; \
                     used {s}",
                    header.first_frame
                ));
            }
            s as i64
        }
        _ => header.first_frame as i64,
    };

    // Labels and descriptions.
    let mut labels = strings_multi(&groups, "POINT", "LABELS").unwrap_or_default();
    if frames == 0 && labels.len() < points {
        // A take of no frames has no sample of any point: what is left of a point without a label is a
        // made-up name. Those are not made (fuzz finding 13: a 3-KB header of 65,499 points, and every
        // writer then wrote 65,499 names).
        warnings.push(format!(
            "the take has no frames, and POINT:LABELS names {} of its {points} points; kept the named ones",
            labels.len()
        ));
        points = labels.len();
    }
    if labels.len() < points {
        if has_params {
            warnings.push(format!(
                "POINT:LABELS has {} labels for {points} points; named the rest M###",
                labels.len()
            ));
        }
        for i in labels.len()..points {
            labels.push(format!("M{:03}", i + 1));
        }
    }
    labels.truncate(points);
    let mut descriptions = strings_multi(&groups, "POINT", "DESCRIPTIONS").unwrap_or_default();
    descriptions.resize(points, String::new());

    let unit = find(&groups, "POINT", "UNITS")
        .map(strings)
        .and_then(|s| s.into_iter().next())
        .filter(|s| !s.is_empty());

    // Up axis from POINT:Y_SCREEN (the screen's vertical axis).
    let up_axis = match find(&groups, "POINT", "Y_SCREEN").map(strings).and_then(|s| s.into_iter().next()) {
        None => UpAxis::Z,
        Some(s) => match s.trim().to_ascii_uppercase().as_str() {
            "+Z" | "Z" => UpAxis::Z,
            "+Y" | "Y" => UpAxis::Y,
            other => {
                warnings.push(format!("POINT:Y_SCREEN {other:?} is not +Y or +Z; took +Z as up"));
                UpAxis::Z
            }
        },
    };

    let mut events = parameter_events(&groups, &mut warnings);
    events.extend(header.events.iter().cloned());

    if frames == 0 && channels > 0 {
        // The same for analog channels without a label in a take of no frames.
        let named = strings_multi(&groups, "ANALOG", "LABELS").map_or(0, |l| l.len());
        if named < channels {
            warnings.push(format!(
                "the take has no frames, and ANALOG:LABELS names {named} of its {channels} channels; kept the \
                 named ones"
            ));
            channels = named;
        }
    }
    let analog = if channels > 0 {
        Some(analog_meta(&groups, channels, rate * per_frame as f64, analog_unsigned, &mut warnings))
    } else {
        None
    };

    let software = {
        let s: Vec<String> = ["COMPANY", "SOFTWARE", "VERSION"]
            .iter()
            .filter_map(|n| find(&groups, "MANUFACTURER", n))
            .map(|p| match &p.value {
                ParameterValue::Char(_) => strings(p).join(" "),
                _ => numbers(p).iter().map(|x| x.to_string()).collect::<Vec<_>>().join("."),
            })
            .filter(|s| !s.is_empty())
            .collect();
        if s.is_empty() { None } else { Some(s.join(" / ")) }
    };

    Ok(Head {
        layout: Layout {
            processor: proc,
            float,
            scale,
            points,
            analog_channels: channels,
            analog_per_frame: per_frame,
            analog_unsigned,
            data_offset,
            frames,
            frame_bytes,
            rate,
            first_frame,
        },
        groups,
        warnings,
        labels,
        descriptions,
        unit,
        up_axis,
        events,
        analog,
        software,
    })
}

fn parameter_events(groups: &[ParameterGroup], warnings: &mut Vec<String>) -> Vec<Event> {
    let Some(times) = find(groups, "EVENT", "TIMES") else { return Vec::new() };
    let times = numbers(times);
    let available = times.len() / 2;
    let used =
        find(groups, "EVENT", "USED").and_then(first_unsigned).map(|u| u as usize).unwrap_or(available);
    let n = if used > available {
        warnings
            .push(format!("EVENT:USED is {used} but EVENT:TIMES holds {available} events; read {available}"));
        available
    } else {
        used
    };
    let labels = strings_multi(groups, "EVENT", "LABELS").unwrap_or_default();
    let contexts = strings_multi(groups, "EVENT", "CONTEXTS").unwrap_or_default();
    let descriptions = strings_multi(groups, "EVENT", "DESCRIPTIONS").unwrap_or_default();
    (0..n)
        .map(|i| Event {
            label: labels.get(i).cloned().unwrap_or_default(),
            context: contexts.get(i).cloned().unwrap_or_default(),
            time: 60.0 * times[2 * i] + times[2 * i + 1],
            description: descriptions.get(i).cloned().unwrap_or_default(),
            origin: "parameters".into(),
        })
        .collect()
}

fn analog_meta(
    groups: &[ParameterGroup],
    channels: usize,
    rate: f64,
    unsigned: bool,
    warnings: &mut Vec<String>,
) -> Analog {
    let mut labels = strings_multi(groups, "ANALOG", "LABELS").unwrap_or_default();
    for i in labels.len()..channels {
        labels.push(format!("A{:03}", i + 1));
    }
    labels.truncate(channels);
    let mut units = strings_multi(groups, "ANALOG", "UNITS").unwrap_or_default();
    units.resize(channels, String::new());
    let mut scales = numbers_multi(groups, "ANALOG", "SCALE").unwrap_or_default();
    if scales.len() < channels {
        warnings.push(format!(
            "ANALOG:SCALE has {} values for {channels} channels; used 1 for the rest",
            scales.len()
        ));
        scales.resize(channels, 1.0);
    }
    scales.truncate(channels);
    let mut offsets: Vec<f64> = numbers_multi(groups, "ANALOG", "OFFSET").unwrap_or_default();
    if unsigned {
        // Offsets of unsigned data are unsigned too.
        for o in offsets.iter_mut() {
            if *o < 0.0 && o.fract() == 0.0 && *o >= -32768.0 {
                *o += 65536.0;
            }
        }
    }
    if offsets.len() < channels {
        if !offsets.is_empty() {
            warnings.push(format!(
                "ANALOG:OFFSET has {} values for {channels} channels; used 0 for the rest",
                offsets.len()
            ));
        }
        offsets.resize(channels, 0.0);
    }
    offsets.truncate(channels);
    let gen_scale =
        find(groups, "ANALOG", "GEN_SCALE").and_then(|p| numbers(p).first().copied()).unwrap_or(1.0);
    Analog { rate, labels, units, scales, gen_scale, offsets, data: Vec::new() }
}

/// What [`finish`] does to every sample, when it is known before the data (the file states a known unit):
/// the decoder then does it as it goes, in one pass over the samples instead of two.
#[derive(Debug, Clone, Copy)]
struct Resolve {
    mpu: f64,
    up_axis: UpAxis,
    ignore_residual: bool,
}

/// Per-sample counts for [`finish`]'s warnings.
#[derive(Debug, Clone, Copy, Default)]
struct Counts {
    /// Valid samples at exactly (0, 0, 0).
    zeros: usize,
    valid: usize,
    /// Flagged samples read as valid (`ignore_residual`).
    revived: usize,
    /// Flagged samples whose coordinates are finite and not all zero.
    flagged_with_coordinates: usize,
}

/// Decoded samples: in the source's units and axes until [`finish`], or already resolved (metres, +Y up,
/// gaps NaN, `counts` filled) when `resolve` was known. Integer storage is kept as the file's words
/// (`words`, 8 bytes a sample; [`IntSamples`] decodes them on reading), its `counts` filled as it goes.
struct Samples {
    positions: Vec<[f32; 3]>,
    residuals: Vec<f32>,
    masks: Vec<u8>,
    words: Vec<[i16; 4]>,
    ignore_residual: bool,
    analog: Vec<f32>,
    /// Per channel `(scale × gen_scale, offset)`.
    analog_transform: Vec<(f64, f64)>,
    resolve: Option<Resolve>,
    counts: Counts,
}

impl Samples {
    /// `fuse`: resolve samples while decoding when the unit is known (always, but in a test that holds
    /// that path to the two-pass one).
    fn new(head: &Head, options: &Options, fuse: bool) -> Samples {
        let l = &head.layout;
        let n = l.frames * l.points;
        let transform = head
            .analog
            .as_ref()
            .map(|a| a.scales.iter().zip(&a.offsets).map(|(s, o)| (s * a.gen_scale, *o)).collect())
            .unwrap_or_default();
        let resolve = head.unit.as_deref().and_then(metres_per_unit).filter(|_| fuse).map(|mpu| Resolve {
            mpu,
            up_axis: head.up_axis,
            ignore_residual: options.ignore_residual,
        });
        let (float_n, int_n) = if l.float { (n, 0) } else { (0, n) };
        Samples {
            positions: Vec::with_capacity(float_n),
            residuals: Vec::with_capacity(float_n),
            masks: Vec::with_capacity(float_n),
            words: Vec::with_capacity(int_n),
            ignore_residual: options.ignore_residual,
            analog: Vec::with_capacity(l.frames * l.analog_channels * l.analog_per_frame),
            analog_transform: transform,
            resolve,
            counts: Counts::default(),
        }
    }

    /// Decodes whole frames (`data.len()` a multiple of the frame size). The processor and storage are
    /// decided once here, not per value.
    fn decode(&mut self, l: &Layout, data: &[u8]) {
        match (l.float, l.processor) {
            (true, Processor::Intel) => self.decode_frames(l, data, f32::from_le_bytes, i16::from_le_bytes),
            (true, Processor::Mips) => self.decode_frames(l, data, f32::from_be_bytes, i16::from_be_bytes),
            (true, Processor::Dec) => self.decode_frames(l, data, dec_f32, i16::from_le_bytes),
            (false, Processor::Mips) => self.decode_frames(l, data, f32::from_be_bytes, i16::from_be_bytes),
            (false, _) => self.decode_frames(l, data, f32::from_le_bytes, i16::from_le_bytes),
        }
    }

    #[inline(always)]
    fn decode_frames(
        &mut self,
        l: &Layout,
        data: &[u8],
        f32_of: impl Fn([u8; 4]) -> f32 + Copy,
        i16_of: impl Fn([u8; 2]) -> i16 + Copy,
    ) {
        let point_bytes = l.points * if l.float { 16 } else { 8 };
        let scale = l.scale.abs();
        for frame in data.chunks_exact(l.frame_bytes) {
            let (pts, ana) = frame.split_at(point_bytes.min(frame.len()));
            if l.float {
                for s in pts.chunks_exact(16).filter_map(|s| s.first_chunk::<16>()) {
                    let x = f32_of([s[0], s[1], s[2], s[3]]);
                    let y = f32_of([s[4], s[5], s[6], s[7]]);
                    let z = f32_of([s[8], s[9], s[10], s[11]]);
                    let w = f32_of([s[12], s[13], s[14], s[15]]);
                    // The residual word of a float file is the 4th float's integer value.
                    let word = if w.is_finite() { w as i32 } else { -1 };
                    self.push_point([x, y, z], word, scale);
                }
                for s in ana.chunks_exact(4).filter_map(|s| s.first_chunk::<4>()) {
                    let raw = l.processor.f32(*s) as f64;
                    self.push_analog(raw);
                }
            } else {
                for s in pts.chunks_exact(8).filter_map(|s| s.first_chunk::<8>()) {
                    let w = [
                        i16_of([s[0], s[1]]),
                        i16_of([s[2], s[3]]),
                        i16_of([s[4], s[5]]),
                        i16_of([s[6], s[7]]),
                    ];
                    self.push_word(w, scale);
                }
                for s in ana.chunks_exact(2).filter_map(|s| s.first_chunk::<2>()) {
                    let raw = if l.analog_unsigned {
                        l.processor.u16(*s) as f64
                    } else {
                        l.processor.i16(*s) as f64
                    };
                    self.push_analog(raw);
                }
            }
        }
    }

    #[inline(always)]
    fn push_point(&mut self, xyz: [f32; 3], word: i32, scale: f64) {
        let finite = xyz.iter().all(|v| v.is_finite());
        let (mut residual, mask) = if word < 0 || !finite {
            // The coordinates stay until `finish` (they help guess a missing unit), then become NaN.
            (-1.0, 0)
        } else {
            (((word & 0xff) as f64 * scale) as f32, ((word >> 8) & 0xff) as u8)
        };
        let Some(r) = self.resolve else {
            self.positions.push(xyz);
            self.residuals.push(residual);
            self.masks.push(mask);
            return;
        };
        // What `finish` does to a sample, here and now: exactly its arithmetic.
        let c = &mut self.counts;
        let real = residual < 0.0 && finite && xyz.iter().any(|v| *v != 0.0);
        c.flagged_with_coordinates += real as usize;
        if real && r.ignore_residual {
            residual = 0.0;
            c.revived += 1;
        }
        let p = if residual < 0.0 {
            [f32::NAN; 3]
        } else {
            c.valid += 1;
            c.zeros += xyz.iter().all(|v| *v == 0.0) as usize;
            let v = r.up_axis.to_y_up([xyz[0] as f64 * r.mpu, xyz[1] as f64 * r.mpu, xyz[2] as f64 * r.mpu]);
            [v[0] as f32, v[1] as f32, v[2] as f32]
        };
        self.positions.push(p);
        self.residuals.push(residual);
        self.masks.push(mask);
    }

    /// An integer sample kept as its words; `finish`'s counts (and `--ignore-residual`'s revival, which makes
    /// the word 0: residual 0, no camera) done here, as they do not depend on the unit. A coordinate that
    /// the scale takes past f32 (or a NaN scale) makes the sample a gap, as in [`Samples::push_point`].
    #[inline(always)]
    fn push_word(&mut self, mut w: [i16; 4], scale: f64) {
        let xyz = IntSamples::scaled(&w, scale);
        let c = &mut self.counts;
        let zero = xyz.iter().all(|v| *v == 0.0);
        if !xyz.iter().all(|v| v.is_finite()) {
            w[3] = -1;
        } else if w[3] < 0 && !zero {
            c.flagged_with_coordinates += 1;
            if self.ignore_residual {
                w[3] = 0;
                c.revived += 1;
            }
        }
        if w[3] >= 0 {
            c.valid += 1;
            c.zeros += zero as usize;
        }
        self.words.push(w);
    }

    /// Samples held.
    fn len(&self) -> usize {
        self.positions.len() + self.words.len()
    }

    #[inline]
    fn push_analog(&mut self, raw: f64) {
        let channels = self.analog_transform.len().max(1);
        let c = self.analog.len() % channels;
        let (k, o) = self.analog_transform.get(c).copied().unwrap_or((1.0, 0.0));
        self.analog.push(((raw - o) * k) as f32);
    }
}

/// Guesses the unit from the data (`len` samples, `at` one in the source's unit): the 95th percentile of
/// |coordinate| under 50 reads as metres.
fn guess_unit(len: usize, at: impl Fn(usize) -> [f32; 3]) -> (&'static str, f64) {
    let step = (len / 20_000).max(1);
    let mut values: Vec<f32> =
        (0..len).step_by(step).flat_map(at).filter(|v| v.is_finite() && *v != 0.0).map(f32::abs).collect();
    if values.is_empty() {
        return ("mm", f64::NAN);
    }
    values.sort_by(f32::total_cmp);
    let p95 = values[(values.len() * 95 / 100).min(values.len() - 1)] as f64;
    (if p95 < 50.0 { "m" } else { "mm" }, p95)
}

/// [`Samples::push_point`]'s resolution, over samples decoded raw (the unit was guessed from them).
fn resolve_samples(samples: &mut Samples, up_axis: UpAxis, mpu: f64, ignore_residual: bool) -> Counts {
    let mut c = Counts::default();
    for (p, r) in samples.positions.iter_mut().zip(samples.residuals.iter_mut()) {
        let real = *r < 0.0 && p.iter().all(|v| v.is_finite()) && p.iter().any(|v| *v != 0.0);
        c.flagged_with_coordinates += real as usize;
        if real && ignore_residual {
            *r = 0.0;
            c.revived += 1;
        }
        if *r < 0.0 {
            *p = [f32::NAN; 3];
        } else {
            c.valid += 1;
            if p.iter().all(|v| *v == 0.0) {
                c.zeros += 1;
            }
            let v = up_axis.to_y_up([p[0] as f64 * mpu, p[1] as f64 * mpu, p[2] as f64 * mpu]);
            *p = [v[0] as f32, v[1] as f32, v[2] as f32];
        }
    }
    c
}

fn finish(path: &Path, mut head: Head, mut samples: Samples, options: &Options) -> Take {
    let l = head.layout.clone();
    let mut warnings = std::mem::take(&mut head.warnings);
    let (unit, mpu, unit_origin) = match head.unit.as_deref().map(|u| (u, metres_per_unit(u))) {
        Some((u, Some(m))) => (u.to_string(), m, "file"),
        other => {
            let (g, p95) = if l.float {
                guess_unit(samples.positions.len(), |i| samples.positions[i])
            } else {
                let scale = l.scale.abs();
                let w = &samples.words;
                guess_unit(w.len(), |i| IntSamples::scaled(&w[i], scale))
            };
            let basis = if p95.is_nan() {
                "no coordinate to judge by, so the C3D default".to_string()
            } else {
                format!("the data (95th percentile |coordinate| {p95:.3})")
            };
            match other {
                Some((u, None)) => warnings
                    .push(format!("POINT:UNITS {u:?} is not a known length unit; guessed {g} from {basis}")),
                _ => warnings.push(format!("POINT:UNITS is absent; guessed {g} from {basis}")),
            }
            (g.to_string(), metres_per_unit(g).unwrap_or(0.001), "guess")
        }
    };
    let counts = match samples.resolve {
        // Integer words are counted as they are read, and resolved as they are read from the Take.
        _ if !l.float => samples.counts,
        // The decoder resolved every sample as it went, with this unit (the file's).
        Some(r) if r.mpu == mpu => samples.counts,
        _ => resolve_samples(&mut samples, head.up_axis, mpu, options.ignore_residual),
    };
    let Counts { zeros, valid, revived, flagged_with_coordinates } = counts;
    if zeros > 0 {
        warnings.push(format!(
            "{zeros} valid samples are exactly (0, 0, 0) with a non-negative residual; kept as valid points, as \
             the C3D spec says (some writers mark gaps that way)"
        ));
    }
    if revived > 0 {
        warnings.push(format!(
            "{revived} samples flagged invalid (residual word < 0) read as valid points with residual 0 \
             (--ignore-residual)"
        ));
    }
    if valid == 0 && samples.len() > 0 {
        let hint = if flagged_with_coordinates > 0 {
            format!(
                "; {flagged_with_coordinates} of them hold coordinates, which --ignore-residual reads as valid \
                 points"
            )
        } else {
            String::new()
        };
        warnings.push(format!(
            "{} all {} samples are invalid (residual word < 0){hint}",
            ALL_INVALID,
            samples.len()
        ));
    }
    let markers = if l.points > 0 {
        let held = if l.float {
            TakeSamples::float(FloatSamples {
                positions: samples.positions,
                residuals: samples.residuals,
                camera_masks: samples.masks,
            })
        } else {
            TakeSamples::int(IntSamples::new(samples.words, l.scale.abs(), mpu, head.up_axis))
        };
        Some(Markers { labels: head.labels, descriptions: head.descriptions, samples: held })
    } else {
        None
    };
    let analog = head.analog.take().map(|mut a| {
        a.data = std::mem::take(&mut samples.analog);
        a
    });
    Take {
        frame_rate: l.rate,
        frames: l.frames,
        first_frame: l.first_frame,
        skeleton: None,
        markers,
        events: head.events,
        analog,
        source: Source {
            format: Format::C3d,
            file_name: path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(),
            unit,
            metres_per_unit: mpu,
            unit_origin: unit_origin.into(),
            up_axis: head.up_axis,
            frame_rate: l.rate,
            first_frame: l.first_frame,
            processor: Some(l.processor.name().into()),
            software: head.software,
            storage: Some(if l.float { "float" } else { "int" }.into()),
            point_scale: Some(l.scale),
        },
        parameters: head.groups,
        warnings,
    }
}

/// Reads a C3D file already in memory. `path` names it in messages.
pub fn read(path: &Path, bytes: &[u8]) -> Result<Take> {
    read_with(path, bytes, &Options::default())
}

/// [`read`] with options.
pub fn read_with(path: &Path, bytes: &[u8], options: &Options) -> Result<Take> {
    read_fused(path, bytes, options, true)
}

/// [`read_with`], resolving the samples as they are decoded (`fuse`) or in a pass after.
fn read_fused(path: &Path, bytes: &[u8], options: &Options, fuse: bool) -> Result<Take> {
    let head = parse_head(path, bytes, bytes.len())?;
    let l = &head.layout;
    let mut samples = Samples::new(&head, options, fuse);
    let start = l.data_offset;
    let end = start + l.frames * l.frame_bytes;
    if let Some(data) = bytes.get(start..end)
        && l.frame_bytes > 0
    {
        samples.decode(l, data);
    }
    let rotations = crate::read::c3d_rotation::locate(&head.groups, l, bytes.len());
    let processor = l.processor;
    let mut take = finish(path, head, samples, options);
    match rotations {
        Ok(Some(r)) => {
            let data = bytes.get(r.offset..r.offset + r.bytes).unwrap_or(&[]);
            crate::read::c3d_rotation::attach(&mut take, &r, data, |b| processor.f32(b));
        }
        Ok(None) => {}
        Err(w) => take.warnings.push(w),
    }
    Ok(take)
}

/// Reads a C3D file from disk, streaming the data section so peak memory stays near the Take's size
/// (the file is never held whole).
pub fn open(path: &Path) -> Result<Take> {
    open_with(path, &Options::default())
}

/// [`open`] with options.
pub fn open_with(path: &Path, options: &Options) -> Result<Take> {
    let io = |e| Error::io(path, e);
    let mut file = std::fs::File::open(path).map_err(io)?;
    let file_len = file.metadata().map_err(io)?.len() as usize;
    let mut first = vec![0u8; BLOCK.min(file_len)];
    file.read_exact(&mut first).map_err(io)?;
    let pblock = first.first().copied().unwrap_or(0) as usize;
    let mut second = [0u8; 4];
    let pstart = pblock.saturating_sub(1) * BLOCK;
    let have_second = pblock >= 2 && pstart + 4 <= file_len && {
        file.seek(SeekFrom::Start(pstart as u64)).map_err(io)?;
        file.read_exact(&mut second).is_ok()
    };
    let mut n = head_len(&first, have_second.then_some(&second[..]), file_len);
    // The data start (header word 9) may lie before the parameters' end; read at least the header.
    n = n.max(first.len());
    let mut headbuf = vec![0u8; n];
    file.seek(SeekFrom::Start(0)).map_err(io)?;
    file.read_exact(&mut headbuf).map_err(io)?;
    let head = parse_head(path, &headbuf, file_len)?;
    drop(headbuf);
    let l = head.layout.clone();
    let mut samples = Samples::new(&head, options, true);
    if l.frame_bytes > 0 && l.frames > 0 {
        file.seek(SeekFrom::Start(l.data_offset as u64)).map_err(io)?;
        // about 1 MiB at a time, and no more than the file's frames (a small file allocates little)
        let per_chunk = ((1 << 20) / l.frame_bytes).clamp(1, l.frames);
        let mut buf = vec![0u8; per_chunk * l.frame_bytes];
        let mut left = l.frames;
        while left > 0 {
            let k = left.min(per_chunk);
            let chunk = &mut buf[..k * l.frame_bytes];
            file.read_exact(chunk).map_err(io)?;
            samples.decode(&l, chunk);
            left -= k;
        }
    }
    let rotations = crate::read::c3d_rotation::locate(&head.groups, &l, file_len);
    let mut take = finish(path, head, samples, options);
    match rotations {
        Ok(Some(r)) => {
            let mut data = vec![0u8; r.bytes];
            file.seek(SeekFrom::Start(r.offset as u64)).map_err(io)?;
            file.read_exact(&mut data).map_err(io)?;
            crate::read::c3d_rotation::attach(&mut take, &r, &data, |b| l.processor.f32(b));
        }
        Ok(None) => {}
        Err(w) => take.warnings.push(w),
    }
    Ok(take)
}

/// Whether bytes look like a C3D file (the key 0x50 in byte 1).
pub fn sniff(bytes: &[u8]) -> bool {
    bytes.get(1) == Some(&0x50)
}

#[cfg(test)]
mod tests {
    //! Synthetic files built here byte by byte (not with our writer), one quirk each.
    use super::*;

    fn e16(p: Processor, v: i16) -> [u8; 2] {
        match p {
            Processor::Mips => v.to_be_bytes(),
            _ => v.to_le_bytes(),
        }
    }

    fn e32(p: Processor, v: f32) -> [u8; 4] {
        match p {
            Processor::Intel => v.to_le_bytes(),
            Processor::Mips => v.to_be_bytes(),
            // VAX F: the IEEE bits of 4v, 16-bit words swapped.
            Processor::Dec => {
                let b = (v * 4.0).to_le_bytes();
                [b[2], b[3], b[0], b[1]]
            }
        }
    }

    fn code(p: Processor) -> u8 {
        match p {
            Processor::Intel => 84,
            Processor::Dec => 85,
            Processor::Mips => 86,
        }
    }

    /// A parameter value to encode.
    enum V<'a> {
        I(&'a [i16]),
        F(&'a [f32]),
        S(&'a [&'a str]),
        Scalar16(i16),
        ScalarF(f32),
    }

    struct Param<'a>(&'a str, &'a str, V<'a>);

    /// The POINT group of two markers, A and B, over `frames` frames at 100 Hz; POINT:UNITS "mm" when `units`.
    fn two_points(scale: f32, frames: i16, units: bool) -> Vec<Param<'static>> {
        let mut params = vec![
            Param("POINT", "USED", V::Scalar16(2)),
            Param("POINT", "SCALE", V::ScalarF(scale)),
            Param("POINT", "RATE", V::ScalarF(100.0)),
            Param("POINT", "FRAMES", V::Scalar16(frames)),
            Param("POINT", "LABELS", V::S(&["A", "B"])),
        ];
        if units {
            params.push(Param("POINT", "UNITS", V::S(&["mm"])));
        }
        params
    }

    fn record(p: Processor, gid: i8, name: &str, body: &[u8]) -> Vec<u8> {
        let mut r = vec![name.len() as u8, gid as u8];
        r.extend_from_slice(name.as_bytes());
        r.extend_from_slice(&e16(p, (body.len() + 2) as i16));
        r.extend_from_slice(body);
        r
    }

    fn param_records(p: Processor, params: &[Param]) -> Vec<Vec<u8>> {
        let mut groups: Vec<&str> = Vec::new();
        for Param(g, _, _) in params {
            if !groups.contains(g) {
                groups.push(g);
            }
        }
        let mut out = Vec::new();
        for (i, g) in groups.iter().enumerate() {
            out.push(record(p, -(i as i8 + 1), g, &[0]));
        }
        for Param(g, name, v) in params {
            let gid = groups.iter().position(|x| x == g).unwrap() as i8 + 1;
            let mut body = Vec::new();
            match v {
                V::I(xs) => {
                    body.extend_from_slice(&[2, 1, xs.len() as u8]);
                    xs.iter().for_each(|&x| body.extend_from_slice(&e16(p, x)));
                }
                V::F(xs) => {
                    body.extend_from_slice(&[4, 1, xs.len() as u8]);
                    xs.iter().for_each(|&x| body.extend_from_slice(&e32(p, x)));
                }
                V::Scalar16(x) => {
                    body.extend_from_slice(&[2, 0]);
                    body.extend_from_slice(&e16(p, *x));
                }
                V::ScalarF(x) => {
                    body.extend_from_slice(&[4, 0]);
                    body.extend_from_slice(&e32(p, *x));
                }
                V::S(ss) => {
                    let len = ss.iter().map(|s| s.len()).max().unwrap_or(1).max(1);
                    body.extend_from_slice(&[0xff, 2, len as u8, ss.len() as u8]);
                    for s in *ss {
                        let mut b = s.as_bytes().to_vec();
                        b.resize(len, b' ');
                        body.extend_from_slice(&b);
                    }
                }
            }
            body.push(0);
            out.push(record(p, gid, name, &body));
        }
        out
    }

    struct Spec<'a> {
        proc: Processor,
        scale: f32,
        rate: f32,
        points: u16,
        first: u16,
        last: u16,
        analog_words: u16,
        analog_per_frame: u16,
        params: Vec<Param<'a>>,
        /// Header events (time, label).
        header_events: Vec<(f32, &'a str)>,
    }

    impl Spec<'_> {
        fn new(proc: Processor, scale: f32, points: u16, frames: u16) -> Self {
            Spec {
                proc,
                scale,
                rate: 100.0,
                points,
                first: 1,
                last: frames,
                analog_words: 0,
                analog_per_frame: 0,
                params: Vec::new(),
                header_events: Vec::new(),
            }
        }
    }

    /// Header, parameter section (ending with a 0 next-offset and zero padding), data start, data.
    fn build(spec: &Spec, records: Vec<Vec<u8>>, data: &[u8]) -> Vec<u8> {
        let p = spec.proc;
        let mut section = vec![1u8, 0x50, 0, code(p)];
        for r in &records {
            section.extend_from_slice(r);
        }
        section.extend_from_slice(&[0, 0]);
        let nblocks = section.len().div_ceil(BLOCK);
        section.resize(nblocks * BLOCK, 0);
        section[2] = nblocks as u8;
        let data_block = 2 + nblocks as u16;
        // DATA_START inside the records would be circular: the tests give it through the header only.
        let mut h = vec![0u8; BLOCK];
        h[0] = 2;
        h[1] = 0x50;
        let mut put = |w: usize, b: &[u8]| h[2 * (w - 1)..2 * (w - 1) + b.len()].copy_from_slice(b);
        put(2, &e16(p, spec.points as i16));
        put(3, &e16(p, spec.analog_words as i16));
        put(4, &e16(p, spec.first as i16));
        put(5, &e16(p, spec.last as i16));
        put(7, &e32(p, spec.scale));
        put(9, &e16(p, data_block as i16));
        put(10, &e16(p, spec.analog_per_frame as i16));
        put(11, &e32(p, spec.rate));
        put(150, &e16(p, 12345));
        put(151, &e16(p, spec.header_events.len() as i16));
        for (i, (t, l)) in spec.header_events.iter().enumerate() {
            put(153 + 2 * i, &e32(p, *t));
            put(199 + 2 * i, format!("{l:<4}").as_bytes());
        }
        let mut out = h;
        out.extend_from_slice(&section);
        out.extend_from_slice(data);
        out.resize(out.len().div_ceil(BLOCK) * BLOCK, 0);
        out
    }

    fn point_int(p: Processor, xyz: [i16; 3], word: i16) -> Vec<u8> {
        let mut v = Vec::new();
        for c in xyz {
            v.extend_from_slice(&e16(p, c));
        }
        v.extend_from_slice(&e16(p, word));
        v
    }

    fn point_float(p: Processor, xyz: [f32; 3], word: f32) -> Vec<u8> {
        let mut v = Vec::new();
        for c in xyz {
            v.extend_from_slice(&e32(p, c));
        }
        v.extend_from_slice(&e32(p, word));
        v
    }

    fn read_ok(bytes: &[u8]) -> Take {
        read(Path::new("t.c3d"), bytes).unwrap_or_else(|e| panic!("{e}"))
    }

    /// The samples resolved as they are decoded (the reader's path when the file states its unit) are the
    /// two-pass reading's exactly (decode raw, then resolve: the reader's path when the unit is guessed),
    /// on every real C3D file (../shared/data/c3d; skipped when absent), with and without
    /// `ignore_residual`, and on every processor and storage of the generated files.
    #[test]
    fn fused_resolution_is_the_two_pass_one_exactly() {
        let same = |path: &Path, bytes: &[u8], options: &Options| {
            let (a, b) = (read_fused(path, bytes, options, true), read_fused(path, bytes, options, false));
            match (a, b) {
                (Ok(a), Ok(b)) => {
                    let bits = |t: &Take| {
                        t.markers
                            .as_ref()
                            .map(|m| m.positions().flatten().map(|v| v.to_bits()).collect::<Vec<_>>())
                    };
                    assert_eq!(bits(&a), bits(&b), "{}", path.display());
                    assert_eq!(format!("{a:?}"), format!("{b:?}"), "{}", path.display());
                    a.markers.map_or(0, |m| m.sample_count())
                }
                (Err(a), Err(b)) => {
                    assert_eq!(a.to_string(), b.to_string());
                    0
                }
                (a, b) => panic!("{}: {:?} vs {:?}", path.display(), a.err(), b.err()),
            }
        };
        for p in [Processor::Intel, Processor::Dec, Processor::Mips] {
            for float in [false, true] {
                let scale = if float { -0.1 } else { 0.1 };
                let mut spec = Spec::new(p, scale, 2, 3);
                spec.params = two_points(scale, 3, true);
                let mut data = Vec::new();
                // A gap with coordinates, a valid origin, valid points with residual and mask bytes.
                for f in 0..3i16 {
                    for m in 0..2i16 {
                        let word = if f == 1 && m == 1 { -1 } else { 0x0203 };
                        let xyz = if f == 2 && m == 0 { [0, 0, 0] } else { [f * 10 + 1, -m, 700] };
                        data.extend(if float {
                            point_float(p, xyz.map(|v| v as f32 * 1.5), word as f32)
                        } else {
                            point_int(p, xyz, word)
                        });
                    }
                }
                let bytes = build(&spec, param_records(p, &spec.params), &data);
                assert_eq!(same(Path::new("gen.c3d"), &bytes, &Options::default()), 6);
            }
        }
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/c3d");
        let Ok(entries) = std::fs::read_dir(&dir) else {
            eprintln!("skipped: {} absent", dir.display());
            return;
        };
        let (mut files, mut samples) = (0, 0);
        for e in entries.flatten() {
            let path = e.path();
            let bytes = std::fs::read(&path).unwrap();
            for ignore_residual in [false, true] {
                samples += same(&path, &bytes, &Options { ignore_residual });
            }
            files += 1;
        }
        assert!(files >= 20, "{files} C3D files in {}", dir.display());
        eprintln!("{files} files, {samples} samples: the same bits");
    }

    #[test]
    fn dec_float_decodes_known_values() {
        // VAX F 1.0 is 0x4080 0x0000 (words), stored little-endian: 80 40 00 00.
        assert_eq!(dec_f32([0x80, 0x40, 0, 0]), 1.0);
        assert_eq!(dec_f32([0x80, 0xc0, 0, 0]), -1.0);
        assert_eq!(dec_f32([0, 0, 0, 0]), 0.0);
        assert_eq!(dec_f32(e32(Processor::Dec, 123.25)), 123.25);
    }

    /// Every processor, int and float storage: positions, gaps, residual bytes and camera masks.
    #[test]
    fn all_processors_int_and_float() {
        for proc in [Processor::Intel, Processor::Dec, Processor::Mips] {
            for float in [false, true] {
                let scale = if float { -0.5 } else { 0.5 };
                let mut spec = Spec::new(proc, scale, 2, 2);
                spec.params = two_points(scale, 2, true);
                let mut data = Vec::new();
                // Frame 1: A at (10, 20, 30) mm, residual byte 4, camera mask 0x05; B a gap.
                // Frame 2: A valid with residual byte 255 (large but valid), B at the origin, residual 0.
                if float {
                    data.extend(point_float(proc, [10.0, 20.0, 30.0], (0x0504) as f32));
                    data.extend(point_float(proc, [1.0, 2.0, 3.0], -1.0));
                    data.extend(point_float(proc, [-10.0, 0.5, 7.0], 255.0));
                    data.extend(point_float(proc, [0.0, 0.0, 0.0], 0.0));
                } else {
                    data.extend(point_int(proc, [20, 40, 60], 0x0504));
                    data.extend(point_int(proc, [1, 2, 3], -1));
                    data.extend(point_int(proc, [-20, 1, 14], 255));
                    data.extend(point_int(proc, [0, 0, 0], 0));
                }
                let bytes = build(&spec, param_records(proc, &spec.params), &data);
                let t = read_ok(&bytes);
                let what = format!("{proc:?} float={float}");
                assert_eq!(t.source.processor.as_deref(), Some(proc.name()), "{what}");
                assert_eq!(t.source.storage.as_deref(), Some(if float { "float" } else { "int" }));
                assert_eq!(t.frames, 2, "{what}");
                let m = t.markers.as_ref().unwrap();
                assert_eq!(m.labels, ["A", "B"]);
                // Z up (default) → Y up: (x, y, z) mm → (x, z, −y) m.
                let a = m.position(0);
                assert!(
                    (a[0] - 0.010).abs() < 1e-7 && (a[1] - 0.030).abs() < 1e-7 && (a[2] + 0.020).abs() < 1e-7
                );
                assert_eq!(m.residual(0), 4.0 * 0.5, "{what}");
                assert_eq!(m.camera_mask(0), 5, "{what}");
                assert!(m.residual(1) < 0.0 && m.position(1)[0].is_nan(), "{what}: gap");
                assert_eq!(m.residual(2), 255.0 * 0.5, "{what}: large residual stays valid");
                assert!(m.residual(3) == 0.0 && m.position(3) == [0.0; 3], "{what}: origin kept valid");
                assert!(t.warnings.iter().any(|w| w.contains("(0, 0, 0)")), "{what}: {:?}", t.warnings);
            }
        }
    }

    /// Integer storage is held as the file's words (8 bytes a sample, not 17), and reads exactly as the same
    /// samples in float storage do: positions, residuals, camera masks, bit for bit, with the unit stated
    /// or guessed, with `--ignore-residual`, and with a scale that takes coordinates past f32 (a gap, as
    /// the float file's infinite coordinates are); decoding it for a stage that changes samples changes
    /// nothing.
    #[test]
    fn int_storage_is_held_compact_and_reads_as_float_storage() {
        for (proc, units, ignore_residual, s) in [Processor::Intel, Processor::Dec, Processor::Mips]
            .into_iter()
            .flat_map(|p| [true, false].map(move |u| (p, u)))
            .flat_map(|(p, u)| [false, true].map(move |i| (p, u, i)))
            .flat_map(|(p, u, i)| [0.25f32, 1e36].map(move |s| (p, u, i, s)))
            // DEC floats have no infinity to write the float file's coordinates with
            .filter(|&(p, _, _, s)| p != Processor::Dec || s < 1.0)
        {
            let read_as = |float: bool| {
                let scale = if float { -s } else { s };
                let mut spec = Spec::new(proc, scale, 2, 2);
                spec.params = two_points(scale, 2, units);
                // A valid with a camera mask; B flagged but holding coordinates; A at the origin;
                // B with the largest residual byte and negative coordinates.
                let samples: [([i16; 3], i16); 4] = [
                    ([400, -800, 1201], 0x0504),
                    ([3, 5, -7], -1),
                    ([0, 0, 0], 0),
                    ([-9, -32768, 32767], 0x7fff),
                ];
                let mut data = Vec::new();
                for (xyz, word) in samples {
                    if float {
                        let v = xyz.map(|c| (c as f64 * s as f64) as f32);
                        data.extend(point_float(proc, v, if word < 0 { -1.0 } else { word as f32 }));
                    } else {
                        data.extend(point_int(proc, xyz, word));
                    }
                }
                let bytes = build(&spec, param_records(proc, &spec.params), &data);
                read_with(Path::new("t.c3d"), &bytes, &Options { ignore_residual })
                    .unwrap_or_else(|e| panic!("{e}"))
            };
            let (int, float) = (read_as(false), read_as(true));
            let what = format!("{proc:?} units {units:?} ignore_residual {ignore_residual} scale {s}");
            let (mi, mf) = (int.markers.as_ref().unwrap(), float.markers.as_ref().unwrap());
            assert!(mi.samples.is_compact() && !mf.samples.is_compact(), "{what}");
            let bits = |m: &Markers| {
                (0..m.sample_count())
                    .map(|i| (m.position(i).map(f32::to_bits), m.residual(i).to_bits(), m.camera_mask(i)))
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(mi), bits(mf), "{what}");
            assert_eq!(mi.camera_mask(0), if s < 1.0 { 5 } else { 0 }, "{what}");
            let gaps = (0..4).filter(|&i| mi.residual(i) < 0.0).count();
            let expected = match (s < 1.0, ignore_residual) {
                (true, false) => 1,
                (true, true) => 0,
                // the first and the last past f32; the flagged one (3e36) within it
                (false, false) => 3,
                (false, true) => 2,
            };
            assert_eq!(gaps, expected, "{what}: gaps");
            assert_eq!(mi.position(1)[0].is_nan(), !ignore_residual, "{what}: the flagged sample");
            assert_eq!(int.warnings, float.warnings, "{what}");
            assert_eq!(int.source.unit, float.source.unit, "{what}");
            let mut decoded = mi.clone();
            let f = decoded.float_mut().clone();
            assert!(!decoded.samples.is_compact(), "{what}");
            assert_eq!(bits(&decoded), bits(mi), "{what}: decoded once");
            assert_eq!(f.positions.len(), 4, "{what}");
        }
    }

    #[test]
    fn labels2_continue_labels_past_255() {
        let names: Vec<String> = (0..300).map(|i| format!("P{i}")).collect();
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        let p = Processor::Intel;
        let mut spec = Spec::new(p, -1.0, 300, 1);
        spec.params = vec![
            Param("POINT", "USED", V::Scalar16(300)),
            Param("POINT", "LABELS", V::S(&refs[..255])),
            Param("POINT", "LABELS2", V::S(&refs[255..])),
            Param("POINT", "DESCRIPTIONS", V::S(&["first"])),
        ];
        let data: Vec<u8> = (0..300).flat_map(|i| point_float(p, [i as f32, 0.0, 0.0], 0.0)).collect();
        let t = read_ok(&build(&spec, param_records(p, &spec.params), &data));
        let m = t.markers.unwrap();
        assert_eq!(m.labels.len(), 300);
        assert_eq!(m.labels[254], "P254");
        assert_eq!(m.labels[299], "P299");
        assert_eq!(m.descriptions[0], "first");
        assert_eq!(m.descriptions[299], "");
        assert!((m.position(299)[0] - 0.299).abs() < 1e-6);
        assert!(t.warnings.iter().any(|w| w.contains("UNITS is absent")));
    }

    #[test]
    fn frames_past_65535_from_trial_fields() {
        let p = Processor::Intel;
        let frames: u32 = 70_000;
        let mut spec = Spec::new(p, 1.0, 1, 65535);
        let end = frames; // first frame 1
        let start_w = [1i16, 0];
        let end_w = [(end & 0xffff) as u16 as i16, (end >> 16) as i16];
        spec.params = vec![
            Param("POINT", "USED", V::Scalar16(1)),
            Param("POINT", "FRAMES", V::Scalar16(-1)), // 65535, saturated
            Param("POINT", "UNITS", V::S(&["m"])),
            Param("TRIAL", "ACTUAL_START_FIELD", V::I(&start_w)),
            Param("TRIAL", "ACTUAL_END_FIELD", V::I(&end_w)),
        ];
        let data: Vec<u8> = (0..frames).flat_map(|f| point_int(p, [(f % 30000) as i16, 0, 0], 0)).collect();
        let t = read_ok(&build(&spec, param_records(p, &spec.params), &data));
        assert_eq!(t.frames, 70_000);
        assert_eq!(t.first_frame, 1);
        let m = t.markers.unwrap();
        assert_eq!(m.position(69_999)[0], (69_999 % 30000) as f32);
    }

    #[test]
    fn parameter_walk_survives_missing_terminator_and_stale_records() {
        let p = Processor::Mips;
        let mut spec = Spec::new(p, -1.0, 1, 1);
        spec.params = vec![
            Param("POINT", "USED", V::Scalar16(1)),
            Param("POINT", "LABELS", V::S(&["REAL"])),
            Param("POINT", "UNITS", V::S(&["mm"])),
        ];
        let mut records = param_records(p, &spec.params);
        // A stale duplicate LABELS record after the last one, whose next-offset points far past the section.
        let mut stale = param_records(p, &[Param("POINT", "LABELS", V::S(&["STALE"]))]).pop().unwrap();
        let name_len = stale[0] as usize;
        stale[2 + name_len..4 + name_len].copy_from_slice(&e16(p, 16129));
        records.push(stale);
        let data = point_float(p, [1.0, 2.0, 3.0], 0.0);
        let mut bytes = build(&spec, records, &data);
        // No zero terminator: fill the rest of the parameter block with 0x7f garbage after the records.
        let used: usize = 512 + 4 + param_records(p, &spec.params).iter().map(Vec::len).sum::<usize>();
        let stale_len = 2 + 5 + 2 + 4 + 5 + 1 + 1;
        for b in &mut bytes[used + stale_len..1024] {
            *b = 0x7f;
        }
        let t = read_ok(&bytes);
        assert_eq!(t.markers.as_ref().unwrap().labels, ["REAL"]);
        assert!(
            t.warnings.iter().any(|w| w.contains("duplicate parameter POINT:LABELS")),
            "{:?}",
            t.warnings
        );
        assert_eq!(t.source.unit, "mm");
    }

    #[test]
    fn events_from_parameters_and_header() {
        let p = Processor::Dec;
        let mut spec = Spec::new(p, -1.0, 0, 10);
        spec.params = vec![
            Param("POINT", "USED", V::Scalar16(0)),
            Param("EVENT", "USED", V::Scalar16(2)),
            Param("EVENT", "LABELS", V::S(&["Foot Strike", "Foot Off"])),
            Param("EVENT", "CONTEXTS", V::S(&["Left", "Right"])),
            Param("EVENT", "TIMES", V::F(&[0.0, 1.5, 1.0, 2.25])),
        ];
        spec.header_events = vec![(0.75, "RHS")];
        let t = read_ok(&build(&spec, param_records(p, &spec.params), &[]));
        assert_eq!(t.events.len(), 3);
        let e = &t.events;
        assert_eq!((e[0].label.as_str(), e[0].context.as_str(), e[0].time), ("Foot Strike", "Left", 1.5));
        assert_eq!((e[1].label.as_str(), e[1].time, e[1].origin.as_str()), ("Foot Off", 62.25, "parameters"));
        assert_eq!((e[2].label.as_str(), e[2].time, e[2].origin.as_str()), ("RHS", 0.75, "header"));
        assert_eq!(t.frames, 10);
        assert!(t.markers.is_none());
    }

    #[test]
    fn analog_signed_and_unsigned() {
        for unsigned in [false, true] {
            let p = Processor::Intel;
            let offsets = [if unsigned { -32768 } else { 10 }, 0];
            let format = [if unsigned { "UNSIGNED" } else { "SIGNED" }];
            let mut spec = Spec::new(p, 1.0, 0, 2);
            spec.analog_words = 4;
            spec.analog_per_frame = 2;
            spec.params = vec![
                Param("POINT", "USED", V::Scalar16(0)),
                Param("POINT", "RATE", V::ScalarF(100.0)),
                Param("ANALOG", "USED", V::Scalar16(2)),
                Param("ANALOG", "RATE", V::ScalarF(200.0)),
                Param("ANALOG", "LABELS", V::S(&["F1", "F2"])),
                Param("ANALOG", "SCALE", V::F(&[0.5, 2.0])),
                Param("ANALOG", "GEN_SCALE", V::ScalarF(2.0)),
                // 32768 as an unsigned offset is stored as −32768.
                Param("ANALOG", "OFFSET", V::I(&offsets)),
                Param("ANALOG", "FORMAT", V::S(&format)),
            ];
            // Two frames × two samples × two channels.
            let raw: [u16; 8] = if unsigned {
                [40000, 1, 32768, 2, 32769, 3, 65535, 4]
            } else {
                [20, 1, 10, 2, (-6i16) as u16, 3, 11, (-4i16) as u16]
            };
            let data: Vec<u8> = raw.iter().flat_map(|r| r.to_le_bytes()).collect();
            let t = read_ok(&build(&spec, param_records(p, &spec.params), &data));
            let a = t.analog.expect("analog");
            assert_eq!(a.rate, 200.0);
            assert_eq!(a.data.len(), 8);
            let off = if unsigned { 32768.0 } else { 10.0 };
            for (i, r) in raw.iter().enumerate() {
                let c = i % 2;
                let rawv = if unsigned { *r as f64 } else { *r as i16 as f64 };
                let expect = (rawv - if c == 0 { off } else { 0.0 }) * [0.5, 2.0][c] * 2.0;
                assert_eq!(a.data[i] as f64, expect, "unsigned={unsigned} sample {i}");
            }
        }
    }

    #[test]
    fn header_and_parameter_disagreement_warns_and_prefers_parameters() {
        let p = Processor::Intel;
        let mut spec = Spec::new(p, -1.0, 1, 3);
        spec.rate = 50.0;
        spec.params = vec![
            Param("POINT", "USED", V::Scalar16(1)),
            Param("POINT", "RATE", V::ScalarF(120.0)),
            Param("POINT", "FRAMES", V::Scalar16(2)),
            Param("POINT", "UNITS", V::S(&["cm"])),
            Param("POINT", "Y_SCREEN", V::S(&["+Y"])),
        ];
        let data: Vec<u8> = (0..3).flat_map(|i| point_float(p, [i as f32, 2.0, 3.0], 0.0)).collect();
        let t = read_ok(&build(&spec, param_records(p, &spec.params), &data));
        assert_eq!(t.frame_rate, 120.0);
        assert_eq!(t.frames, 2);
        assert!(t.warnings.iter().any(|w| w.contains("frame rate")), "{:?}", t.warnings);
        assert!(t.warnings.iter().any(|w| w.contains("frame count")), "{:?}", t.warnings);
        // Y up in cm: unchanged axes, × 0.01.
        assert_eq!(t.source.up_axis, UpAxis::Y);
        let m = t.markers.unwrap();
        assert!((m.position(1)[0] - 0.01).abs() < 1e-7 && (m.position(1)[1] - 0.02).abs() < 1e-7);
    }

    #[test]
    fn absurd_counts_are_limit_errors_and_truncation_names_the_offset() {
        let p = Processor::Intel;
        let mut spec = Spec::new(p, -1.0, 1, 2);
        spec.params =
            vec![Param("POINT", "USED", V::Scalar16(1)), Param("POINT", "LONG_FRAMES", V::ScalarF(2e9))];
        let data: Vec<u8> = (0..2).flat_map(|_| point_float(p, [1.0, 2.0, 3.0], 0.0)).collect();
        let bytes = build(&spec, param_records(p, &spec.params), &data);
        match read(Path::new("t.c3d"), &bytes) {
            Err(Error::Limit { .. }) => {}
            other => panic!("expected a limit error, got {other:?}"),
        }
        let short = &bytes[..300];
        let e = read(Path::new("t.c3d"), short).unwrap_err().to_string();
        assert!(e.contains("byte 300"), "{e}");
        let mut bad = bytes.clone();
        bad[1] = 0x51;
        let e = read(Path::new("t.c3d"), &bad).unwrap_err().to_string();
        assert!(e.contains("byte 1") && e.contains("0x50"), "{e}");
    }

    #[test]
    fn no_parameter_section_reads_from_the_header() {
        let p = Processor::Intel;
        let spec = Spec::new(p, -1.0, 2, 2);
        let data: Vec<u8> =
            (0..4).flat_map(|i| point_float(p, [1000.0 + i as f32, 500.0, 800.0], 0.0)).collect();
        let bytes = build(&spec, Vec::new(), &data);
        let t = read_ok(&bytes);
        let m = t.markers.unwrap();
        assert_eq!(m.labels, ["M001", "M002"]);
        assert_eq!(t.source.unit, "mm");
        assert_eq!(t.source.unit_origin, "guess");
    }
}
