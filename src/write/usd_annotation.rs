//! The USD side of an annotated export: an [`Annotation`] turned into [`UsdExtras`] for the USD writer
//! ([`super::usd`]), which writes them as given.
//!
//! What goes where:
//! - **The whole document**, as compact JSON text (`serde_json`), in the layer's
//!   `customLayerData.mocapseg.annotation` (a `string`). JSON text and not a USD dictionary because the
//!   document does not map onto one exactly: `whole_body.labels` is a map with integer keys, `intervals`
//!   an array of pairs, optional fields are absent rather than null, and a dictionary would have to pick
//!   `int` or `double` for every number. The string gives back the same document (`serde_json` writes
//!   shortest round-trip floats), read with `json.loads(layer.customLayerData["mocapseg"]["annotation"])`.
//! - **Per body**, four time-sampled attributes, held between samples (USD never interpolates `token` or
//!   `int`, so each is a step function over frames):
//!   `token mocapseg:<id>:primitive` (the segment's label, `""` when it has none),
//!   `int mocapseg:<id>:symbol` (its primitive symbol, `-1` when it has none),
//!   `int mocapseg:<id>:segment` (its index in the body's `segments`) and
//!   `int mocapseg:<id>:episode` (the id of the episode covering the frame). A frame that no segment covers
//!   has `""`/`-1`/`-1`, and `-1` is the episode outside any episode. Samples are written at time code 0
//!   and wherever the value changes: each segment's first frame, and the end of a segment or episode when
//!   nothing follows it at once. After the last sample USD holds the last value, so the last frame of the
//!   take (time code `frames - 1`) has its segment's values, and no sample is written at `frames`. Where
//!   segments (or episodes) overlap, the one that started last covers the frame.
//! - `<id>` is [`usd_identifier`] of the body's name, made unique over the whole annotation (`_1`, `_2`
//!   suffixes; names the writer or `UsdCollectionAPI` use themselves are reserved). Every attribute's
//!   `customData` keeps the original name and the body's index in `bodies`:
//!   `customData = { dictionary mocapseg = { string body = "LeftKnee"; int bodyIndex = 0 } }`, the key paths
//!   `mocapseg:body` and `mocapseg:bodyIndex` of `GetCustomDataByKey`.
//! - **Which prim**: a body whose `markers` are all marker labels of the take goes on the `Points` prim;
//!   any other body on the `Skeleton` when the take has one, else on the `Points` prim, else on the root.
//! - **A `UsdCollectionAPI:<id>` per body on the `Points` prim**: markers are elements of one `Points`
//!   prim, which no USD path can address, so the collection `includes` the `Points` prim itself
//!   (`expansionRule = "explicitOnly"`), and `uniform int64[] mocapseg:<id>:markerIds` lists the body's
//!   markers by the ids the `Points` prim's `ids` use (a label the take has twice gives both ids). This
//!   keeps the writer's one-`Points` layout unchanged (a file with and without annotation has the same
//!   animation), and every validator clean, where per-marker child prims would put children under a
//!   gprim and copy the data. Bodies on the `Skeleton` get no collection: the body is a joint, and the
//!   attributes name it.
//! - **The whole-body sequence**, when present, as the same four attributes named
//!   `mocapseg:wholeBody:*` on the root prim (`segment` is the interval's index, `primitive` the
//!   symbol's label from `labels`); their `customData` is `mocapseg:body = "wholeBody"`, with no index.
//!   Next to its episodes, in the same style, `int mocapseg:wholeBody:activity`: the id of the activity
//!   (`whole_body.activities`) covering the frame, `-1` outside any, held between samples; written only
//!   when there are activities.
//!
//! What it does not do: decide what the annotation says (segmentation and primitives are elsewhere), or
//! write the file ([`super::usd`]). An annotation that does not fit the take (another frame count or rate,
//! a segment outside the take, a symbol beyond `int`) is refused, never written half right.

use std::collections::{BTreeSet, HashMap, HashSet};

use super::usd::{Attribute, PrimExtras, Relationship, UsdExtras, Value, unique_name, usd_identifier};
use crate::annotation::{Annotation, EpisodeAnnotation, SequenceAnnotation};
use crate::{Error, Result, Take};

/// Identifiers a body may not take: the writer's own `mocapseg:*` names, the whole-body namespace, and
/// the property base names `UsdCollectionAPI` refuses as instance names.
const RESERVED: &[&str] = &[
    "jointNames",
    "endSites",
    "markerLabels",
    "markerDescriptions",
    "wholeBody",
    "annotation",
    "collection",
    "includes",
    "excludes",
    "expansionRule",
    "includeRoot",
    "membershipExpression",
];

/// The values a frame gets: label, symbol, segment index.
#[derive(Debug, Clone, PartialEq)]
struct Step {
    label: String,
    symbol: i32,
    segment: i32,
}

impl Step {
    fn none() -> Self {
        Step { label: String::new(), symbol: -1, segment: -1 }
    }
}

/// The USD additions for `annotation` on `take` (see the module docs for what goes where).
pub fn annotation_extras(take: &Take, annotation: &Annotation) -> Result<UsdExtras> {
    let file = &take.source.file_name;
    let invalid = |message: String| Error::Invalid(format!("{file}: USD annotation: {message}"));
    check_fits(take, annotation).map_err(invalid)?;

    let mut extras = UsdExtras::default();
    let json = serde_json::to_string(annotation).map_err(|e| invalid(format!("cannot write JSON: {e}")))?;
    extras.layer_data.push(("annotation".into(), Value::String(json)));

    let mut used: HashSet<String> = RESERVED.iter().map(|s| s.to_string()).collect();
    let labels: HashMap<&str, Vec<i64>> = match &take.markers {
        Some(m) => {
            let mut map: HashMap<&str, Vec<i64>> = HashMap::new();
            for (k, label) in m.labels.iter().enumerate() {
                map.entry(label.as_str()).or_default().push(k as i64);
            }
            map
        }
        None => HashMap::new(),
    };
    for (b, body) in annotation.bodies.iter().enumerate() {
        let id = unique_name(usd_identifier(&body.name), &mut used);
        let on_markers = take.markers.is_some()
            && ((!body.markers.is_empty() && body.markers.iter().all(|m| labels.contains_key(m.as_str())))
                || take.skeleton.is_none());
        let custom = body_custom_data(&body.name, b).map_err(invalid)?;
        let segments: Vec<(usize, usize, Step)> = body
            .segments
            .iter()
            .enumerate()
            .map(|(k, s)| {
                let symbol = match s.symbol {
                    Some(v) => to_i32(v as usize, "symbol")?,
                    None => -1,
                };
                let step = Step {
                    label: s.label.clone().unwrap_or_default(),
                    symbol,
                    segment: to_i32(k, "segment")?,
                };
                Ok((s.start, s.end, step))
            })
            .collect::<std::result::Result<_, String>>()
            .map_err(invalid)?;
        let attributes =
            step_attributes(&id, take.frames, &segments, &body.episodes, &custom).map_err(invalid)?;
        let prim = if on_markers {
            &mut extras.markers
        } else if take.skeleton.is_some() {
            &mut extras.skeleton
        } else {
            &mut extras.root
        };
        prim.attributes.extend(attributes);
        if on_markers {
            add_collection(prim, &id, body.markers.iter().filter_map(|m| labels.get(m.as_str())), &custom);
        }
    }
    if let Some(seq) = &annotation.whole_body {
        let custom = vec![(
            "mocapseg".to_string(),
            Value::Dictionary(vec![("body".into(), Value::String("wholeBody".into()))]),
        )];
        let intervals = whole_body_steps(seq).map_err(invalid)?;
        let attributes =
            step_attributes("wholeBody", take.frames, &intervals, &seq.episodes, &custom).map_err(invalid)?;
        extras.root.attributes.extend(attributes);
        if !seq.activities.is_empty() {
            let ranges: Vec<(usize, usize, i32)> = seq
                .activities
                .iter()
                .map(|a| Ok((a.start, a.end, to_i32(a.id as usize, "activity id")?)))
                .collect::<std::result::Result<_, String>>()
                .map_err(invalid)?;
            extras.root.attributes.push(Attribute {
                name: "mocapseg:wholeBody:activity".into(),
                uniform: false,
                default: None,
                time_samples: steps(take.frames, &ranges, -1)
                    .into_iter()
                    .map(|(t, id)| (t as f64, Value::Int(id)))
                    .collect(),
                custom_data: custom,
            });
        }
    }
    Ok(extras)
}

/// `customData = { dictionary mocapseg = { string body; int bodyIndex } }`.
fn body_custom_data(name: &str, index: usize) -> std::result::Result<Vec<(String, Value)>, String> {
    let entries = vec![
        ("body".to_string(), Value::String(name.into())),
        ("bodyIndex".into(), Value::Int(to_i32(index, "body")?)),
    ];
    Ok(vec![("mocapseg".to_string(), Value::Dictionary(entries))])
}

fn to_i32(v: usize, what: &str) -> std::result::Result<i32, String> {
    i32::try_from(v).map_err(|_| format!("{what} {v} does not fit a USD int"))
}

/// The annotation must describe this take: same frame count and rate, every range inside it.
fn check_fits(take: &Take, a: &Annotation) -> std::result::Result<(), String> {
    if a.frames != take.frames {
        return Err(format!("annotation is for {} frames, the take has {}", a.frames, take.frames));
    }
    let rate_ok = (a.frame_rate - take.frame_rate).abs() <= 1e-9 * take.frame_rate.abs();
    if !rate_ok {
        return Err(format!("annotation is at {} Hz, the take at {} Hz", a.frame_rate, take.frame_rate));
    }
    let range = |what: &dyn Fn() -> String, start: usize, end: usize| {
        if start < end && end <= take.frames {
            Ok(())
        } else {
            Err(format!(
                "{}: frames [{start}, {end}) are not a range within the take's {} frames",
                what(),
                take.frames
            ))
        }
    };
    let episodes = |whose: &str, episodes: &[EpisodeAnnotation]| -> std::result::Result<(), String> {
        for (e, ep) in episodes.iter().enumerate() {
            range(&|| format!("{whose} episode {e}"), ep.start, ep.end)?;
            to_i32(ep.id as usize, "episode id")?;
        }
        Ok(())
    };
    for body in &a.bodies {
        for (k, s) in body.segments.iter().enumerate() {
            range(&|| format!("body {:?} segment {k}", body.name), s.start, s.end)?;
        }
        episodes(&format!("body {:?}", body.name), &body.episodes)?;
    }
    if let Some(seq) = &a.whole_body {
        if seq.intervals.len() != seq.symbols.len() {
            return Err(format!(
                "whole body: {} intervals but {} symbols",
                seq.intervals.len(),
                seq.symbols.len()
            ));
        }
        for (k, [start, end]) in seq.intervals.iter().enumerate() {
            range(&|| format!("whole body interval {k}"), *start, *end)?;
        }
        episodes("whole body", &seq.episodes)?;
        for (k, a) in seq.activities.iter().enumerate() {
            range(&|| format!("whole body activity {k}"), a.start, a.end)?;
            to_i32(a.id as usize, "activity id")?;
        }
    }
    Ok(())
}

fn whole_body_steps(seq: &SequenceAnnotation) -> std::result::Result<Vec<(usize, usize, Step)>, String> {
    seq.intervals
        .iter()
        .zip(&seq.symbols)
        .enumerate()
        .map(|(k, ([start, end], symbol))| {
            let step = Step {
                label: seq.labels.get(symbol).cloned().unwrap_or_default(),
                symbol: to_i32(*symbol as usize, "whole-body symbol")?,
                segment: to_i32(k, "interval")?,
            };
            Ok((*start, *end, step))
        })
        .collect()
}

/// The value at each time where it may change (0 and every range's start and end before `frames`),
/// painted from the ranges in order of start (a later start covers an earlier one), runs of equal values
/// merged. Every range is within `[0, frames)` (checked before).
fn steps<T: Clone + PartialEq>(frames: usize, ranges: &[(usize, usize, T)], none: T) -> Vec<(usize, T)> {
    let mut times: BTreeSet<usize> = BTreeSet::from([0]);
    for (start, end, _) in ranges {
        times.insert(*start);
        if *end < frames {
            times.insert(*end);
        }
    }
    let times: Vec<usize> = times.into_iter().collect();
    let mut values: Vec<T> = vec![none; times.len()];
    let mut order: Vec<usize> = (0..ranges.len()).collect();
    order.sort_by_key(|&i| ranges.get(i).map_or(0, |r| r.0));
    for i in order {
        let Some((start, end, value)) = ranges.get(i) else { continue };
        let from = times.partition_point(|t| t < start);
        let to = times.partition_point(|t| t < end);
        for v in values.get_mut(from..to).unwrap_or(&mut []) {
            *v = value.clone();
        }
    }
    let mut out: Vec<(usize, T)> = Vec::with_capacity(times.len());
    for (t, v) in times.into_iter().zip(values) {
        if out.last().is_none_or(|(_, last)| *last != v) {
            out.push((t, v));
        }
    }
    out
}

/// The four held attributes `mocapseg:<id>:{primitive,symbol,segment,episode}`.
fn step_attributes(
    id: &str,
    frames: usize,
    segments: &[(usize, usize, Step)],
    episodes: &[EpisodeAnnotation],
    custom: &[(String, Value)],
) -> std::result::Result<Vec<Attribute>, String> {
    let segment_steps = steps(frames, segments, Step::none());
    let episode_ranges: Vec<(usize, usize, i32)> = episodes
        .iter()
        .map(|e| Ok((e.start, e.end, to_i32(e.id as usize, "episode id")?)))
        .collect::<std::result::Result<_, String>>()?;
    let episode_steps = steps(frames, &episode_ranges, -1);
    let attribute = |name: &str, samples: Vec<(f64, Value)>| Attribute {
        name: format!("mocapseg:{id}:{name}"),
        uniform: false,
        default: None,
        time_samples: samples,
        custom_data: custom.to_vec(),
    };
    let each = |f: &dyn Fn(&Step) -> Value| -> Vec<(f64, Value)> {
        segment_steps.iter().map(|(t, s)| (*t as f64, f(s))).collect()
    };
    Ok(vec![
        attribute("primitive", each(&|s| Value::Token(s.label.clone()))),
        attribute("symbol", each(&|s| Value::Int(s.symbol))),
        attribute("segment", each(&|s| Value::Int(s.segment))),
        attribute("episode", episode_steps.into_iter().map(|(t, e)| (t as f64, Value::Int(e))).collect()),
    ])
}

/// `CollectionAPI:<id>` on the `Points` prim: it includes the prim, and `mocapseg:<id>:markerIds` says
/// which of its points are the body's.
fn add_collection<'a>(
    prim: &mut PrimExtras,
    id: &str,
    ids: impl Iterator<Item = &'a Vec<i64>>,
    custom: &[(String, Value)],
) {
    let mut marker_ids: Vec<i64> = ids.flatten().copied().collect();
    marker_ids.sort_unstable();
    marker_ids.dedup();
    prim.api_schemas.push(format!("CollectionAPI:{id}"));
    prim.relationships
        .push(Relationship { name: format!("collection:{id}:includes"), targets: vec!["Markers".into()] });
    prim.attributes.push(Attribute {
        name: format!("collection:{id}:expansionRule"),
        uniform: true,
        default: Some(Value::Token("explicitOnly".into())),
        ..Default::default()
    });
    prim.attributes.push(Attribute {
        name: format!("mocapseg:{id}:markerIds"),
        uniform: true,
        default: Some(Value::Int64Array(marker_ids)),
        custom_data: custom.to_vec(),
        ..Default::default()
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::annotation::{ActivityAnnotation, BodyAnnotation, SegmentAnnotation, Settings, VERSION};
    use crate::take::{Format, Markers, Source, UpAxis};

    #[test]
    fn steps_hold_values_and_mark_gaps_and_overlaps() {
        let ranges = [(5, 20, 'a'), (25, 40, 'b'), (30, 35, 'c'), (40, 50, 'd')];
        let got = steps(50, &ranges, '-');
        // Worked by hand: nothing before 5, a gap at 20..25, c inside b, d to the end (no sample at 50).
        let want = [(0, '-'), (5, 'a'), (20, '-'), (25, 'b'), (30, 'c'), (35, 'b'), (40, 'd')];
        assert_eq!(got, want);
        assert_eq!(steps(6, &[(0, 3, 1), (3, 6, 1)], -1), [(0, 1)], "equal neighbours merge");
        assert_eq!(
            steps(6, &[(3, 6, 1), (0, 3, 2)], -1),
            [(0, 2), (3, 1)],
            "order of the list does not matter"
        );
        assert_eq!(
            steps(4, &[(0, 4, 9), (0, 2, 8)], -1),
            [(0, 8), (2, 9)],
            "same start: the later one covers"
        );
        assert_eq!(steps::<i32>(0, &[], -1), [(0, -1)]);
    }

    proptest::proptest! {
        /// Held between samples, the steps give at every frame what a brute-force search for the range
        /// that covers it (latest start, later in the list on ties) gives; times rise strictly in range.
        #[test]
        fn steps_agree_with_brute_force(
            frames in 1usize..40,
            raw in proptest::collection::vec((0usize..40, 1usize..15), 0..8),
        ) {
            let ranges: Vec<(usize, usize, i32)> = raw
                .iter()
                .enumerate()
                .map(|(i, (s, len))| (s % frames, (s % frames + len).min(frames), i as i32))
                .collect();
            let got = steps(frames, &ranges, -1);
            proptest::prop_assert!(got.windows(2).all(|w| w[0].0 < w[1].0));
            proptest::prop_assert!(got.first().is_some_and(|f| f.0 == 0) && got.iter().all(|(t, _)| *t < frames));
            for f in 0..frames {
                let mut want = -1;
                let mut best: Option<usize> = None;
                for (s, e, v) in &ranges {
                    if *s <= f && f < *e && best.is_none_or(|b| *s >= b) {
                        best = Some(*s);
                        want = *v;
                    }
                }
                let held = got.iter().rev().find(|(t, _)| *t <= f).map(|(_, v)| *v);
                proptest::prop_assert_eq!(held, Some(want), "frame {}", f);
            }
        }
    }

    fn take(frames: usize, labels: &[&str]) -> Take {
        let n = labels.len();
        Take {
            frame_rate: 50.0,
            frames,
            first_frame: 1,
            skeleton: None,
            markers: Some(Markers::new(
                labels.iter().map(|s| s.to_string()).collect(),
                vec![String::new(); n],
                vec![[0.0; 3]; frames * n],
                vec![0.0; frames * n],
                vec![0; frames * n],
            )),
            events: vec![],
            analog: None,
            source: Source {
                format: Format::C3d,
                file_name: "t.c3d".into(),
                unit: "mm".into(),
                metres_per_unit: 0.001,
                unit_origin: "file".into(),
                up_axis: UpAxis::Z,
                frame_rate: 50.0,
                first_frame: 1,
                processor: None,
                software: None,
                storage: None,
                point_scale: None,
            },
            parameters: vec![],
            warnings: vec![],
        }
    }

    fn seg(start: usize, end: usize, symbol: Option<u32>) -> SegmentAnnotation {
        SegmentAnnotation {
            start,
            end,
            start_time: start as f64 / 50.0,
            end_time: end as f64 / 50.0,
            error: 0.0,
            error_linf: 0.0,
            params: Default::default(),
            symbol,
            label: None,
        }
    }

    fn doc(frames: usize, bodies: Vec<(&str, Vec<&str>, Vec<SegmentAnnotation>)>) -> Annotation {
        Annotation {
            version: VERSION,
            frame_rate: 50.0,
            frames,
            settings: Settings {
                model: "linear".into(),
                degree: None,
                solver: "segments".into(),
                segments: Some(1),
                bound: None,
                min_len: None,
                max_len: None,
                primitives: None,
                quant_step: None,
                codebook: None,
                window: None,
                threshold: None,
            },
            bodies: bodies
                .into_iter()
                .map(|(name, markers, segments)| BodyAnnotation {
                    name: name.into(),
                    markers: markers.into_iter().map(String::from).collect(),
                    model: "linear".into(),
                    solver: "k".into(),
                    method: "k-link".into(),
                    total_error: 0.0,
                    segments,
                    episodes: vec![],
                    contacts: Vec::new(),
                    keys: None,
                    frame: None,
                    bound: None,
                    bound_reason: None,
                })
                .collect(),
            whole_body: None,
            warnings: Vec::new(),
            filled: Vec::new(),
            gait_events: Vec::new(),
        }
    }

    #[test]
    fn marker_bodies_get_a_collection_and_unique_names() {
        let t = take(4, &["L.ASI", "R.ASI", "L.ASI"]);
        let a = doc(
            4,
            vec![
                ("includes", vec!["L.ASI"], vec![seg(0, 4, Some(2))]),
                ("a b", vec!["R.ASI", "nope"], vec![]),
            ],
        );
        let x = annotation_extras(&t, &a).unwrap();
        // The reserved name is renamed; "a b" lists an unknown label, but with no skeleton it still lands
        // on the Points prim, with the ids it does have.
        assert_eq!(x.markers.api_schemas, ["CollectionAPI:includes_1", "CollectionAPI:a_b"]);
        let ids = |id: &str| {
            x.markers
                .attributes
                .iter()
                .find(|a| a.name == format!("mocapseg:{id}:markerIds"))
                .map(|a| a.default.clone())
        };
        assert_eq!(ids("includes_1"), Some(Some(Value::Int64Array(vec![0, 2]))));
        assert_eq!(ids("a_b"), Some(Some(Value::Int64Array(vec![1]))));
        let symbol = x.markers.attributes.iter().find(|a| a.name == "mocapseg:includes_1:symbol").unwrap();
        assert_eq!(symbol.time_samples, [(0.0, Value::Int(2))]);
        let body = Value::Dictionary(vec![
            ("body".into(), Value::String("includes".into())),
            ("bodyIndex".into(), Value::Int(0)),
        ]);
        assert_eq!(symbol.custom_data, [("mocapseg".to_string(), body)]);
        // A body without segments is "nothing" throughout.
        let segment = x.markers.attributes.iter().find(|a| a.name == "mocapseg:a_b:segment").unwrap();
        assert_eq!(segment.time_samples, [(0.0, Value::Int(-1))]);
        let Some((key, Value::String(json))) = x.layer_data.first() else { panic!("no document") };
        assert_eq!(key, "annotation");
        assert_eq!(serde_json::from_str::<Annotation>(json).unwrap(), a);
        assert!(x.skeleton.attributes.is_empty() && x.root.attributes.is_empty());
    }

    fn activity(id: u32, start: usize, end: usize) -> ActivityAnnotation {
        ActivityAnnotation {
            id,
            start,
            end,
            start_time: start as f64 / 50.0,
            end_time: end as f64 / 50.0,
            label: format!("activity {id}"),
            episodes: vec![],
            motion: None,
        }
    }

    #[test]
    fn activities_sit_next_to_the_episodes_as_held_ids() {
        let t = take(10, &["A"]);
        let mut a = doc(10, vec![("b", vec!["A"], vec![seg(0, 10, Some(1))])]);
        a.whole_body = Some(SequenceAnnotation {
            intervals: vec![[0, 10]],
            symbols: vec![0],
            labels: Default::default(),
            episodes: vec![],
            activities: vec![activity(3, 1, 4), activity(0, 4, 8), activity(3, 8, 10)],
        });
        let x = annotation_extras(&t, &a).unwrap();
        let got =
            x.root.attributes.iter().find(|a| a.name == "mocapseg:wholeBody:activity").expect("attribute");
        let want: Vec<(f64, Value)> =
            [(0, -1), (1, 3), (4, 0), (8, 3)].into_iter().map(|(t, v)| (t as f64, Value::Int(v))).collect();
        assert_eq!(got.time_samples, want);
        assert!(x.root.attributes.iter().any(|a| a.name == "mocapseg:wholeBody:episode"));
        // Without activities there is no attribute.
        a.whole_body.as_mut().unwrap().activities.clear();
        let x = annotation_extras(&t, &a).unwrap();
        assert!(!x.root.attributes.iter().any(|a| a.name == "mocapseg:wholeBody:activity"));
    }

    #[test]
    fn annotations_that_do_not_fit_are_refused() {
        let t = take(4, &["A"]);
        let ok = doc(4, vec![("b", vec!["A"], vec![seg(0, 4, Some(1))])]);
        assert!(annotation_extras(&t, &ok).is_ok());
        let mut cases = Vec::new();
        let mut a = ok.clone();
        a.frame_rate = 60.0;
        cases.push((a, "60 Hz"));
        let mut a = ok.clone();
        a.bodies[0].segments[0].symbol = Some(u32::MAX);
        cases.push((a, "does not fit"));
        let mut a = ok.clone();
        a.bodies[0].segments.push(seg(2, 2, None));
        cases.push((a, "[2, 2)"));
        let mut a = ok.clone();
        a.whole_body = Some(SequenceAnnotation {
            intervals: vec![[0, 4]],
            symbols: vec![],
            labels: Default::default(),
            episodes: vec![],
            activities: Vec::new(),
        });
        cases.push((a, "1 intervals but 0 symbols"));
        let mut a = ok.clone();
        a.whole_body = Some(SequenceAnnotation {
            intervals: vec![[0, 4]],
            symbols: vec![0],
            labels: Default::default(),
            episodes: vec![],
            activities: vec![activity(7, 2, 5)],
        });
        cases.push((a, "activity 0: frames [2, 5)"));
        for (a, needle) in cases {
            let e = annotation_extras(&t, &a).unwrap_err().to_string();
            assert!(e.contains("t.c3d") && e.contains(needle), "{e}");
        }
    }
}
