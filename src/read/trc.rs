//! TRC (Motion Analysis "track row column", the marker format of OpenSim) reader: a `.trc` file's bytes in,
//! a [`Take`] with [`Markers`] out.
//!
//! The layout: line 1 `PathFileType 4 (X/Y/Z) <file name>`; line 2 the header keys and line 3 their values
//! (`DataRate`, `CameraRate`, `NumFrames`, `NumMarkers`, `Units`, `OrigDataRate`, `OrigDataStartFrame`,
//! `OrigNumFrames`, in any order); line 4 `Frame#  Time  <label>  <empty>  <empty>  <label> ...`; line 5
//! `X1 Y1 Z1 X2 ...`; then, after an optional blank line, one row per frame: frame number, time, and three
//! coordinates per marker.
//!
//! What it accepts, because real files do it: tab separation (the norm: a cell may then be empty, and cells
//! are trimmed, so labels keep their inner spaces, `genou1_ NewMarker`) or runs of spaces when a line holds
//! no tab; CRLF; header and data lines ending with a tab; numbers padded with spaces (`       151`); an
//! empty cell or a NaN in any letter case (`NaN`, `nan`, `NAN`, `naN`) as a gap; rows that stop early (the
//! markers they leave out are gaps) or that carry more markers than the label row names (the extra ones are
//! named `unlabelled_<k>`, 1-based by column, with a warning; BTK reads the same file the same way); labels
//! placed on the columns of their markers (`2 + 3k`) or one after another with odd spacing; no blank line
//! before the data. A marker with a gap in any of its three coordinates is a gap for that frame.
//!
//! What it refuses, with the line and what was expected: a first line that does not start `PathFileType`, a
//! data format other than three coordinates (`X/Y/Z`), a header value row shorter than its keys or a
//! `DataRate` that is not a positive number (`CameraRate` serves if `DataRate` is absent), a `Units` that is
//! not a length unit (`mm`, `cm`, `m`, `in`, `ft`), a label row that does not start `Frame#`, a frame number
//! that is not an integer, a time or a coordinate that is not a number (or is infinite, or a coordinate too large for the take's
//! f32), and a file that ends before its first data row (unless `NumFrames` is 0),
//! and a take whose `frames * markers` would exceed eight samples per byte of file ([`Error::Limit`]). Counts come from the
//! rows themselves, never from the header: `NumFrames` and `NumMarkers` disagreeing with the rows is a
//! warning.
//!
//! How the Take is filled: the rows in file order are frames `0..n`; `frame_rate` is `DataRate`;
//! `first_frame` is the first row's frame number (a jump in the numbers is a warning: the take is the rows
//! at `DataRate`). Positions are scaled to metres; TRC does not state an up axis, and OpenSim's is +Y, so
//! the coordinates are taken as +Y up (`--up z` says otherwise). Residuals are 0 where seen, -1 at gaps.
//!
//! What it leaves to others: the format sniffing ([`crate::read::read_bytes`]), anything past the Take.

use std::path::Path;

use crate::take::{Format, Markers, Source, UpAxis};
use crate::{Error, Result, Take};

/// Most take samples (`frames * markers`) per byte of file before a file counts as absurd.
const SAMPLES_PER_BYTE: u64 = 8;

/// True when the text starts (after an optional byte-order mark and white space) with `PathFileType`.
pub fn sniff(bytes: &[u8]) -> bool {
    let text = bytes.strip_prefix(&[0xEF, 0xBB, 0xBF]).unwrap_or(bytes);
    let start = text.iter().position(|c| !c.is_ascii_whitespace()).unwrap_or(text.len());
    text.get(start..start + 12).is_some_and(|w| w.eq_ignore_ascii_case(b"PathFileType"))
}

/// Metres per unit for the length units TRC files state.
pub fn metres_per_unit(unit: &str) -> Option<f64> {
    Some(match unit.to_ascii_lowercase().as_str() {
        "mm" | "millimeters" | "millimetres" => 0.001,
        "cm" | "centimeters" | "centimetres" => 0.01,
        "m" | "meters" | "metres" => 1.0,
        "in" | "inch" | "inches" => 0.0254,
        "ft" | "feet" => 0.3048,
        _ => return None,
    })
}

/// One line of the file split into cells: on tabs when it holds one (cells trimmed, empty cells kept),
/// else on runs of white space.
fn cells(line: &str) -> Vec<&str> {
    if line.contains('\t') {
        line.split('\t').map(str::trim).collect()
    } else {
        line.split_whitespace().collect()
    }
}

/// The lines of the file (CR, LF or CRLF ends), each with its 1-based number.
fn lines(bytes: &[u8]) -> Vec<(usize, std::borrow::Cow<'_, str>)> {
    let text = bytes.strip_prefix(&[0xEF, 0xBB, 0xBF]).unwrap_or(bytes);
    let mut out = Vec::new();
    for (i, raw) in text.split(|&c| c == b'\n').enumerate() {
        let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
        out.push((i + 1, String::from_utf8_lossy(raw)));
    }
    // A final line end leaves one empty piece after it.
    if out.last().is_some_and(|(_, l)| l.is_empty()) {
        out.pop();
    }
    out
}

/// A coordinate cell: `Some(value)`, `None` for a gap (empty or NaN), or an error message.
/// `mpu` is the file's metres per unit: the take holds f32 metres, so the bound is the largest f32 in
/// metres, in the file's unit (fuzz finding 14: a bound of the largest f32 in the file's unit refused a
/// coordinate of 1.7e41 mm, 1.7e38 m, that the TRC writer had written from a take).
fn coordinate(cell: &str, mpu: f64) -> std::result::Result<Option<f64>, String> {
    let t = cell.trim();
    let unsigned = t.strip_prefix(['-', '+']).unwrap_or(t);
    if t.is_empty() || unsigned.eq_ignore_ascii_case("nan") {
        return Ok(None);
    }
    match t.parse::<f64>() {
        // A take holds f32 metres: a larger value would become infinite.
        Ok(v) if (v * mpu).abs() <= f32::MAX as f64 => Ok(Some(v)),
        Ok(v) if v.is_finite() => Err(format!(
            "'{t}' is out of range: expected a coordinate of magnitude at most {:e} (the largest f32, in \
             metres), an empty cell or NaN",
            f32::MAX as f64 / mpu
        )),
        Ok(_) => Err(format!("'{t}' is infinite: expected a coordinate, an empty cell or NaN")),
        Err(_) => Err(format!("'{t}' is not a number: expected a coordinate, an empty cell or NaN")),
    }
}

/// Reads a TRC file already in memory. `path` names it in messages.
pub fn read(path: &Path, bytes: &[u8]) -> Result<Take> {
    let err = |line: usize, msg: String| Error::at_line(path, line, msg);
    let all = lines(bytes);
    let mut warnings = Vec::new();
    if all.iter().take(5).any(|(_, l)| l.contains('\u{FFFD}')) {
        warnings.push("the header is not UTF-8: invalid bytes read as U+FFFD".to_string());
    }
    let get = |i: usize| all.get(i).map(|(_, l)| l.as_ref());

    // Line 1: PathFileType <n> (X/Y/Z) <file name>, its words split on any white space: OpenSim's
    // Rajagopal data, OpenCap and MATLAB writers put `PathFileType  4\t(X/Y/Z) <path>` (two spaces, a tab,
    // a space), which split on tabs alone gives a first cell `PathFileType  4` (issue 25).
    let first: Vec<&str> = get(0).unwrap_or("").split_whitespace().collect();
    if !first.first().is_some_and(|c| c.eq_ignore_ascii_case("PathFileType")) {
        return Err(err(
            1,
            "expected 'PathFileType <n> (X/Y/Z) <file name>' (a TRC file's first line)".into(),
        ));
    }
    if let Some(layout) = first.get(2).filter(|c| c.starts_with('(')) {
        let components = layout.trim_matches(|c| c == '(' || c == ')').split('/').count();
        if components != 3 {
            return Err(Error::Unsupported {
                file: path.to_path_buf(),
                message: format!(
                    "line 1: data format {layout}: only three coordinates per marker (X/Y/Z) are read"
                ),
            });
        }
    }

    // Lines 2 and 3: header keys and values.
    let (Some(keys), Some(values)) = (get(1), get(2)) else {
        return Err(err(
            all.len() + 1,
            "file ends in the header: expected the header keys and values (lines 2 and 3)".into(),
        ));
    };
    let keys: Vec<&str> = cells(keys);
    let mut values: Vec<&str> = cells(values);
    let keys: Vec<&str> = keys.into_iter().filter(|k| !k.is_empty()).collect();
    // A MATLAB writer seen in the wild puts two tabs between values (`100.0\t\t100.0\t\t500\t\t...`) under
    // keys one tab apart: when the non-empty values are exactly one per key, they are the keys' values in
    // order, whatever empty cells lie between them. Otherwise an empty cell is an empty value.
    if values.iter().filter(|v| !v.is_empty()).count() == keys.len()
        && values.iter().take(keys.len()).any(|v| v.is_empty())
    {
        values.retain(|v| !v.is_empty());
    }
    let value_of = |key: &str| -> Option<&str> {
        let i = keys.iter().position(|k| k.eq_ignore_ascii_case(key))?;
        values.get(i).copied().filter(|v| !v.is_empty())
    };
    if keys.iter().any(|k| k.parse::<f64>().is_ok()) {
        return Err(err(
            2,
            "expected header keys (DataRate, CameraRate, NumFrames, NumMarkers, Units, ...)".into(),
        ));
    }
    let present = values.iter().rposition(|v| !v.is_empty()).map_or(0, |i| i + 1);
    if present < keys.len() {
        return Err(err(
            3,
            format!(
                "{} header values for {} keys on line 2: expected one value per key",
                present,
                keys.len()
            ),
        ));
    }
    let rate_of = |key: &str| -> Result<Option<f64>> {
        match value_of(key) {
            None => Ok(None),
            Some(v) => match v.parse::<f64>() {
                Ok(r) if r.is_finite() && r > 0.0 => Ok(Some(r)),
                _ => Err(err(3, format!("{key} '{v}': expected a positive number of frames per second"))),
            },
        }
    };
    let count_of = |key: &str| -> Result<Option<u64>> {
        match value_of(key) {
            None => Ok(None),
            Some(v) => v
                .parse::<u64>()
                .map(Some)
                .map_err(|_| err(3, format!("{key} '{v}': expected a whole number"))),
        }
    };
    let data_rate = rate_of("DataRate")?;
    let camera_rate = rate_of("CameraRate")?;
    let Some(frame_rate) = data_rate.or(camera_rate) else {
        return Err(err(
            3,
            "no DataRate (nor CameraRate): expected the frames per second in the header".into(),
        ));
    };
    let num_frames = count_of("NumFrames")?;
    let num_markers = count_of("NumMarkers")?;
    // A frame number, which may be negative as the Frame# column's may (fuzz finding 11: a take whose
    // first row is frame -30551019 was written with that start and then refused on reading back).
    if let Some(v) = value_of("OrigDataStartFrame") {
        v.parse::<i64>()
            .map_err(|_| err(3, format!("OrigDataStartFrame '{v}': expected a whole frame number")))?;
    }
    let (unit, mpu, unit_origin) = match value_of("Units") {
        Some(u) => match metres_per_unit(u) {
            Some(m) => (u.to_string(), m, "file"),
            None => return Err(err(3, format!("Units '{u}': expected a length unit (mm, cm, m, in, ft)"))),
        },
        None => {
            warnings.push("no Units in the header: read as mm".into());
            ("mm".to_string(), 0.001, "default")
        }
    };

    // Line 4: Frame# Time <labels>; line 5: X1 Y1 Z1 ...
    let Some(label_line) = get(3) else {
        return Err(err(
            all.len() + 1,
            "file ends in the header: expected the label row 'Frame#  Time  <marker> ...' (line 4)".into(),
        ));
    };
    let label_cells = cells(label_line);
    if !label_cells.first().is_some_and(|c| c.eq_ignore_ascii_case("Frame#")) {
        return Err(err(4, "expected the label row 'Frame#  Time  <marker> ...'".into()));
    }
    let rest = label_cells.get(2..).unwrap_or(&[]);
    let aligned =
        label_line.contains('\t') && rest.iter().enumerate().all(|(i, c)| c.is_empty() || i % 3 == 0);
    let mut labels: Vec<String> = if aligned {
        let last = rest.iter().rposition(|c| !c.is_empty()).map_or(0, |i| i / 3 + 1);
        (0..last).map(|k| rest[3 * k].to_string()).collect()
    } else {
        rest.iter().filter(|c| !c.is_empty()).map(|c| c.to_string()).collect()
    };

    // The data: the first line after line 4 whose first cell is a number, and every non-blank line after.
    let mut start = 4;
    while let Some((_, l)) = all.get(start) {
        let c = cells(l);
        if c.first().is_some_and(|c| !c.is_empty() && c.parse::<f64>().is_ok()) {
            break;
        }
        if start >= 6 && !l.trim().is_empty() {
            return Err(err(start + 1, "expected a data row (frame number, time, coordinates)".into()));
        }
        start += 1;
    }
    let mut frames_no: Vec<i64> = Vec::new();
    let mut times: Vec<f64> = Vec::new();
    let mut values: Vec<f64> = Vec::new();
    let mut row_start: Vec<usize> = Vec::new();
    let mut widest = 0usize;
    for (n, l) in all.iter().skip(start) {
        if l.trim().is_empty() {
            continue;
        }
        let c = cells(l);
        let frame = c[0]
            .parse::<i64>()
            .map_err(|_| err(*n, format!("'{}': expected a frame number (a whole number)", c[0])))?;
        let time = match c.get(1).map(|t| t.parse::<f64>()) {
            Some(Ok(t)) if t.is_finite() => t,
            Some(_) => return Err(err(*n, format!("'{}': expected the time in seconds", c[1]))),
            None => return Err(err(*n, "expected the time in seconds after the frame number".into())),
        };
        let cols = c.get(2..).unwrap_or(&[]);
        let used = cols.iter().rposition(|v| !v.is_empty()).map_or(0, |i| i + 1);
        row_start.push(values.len());
        for (k, cell) in cols[..used].iter().enumerate() {
            let v = coordinate(cell, mpu).map_err(|m| err(*n, format!("column {}: {m}", k + 3)))?;
            values.push(v.unwrap_or(f64::NAN));
        }
        widest = widest.max(used.div_ceil(3));
        frames_no.push(frame);
        times.push(time);
    }
    let frames = frames_no.len();
    row_start.push(values.len());
    if frames == 0 && num_frames != Some(0) {
        return Err(err(
            all.len() + 1,
            "file ends before the first data row (frame number, time, coordinates)".into(),
        ));
    }

    // Markers: as many as the labels or the widest row, whichever is more.
    let count = labels.len().max(widest);
    if (frames as u64).saturating_mul(count as u64) > SAMPLES_PER_BYTE * bytes.len() as u64 + 1024 {
        return Err(Error::limit(
            path,
            0,
            format!(
                "line 4: {frames} rows x {count} markers is more samples than {} bytes can hold",
                bytes.len()
            ),
        ));
    }
    if widest > labels.len() {
        warnings.push(format!(
            "the label row names {} markers, rows hold up to {widest}: the others are named unlabelled_<k>",
            labels.len()
        ));
        labels.extend((labels.len()..widest).map(|k| format!("unlabelled_{}", k + 1)));
    }
    if let Some(n) = num_markers
        && n != count as u64
    {
        warnings.push(format!("NumMarkers is {n}, the file holds {count} markers: read {count}"));
    }
    if let Some(n) = num_frames
        && n != frames as u64
    {
        warnings.push(format!("NumFrames is {n}, the file holds {frames} rows: read {frames}"));
    }
    if let Some(w) = frames_no.windows(2).position(|w| w[0].checked_add(1) != Some(w[1])) {
        warnings.push(format!(
            "frame numbers jump from {} to {} (row {}): the take is the rows in order at {frame_rate} per second",
            frames_no[w],
            frames_no[w + 1],
            w + 2
        ));
    }
    if let Some(f) = (0..frames).find(|&f| ((times[f] - times[0]) * frame_rate - f as f64).abs() > 0.5) {
        warnings.push(format!(
            "row {}: time {} is not {} frames after the first at DataRate {frame_rate}",
            f + 1,
            times[f],
            f
        ));
    }
    {
        let mut seen = std::collections::HashSet::new();
        let dup: Vec<&str> = labels.iter().filter(|l| !seen.insert(l.as_str())).map(String::as_str).collect();
        if !dup.is_empty() {
            warnings.push(format!("duplicate marker labels (kept as they are): {}", dup.join(", ")));
        }
    }

    let mut positions = Vec::with_capacity(frames * count);
    let mut residuals = Vec::with_capacity(frames * count);
    let mut partial = 0usize;
    for f in 0..frames {
        let row = &values[row_start[f]..row_start[f + 1]];
        for k in 0..count {
            let xyz: [f64; 3] = std::array::from_fn(|a| row.get(3 * k + a).copied().unwrap_or(f64::NAN));
            let seen = xyz.iter().filter(|v| v.is_finite()).count();
            if seen == 3 {
                let p = UpAxis::Y.to_y_up(xyz.map(|v| v * mpu));
                positions.push(p.map(|v| v as f32));
                residuals.push(0.0);
            } else {
                partial += usize::from(seen > 0);
                positions.push([f32::NAN; 3]);
                residuals.push(-1.0);
            }
        }
    }
    if partial > 0 {
        warnings.push(format!("{partial} samples have some coordinates but not all three: read as gaps"));
    }
    let first_frame = frames_no.first().copied().unwrap_or(1);
    Ok(Take {
        frame_rate,
        frames,
        first_frame,
        skeleton: None,
        markers: Some(Markers::new(
            labels,
            vec![String::new(); count],
            positions,
            residuals,
            vec![0; frames * count],
        )),
        events: Vec::new(),
        analog: None,
        source: Source {
            format: Format::Trc,
            file_name: path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(),
            unit,
            metres_per_unit: mpu,
            unit_origin: unit_origin.into(),
            up_axis: UpAxis::Y,
            frame_rate,
            first_frame,
            processor: None,
            software: None,
            storage: None,
            point_scale: None,
        },
        parameters: Vec::new(),
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read_str(s: &str) -> Result<Take> {
        read(Path::new("t.trc"), s.as_bytes())
    }

    const HEAD: &str = "PathFileType\t4\t(X/Y/Z)\tt.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n100\t100\t2\t2\tmm\nFrame#\tTime\tA\t\t\tB\t\t\nX1\tY1\tZ1\tX2\tY2\tZ2\n\n";

    #[test]
    fn reads_gaps_nan_and_short_rows() {
        let t =
            read_str(&format!("{HEAD}1\t0\t1\t2\t3\tNaN\t5\t6\n2\t0.01\t\t\t\t7\t8\t9\n3\t0.02\t1\t2\t3\n"))
                .unwrap();
        let m = t.markers.as_ref().unwrap();
        assert_eq!(t.frames, 3);
        assert_eq!(m.labels, ["A", "B"]);
        assert_eq!(m.position(0), [0.001, 0.002, 0.003]);
        assert!(!m.valid(0, 1) && !m.valid(1, 0) && m.valid(1, 1) && !m.valid(2, 1));
        assert!(m.position(1)[0].is_nan());
        assert_eq!(t.first_frame, 1);
        assert!(t.warnings.iter().any(|w| w.contains("NumFrames is 2")), "{:?}", t.warnings);
    }

    #[test]
    fn space_separated_and_odd_label_spacing() {
        let s = "PathFileType 4 (X/Y/Z) t.trc\r\nDataRate CameraRate NumFrames NumMarkers Units\r\n60 60 1 2 m\r\nFrame# Time A B\r\nX1 Y1 Z1 X2 Y2 Z2\r\n1 0 1 2 3 4 5 6\r\n";
        let t = read_str(s).unwrap();
        let m = t.markers.as_ref().unwrap();
        assert_eq!(m.labels, ["A", "B"]);
        assert_eq!(m.position(1), [4.0, 5.0, 6.0]);
        assert_eq!(t.frame_rate, 60.0);
    }

    #[test]
    fn wider_rows_than_labels_get_unlabelled_markers() {
        let s = "PathFileType\t4\t(X/Y/Z)\tt\nDataRate\tNumMarkers\tUnits\n10\t0\tmm\nFrame#\tTime\t\n\t\t\n\n1\t0\t1\t2\t3\t4\t5\t6\n2\t0.1\t1\t2\t3\n";
        let t = read_str(s).unwrap();
        let m = t.markers.as_ref().unwrap();
        assert_eq!(m.labels, ["unlabelled_1", "unlabelled_2"]);
        assert!(m.valid(0, 1) && !m.valid(1, 1));
    }

    #[test]
    fn refuses_with_the_line() {
        let bad = [
            ("Frame#\n", "line 1"),
            ("PathFileType\t4\t(X/Y/Z)\tt\nDataRate\tUnits\n0\tmm\n", "line 3"),
            ("PathFileType\t4\t(X/Y/Z)\tt\nDataRate\tUnits\n10\tparsec\n", "line 3"),
            ("PathFileType\t4\t(X/Y/Z)\tt\nDataRate\tUnits\n10\tmm\nTime\n", "line 4"),
        ];
        for (s, want) in bad {
            let e = read_str(s).unwrap_err().to_string();
            assert!(e.starts_with("t.trc: ") && e.contains(want), "{e}");
        }
        let e = read_str(&format!("{HEAD}1\t0\t1\tx\t3\n")).unwrap_err().to_string();
        assert!(e.contains("line 7") && e.contains("'x' is not a number"), "{e}");
        let e = read_str(&format!("{HEAD}1\t0\t1\tinf\t3\n")).unwrap_err().to_string();
        assert!(e.contains("infinite"), "{e}");
        let e = read_str(&format!("{HEAD}1.5\t0\t1\t2\t3\n")).unwrap_err().to_string();
        assert!(e.contains("line 7") && e.contains("frame number"), "{e}");
    }
}
