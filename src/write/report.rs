//! The report: one self-contained HTML page that plays a take with what the analysis found (3-D view,
//! timeline of segments, episodes, activities and events, error plots, gaps), and a static SVG timeline.
//!
//! The page is one file that opens from disk with no network: the pinned three.js build
//! (`assets/report/three.min.js`, built by esbuild from the npm package that `package-lock.json` pins),
//! the page's script and style, and the data are inlined. The data is one JSON document in a
//! `<script type="application/json">`: the [`Annotation`] as it is, the take's events, the gaps per
//! marker, the error–K curves, and the poses the 3-D view plays (markers without the C3D model outputs,
//! which are not places), downsampled to at most
//! [`POSE_FPS`] frames per second and quantized to 16-bit integers per coordinate (base64), which keeps
//! the page small (the size of a long take's page is in the README).
//!
//! DOM contract (for tests and tools): every segment box is a `.seg` with `data-body`, `data-start`,
//! `data-end` (0-based frames, half-open, as in the JSON); every episode box an `.episode` and every
//! activity box an `.activity`, with the same attributes (`data-body="whole body"` for the whole-body
//! rows); the page sets `window.mocapseg = {annotation, seek(frame), frame()}`.
//!
//! What it does not do: find anything. It takes the Take, the Annotation and the curves as computed
//! elsewhere (`crate::analysis`), and knows nothing of how a segment was found.

use std::fmt::Write as _;
use std::path::Path;

use serde_json::{Value, json};

use crate::annotation::Annotation;
use crate::segment::ErrorCurve;
use crate::{Error, Result, Take};

/// The three.js build the page embeds: three's core, WebGLRenderer and OrbitControls, one classic
/// script (global `THREE`), exactly as `npm run build:report-three` makes it from the pinned package.
pub const THREE_JS: &str = include_str!("../../assets/report/three.min.js");
const PAGE_JS: &str = include_str!("../../assets/report/report.js");
const PAGE_CSS: &str = include_str!("../../assets/report/report.css");

/// Poses the 3-D view plays: at most this many per second of take, to 1% (every `step`-th frame).
pub const POSE_FPS: f64 = 30.0;

/// The HTML page for a take and its annotation. `curves` are the error–K curves of the annotation's
/// bodies (by name; a body without one shows none). Refuses an annotation that does not fit the take.
pub fn html(take: &Take, annotation: &Annotation, curves: &[ErrorCurve]) -> Result<String> {
    check_fits(take, annotation)?;
    let data = page_data(take, annotation, curves)?;
    let json = serde_json::to_string(&data).map_err(|e| Error::Invalid(format!("report data: {e}")))?;
    let title = format!("mocapseg report: {}", take.source.file_name);
    let mut o = String::with_capacity(json.len() + THREE_JS.len() + PAGE_JS.len() + 4096);
    o.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    o.push_str("<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data:\">\n");
    let _ = writeln!(o, "<title>{}</title>", escape(&title));
    let _ = writeln!(o, "<style>\n{PAGE_CSS}</style>\n</head>\n<body>");
    o.push_str("<script id=\"mocapseg-data\" type=\"application/json\">");
    o.push_str(&script_safe(&json));
    o.push_str("</script>\n<script>\n");
    o.push_str(THREE_JS);
    o.push_str("\n</script>\n<script>\n");
    o.push_str(PAGE_JS);
    o.push_str("\n</script>\n</body>\n</html>\n");
    Ok(o)
}

/// Writes the HTML page atomically.
pub fn write_html(path: &Path, take: &Take, annotation: &Annotation, curves: &[ErrorCurve]) -> Result<()> {
    let page = html(take, annotation, curves)?;
    super::atomic_write(path, page.as_bytes())
}

/// Writes the SVG timeline atomically.
pub fn write_svg(path: &Path, take: &Take, annotation: &Annotation) -> Result<()> {
    let svg = timeline_svg(take, annotation)?;
    super::atomic_write(path, svg.as_bytes())
}

fn check_fits(take: &Take, a: &Annotation) -> Result<()> {
    if a.frames != take.frames {
        return Err(Error::Invalid(format!(
            "{}: the annotation has {} frames, the take {}",
            take.source.file_name, a.frames, take.frames
        )));
    }
    for b in &a.bodies {
        if let Some(g) = b.segments.iter().find(|g| g.start >= g.end || g.end > a.frames) {
            return Err(Error::Invalid(format!(
                "{}: body {}: segment [{}, {}) is not inside the take's {} frames",
                take.source.file_name, b.name, g.start, g.end, a.frames
            )));
        }
    }
    Ok(())
}

/// A take frame for a C3D event time: frame `f` is at `(f + first_frame - 1) / rate` on the event clock.
fn event_frame(take: &Take, time: f64) -> f64 {
    time * take.frame_rate - (take.first_frame - 1) as f64
}

/// The data the page reads: everything but the annotation is made here, from the take.
fn page_data(take: &Take, annotation: &Annotation, curves: &[ErrorCurve]) -> Result<Value> {
    let events: Vec<Value> = take
        .events
        .iter()
        .map(|e| {
            json!({"label": e.label, "context": e.context, "time": e.time,
                   "frame": round3(event_frame(take, e.time))})
        })
        .collect();
    let curves: Vec<Value> = annotation
        .bodies
        .iter()
        .map(|b| match curves.iter().find(|c| c.body == b.name) {
            Some(c) => json!({
                "body": b.name,
                "opt": c.opt.iter().map(|&v| finite(v)).collect::<Vec<Value>>(),
                "stride": c.stride,
                "exact": c.exact,
            }),
            None => Value::Null,
        })
        .collect();
    Ok(json!({
        "annotation": annotation,
        "take": {
            "name": take.source.file_name,
            "format": take.source.format,
            "frames": take.frames,
            "frame_rate": take.frame_rate,
            "first_frame": take.first_frame,
            "unit": take.source.unit,
        },
        "events": events,
        "pose": poses(take, annotation),
        "gaps": gaps(take),
        "curves": curves,
    }))
}

fn finite(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

/// Per marker: the gaps as `[start, end)` frame intervals, and the missing frame count.
fn gaps(take: &Take) -> Value {
    let Some(m) = take.markers.as_ref() else { return Value::Null };
    let mut intervals = Vec::with_capacity(m.count());
    let mut missing = Vec::with_capacity(m.count());
    for k in 0..m.count() {
        let mut runs: Vec<[usize; 2]> = Vec::new();
        let mut count = 0usize;
        let mut open: Option<usize> = None;
        for f in 0..take.frames {
            let gap = !m.valid(f, k) || m.position(m.index(f, k)).iter().any(|v| !v.is_finite());
            if gap {
                count += 1;
                open.get_or_insert(f);
            } else if let Some(s) = open.take() {
                runs.push([s, f]);
            }
        }
        if let Some(s) = open {
            runs.push([s, take.frames]);
        }
        intervals.push(runs);
        missing.push(count);
    }
    json!({"labels": m.labels, "intervals": intervals, "missing": missing})
}

/// The poses the 3-D view plays: points (skeleton joints and end sites, or markers) at every `step`-th
/// frame, quantized to i16 about the data's centre (`-32768`: missing), base64 of little-endian i16;
/// with the edges to draw, and per annotation body the points and edges to highlight.
fn poses(take: &Take, annotation: &Annotation) -> Value {
    // (a 1% slack keeps 120.005 Hz at every 4th frame)
    let step = ((take.frame_rate / POSE_FPS) * 0.99).ceil().max(1.0) as usize;
    let sampled: Vec<usize> = (0..take.frames).step_by(step.max(1)).collect();
    let (kind, names, edges, points): PoseParts = if let Some(sk) = take.skeleton.as_ref() {
        let mut names: Vec<String> = sk.joints.iter().map(|j| j.name.clone()).collect();
        let mut edges = Vec::new();
        let mut ends = Vec::new(); // (joint, offset)
        for (j, joint) in sk.joints.iter().enumerate() {
            if let Some(p) = joint.parent {
                edges.push([p, j]);
            }
            for e in &joint.end_sites {
                edges.push([j, names.len()]);
                names.push(e.name.clone());
                ends.push((j, e.offset));
            }
        }
        let per = names.len();
        let mut pts = Vec::with_capacity(sampled.len() * per);
        for &f in &sampled {
            let world = sk.world_at(f);
            pts.extend(world.iter().map(|(_, p)| [p.x as f32, p.y as f32, p.z as f32]));
            for &(j, off) in &ends {
                let (r, p) = world[j];
                let q = p + r * off;
                pts.push([q.x as f32, q.y as f32, q.z as f32]);
            }
        }
        ("skeleton", names, edges, pts)
    } else if let Some(m) = take.markers.as_ref() {
        // Model outputs (angles, forces, moments, powers) are not places: drawn as points they sit in a
        // cluster at the origin, far from the subject, and the view would frame both.
        let outputs = crate::bodies::model_outputs(take);
        let shown: Vec<usize> =
            (0..m.count()).filter(|&k| !outputs.get(k).copied().unwrap_or(false)).collect();
        let mut pts = Vec::with_capacity(sampled.len() * shown.len());
        for &f in &sampled {
            for &k in &shown {
                let p = m.position(m.index(f, k));
                pts.push(if m.valid(f, k) { p } else { [f32::NAN; 3] });
            }
        }
        ("markers", shown.iter().map(|&k| m.labels[k].clone()).collect(), Vec::new(), pts)
    } else {
        ("none", Vec::new(), Vec::new(), Vec::new())
    };
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for p in points.iter().filter(|p| p.iter().all(|v| v.is_finite())) {
        for c in 0..3 {
            lo[c] = lo[c].min(p[c]);
            hi[c] = hi[c].max(p[c]);
        }
    }
    let any = lo[0].is_finite();
    let centre: [f64; 3] =
        std::array::from_fn(|c| if any { (lo[c] as f64 + hi[c] as f64) / 2.0 } else { 0.0 });
    let half =
        (0..3).map(|c| if any { (hi[c] as f64 - lo[c] as f64) / 2.0 } else { 0.0 }).fold(1e-3, f64::max);
    let scale = half / 32000.0;
    let mut bytes = Vec::with_capacity(points.len() * 6);
    for p in &points {
        for c in 0..3 {
            let q = if p[c].is_finite() {
                ((p[c] as f64 - centre[c]) / scale).round().clamp(-32767.0, 32767.0) as i16
            } else {
                i16::MIN
            };
            bytes.extend_from_slice(&q.to_le_bytes());
        }
    }
    let index = |n: &str| names.iter().position(|x| x == n);
    let body_points: Vec<Vec<usize>> = annotation
        .bodies
        .iter()
        .map(|b| {
            let mut v: Vec<usize> = b.markers.iter().filter_map(|n| index(n)).collect();
            if let Some(j) = index(&b.name) {
                v.push(j);
            }
            v
        })
        .collect();
    let body_edges: Vec<Vec<usize>> = annotation
        .bodies
        .iter()
        .map(|b| {
            let Some(j) = index(&b.name) else { return Vec::new() };
            // a joint's rotation moves every bone that hangs off it
            edges.iter().enumerate().filter(|(_, e)| e[0] == j).map(|(i, _)| i).collect()
        })
        .collect();
    json!({
        "kind": kind,
        "step": step,
        "frames": sampled.len(),
        "names": names,
        "edges": edges,
        "centre": centre,
        "scale": scale,
        "data": base64(&bytes),
        "body_points": body_points,
        "body_edges": body_edges,
    })
}

/// What the poses are of: kind, point names, edges, and the points of every sampled frame.
type PoseParts = (&'static str, Vec<String>, Vec<[usize; 2]>, Vec<[f32; 3]>);

/// Standard base64 with padding.
fn base64(bytes: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut o = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let n = (c[0] as u32) << 16 | (*c.get(1).unwrap_or(&0) as u32) << 8 | *c.get(2).unwrap_or(&0) as u32;
        o.push(T[(n >> 18) as usize & 63] as char);
        o.push(T[(n >> 12) as usize & 63] as char);
        o.push(if c.len() > 1 { T[(n >> 6) as usize & 63] as char } else { '=' });
        o.push(if c.len() > 2 { T[n as usize & 63] as char } else { '=' });
    }
    o
}

/// JSON made safe inside a `<script>` element: no `</script`, no `<!--`, no HTML parser surprises.
fn script_safe(json: &str) -> String {
    json.replace('<', "\\u003c").replace('>', "\\u003e").replace('&', "\\u0026")
}

/// Text escaped for HTML and XML content and attribute values.
pub fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c if (c as u32) < 0x20 && c != '\n' && c != '\t' => o.push(' '),
            c => o.push(c),
        }
    }
    o
}

/// The colour of primitive `symbol` (a ten-colour qualitative palette, the same as the page's); grey
/// shades alternate for segments without a symbol.
pub fn symbol_colour(symbol: Option<u32>, index: usize) -> &'static str {
    const PALETTE: [&str; 10] = [
        "#4e79a7", "#f28e2b", "#e15759", "#76b7b2", "#59a14f", "#edc948", "#b07aa1", "#ff9da7", "#9c755f",
        "#bab0ac",
    ];
    match symbol {
        Some(s) => PALETTE[s as usize % PALETTE.len()],
        None if index.is_multiple_of(2) => "#9aa0a6",
        None => "#c4c8cc",
    }
}

/// The static timeline: one row per body with its segments (coloured by primitive) and its floor
/// contacts (a dark bar along the row's foot, `class="contact"`), rows above for
/// whole-body episodes, activities and C3D events, and a time axis in seconds. Every box is a `<rect>`
/// with the same `data-body`, `data-start`, `data-end` as the page's boxes, and a `<title>`.
pub fn timeline_svg(take: &Take, a: &Annotation) -> Result<String> {
    check_fits(take, a)?;
    let (label_w, track_w, row_h, gap) = (180.0, 900.0, 18.0, 4.0);
    let frames = a.frames.max(1) as f64;
    let x = |f: f64| label_w + track_w * f / frames;
    let wb = a.whole_body.as_ref();
    let activities = wb.map(|w| w.activities.as_slice()).unwrap_or(&[]);
    let episodes = wb.map(|w| w.episodes.as_slice()).unwrap_or(&[]);
    let mut rows: Vec<String> = Vec::new();
    if !take.events.is_empty() {
        rows.push("events".into());
    }
    if !activities.is_empty() {
        rows.push("activities".into());
    }
    if !episodes.is_empty() {
        rows.push("episodes".into());
    }
    let top_rows = rows.len();
    rows.extend(a.bodies.iter().map(|b| b.name.clone()));
    let height = 30.0 + rows.len() as f64 * (row_h + gap) + 30.0;
    let width = label_w + track_w + 20.0;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" viewBox=\"0 0 {width} {height}\" font-family=\"DejaVu Sans, sans-serif\" font-size=\"11\">"
    );
    let _ = writeln!(o, "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>");
    let _ = writeln!(
        o,
        "<text x=\"4\" y=\"16\" font-size=\"13\" font-weight=\"bold\">{} — {} frames @ {} Hz, {} bodies</text>",
        escape(&take.source.file_name),
        a.frames,
        crate::inspect::rate(a.frame_rate),
        a.bodies.len()
    );
    let y_of = |r: usize| 30.0 + r as f64 * (row_h + gap);
    for (r, name) in rows.iter().enumerate() {
        let _ = writeln!(
            o,
            "<text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
            label_w - 6.0,
            y_of(r) + row_h - 5.0,
            escape(name)
        );
        let _ = writeln!(
            o,
            "<rect x=\"{label_w}\" y=\"{:.1}\" width=\"{track_w}\" height=\"{row_h}\" fill=\"#f1f3f4\"/>",
            y_of(r)
        );
    }
    let mut r = 0;
    let rect = |o: &mut String,
                cls: &str,
                body: &str,
                s: usize,
                e: usize,
                y: f64,
                fill: &str,
                title: &str| {
        let _ = writeln!(
            o,
            "<rect class=\"{cls}\" data-body=\"{}\" data-start=\"{s}\" data-end=\"{e}\" x=\"{:.2}\" y=\"{y:.1}\" width=\"{:.2}\" height=\"{row_h}\" fill=\"{fill}\" stroke=\"#ffffff\" stroke-width=\"0.5\"><title>{}</title></rect>",
            escape(body),
            x(s as f64),
            (x(e as f64) - x(s as f64)).max(0.5),
            escape(title)
        );
    };
    if !take.events.is_empty() {
        for ev in &take.events {
            let f = event_frame(take, ev.time).clamp(0.0, frames);
            let _ = writeln!(
                o,
                "<line class=\"event\" x1=\"{0:.2}\" x2=\"{0:.2}\" y1=\"{1:.1}\" y2=\"{2:.1}\" stroke=\"#202124\" stroke-width=\"1.5\"><title>{3}</title></line>",
                x(f),
                y_of(r),
                y_of(r) + row_h,
                escape(&format!("{} {} at {:.3} s", ev.context, ev.label, ev.time))
            );
        }
        r += 1;
    }
    if !activities.is_empty() {
        for (i, act) in activities.iter().enumerate() {
            let fill = symbol_colour(Some(act.id), i);
            rect(&mut o, "activity", "whole body", act.start, act.end, y_of(r), fill, &act.label);
        }
        r += 1;
    }
    if !episodes.is_empty() {
        for (i, ep) in episodes.iter().enumerate() {
            let fill = symbol_colour(Some(ep.id), i);
            rect(&mut o, "episode", "whole body", ep.start, ep.end, y_of(r), fill, &ep.label);
        }
        r += 1;
    }
    debug_assert_eq!(r, top_rows);
    for b in &a.bodies {
        for (i, g) in b.segments.iter().enumerate() {
            let title = format!(
                "{} [{}, {}) {}error {:.3e} m², L∞ {:.4} m",
                b.name,
                g.start,
                g.end,
                g.label.as_deref().map(|l| format!("{l}; ")).unwrap_or_default(),
                g.error,
                g.error_linf
            );
            rect(&mut o, "seg", &b.name, g.start, g.end, y_of(r), symbol_colour(g.symbol, i), &title);
        }
        // where it rests on the floor: a dark bar along the row's foot
        for c in &b.contacts {
            let _ = writeln!(
                o,
                "<rect class=\"contact\" data-body=\"{}\" data-start=\"{}\" data-end=\"{}\" x=\"{:.2}\" y=\"{:.1}\" width=\"{:.2}\" height=\"3\" fill=\"#202124\"><title>{}</title></rect>",
                escape(&b.name),
                c.start,
                c.end,
                x(c.start as f64),
                y_of(r) + row_h - 3.0,
                (x(c.end as f64) - x(c.start as f64)).max(0.5),
                escape(&format!(
                    "{} on the floor [{}, {}), {:.3}–{:.3} s",
                    b.name, c.start, c.end, c.start_time, c.end_time
                ))
            );
        }
        r += 1;
    }
    // time axis in seconds
    let axis_y = y_of(rows.len()) + 4.0;
    let _ = writeln!(
        o,
        "<line x1=\"{label_w}\" x2=\"{}\" y1=\"{axis_y:.1}\" y2=\"{axis_y:.1}\" stroke=\"#5f6368\"/>",
        label_w + track_w
    );
    let duration = a.frames as f64 / a.frame_rate.max(1e-9);
    let tick = nice_step(duration / 10.0);
    let mut t = 0.0;
    while t <= duration + 1e-9 {
        let px = x(t * a.frame_rate);
        let _ = writeln!(
            o,
            "<line x1=\"{px:.2}\" x2=\"{px:.2}\" y1=\"{axis_y:.1}\" y2=\"{:.1}\" stroke=\"#5f6368\"/><text x=\"{px:.2}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>",
            axis_y + 4.0,
            axis_y + 15.0,
            trim_number(t)
        );
        t += tick;
    }
    let _ =
        writeln!(o, "<text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">s</text>", label_w - 6.0, axis_y + 15.0);
    o.push_str("</svg>\n");
    Ok(o)
}

/// 1, 2 or 5 times a power of ten, at least `raw`.
fn nice_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let p = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0].into_iter().map(|m| m * p).find(|&s| s >= raw).unwrap_or(10.0 * p)
}

fn trim_number(v: f64) -> String {
    let s = format!("{v:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// One line of a batch's index page.
#[derive(Debug, Clone)]
pub struct IndexEntry {
    /// The input, as given.
    pub input: String,
    /// The report's path relative to the index, when one was written.
    pub report: Option<String>,
    /// "ok" or "failed".
    pub status: String,
    /// Why it failed, or warnings.
    pub message: Option<String>,
    pub frames: Option<usize>,
    pub bodies: Option<usize>,
    pub segments: Option<usize>,
    pub episodes: Option<usize>,
}

/// The batch index page: a table of every input with its status, frames, bodies and segment counts,
/// linking each report. No script.
pub fn index_html(title: &str, entries: &[IndexEntry]) -> String {
    let mut o = String::new();
    o.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    let _ = writeln!(o, "<title>{}</title>", escape(title));
    o.push_str("<style>body{font:14px system-ui,sans-serif;margin:1.5em}table{border-collapse:collapse}td,th{padding:3px 10px;border-bottom:1px solid #ddd;text-align:left}td.n{text-align:right}tr.failed td{color:#b00020}</style>\n</head>\n<body>\n");
    let ok = entries.iter().filter(|e| e.status == "ok").count();
    let _ = writeln!(
        o,
        "<h1>{}</h1>\n<p>{ok} reports, {} failed, of {} inputs.</p>",
        escape(title),
        entries.len() - ok,
        entries.len()
    );
    o.push_str("<table>\n<tr><th>input</th><th>status</th><th>frames</th><th>bodies</th><th>segments</th><th>episodes</th><th>message</th></tr>\n");
    let num = |v: Option<usize>| v.map(|n| n.to_string()).unwrap_or_default();
    for e in entries {
        let name = match &e.report {
            Some(r) => format!("<a href=\"{}\">{}</a>", escape(r), escape(&e.input)),
            None => escape(&e.input),
        };
        let _ = writeln!(
            o,
            "<tr class=\"{}\"><td>{name}</td><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td>{}</td></tr>",
            escape(&e.status),
            escape(&e.status),
            num(e.frames),
            num(e.bodies),
            num(e.segments),
            num(e.episodes),
            escape(e.message.as_deref().unwrap_or(""))
        );
    }
    o.push_str("</table>\n</body>\n</html>\n");
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_the_standard_alphabet_and_padding() {
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foo"), "Zm9v");
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
        assert_eq!(base64(&[0xff, 0xfe, 0x00]), "//4A");
    }

    #[test]
    fn script_data_cannot_close_its_element() {
        let s = script_safe(r#"{"label":"</script><!-- & >"}"#);
        assert!(!s.contains('<') && !s.contains('>') && !s.contains('&'));
        let back: Value = serde_json::from_str(&s).unwrap();
        assert_eq!(back["label"], "</script><!-- & >");
    }

    #[test]
    fn the_embedded_three_build_cannot_close_its_element() {
        assert!(!THREE_JS.contains("</script") && !PAGE_JS.contains("</script"));
        assert!(THREE_JS.contains("OrbitControls") && THREE_JS.len() > 100_000);
    }

    #[test]
    fn nice_steps() {
        assert_eq!(nice_step(0.7), 1.0);
        assert_eq!(nice_step(1.2), 2.0);
        assert_eq!(nice_step(3.0), 5.0);
        assert_eq!(nice_step(0.03), 0.05);
        assert_eq!(trim_number(2.5), "2.5");
        assert_eq!(trim_number(10.0), "10");
    }
}
