//! Whether repeated cycles get the same motion (`scripts/measure_understanding.py`, part 3c).
//!
//! For each take: the analysis with the CLI's defaults (`--episodes`), then every whole-body episode (one
//! cycle: a stride, a jumping jack) of every activity that has at least three, described as a clip of its
//! own (the library's descriptor, `library::summary`), and given the nearest motion of the library in
//! LIBRARY_DIR (its `library.json`, as `--base` would assign it). Printed as JSON, one object a take: per
//! activity, its cycles' motions, the share of its cycles that get the activity's most common motion, and
//! the share of consecutive cycles whose descriptors lie within the library's motion distance of each
//! other (the comparison the library makes, which tolerates cuts a few frames apart and strings that
//! differ in a symbol, as string equality does not).
//!
//! Usage: cargo run --release --example library_cycles -- LIBRARY_DIR FILE...

use std::path::Path;

use mocapseg::analysis::{self, Options};
use mocapseg::annotation::ActivityAnnotation;
use mocapseg::library::Library;
use serde_json::json;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [dir, files @ ..] = args.as_slice() else {
        anyhow::bail!("usage: library_cycles LIBRARY_DIR FILE...");
    };
    let lib: Library = serde_json::from_str(&std::fs::read_to_string(Path::new(dir).join("library.json"))?)?;
    let options = Options {
        model: analysis::ModelChoice::Newton,
        solver: mocapseg::segment::Solver::MaxErrorLinf(0.02),
        min_len: 2,
        max_len: None,
        bodies: analysis::BodySource::Auto,
        only: Vec::new(),
        exclude: Vec::new(),
        strict: false,
        solver_is_default: true,
        primitives: Some(mocapseg::understand::primitives::Quantizer::Strokes),
        episodes: Some(mocapseg::understand::episodes::VotingExperts::default()),
        whole_body: analysis::WholeBodyEpisodes::default(),
    };
    let scale = &lib.settings.scale;
    let missing = lib.settings.missing;
    for f in files {
        let take = mocapseg::read::open(Path::new(f), &Default::default())?;
        let (annotation, _) = analysis::analyse_take(&take, &options)?;
        let Some(wb) = annotation.whole_body.as_ref() else { continue };
        let mut out = Vec::new();
        for a in &wb.activities {
            let cycles: Vec<(usize, usize)> = wb
                .episodes
                .iter()
                .filter(|e| e.start >= a.start && e.end <= a.end && e.end > e.start)
                .map(|e| (e.start, e.end))
                .collect();
            if cycles.len() < 3 {
                continue;
            }
            let mut one = annotation.clone();
            if let Some(w) = one.whole_body.as_mut() {
                w.activities = cycles
                    .iter()
                    .enumerate()
                    .map(|(k, &(s, e))| ActivityAnnotation {
                        id: k as u32,
                        start: s,
                        end: e,
                        start_time: s as f64 / take.frame_rate,
                        end_time: e as f64 / take.frame_rate,
                        label: String::new(),
                        episodes: Vec::new(),
                        motion: None,
                    })
                    .collect();
            }
            let summary = analysis::summarise(&take, &options, &one, f);
            let motions: Vec<Option<u32>> = summary
                .activities
                .iter()
                .map(|c| {
                    lib.motions
                        .iter()
                        .filter_map(|m| c.descriptor.distance(&m.centre, scale, missing).map(|d| (d, m.id)))
                        .min_by(|x, y| x.0.total_cmp(&y.0))
                        .map(|x| x.1)
                })
                .collect();
            let mut counts: Vec<(Option<u32>, usize)> = Vec::new();
            for m in &motions {
                match counts.iter_mut().find(|c| c.0 == *m) {
                    Some(c) => c.1 += 1,
                    None => counts.push((*m, 1)),
                }
            }
            let most = counts.iter().map(|c| c.1).max().unwrap_or(0);
            // cycles `step` apart within the motion distance of each other
            let within = |step: usize| {
                summary
                    .activities
                    .windows(step + 1)
                    .filter(|w| {
                        w[0].descriptor
                            .distance(&w[step].descriptor, scale, missing)
                            .is_some_and(|d| d <= lib.settings.threshold)
                    })
                    .count()
            };
            let close = within(1);
            // a walk's whole-body cycles are its steps, left then right: a cycle and the one after next
            // are the same phase
            let close2 = within(2);
            out.push(json!({
                "activity": [a.start, a.end],
                "cycles": cycles.len(),
                "motions": motions,
                "same_motion": most as f64 / motions.len() as f64,
                "consecutive_within_distance": close as f64 / (summary.activities.len() - 1) as f64,
                "next_but_one_within_distance": close2 as f64 / (summary.activities.len() - 2) as f64,
            }));
        }
        println!("{}", json!({ "input": f, "activities": out }));
    }
    Ok(())
}
