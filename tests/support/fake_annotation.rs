//! A made-up but well-formed [`Annotation`] for any take, for testing writers until the real segmentation
//! fills one: every body (a BVH joint; for markers, runs of four consecutive markers) cut into
//! fixed-length segments (a length that differs between bodies, so the whole-body intervals are the union
//! of differing cuts), symbols by position, and whole-body episodes made of consecutive intervals: one
//! that repeats (id 0, twice) and one that does not (id 1), and three activities (walking, standing,
//! walking: the repeat shares id 0). The content means nothing; the shape is real.
//! Shared by `tests/gltf_annotated.rs` and `examples/blender_expect.rs`.

use std::collections::{BTreeMap, BTreeSet, HashMap};

use mocapseg::Take;
use mocapseg::annotation::{
    ActivityAnnotation, Annotation, BodyAnnotation, ContactAnnotation, EpisodeAnnotation, SegmentAnnotation,
    SequenceAnnotation, Settings, VERSION,
};

/// Bodies of the take: `(name, markers)`.
fn bodies(take: &Take) -> Vec<(String, Vec<String>)> {
    if let Some(s) = &take.skeleton {
        return s
            .joints
            .iter()
            .enumerate()
            .map(|(j, joint)| {
                let children: Vec<String> =
                    s.joints.iter().filter(|c| c.parent == Some(j)).map(|c| c.name.clone()).collect();
                (joint.name.clone(), if children.is_empty() { vec![joint.name.clone()] } else { children })
            })
            .collect();
    }
    match &take.markers {
        Some(m) => m.labels.chunks(4).enumerate().map(|(k, c)| (format!("body{k}"), c.to_vec())).collect(),
        None => Vec::new(),
    }
}

/// The annotation: body `b`'s segments are `base + 7 (b mod 3)` frames long (the last one shorter).
pub fn fake_annotation(take: &Take, base: usize) -> Annotation {
    let frames = take.frames;
    let rate = take.frame_rate;
    let t = |f: usize| f as f64 / rate;
    let mut cuts = BTreeSet::from([0, frames]);
    let mut annotated = Vec::new();
    for (b, (name, markers)) in bodies(take).into_iter().enumerate() {
        let len = (base + 7 * (b % 3)).max(1);
        let mut segments = Vec::new();
        let mut start = 0;
        while start < frames {
            let end = (start + len).min(frames);
            let k = segments.len();
            let symbol = (k % 3) as u32;
            segments.push(SegmentAnnotation {
                start,
                end,
                start_time: t(start),
                end_time: t(end),
                error: 0.001 * (k + 1) as f64,
                error_linf: 0.0,
                params: BTreeMap::from([("omega".to_string(), 0.5 + k as f64), ("tau".to_string(), 0.25)]),
                symbol: Some(symbol),
                label: Some(format!("{name} swings {}", ["forward", "back", "left"][symbol as usize])),
            });
            cuts.insert(start);
            start = end;
        }
        let total_error = segments.iter().map(|s| s.error).sum();
        // every other body rests on the floor over its second and last segments
        let contacts = if annotated.len() % 2 == 0 && segments.len() >= 3 {
            [1, segments.len() - 1]
                .iter()
                .map(|&k| {
                    let g: &SegmentAnnotation = &segments[k];
                    ContactAnnotation {
                        start: g.start,
                        end: g.end,
                        start_time: g.start_time,
                        end_time: g.end_time,
                    }
                })
                .collect()
        } else {
            Vec::new()
        };
        annotated.push(BodyAnnotation {
            contacts,
            keys: None,
            name,
            markers,
            model: "newton".into(),
            solver: "k".into(),
            method: "k-link".into(),
            total_error,
            segments,
            episodes: Vec::new(),
            frame: None,
            bound: None,
            bound_reason: None,
        });
    }
    let cuts: Vec<usize> = cuts.into_iter().collect();
    let intervals: Vec<[usize; 2]> = cuts.windows(2).map(|w| [w[0], w[1]]).filter(|w| w[0] < w[1]).collect();
    // Whole-body symbol: the tuple of the bodies' symbols at the interval's start, numbered on first sight.
    let mut ids: HashMap<Vec<Option<u32>>, u32> = HashMap::new();
    let mut symbols = Vec::new();
    for &[start, _] in &intervals {
        let tuple: Vec<Option<u32>> = annotated
            .iter()
            .map(|b| b.segments.iter().find(|s| s.start <= start && start < s.end).and_then(|s| s.symbol))
            .collect();
        let next = ids.len() as u32;
        symbols.push(*ids.entry(tuple).or_insert(next));
    }
    let labels: BTreeMap<u32, String> = symbols.iter().map(|&s| (s, format!("pose {s}"))).collect();
    let episode = |id: u32, first: usize, last: usize| -> Option<EpisodeAnnotation> {
        let (a, b) = (intervals.get(first)?, intervals.get(last)?);
        let syms = symbols.get(first..=last)?.to_vec();
        let label = syms.iter().map(|s| labels[s].as_str()).collect::<Vec<_>>().join("-");
        Some(EpisodeAnnotation {
            id,
            start: a[0],
            end: b[1],
            start_time: t(a[0]),
            end_time: t(b[1]),
            symbols: syms,
            label: format!("walk {id} {label}").chars().take(40).collect(),
        })
    };
    let n = intervals.len();
    let mut episodes: Vec<EpisodeAnnotation> = Vec::new();
    if n >= 8 {
        episodes.extend(episode(0, 1, 2));
        episodes.extend(episode(1, n / 2, n / 2 + 1));
        if let Some(mut again) = episode(0, n - 3, n - 2) {
            again.label = episodes[0].label.clone();
            episodes.push(again);
        }
    }
    // Activities: walking, standing, walking again (the repeat shares id 0), each listing the episodes that
    // start inside it.
    let mut activities = Vec::new();
    if n >= 8 {
        let cuts = [0, intervals[n / 2][0], intervals[3 * n / 4][0], frames];
        for (k, w) in cuts.windows(2).enumerate() {
            let id = (k % 2) as u32;
            activities.push(ActivityAnnotation {
                id,
                start: w[0],
                end: w[1],
                start_time: t(w[0]),
                end_time: t(w[1]),
                label: ["walking", "standing"][id as usize].into(),
                episodes: episodes
                    .iter()
                    .filter(|e| w[0] <= e.start && e.start < w[1])
                    .map(|e| e.id)
                    .collect(),
                motion: None,
            });
        }
    }
    Annotation {
        version: VERSION,
        frame_rate: rate,
        frames,
        settings: Settings {
            model: "newton".into(),
            degree: None,
            solver: "segments".into(),
            segments: Some(frames / base.max(1)),
            bound: None,
            min_len: Some(2),
            max_len: None,
            primitives: Some("uniform".into()),
            quant_step: Some(vec![0.1, 0.2]),
            codebook: None,
            window: Some(3),
            threshold: Some(1.5),
        },
        bodies: annotated,
        whole_body: Some(SequenceAnnotation { intervals, symbols, labels, episodes, activities }),
        warnings: Vec::new(),
        filled: Vec::new(),
        gait_events: Vec::new(),
    }
}
