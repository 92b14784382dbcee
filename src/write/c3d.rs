//! C3D writer: a [`Take`] out as an Intel C3D file that ezc3d and py-c3d read.
//!
//! What it writes:
//! - Intel processor type; the source's storage (float, or int with the source's `POINT:SCALE`) and the
//!   source's unit and up axis (positions converted back from metres and +Y up). Takes that did not come
//!   from C3D are written as float in their source unit (mm when it is not a length C3D knows), and so
//!   is an int take whose (edited) positions no longer fit 16 bits at the source scale;
//! - residuals and camera masks in the residual word; gaps as residual −1 with zero coordinates;
//! - analog channels re-encoded with their SCALE, OFFSET and GEN_SCALE (`ANALOG:FORMAT` "UNSIGNED" kept);
//! - events: those from the header table back into the header table (at most 18), all others into the
//!   `EVENT` group;
//! - every parameter of [`Take::parameters`] passed through, with the POINT, ANALOG, EVENT and TRIAL
//!   parameters that describe the data regenerated so they agree with it (counts, `DATA_START`, `FRAMES`,
//!   `LONG_FRAMES` and `TRIAL` fields past 65535 frames, `LABELS` split into `LABELS2`, ... past 255).
//!   The `ROTATION` and `DATA_BLOCKS` groups are dropped: they describe rotation data we do not carry, and
//!   a reader would look for it past our data.
//! - A take with a skeleton and no markers (BVH) is written with the world positions of its joints and end
//!   sites as markers, labelled with their names: the motion, inspectable in any C3D tool.
//!
//! - Descriptions are cut to 127 bytes (ezc3d reads their length as a signed byte and rejects longer
//!   ones); the data is padded to whole blocks except past 65535 frames (ezc3d then counts frames from the
//!   file length).
//!
//! What it does not do: no reading (`crate::read::c3d`), no DEC or MIPS output.

use std::path::{Path, PathBuf};

use crate::read::c3d::{BLOCK, HEADER_EVENTS_MAX, metres_per_unit};
use crate::take::{Format, Parameter, ParameterGroup, ParameterValue, Take, UpAxis};
use crate::{Error, Result};

/// Writes a take as a C3D file, atomically.
pub fn write(take: &Take, path: &Path) -> Result<()> {
    let bytes = to_bytes(take)?;
    crate::write::atomic_write(path, &bytes)
}

/// Points to write, in the take's space (metres, +Y up).
struct PointData<'a> {
    labels: Vec<String>,
    descriptions: Vec<String>,
    positions: std::borrow::Cow<'a, [[f32; 3]]>,
    residuals: std::borrow::Cow<'a, [f32]>,
    masks: std::borrow::Cow<'a, [u8]>,
}

fn point_data(take: &Take) -> Result<PointData<'_>> {
    use std::borrow::Cow;
    if let Some(m) = &take.markers {
        let n = take.frames * m.count();
        let (positions, residuals, masks) = m.lengths();
        if positions != n || residuals != n || masks != n {
            return Err(Error::Invalid(format!(
                "{}: markers hold {positions} positions, {residuals} residuals and {masks} camera masks for {} \
                 frames × {} markers",
                take.source.file_name,
                take.frames,
                m.count()
            )));
        }
        let mut descriptions = m.descriptions.clone();
        descriptions.resize(m.count(), String::new());
        let (positions, residuals, masks) = match m.float() {
            Cow::Borrowed(f) => (
                Cow::Borrowed(&f.positions[..]),
                Cow::Borrowed(&f.residuals[..]),
                Cow::Borrowed(&f.camera_masks[..]),
            ),
            Cow::Owned(f) => (Cow::Owned(f.positions), Cow::Owned(f.residuals), Cow::Owned(f.camera_masks)),
        };
        return Ok(PointData { labels: m.labels.clone(), descriptions, positions, residuals, masks });
    }
    // A C3D source's skeleton is its ROTATION data, which the parameters carry: no points are made of it.
    let Some(s) = take.skeleton.as_ref().filter(|_| take.source.format != Format::C3d) else {
        return Ok(PointData {
            labels: Vec::new(),
            descriptions: Vec::new(),
            positions: Cow::Owned(Vec::new()),
            residuals: Cow::Owned(Vec::new()),
            masks: Cow::Owned(Vec::new()),
        });
    };
    let mut labels: Vec<String> = s.joints.iter().map(|j| j.name.clone()).collect();
    for j in &s.joints {
        labels.extend(j.end_sites.iter().map(|e| e.name.clone()));
    }
    let per_frame = labels.len();
    let mut positions = Vec::with_capacity(take.frames * per_frame);
    if s.translations.len() < take.frames * s.joints.len() || s.rotations.len() < take.frames * s.joints.len()
    {
        return Err(Error::Invalid(format!(
            "{}: skeleton holds fewer frames than the take",
            take.source.file_name
        )));
    }
    for f in 0..take.frames {
        let world = s.world_at(f);
        let mut ends = Vec::new();
        for (j, (r, p)) in s.joints.iter().zip(&world) {
            positions.push([p.x as f32, p.y as f32, p.z as f32]);
            for e in &j.end_sites {
                let q = p + r * e.offset;
                ends.push([q.x as f32, q.y as f32, q.z as f32]);
            }
        }
        positions.extend(ends);
    }
    let n = positions.len();
    Ok(PointData {
        descriptions: labels.iter().map(|_| String::new()).collect(),
        labels,
        positions: Cow::Owned(positions),
        residuals: Cow::Owned(vec![0.0; n]),
        masks: Cow::Owned(vec![0; n]),
    })
}

fn invalid(take: &Take, message: String) -> Error {
    Error::Invalid(format!("{}: cannot write C3D: {message}", take.source.file_name))
}

/// The C3D bytes of a take.
pub fn to_bytes(take: &Take) -> Result<Vec<u8>> {
    let src = &take.source;
    let points = point_data(take)?;
    let n_points = points.labels.len();
    if n_points > u16::MAX as usize {
        return Err(invalid(take, format!("{n_points} points (at most 65535)")));
    }
    // The header and POINT:RATE hold the rate as an f32: one past it (or too small for it) would be
    // written as infinity or 0, which no reader takes back.
    let rate32 = take.frame_rate as f32;
    if !(take.frame_rate > 0.0 && rate32.is_finite() && rate32 > 0.0) {
        return Err(invalid(
            take,
            format!(
                "frame rate {} Hz (a C3D holds a positive f32 rate, at most {:e})",
                if (1e-3..1e9).contains(&take.frame_rate.abs()) {
                    take.frame_rate.to_string()
                } else {
                    format!("{:e}", take.frame_rate)
                },
                f32::MAX
            ),
        ));
    }
    // Unit and axes of the output.
    let (unit, mpu) = match metres_per_unit(&src.unit) {
        Some(m) => (src.unit.clone(), m),
        None => ("mm".to_string(), 0.001),
    };
    let up = src.up_axis;
    let to_source = |p: &[f32; 3]| -> [f64; 3] {
        let v = up.from_y_up([p[0] as f64, p[1] as f64, p[2] as f64]);
        [v[0] / mpu, v[1] / mpu, v[2] / mpu]
    };
    // Storage: int only for an int source whose positions still fit 16 bits at its scale.
    let source_scale = src.point_scale.filter(|s| s.is_finite() && *s != 0.0);
    let mut float = !(src.format == Format::C3d && src.storage.as_deref() == Some("int"));
    let mut scale = source_scale.map(f64::abs).unwrap_or(1.0);
    if !float {
        let fits =
            points.positions.iter().zip(points.residuals.iter()).filter(|(_, r)| **r >= 0.0).all(|(p, _)| {
                to_source(p).iter().all(|c| c.is_finite() && (c / scale).round().abs() <= 32767.0)
            });
        if !fits {
            float = true;
        }
    }
    if float {
        scale = -scale;
    }
    let abs_scale = scale.abs();

    // Analog layout.
    let (channels, per_frame) = match &take.analog {
        Some(a) if !a.labels.is_empty() => {
            let s = (a.rate / take.frame_rate).round();
            if !(s >= 1.0 && s <= u16::MAX as f64 && (a.rate as f32).is_finite()) {
                return Err(invalid(
                    take,
                    format!("analog rate {} for frame rate {}", a.rate, take.frame_rate),
                ));
            }
            let s = s as usize;
            let c = a.labels.len();
            if a.data.len() != take.frames * s * c
                || a.scales.len() != c
                || a.offsets.len() != c
                || a.units.len() != c
            {
                return Err(invalid(
                    take,
                    format!(
                        "analog holds {} samples for {} frames × {s} × {c} channels (or scales/offsets/units do \
                         not match the channels)",
                        a.data.len(),
                        take.frames
                    ),
                ));
            }
            if c * s > u16::MAX as usize {
                return Err(invalid(
                    take,
                    format!("{c} analog channels × {s} samples per frame exceed 65535"),
                ));
            }
            (c, s)
        }
        _ => (0, 0),
    };
    let unsigned = take.analog.is_some()
        && !float
        && crate::read::c3d::find(&take.parameters, "ANALOG", "FORMAT")
            .map(crate::read::c3d::strings)
            .and_then(|s| s.first().map(|f| f.eq_ignore_ascii_case("UNSIGNED")))
            .unwrap_or(false);

    // Parameters, regenerated where they describe the data.
    let mut groups: Vec<ParameterGroup> = take
        .parameters
        .iter()
        .filter(|g| !["ROTATION", "DATA_BLOCKS"].iter().any(|n| g.name.eq_ignore_ascii_case(n)))
        .cloned()
        .collect();
    let first_frame = take.first_frame.max(1) as u64;
    let last_frame = first_frame + take.frames.max(1) as u64 - 1;
    let frames = take.frames as u64;
    {
        let g = group(&mut groups, "POINT", "3-D point parameters");
        set(g, "USED", "Number of points", int16(&[n_points as u16 as i16]));
        set(g, "SCALE", "3-D scale factor", float_scalar(scale as f32));
        set(g, "RATE", "3-D frame rate", float_scalar(take.frame_rate as f32));
        set(g, "DATA_START", "Data start block", int16(&[0]));
        set(g, "FRAMES", "Number of frames", int16(&[frames.min(65535) as u16 as i16]));
        if frames > 65535 {
            set(g, "LONG_FRAMES", "Number of frames", float_scalar(frames as f32));
        } else {
            remove(g, "LONG_FRAMES");
        }
        set_strings_split(g, "LABELS", "Point labels", &points.labels);
        set_strings_split(g, "DESCRIPTIONS", "Point descriptions", &points.descriptions);
        set(g, "UNITS", "Units", chars(&unit));
        let (xs, ys) = match up {
            UpAxis::Z => ("+X", "+Z"),
            UpAxis::Y => ("+X", "+Y"),
        };
        let y_screen = crate::read::c3d::strings_of(g, "Y_SCREEN");
        let keep = matches!(
            (up, y_screen.as_deref().map(|s| s.to_ascii_uppercase())),
            (UpAxis::Z, Some(ref s)) if s == "+Z" || s == "Z"
        ) || matches!((up, y_screen.as_deref()), (UpAxis::Y, Some("+Y" | "Y" | "+y" | "y")));
        if !keep || crate::read::c3d::strings_of(g, "X_SCREEN").is_none() {
            set(g, "X_SCREEN", "X screen axis", chars(xs));
            set(g, "Y_SCREEN", "Y screen axis", chars(ys));
        }
    }
    let has_trial = groups.iter().any(|g| g.name.eq_ignore_ascii_case("TRIAL"));
    if has_trial || frames > 65535 {
        let g = group(&mut groups, "TRIAL", "Trial parameters");
        let words = |v: u64| int16(&[(v & 0xffff) as u16 as i16, ((v >> 16) & 0xffff) as u16 as i16]);
        set(g, "ACTUAL_START_FIELD", "Start frame", words(first_frame));
        set(g, "ACTUAL_END_FIELD", "End frame", words(last_frame));
    }
    {
        let g = group(&mut groups, "ANALOG", "Analog data parameters");
        let empty = Vec::new();
        let (labels, units, scales, offsets, gen_scale, rate) = match &take.analog {
            Some(a) if channels > 0 => {
                (&a.labels, &a.units, a.scales.clone(), a.offsets.clone(), a.gen_scale, a.rate)
            }
            _ => (&empty, &empty, Vec::new(), Vec::new(), 1.0, 0.0),
        };
        set(g, "USED", "Number of analog channels", int16(&[channels as u16 as i16]));
        set_strings_split(g, "LABELS", "Channel labels", labels);
        let keep_desc = crate::read::c3d::find_in(g, "DESCRIPTIONS")
            .map(|p| crate::read::c3d::strings(p).len() == channels)
            .unwrap_or(false);
        if !keep_desc {
            set_strings_split(g, "DESCRIPTIONS", "Channel descriptions", &vec![String::new(); channels]);
        }
        set_strings_split(g, "UNITS", "Channel units", units);
        set(
            g,
            "SCALE",
            "Channel scales",
            floats(&scales.iter().map(|&s| s as f32).collect::<Vec<_>>(), channels),
        );
        let off: Vec<i16> = offsets
            .iter()
            .map(|&o| if unsigned && o > 32767.0 { o.round() as u16 as i16 } else { o.round() as i16 })
            .collect();
        set(g, "OFFSET", "Channel offsets", int16_array(&off));
        set(g, "GEN_SCALE", "General scale", float_scalar(gen_scale as f32));
        set(g, "RATE", "Analog rate", float_scalar(rate as f32));
        for k in 2..10 {
            remove(g, &format!("SCALE{k}"));
            remove(g, &format!("OFFSET{k}"));
        }
    }
    let param_events: Vec<&crate::take::Event> =
        take.events.iter().filter(|e| e.origin != "header").collect();
    let header_events: Vec<&crate::take::Event> =
        take.events.iter().filter(|e| e.origin == "header").take(HEADER_EVENTS_MAX).collect();
    let has_event_group = groups.iter().any(|g| g.name.eq_ignore_ascii_case("EVENT"));
    if has_event_group || !param_events.is_empty() {
        let g = group(&mut groups, "EVENT", "Event parameters");
        let n = param_events.len();
        set(g, "USED", "Number of events", int16(&[n as u16 as i16]));
        let labels: Vec<String> = param_events.iter().map(|e| e.label.clone()).collect();
        let contexts: Vec<String> = param_events.iter().map(|e| e.context.clone()).collect();
        let descs: Vec<String> = param_events.iter().map(|e| e.description.clone()).collect();
        set_strings_split(g, "LABELS", "Event labels", &labels);
        set_strings_split(g, "CONTEXTS", "Event contexts", &contexts);
        set_strings_split(g, "DESCRIPTIONS", "Event descriptions", &descs);
        let mut times = Vec::with_capacity(2 * n);
        for e in &param_events {
            let minutes = (e.time / 60.0).floor();
            times.push(minutes as f32);
            times.push((e.time - 60.0 * minutes) as f32);
        }
        set(
            g,
            "TIMES",
            "Event times (minutes, seconds)",
            Parameter {
                name: String::new(),
                description: String::new(),
                dimensions: vec![2, n],
                value: ParameterValue::Float(times),
                locked: false,
            },
        );
        if param_events.iter().any(|e| crate::gait::is_detected(e)) {
            // events added to the file's (gait events): the per-event arrays Vicon Nexus writes, the file's
            // own values kept for its own events, in file order (they come first)
            let own = param_events.iter().filter(|e| !crate::gait::is_detected(e)).count();
            let old_numbers = |name: &str| -> Vec<f64> {
                crate::read::c3d::find_in(g, name)
                    .filter(|p| p.dimensions.len() <= 1)
                    .map(crate::read::c3d::numbers)
                    .unwrap_or_default()
            };
            let (old_icons, old_flags) = (old_numbers("ICON_IDS"), old_numbers("GENERIC_FLAGS"));
            let old_subjects: Vec<String> =
                crate::read::c3d::find_in(g, "SUBJECTS").map(crate::read::c3d::strings).unwrap_or_default();
            let subject = old_subjects.first().cloned().unwrap_or_else(|| subject_name(take));
            let mut icons = Vec::with_capacity(n);
            let mut flags = Vec::with_capacity(n);
            let mut subjects = Vec::with_capacity(n);
            for (i, e) in param_events.iter().enumerate() {
                let kept = i < own;
                let icon = match e.label.as_str() {
                    "Foot Strike" => 1,
                    "Foot Off" => 2,
                    _ => 0,
                };
                icons.push(if kept { old_icons.get(i).map_or(icon, |&v| v as i16) } else { icon });
                flags.push(if kept { old_flags.get(i).map_or(0, |&v| v as i16) } else { 0 });
                subjects.push(if kept {
                    old_subjects.get(i).cloned().unwrap_or_default()
                } else {
                    subject.clone()
                });
            }
            set(g, "ICON_IDS", "Event icon ids", int16_array(&icons));
            set(g, "GENERIC_FLAGS", "Event generic flags", int16_array(&flags));
            set_strings_split(g, "SUBJECTS", "Event subjects", &subjects);
        }
        for extra in ["ICON_IDS", "GENERIC_FLAGS", "SUBJECTS"] {
            if let Some(p) = crate::read::c3d::find_in(g, extra)
                && (p.dimensions.last().copied().unwrap_or(0) != n || p.dimensions.len() > 2)
            {
                remove(g, extra);
            }
        }
    }

    // Serialize: the parameter section's size does not depend on DATA_START's value.
    let section = parameter_section(take, &groups)?;
    let nblocks = section.len() / BLOCK;
    let data_block = 2 + nblocks;
    if data_block > u16::MAX as usize || nblocks > 255 {
        return Err(invalid(take, format!("parameter section of {nblocks} blocks (at most 255)")));
    }
    if let Some(g) = groups.iter_mut().find(|g| g.name.eq_ignore_ascii_case("POINT")) {
        set(g, "DATA_START", "Data start block", int16(&[data_block as u16 as i16]));
    }
    let section = parameter_section(take, &groups)?;

    let word = if float { 4 } else { 2 };
    let frame_bytes = n_points * 4 * word + channels * per_frame * word;
    let data_len = take.frames * frame_bytes;
    // The data is padded to whole blocks, except past 65535 frames: there the header's 16-bit frame
    // words are saturated and ezc3d counts frames from the file's length, so padding that could hold a
    // frame would read as one more.
    let padded = if frames > 65535 { data_len } else { data_len.div_ceil(BLOCK) * BLOCK };
    let total = (data_block - 1) * BLOCK + padded;
    let mut out = Vec::with_capacity(total);

    // Header.
    let mut header = [0u8; BLOCK];
    let put16 = |h: &mut [u8; BLOCK], w: usize, v: u16| {
        let o = 2 * (w - 1);
        h[o..o + 2].copy_from_slice(&v.to_le_bytes());
    };
    header[0] = 2;
    header[1] = 0x50;
    put16(&mut header, 2, n_points as u16);
    put16(&mut header, 3, (channels * per_frame) as u16);
    put16(&mut header, 4, first_frame.min(65535) as u16);
    put16(&mut header, 5, last_frame.min(65535) as u16);
    put16(&mut header, 6, 10);
    header[12..16].copy_from_slice(&(scale as f32).to_le_bytes());
    put16(&mut header, 9, data_block as u16);
    put16(&mut header, 10, per_frame as u16);
    header[20..24].copy_from_slice(&(take.frame_rate as f32).to_le_bytes());
    put16(&mut header, 150, 12345);
    put16(&mut header, 151, header_events.len() as u16);
    for (i, e) in header_events.iter().enumerate() {
        let t = 304 + 4 * i;
        header[t..t + 4].copy_from_slice(&(e.time as f32).to_le_bytes());
        header[376 + i] = 1;
        let mut label = [b' '; 4];
        for (d, s) in label.iter_mut().zip(e.label.bytes()) {
            *d = s;
        }
        header[396 + 4 * i..400 + 4 * i].copy_from_slice(&label);
    }
    out.extend_from_slice(&header);
    out.extend_from_slice(&section);

    // Data.
    let analog = take.analog.as_ref().filter(|_| channels > 0);
    let transform: Vec<(f64, f64)> = analog
        .map(|a| a.scales.iter().zip(&a.offsets).map(|(s, o)| (s * a.gen_scale, *o)).collect())
        .unwrap_or_default();
    let per_frame_analog = channels * per_frame;
    for f in 0..take.frames {
        for m in 0..n_points {
            let i = f * n_points + m;
            let r = points.residuals[i];
            let valid = r >= 0.0 && points.positions[i].iter().all(|c| c.is_finite());
            let (xyz, w) = if valid {
                let res = (r as f64 / abs_scale).round().clamp(0.0, 255.0) as i32;
                // In an int file bit 15 is the sign (invalid): masks keep 7 bits there, 8 in a float file.
                let mask = if float { points.masks[i] as i32 } else { points.masks[i] as i32 & 0x7f };
                (to_source(&points.positions[i]), (mask << 8) | res)
            } else {
                ([0.0; 3], -1)
            };
            if float {
                for c in xyz {
                    out.extend_from_slice(&(c as f32).to_le_bytes());
                }
                out.extend_from_slice(&(w as f32).to_le_bytes());
            } else {
                for c in xyz {
                    out.extend_from_slice(&((c / abs_scale).round() as i16).to_le_bytes());
                }
                out.extend_from_slice(&(w as i16).to_le_bytes());
            }
        }
        if let Some(a) = analog {
            let base = f * per_frame_analog;
            for (k, v) in a.data[base..base + per_frame_analog].iter().enumerate() {
                let (gain, offset) = transform[k % channels];
                let raw = if gain != 0.0 { *v as f64 / gain + offset } else { offset };
                if float {
                    out.extend_from_slice(&(raw as f32).to_le_bytes());
                } else if unsigned {
                    out.extend_from_slice(&(raw.round().clamp(0.0, 65535.0) as u16).to_le_bytes());
                } else {
                    out.extend_from_slice(&(raw.round().clamp(-32768.0, 32767.0) as i16).to_le_bytes());
                }
            }
        }
    }
    out.resize(total, 0);
    Ok(out)
}

/// The group named `name`, created at the end if absent.
fn group<'a>(groups: &'a mut Vec<ParameterGroup>, name: &str, description: &str) -> &'a mut ParameterGroup {
    let i = match groups.iter().position(|g| g.name.eq_ignore_ascii_case(name)) {
        Some(i) => i,
        None => {
            groups.push(ParameterGroup {
                name: name.to_string(),
                description: description.to_string(),
                parameters: Vec::new(),
            });
            groups.len() - 1
        }
    };
    &mut groups[i]
}

/// The subject the take's events belong to: `SUBJECTS:NAMES`' first name, else empty.
fn subject_name(take: &Take) -> String {
    take.parameters
        .iter()
        .find(|g| g.name.eq_ignore_ascii_case("SUBJECTS"))
        .and_then(|g| crate::read::c3d::find_in(g, "NAMES"))
        .map(crate::read::c3d::strings)
        .and_then(|v| v.into_iter().next())
        .unwrap_or_default()
}

/// Sets a parameter, keeping its place, description and lock when it exists.
fn set(g: &mut ParameterGroup, name: &str, description: &str, mut p: Parameter) {
    p.name = name.to_string();
    match g.parameters.iter_mut().find(|q| q.name.eq_ignore_ascii_case(name)) {
        Some(q) => {
            q.dimensions = p.dimensions;
            q.value = p.value;
        }
        None => {
            p.description = description.to_string();
            g.parameters.push(p);
        }
    }
}

fn remove(g: &mut ParameterGroup, name: &str) {
    g.parameters.retain(|q| !q.name.eq_ignore_ascii_case(name));
}

/// Sets `NAME`, `NAME2`, ... to `values` in chunks of 255, removing stale continuations.
fn set_strings_split(g: &mut ParameterGroup, name: &str, description: &str, values: &[String]) {
    for k in 2..100 {
        remove(g, &format!("{name}{k}"));
    }
    let mut chunks: Vec<&[String]> = values.chunks(255).collect();
    if chunks.is_empty() {
        chunks.push(&[]);
    }
    for (k, chunk) in chunks.iter().enumerate() {
        let n = if k == 0 { name.to_string() } else { format!("{name}{}", k + 1) };
        set(g, &n, description, string_array(chunk));
    }
}

fn param(dimensions: Vec<usize>, value: ParameterValue) -> Parameter {
    Parameter { name: String::new(), description: String::new(), dimensions, value, locked: false }
}

fn int16(v: &[i16]) -> Parameter {
    if v.len() == 1 { param(vec![], ParameterValue::Int16(v.to_vec())) } else { int16_array(v) }
}

fn int16_array(v: &[i16]) -> Parameter {
    param(vec![v.len()], ParameterValue::Int16(v.to_vec()))
}

fn float_scalar(x: f32) -> Parameter {
    param(vec![], ParameterValue::Float(vec![x]))
}

fn floats(v: &[f32], n: usize) -> Parameter {
    let mut v = v.to_vec();
    v.resize(n, 1.0);
    param(vec![n], ParameterValue::Float(v))
}

fn chars(s: &str) -> Parameter {
    let b: Vec<u8> = s.bytes().take(255).collect();
    param(vec![b.len()], ParameterValue::Char(b))
}

/// A 2-D char array: every string padded with spaces to the longest (at most 255 bytes).
fn string_array(values: &[String]) -> Parameter {
    let len = values.iter().map(|s| s.len()).max().unwrap_or(0).clamp(1, 255);
    let mut bytes = Vec::with_capacity(len * values.len());
    for s in values {
        let mut b: Vec<u8> = s.as_bytes().to_vec();
        // Cut at a char boundary so the text stays valid UTF-8.
        let mut cut = b.len().min(len);
        while cut > 0 && !s.is_char_boundary(cut) {
            cut -= 1;
        }
        b.truncate(cut);
        b.resize(len, b' ');
        bytes.extend_from_slice(&b);
    }
    param(vec![len, values.len()], ParameterValue::Char(bytes))
}

/// The parameter section: 4-byte header, groups (ids −1, −2, ...) each followed by its parameters, zero
/// padding to whole blocks (a zero name length ends the section for readers that look for it).
fn parameter_section(take: &Take, groups: &[ParameterGroup]) -> Result<Vec<u8>> {
    let file = || PathBuf::from(&take.source.file_name);
    let groups: Vec<&ParameterGroup> = groups.iter().filter(|g| valid_name(&g.name)).collect();
    if groups.len() > 127 {
        return Err(Error::Unsupported {
            file: file(),
            message: format!("{} parameter groups (at most 127)", groups.len()),
        });
    }
    let mut out = vec![1u8, 0x50, 0, 84];
    let mut records: Vec<Vec<u8>> = Vec::new();
    for (gi, g) in groups.iter().enumerate() {
        let id = (gi + 1) as i8;
        let mut r = Vec::new();
        r.push(g.name.len() as u8);
        r.push((-id) as u8);
        r.extend_from_slice(g.name.as_bytes());
        let desc = cut(&g.description);
        r.extend_from_slice(&((3 + desc.len()) as u16).to_le_bytes());
        r.push(desc.len() as u8);
        r.extend_from_slice(desc);
        records.push(r);
        for p in g.parameters.iter().filter(|p| valid_name(&p.name)) {
            let (kind, elem, data): (i8, usize, Vec<u8>) = match &p.value {
                ParameterValue::Char(b) => (-1, 1, b.clone()),
                ParameterValue::Byte(b) => (1, 1, b.clone()),
                ParameterValue::Int16(v) => (2, 2, v.iter().flat_map(|x| x.to_le_bytes()).collect()),
                ParameterValue::Float(v) => (4, 4, v.iter().flat_map(|x| x.to_le_bytes()).collect()),
            };
            let count: usize = p.dimensions.iter().product();
            if p.dimensions.len() > 255 || p.dimensions.iter().any(|&d| d > 255) || count * elem != data.len()
            {
                return Err(Error::Unsupported {
                    file: file(),
                    message: format!(
                        "parameter {}:{} has dimensions {:?} for {} bytes of values",
                        g.name,
                        p.name,
                        p.dimensions,
                        data.len()
                    ),
                });
            }
            let desc = cut(&p.description);
            let next = 2 + 2 + p.dimensions.len() + data.len() + 1 + desc.len();
            if next > i16::MAX as usize {
                return Err(Error::Unsupported {
                    file: file(),
                    message: format!("parameter {}:{} takes {next} bytes (at most 32767)", g.name, p.name),
                });
            }
            let mut r = Vec::with_capacity(next + 2 + p.name.len());
            let len = p.name.len() as i8;
            r.push(if p.locked { (-len) as u8 } else { len as u8 });
            r.push(id as u8);
            r.extend_from_slice(p.name.as_bytes());
            r.extend_from_slice(&(next as u16).to_le_bytes());
            r.push(kind as u8);
            r.push(p.dimensions.len() as u8);
            r.extend(p.dimensions.iter().map(|&d| d as u8));
            r.extend_from_slice(&data);
            r.push(desc.len() as u8);
            r.extend_from_slice(desc);
            records.push(r);
        }
    }
    let last = records.len().saturating_sub(1);
    for (i, r) in records.iter_mut().enumerate() {
        if i == last {
            // The last record's next-offset is 0: the section ends here.
            let name_len = (r[0] as i8).unsigned_abs() as usize;
            r[2 + name_len] = 0;
            r[3 + name_len] = 0;
        }
        out.extend_from_slice(r);
    }
    // Room for a zero terminator, then whole blocks.
    out.extend_from_slice(&[0, 0]);
    let blocks = out.len().div_ceil(BLOCK);
    out.resize(blocks * BLOCK, 0);
    out[2] = blocks.min(255) as u8;
    Ok(out)
}

fn valid_name(name: &str) -> bool {
    !name.is_empty() && name.len() <= 127 && name.bytes().all(|b| b.is_ascii_graphic())
}

/// A description's bytes, at most 127: the spec allows 255, but ezc3d reads the length as a signed byte
/// and rejects the file past 127.
fn cut(s: &str) -> &[u8] {
    let mut n = s.len().min(127);
    while n > 0 && !s.is_char_boundary(n) {
        n -= 1;
    }
    &s.as_bytes()[..n]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::read::c3d::read;
    use crate::take::{Analog, Event, Joint, Markers, Skeleton, Source};
    use nalgebra::{UnitQuaternion, Vector3};

    fn source(storage: &str, scale: f64, up: UpAxis) -> Source {
        Source {
            format: Format::C3d,
            file_name: "t.c3d".into(),
            unit: "mm".into(),
            metres_per_unit: 0.001,
            unit_origin: "file".into(),
            up_axis: up,
            frame_rate: 100.0,
            first_frame: 1,
            processor: Some("intel".into()),
            software: None,
            storage: Some(storage.into()),
            point_scale: Some(scale),
        }
    }

    fn take(n_markers: usize, frames: usize, storage: &str, scale: f64) -> Take {
        let labels: Vec<String> = (0..n_markers).map(|i| format!("M{i}")).collect();
        let n = n_markers * frames;
        let positions: Vec<[f32; 3]> =
            (0..n).map(|i| [(i % 1000) as f32 * 0.001, 0.5, -((i % 7) as f32) * 0.01]).collect();
        let mut residuals = vec![1.0f32; n];
        residuals[0] = -1.0;
        let mut positions = positions;
        positions[0] = [f32::NAN; 3];
        Take {
            frame_rate: 100.0,
            frames,
            first_frame: 1,
            skeleton: None,
            markers: Some(Markers::new(
                labels,
                vec![String::new(); n_markers],
                positions,
                residuals,
                vec![3; n],
            )),
            events: vec![
                Event {
                    label: "Foot Strike".into(),
                    context: "Left".into(),
                    time: 61.5,
                    description: String::new(),
                    origin: "parameters".into(),
                },
                Event {
                    label: "RHS".into(),
                    context: String::new(),
                    time: 0.25,
                    description: String::new(),
                    origin: "header".into(),
                },
            ],
            analog: None,
            source: source(storage, scale, UpAxis::Z),
            parameters: Vec::new(),
            warnings: Vec::new(),
        }
    }

    #[test]
    fn labels_past_255_split_and_come_back() {
        let t = take(300, 2, "float", -0.1);
        let bytes = to_bytes(&t).unwrap();
        let b = read(Path::new("t.c3d"), &bytes).unwrap();
        assert!(crate::read::c3d::find(&b.parameters, "POINT", "LABELS2").is_some());
        let (ma, mb) = (t.markers.as_ref().unwrap(), b.markers.as_ref().unwrap());
        assert_eq!(mb.labels, ma.labels);
        assert!(mb.position(0)[0].is_nan() && mb.residual(0) < 0.0);
        assert_eq!(mb.camera_mask(1), 3);
        assert!((mb.residual(1) - 1.0).abs() < 0.051, "residual on a 0.1 step: {}", mb.residual(1));
        for i in 1..ma.sample_count() {
            for c in 0..3 {
                assert!(
                    (ma.position(i)[c] - mb.position(i)[c]).abs() <= 1e-7 * ma.position(i)[c].abs().max(1.0)
                );
            }
        }
        assert_eq!(b.events.len(), 2);
        assert_eq!((b.events[0].label.as_str(), b.events[0].time), ("Foot Strike", 61.5));
        assert_eq!((b.events[1].origin.as_str(), b.events[1].label.as_str()), ("header", "RHS"));
        assert!(b.warnings.is_empty(), "{:?}", b.warnings);
    }

    #[test]
    fn frames_past_65535_int_storage() {
        let t = take(1, 70_000, "int", 0.1);
        let bytes = to_bytes(&t).unwrap();
        let b = read(Path::new("t.c3d"), &bytes).unwrap();
        assert_eq!(b.frames, 70_000);
        assert_eq!(b.source.storage.as_deref(), Some("int"));
        let (ma, mb) = (t.markers.as_ref().unwrap(), b.markers.as_ref().unwrap());
        // Int storage at 0.1 mm: within half a step.
        for i in 1..70_000 {
            for c in 0..3 {
                assert!((ma.position(i)[c] - mb.position(i)[c]).abs() <= 0.5e-4 + 1e-9, "sample {i}");
            }
        }
        assert!(b.warnings.is_empty(), "{:?}", b.warnings);
    }

    /// Fuzz finding 18 (`convert`): a TRC's `DataRate` of 4e57 Hz, finite in the f64 of the Take, was
    /// written to the C3D's f32 rate as infinity, and the file did not read back. Such a rate is refused
    /// now, as one too small for an f32; the largest f32 rate is written and reads back.
    #[test]
    fn a_rate_past_f32_is_refused() {
        for rate in [4.031388888888889e57, 1e-50, f64::INFINITY, -1.0] {
            let mut t = take(2, 3, "float", -0.1);
            t.frame_rate = rate;
            let e = to_bytes(&t).unwrap_err().to_string();
            assert!(e.contains("a C3D holds a positive f32 rate"), "{rate}: {e}");
        }
        let mut t = take(2, 3, "float", -0.1);
        t.frame_rate = f32::MAX as f64;
        let b = read(Path::new("t.c3d"), &to_bytes(&t).unwrap()).unwrap();
        assert_eq!(b.frame_rate, f32::MAX as f64);
    }

    #[test]
    fn int_positions_that_overflow_fall_back_to_float() {
        let mut t = take(1, 2, "int", 0.01);
        t.markers.as_mut().unwrap().float_mut().positions[1] = [400.0, 0.0, 0.0]; // 400 m at 0.01 mm does not fit
        let b = read(Path::new("t.c3d"), &to_bytes(&t).unwrap()).unwrap();
        assert_eq!(b.source.storage.as_deref(), Some("float"));
        assert!((b.markers.unwrap().position(1)[0] - 400.0).abs() < 1e-3);
    }

    #[test]
    fn analog_reencodes_to_the_same_values() {
        let mut t = take(1, 3, "int", 0.1);
        let data: Vec<f32> = (0..12).map(|i| (i as f32 - 5.0) * 0.25).collect();
        t.analog = Some(Analog {
            rate: 200.0,
            labels: vec!["A".into(), "B".into()],
            units: vec!["V".into(), "N".into()],
            scales: vec![0.25, 0.5],
            gen_scale: 1.0,
            offsets: vec![0.0, 2.0],
            data: data.clone(),
        });
        let b = read(Path::new("t.c3d"), &to_bytes(&t).unwrap()).unwrap();
        let a = b.analog.unwrap();
        assert_eq!(a.rate, 200.0);
        assert_eq!(a.units, ["V", "N"]);
        for (i, (x, y)) in data.iter().zip(&a.data).enumerate() {
            let step = [0.25f32, 0.5][i % 2];
            assert!((x - y).abs() <= step / 2.0 + 1e-6, "sample {i}: {x} vs {y}");
        }
    }

    #[test]
    fn a_skeleton_is_written_as_joint_positions() {
        let joint = |name: &str, parent: Option<usize>, y: f64| Joint {
            name: name.into(),
            parent,
            offset: Vector3::new(0.0, y, 0.0),
            channels: Vec::new(),
            end_sites: Vec::new(),
        };
        let mut joints = vec![joint("Hips", None, 0.0), joint("Spine", Some(0), 0.5)];
        joints[1].end_sites.push(crate::take::EndSite {
            name: "Head".into(),
            offset: Vector3::new(0.0, 0.25, 0.0),
            named: true,
        });
        let frames = 2;
        let mut translations = Vec::new();
        for f in 0..frames {
            translations.push(Vector3::new(f as f64, 1.0, 0.0));
            translations.push(Vector3::new(0.0, 0.5, 0.0));
        }
        let rotations = vec![UnitQuaternion::identity(); 2 * frames];
        let mut src = source("float", -1.0, UpAxis::Y);
        src.format = Format::Bvh;
        src.unit = "cm".into();
        let t = Take {
            frame_rate: 30.0,
            frames,
            first_frame: 1,
            skeleton: Some(Skeleton { joints, translations, rotations }),
            markers: None,
            events: Vec::new(),
            analog: None,
            source: src,
            parameters: Vec::new(),
            warnings: Vec::new(),
        };
        let b = read(Path::new("t.c3d"), &to_bytes(&t).unwrap()).unwrap();
        let m = b.markers.unwrap();
        assert_eq!(m.labels, ["Hips", "Spine", "Head"]);
        assert_eq!(b.source.unit, "cm");
        assert_eq!(b.source.up_axis, UpAxis::Y);
        // Frame 1: hips at (1, 1, 0), spine 0.5 above, head 0.25 above that.
        let p = [m.position(3), m.position(4), m.position(5)];
        assert!(
            (p[0][0] - 1.0).abs() < 1e-6 && (p[1][1] - 1.5).abs() < 1e-6 && (p[2][1] - 1.75).abs() < 1e-6
        );
    }
}
