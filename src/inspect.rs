//! A summary of a Take for people (`mocapseg inspect`) and for programs (`--json`): format, rate, frames,
//! duration, joints or markers by name, gaps, events, units, processor type. Reads nothing itself.

use serde::Serialize;

use crate::take::{Event, Format, Take, UpAxis};

/// What `mocapseg inspect --json` prints.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct Summary {
    pub file: String,
    pub format: Format,
    pub frame_rate: f64,
    pub frames: usize,
    pub first_frame: i64,
    pub duration: f64,
    pub unit: String,
    pub unit_origin: String,
    pub up_axis: UpAxis,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub processor: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub software: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub storage: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub joints: Option<Vec<String>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub markers: Option<Vec<String>>,
    /// Per marker: frames where it is missing (C3D).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gaps: Option<Vec<MarkerGaps>>,
    /// In time order, each with its `source`: "file" (the lab's, as the file holds it) or "detected"
    /// (found by mocapseg's `--gait-events`: now, with `inspect --gait-events`, or in the run that wrote
    /// the file).
    pub events: Vec<EventSummary>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub analog: Option<AnalogSummary>,
    pub warnings: Vec<String>,
    /// Each joint (skeleton) or marker mapped to the canonical humanoid (`humanoid`): name → part key
    /// (`upper_arm_l`); what maps to no part is in `unmapped`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub humanoid: Option<std::collections::BTreeMap<String, String>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unmapped: Option<Vec<String>>,
    /// The takes (animations) of a file that holds several (glTF), by name; the one read is the first,
    /// or `--take`'s. Filled by the caller (`read::takes`), not from the Take.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub takes: Option<Vec<String>>,
    /// Of those takes, the one read and why (FBX: the first stack that moves the skeleton unless `--take`
    /// names one). Filled by the caller (`read::take_read`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub take_read: Option<TakeRead>,
}

/// One event and where it came from.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct EventSummary {
    #[serde(flatten)]
    pub event: Event,
    /// "file" or "detected".
    pub source: String,
}

/// The take a file's read uses, and why.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct TakeRead {
    pub name: String,
    pub why: String,
}

/// Gaps of one marker.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct MarkerGaps {
    pub marker: String,
    /// Frames missing, out of the take's frames.
    pub missing_frames: usize,
    /// Runs of missing frames as `[start, end)` frame indices.
    pub runs: Vec<[usize; 2]>,
    /// C3D: frames where it is present with residual 0, the C3D convention for an interpolated (filled)
    /// point, as `convert --fill-gaps` writes them. 0 for other formats.
    pub filled_frames: usize,
}

/// Analog channels in brief.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct AnalogSummary {
    pub rate: f64,
    pub channels: Vec<String>,
    pub samples: usize,
}

/// Summarises a take.
pub fn summarise(take: &Take) -> Summary {
    let s = &take.source;
    // The canonical humanoid's names for the skeleton's joints, else the markers.
    let map: Vec<(String, Option<crate::humanoid::Part>)> = match (&take.skeleton, &take.markers) {
        (Some(sk), _) => {
            let names: Vec<&str> = sk.joints.iter().map(|j| j.name.as_str()).collect();
            names.iter().map(|n| n.to_string()).zip(crate::humanoid::map_joints(&names)).collect()
        }
        (None, Some(m)) => m.labels.iter().map(|l| (l.clone(), crate::humanoid::marker_part(l))).collect(),
        _ => Vec::new(),
    };
    let gaps = take.markers.as_ref().map(|m| {
        (0..m.count())
            .map(|k| {
                let mut runs = Vec::new();
                let mut start = None;
                for f in 0..take.frames {
                    match (m.valid(f, k), start) {
                        (false, None) => start = Some(f),
                        (true, Some(a)) => {
                            runs.push([a, f]);
                            start = None;
                        }
                        _ => {}
                    }
                }
                if let Some(a) = start {
                    runs.push([a, take.frames]);
                }
                let missing = runs.iter().map(|r| r[1] - r[0]).sum();
                let filled_frames = if s.format == Format::C3d {
                    (0..take.frames).filter(|&f| m.residual(m.index(f, k)) == 0.0).count()
                } else {
                    0
                };
                MarkerGaps { marker: m.labels[k].clone(), missing_frames: missing, runs, filled_frames }
            })
            .collect()
    });
    Summary {
        file: s.file_name.clone(),
        format: s.format,
        frame_rate: take.frame_rate,
        frames: take.frames,
        first_frame: take.first_frame,
        duration: take.duration(),
        unit: s.unit.clone(),
        unit_origin: s.unit_origin.clone(),
        up_axis: s.up_axis,
        processor: s.processor.clone(),
        software: s.software.clone(),
        storage: s.storage.clone(),
        joints: take.skeleton.as_ref().map(|sk| sk.joints.iter().map(|j| j.name.clone()).collect()),
        markers: take.markers.as_ref().map(|m| m.labels.clone()),
        gaps,
        events: {
            let mut events: Vec<EventSummary> = take
                .events
                .iter()
                .map(|e| EventSummary {
                    event: e.clone(),
                    source: if crate::gait::is_detected(e) { "detected" } else { "file" }.into(),
                })
                .collect();
            events.sort_by(|a, b| a.event.time.total_cmp(&b.event.time));
            events
        },
        analog: take.analog.as_ref().map(|a| AnalogSummary {
            rate: a.rate,
            channels: a.labels.clone(),
            samples: if a.labels.is_empty() { 0 } else { a.data.len() / a.labels.len() },
        }),
        warnings: take.warnings.clone(),
        humanoid: Some(map.iter().filter_map(|(n, p)| p.map(|p| (n.clone(), p.key()))).collect()),
        unmapped: Some(map.iter().filter(|(_, p)| p.is_none()).map(|(n, _)| n.clone()).collect()),
        takes: None,
        take_read: None,
    }
}

/// A rate as a person writes it: the fewest decimals (up to 9) that keep it within single precision
/// (a relative 1e-7), where C3D stores rates and BVH frame times usually come from: 120.00048000192001
/// is "120.00048", 25.000001907348633 is "25". The JSON keeps the exact value.
pub fn rate(hz: f64) -> String {
    if !hz.is_finite() {
        return hz.to_string();
    }
    let tol = hz.abs() * 1e-7;
    for d in 0..=9 {
        let text = format!("{hz:.d$}");
        if text.parse::<f64>().is_ok_and(|r| (r - hz).abs() <= tol) {
            return text;
        }
    }
    hz.to_string()
}

/// The human-readable form of a summary.
pub fn render_text(s: &Summary) -> String {
    use std::fmt::Write;
    let mut o = String::new();
    let format = s.format.name();
    let _ = writeln!(
        o,
        "{}: {format} {} frames @ {} Hz ({:.3} s), first frame {}",
        s.file,
        s.frames,
        rate(s.frame_rate),
        s.duration,
        s.first_frame
    );
    let _ = writeln!(o, "  unit {} ({}), up axis {:?}", s.unit, s.unit_origin, s.up_axis);
    if let Some(p) = &s.processor {
        let _ = writeln!(o, "  processor {p}, storage {}", s.storage.as_deref().unwrap_or("?"));
    }
    if let Some(sw) = &s.software {
        let _ = writeln!(o, "  software {sw}");
    }
    if let Some(j) = &s.joints {
        let _ = writeln!(o, "  {} joints: {}", j.len(), j.join(", "));
    }
    if let Some(m) = &s.markers {
        let _ = writeln!(o, "  {} markers: {}", m.len(), m.join(", "));
    }
    if let Some(h) = s.humanoid.as_ref().filter(|h| !h.is_empty()) {
        let pairs: Vec<String> = h.iter().map(|(n, p)| format!("{n} → {p}")).collect();
        let _ = writeln!(o, "  humanoid map: {}", pairs.join(", "));
    }
    if let Some(u) = s.unmapped.as_ref().filter(|u| !u.is_empty()) {
        let _ = writeln!(o, "  unmapped: {}", u.join(", "));
    }
    if let Some(g) = &s.gaps {
        let with: Vec<_> = g.iter().filter(|g| g.missing_frames > 0).collect();
        let total: usize = with.iter().map(|g| g.missing_frames).sum();
        let _ = writeln!(o, "  gaps: {} markers with gaps, {} missing samples", with.len(), total);
        let filled: Vec<_> = g.iter().filter(|g| g.filled_frames > 0).collect();
        if !filled.is_empty() {
            let samples: usize = filled.iter().map(|g| g.filled_frames).sum();
            let _ = writeln!(
                o,
                "  filled: {} markers with filled samples (residual 0: interpolated), {samples} samples",
                filled.len()
            );
        }
    }
    if let Some(a) = &s.analog {
        let _ = writeln!(
            o,
            "  analog: {} channels @ {} Hz, {} samples",
            a.channels.len(),
            rate(a.rate),
            a.samples
        );
    }
    if let Some(t) = &s.takes {
        let _ = writeln!(o, "  {} takes: {}", t.len(), t.join(", "));
    }
    if let Some(t) = &s.take_read {
        let _ = writeln!(o, "  take read: {} ({})", t.name, t.why);
    }
    let detected = s.events.iter().filter(|e| e.source == "detected").count();
    if detected > 0 {
        let _ = writeln!(
            o,
            "  {} events ({} from the file, {detected} detected)",
            s.events.len(),
            s.events.len() - detected
        );
    } else {
        let _ = writeln!(o, "  {} events", s.events.len());
    }
    for e in &s.events {
        let (e, source) = (&e.event, &e.source);
        let label = format!("{} {}", e.context, e.label);
        let _ = writeln!(o, "    {:>9.4} s  {:<24} {source}", e.time, label.trim());
    }
    o
}

#[cfg(test)]
mod tests {
    #[test]
    fn rates_read_as_people_write_them() {
        assert_eq!(super::rate(120.00048000192001), "120.00048");
        assert_eq!(super::rate(25.000001907348633), "25");
        assert_eq!(super::rate(29.97), "29.97");
        assert_eq!(super::rate(1.0 / 0.008333), "120.0048");
        assert_eq!(super::rate(0.0), "0");
    }
}
