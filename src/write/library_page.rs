//! The library's page (`DIR/index.html` of `mocapseg library build`): one row per motion, with its name,
//! label, the parts and primitives that define it, and its clips grouped by take, each clip linking to
//! that take's report page at the clip's first frame (`reports/NAME.html#frame=N`, which the report
//! viewer seeks to) where the library wrote report pages, else to the take's export. Then one row per
//! take with its status, its map's unmapped bodies and its most similar takes. Static HTML, no script,
//! no network.
//!
//! What it leaves to others: the library it shows (`library`), and the report pages it links.

use std::fmt::Write as _;

use super::report::escape;
use crate::library::Library;

/// The page.
pub fn html(lib: &Library) -> String {
    let mut o = String::new();
    o.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    o.push_str("<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; style-src 'unsafe-inline'\">\n");
    o.push_str("<title>mocapseg library</title>\n");
    o.push_str("<style>body{font:14px system-ui,sans-serif;margin:1.5em}table{border-collapse:collapse;margin-bottom:2em}td,th{padding:3px 10px;border-bottom:1px solid #ddd;text-align:left;vertical-align:top}td.n{text-align:right}tr.failed td{color:#b00020}.clips a{margin-right:.6em;white-space:nowrap}.take{color:#555}.named{font-weight:600}</style>\n</head>\n<body>\n");
    let ok = lib.takes.iter().filter(|t| t.status == "ok").count();
    let clips: usize = lib.motions.iter().map(|m| m.clips).sum();
    let _ = writeln!(
        o,
        "<h1>mocapseg library</h1>\n<p>{} motions over {clips} clips in {ok} takes ({} not analysed).</p>",
        lib.motions.len(),
        lib.takes.len() - ok
    );
    o.push_str("<h2>Motions</h2>\n<table id=\"motions\">\n<tr><th>id</th><th>name</th><th>defined by</th><th>takes</th><th>clips</th><th>seconds</th><th>clips by take</th></tr>\n");
    for m in &lib.motions {
        let defined: Vec<String> = m
            .defined_by
            .iter()
            .map(|p| format!("{} ({})", escape(&p.part), escape(&p.primitives.join(", "))))
            .collect();
        let mut cells = String::new();
        for input in &m.takes {
            let Some(t) = lib.takes.iter().find(|t| &t.input == input) else { continue };
            let _ = write!(cells, "<div><span class=\"take\">{}</span> ", escape(input));
            for a in t.activities.iter().filter(|a| a.motion == m.id) {
                let text = format!("{:.1}–{:.1} s", a.start_time, a.end_time);
                let href =
                    t.report.as_ref().map(|r| format!("{r}#frame={}", a.start)).or_else(|| t.output.clone());
                match href {
                    Some(h) => {
                        let _ = write!(
                            cells,
                            "<a class=\"clip\" data-motion=\"{}\" data-input=\"{}\" data-start=\"{}\" data-end=\"{}\" href=\"{}\">{text}</a>",
                            m.id,
                            escape(input),
                            a.start,
                            a.end,
                            escape(&h)
                        );
                    }
                    None => {
                        let _ = write!(
                            cells,
                            "<span class=\"clip\" data-motion=\"{}\" data-input=\"{}\" data-start=\"{}\" data-end=\"{}\">{text}</span> ",
                            m.id,
                            escape(input),
                            a.start,
                            a.end
                        );
                    }
                }
            }
            cells.push_str("</div>");
        }
        let _ = writeln!(
            o,
            "<tr class=\"motion\" data-motion=\"{}\"><td class=\"n\">{}</td><td class=\"{}\">{}{}</td><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{:.1}</td><td class=\"clips\">{cells}</td></tr>",
            m.id,
            m.id,
            if m.named { "named" } else { "" },
            escape(&m.name),
            // a named motion also shows what it is in words; an unnamed one's name is its label
            if m.named { format!("<br><small>{}</small>", escape(&m.label)) } else { String::new() },
            defined.join("<br>"),
            m.takes.len(),
            m.clips,
            m.seconds
        );
    }
    o.push_str("</table>\n<h2>Takes</h2>\n<table id=\"takes\">\n<tr><th>take</th><th>status</th><th>frames</th><th>motions</th><th>unmapped bodies</th><th>most similar</th></tr>\n");
    for t in &lib.takes {
        let name = match (&t.report, &t.output) {
            (Some(r), _) => format!("<a href=\"{}\">{}</a>", escape(r), escape(&t.input)),
            (None, Some(out)) => format!("<a href=\"{}\">{}</a>", escape(out), escape(&t.input)),
            _ => escape(&t.input),
        };
        let mut ids: Vec<u32> = t.activities.iter().map(|a| a.motion).collect();
        ids.dedup();
        let ids: Vec<String> = ids.iter().map(u32::to_string).collect();
        let similar: Vec<String> =
            t.similar.iter().take(3).map(|s| format!("{} ({:.2})", escape(&s.input), s.score)).collect();
        let status = match &t.message {
            Some(m) => format!("{}: {}", escape(&t.status), escape(m)),
            None => escape(&t.status),
        };
        let _ = writeln!(
            o,
            "<tr class=\"{}\"><td>{name}</td><td>{status}</td><td class=\"n\">{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            escape(&t.status),
            t.frames,
            ids.join(" "),
            escape(&t.unmapped.join(", ")),
            similar.join("<br>")
        );
    }
    o.push_str("</table>\n</body>\n</html>\n");
    o
}
