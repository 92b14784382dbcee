//! `--gait-events` (convert, segment, batch): foot strikes and foot offs found from the foot markers
//! (`mocapseg::gait`), added to the take's events (kept beside the file's own, never over them) and to
//! the annotation.

use std::path::Path;

use clap::Args;
use mocapseg::annotation::{Annotation, GaitEventAnnotation};
use mocapseg::gait;

/// Gait events (marker takes; skeletons with foot and toe joints).
#[derive(Debug, Clone, Args)]
pub struct GaitArgs {
    /// Find `Foot Strike` and `Foot Off` events (context Left/Right) from the foot markers (heel, toe,
    /// ankle: LHEE, LTOE, LANK, ...; a skeleton's foot and toe joints) and the feet's floor contacts, and
    /// write them with the take's own
    /// events (C3D EVENT group as Vicon writes it, glTF and Blender markers, USD layer data) and in the
    /// annotation (`gait_events`). The file's own events are kept as they are. A take without named feet is an
    /// error (in `batch`, a warning).
    ///
    /// Example: mocapseg convert samples/c3dorg-s03_gait-pig.c3d -o events.c3d --gait-events
    #[arg(long)]
    pub gait_events: bool,
}

impl GaitArgs {
    /// Finds the events when asked, adds them to the take's events and returns them for the annotation
    /// (`None` when not asked). A take without feet is an error naming `input` and what was looked for,
    /// or, with `lenient` (batch), a warning in `notes`. A take whose feet never strike is a warning.
    pub fn apply(
        &self,
        take: &mut mocapseg::Take,
        input: &Path,
        lenient: bool,
        notes: &mut Vec<String>,
    ) -> anyhow::Result<Option<Vec<GaitEventAnnotation>>> {
        if !self.gait_events {
            return Ok(None);
        }
        let feet = gait::find_feet(take);
        if feet.feet.is_empty() {
            let what = if take.markers.is_none() {
                "its skeleton has no joints named foot and toe on either side (LeftFoot and LeftToeBase, ...)"
                    .to_string()
            } else {
                "none of its markers names a heel, toe, ankle or foot marker of a side (LHEE, RTOE, LANK, \
                 R.TO, LFT1, ...)"
                    .to_string()
            };
            let message = format!("{}: --gait-events: no feet to find events on: {what}", input.display());
            if lenient {
                notes.push(format!("{message}; written without gait events"));
                return Ok(Some(Vec::new()));
            }
            anyhow::bail!("{message}");
        }
        let events = gait::detect(take, &feet, &gait::GaitOptions::default());
        if events.is_empty() {
            notes.push(format!(
                "{}: --gait-events: the feet ({}) never strike or leave the floor: no gait events",
                input.display(),
                feet.feet.iter().map(|f| gait::context(f.side)).collect::<Vec<_>>().join(", ")
            ));
        }
        // a file this option wrote already holds these: they are not added twice (a lab's event at the
        // same frame stays beside the detected one, each with its source)
        let half_frame = 0.5 / take.frame_rate;
        let new: Vec<mocapseg::take::Event> = gait::take_events(take, &events)
            .into_iter()
            .filter(|e| {
                !take.events.iter().any(|o| {
                    gait::is_detected(o)
                        && o.label == e.label
                        && o.context == e.context
                        && (o.time - e.time).abs() < half_frame
                })
            })
            .collect();
        take.events.extend(new);
        Ok(Some(gait::annotation(take, &events)))
    }
}

/// Puts the detected events into the write options' annotation, making a document with no analysis when
/// none was asked.
pub fn annotate(
    options: &mut mocapseg::write::WriteOptions,
    take: &mocapseg::Take,
    events: Vec<GaitEventAnnotation>,
) {
    if events.is_empty() {
        return;
    }
    let annotation =
        options.annotation.get_or_insert_with(|| Annotation::without_analysis(take.frame_rate, take.frames));
    annotation.gait_events = events;
}
