//! Annotated USD against Pixar's usd-core: a synthetic take with both a skeleton and markers (awkward and
//! duplicate body names, a reserved name, gaps and overlaps between segments, episodes, a whole-body
//! sequence) and two real samples (fixed-length segments per body with made-up symbols) are written through
//! `write::write_any` with and without an annotation. `scripts/check_usd.py` runs every usd-core validator
//! on the annotated files, compares the animation with the Take's own forward kinematics and marker
//! positions, parses the document back out of `customLayerData` and reads every `mocapseg:*` attribute at
//! every segment's first and last frame against the JSON the test wrote. In Rust, the un-annotated file's
//! lines must all appear, in order, in the annotated one (the annotation only adds). The checker must also
//! fail on a tampered file and on a wrong expectation.

#[path = "support/positions.rs"]
mod positions;
#[path = "support/synthetic.rs"]
mod synthetic;
#[path = "support/tools.rs"]
mod tools;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use mocapseg::Take;
use mocapseg::annotation::{
    Annotation, BodyAnnotation, EpisodeAnnotation, SegmentAnnotation, SequenceAnnotation, Settings, VERSION,
};
use mocapseg::take::{Format, Joint};
use mocapseg::write::{WriteOptions, write_any};
use nalgebra::{UnitQuaternion, Vector3};

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn settings() -> Settings {
    Settings {
        model: "newton".into(),
        degree: None,
        solver: "segments".into(),
        segments: Some(4),
        bound: None,
        min_len: Some(2),
        max_len: None,
        primitives: Some("uniform".into()),
        quant_step: Some(vec![0.1, 0.25]),
        codebook: None,
        window: Some(3),
        threshold: Some(1.5),
    }
}

fn segment(
    rate: f64,
    start: usize,
    end: usize,
    symbol: Option<u32>,
    label: Option<&str>,
) -> SegmentAnnotation {
    SegmentAnnotation {
        start,
        end,
        start_time: start as f64 / rate,
        end_time: end as f64 / rate,
        error: 0.001 * (end - start) as f64 + 1e-7,
        error_linf: 0.0,
        params: BTreeMap::from([("omega".to_string(), 0.1 * start as f64), ("tau".to_string(), -1.0 / 3.0)]),
        symbol,
        label: label.map(str::to_string),
    }
}

fn episode(rate: f64, id: u32, start: usize, end: usize, symbols: Vec<u32>) -> EpisodeAnnotation {
    let label = symbols.iter().map(|s| format!("p{s}")).collect::<Vec<_>>().join(" ");
    EpisodeAnnotation {
        id,
        start,
        end,
        start_time: start as f64 / rate,
        end_time: end as f64 / rate,
        symbols,
        label,
    }
}

/// Fixed-length segments of `len` frames (the last one shorter), symbols cycling with the body, every
/// fourth segment without a label; episodes of three segments each, ids alternating, every third group
/// left out (so some frames are outside any episode).
fn fixed_body(take: &Take, name: &str, markers: Vec<String>, len: usize, b: usize) -> BodyAnnotation {
    let rate = take.frame_rate;
    let mut segments = Vec::new();
    let mut start = 0;
    while start < take.frames {
        let end = (start + len).min(take.frames);
        let k = segments.len();
        let symbol = ((k + b) % 3) as u32;
        let label = format!("{name} p{symbol} ±");
        segments.push(segment(rate, start, end, Some(symbol), (k % 4 != 3).then_some(label.as_str())));
        start = end;
    }
    let mut episodes = Vec::new();
    for (g, group) in segments.chunks(3).enumerate() {
        if g % 3 == 2 {
            continue;
        }
        let (Some(first), Some(last)) = (group.first(), group.last()) else { continue };
        let symbols = group.iter().filter_map(|s| s.symbol).collect();
        episodes.push(episode(rate, (g % 2) as u32, first.start, last.end, symbols));
    }
    BodyAnnotation {
        name: name.into(),
        markers,
        model: "linear".into(),
        solver: "k".into(),
        method: "k-link".into(),
        total_error: segments.iter().map(|s| s.error).sum(),
        segments,
        episodes,
        contacts: Vec::new(),
        keys: None,
        frame: None,
        bound: None,
        bound_reason: None,
    }
}

/// The whole-body sequence: intervals cut at every key frame of the given bodies.
fn whole_body(take: &Take, bodies: &[BodyAnnotation]) -> SequenceAnnotation {
    let mut cuts: Vec<usize> = bodies.iter().flat_map(|b| b.segments.iter().map(|s| s.start)).collect();
    cuts.push(take.frames);
    cuts.sort_unstable();
    cuts.dedup();
    let intervals: Vec<[usize; 2]> = cuts.windows(2).map(|w| [w[0], w[1]]).collect();
    let symbols: Vec<u32> = (0..intervals.len()).map(|i| (i * 7 % 5) as u32).collect();
    let labels =
        BTreeMap::from([(0, "still".to_string()), (2, "both \"turn\"".to_string()), (4, "walk".to_string())]);
    let rate = take.frame_rate;
    let episodes = match (intervals.get(1), intervals.get(3)) {
        (Some(a), Some(b)) => vec![episode(rate, 7, a[0], b[1], symbols[1..4].to_vec())],
        _ => vec![],
    };
    SequenceAnnotation { intervals, symbols, labels, episodes, activities: Vec::new() }
}

fn annotation(take: &Take, bodies: Vec<BodyAnnotation>, whole: bool) -> Annotation {
    let whole_body = whole.then(|| whole_body(take, &bodies));
    Annotation {
        version: VERSION,
        frame_rate: take.frame_rate,
        frames: take.frames,
        settings: settings(),
        bodies,
        whole_body,
        warnings: Vec::new(),
        filled: Vec::new(),
        gait_events: Vec::new(),
    }
}

fn joint(name: &str, parent: Option<usize>, offset: [f64; 3]) -> Joint {
    synthetic::joint(name, parent, offset, &[])
}

/// A take with a skeleton (awkward names) and markers (with gaps), both moving.
fn synthetic(frames: usize) -> Take {
    let joints = vec![
        joint("mixamorig:Hips", None, [0.0, 0.9, 0.0]),
        joint("Left Knee", Some(0), [0.1, -0.4, 0.0]),
        joint("Left Knee", Some(0), [-0.1, -0.4, 0.0]),
        joint("jointNames", Some(0), [0.0, 0.3, 0.0]),
        joint("Schädel", Some(3), [0.0, 0.2, 0.0]),
    ];
    let skeleton = synthetic::skeleton(joints, frames, |f, j, jt| {
        let t = f as f64 * 0.04;
        let mut o = jt.offset;
        if j == 0 {
            o += Vector3::new(0.5 * t.sin(), 0.02 * t.cos(), 0.2 * t);
        }
        (o, UnitQuaternion::from_euler_angles(0.3 * (t + j as f64).sin(), 0.5 * t, -0.2 * j as f64))
    });
    let labels = ["A22:LASI \"x\"", "RASI", "LASI", "RASI", "C7", "T10"];
    let markers = synthetic::markers(labels.iter().map(|s| s.to_string()).collect(), frames, |f, k| {
        let t = f as f32 * 0.03 + k as f32;
        let gap = k == 2 && (10..14).contains(&f);
        (!gap).then(|| ([t.sin(), 1.0 + 0.1 * t.cos(), 0.01 * k as f32], 0.5))
    });
    let mut take =
        synthetic::empty_take(synthetic::source(Format::Bvh, "both: annotated.bvh", 100.0), frames);
    take.skeleton = Some(skeleton);
    take.markers = Some(markers);
    take
}

/// Bodies on the skeleton (joint names, duplicate and reserved names) and on the markers (labels, one
/// present twice), with hand-made gaps and overlaps.
fn synthetic_annotation(take: &Take) -> Annotation {
    let rate = take.frame_rate;
    let s = |a, b, sym: Option<u32>, l: Option<&str>| segment(rate, a, b, sym, l);
    let mut bodies = vec![
        fixed_body(take, "Left Knee", vec!["Left Knee".into()], 9, 0),
        fixed_body(take, "Left Knee", vec!["Left Knee".into()], 13, 1),
        fixed_body(take, "jointNames", vec!["Schädel".into()], 7, 2),
        fixed_body(take, "pelvis", vec!["A22:LASI \"x\"".into(), "RASI".into()], 11, 3),
        fixed_body(take, "trunk", vec!["C7".into(), "T10".into()], 40, 4),
    ];
    // Starts late, leaves a gap, overlaps (the later start covers), stops before the end.
    bodies.push(BodyAnnotation {
        name: "mixamorig:Hips".into(),
        markers: vec!["mixamorig:Hips".into()],
        model: "linear".into(),
        solver: "k".into(),
        method: "greedy".into(),
        total_error: 0.5,
        segments: vec![
            s(5, 20, Some(1), Some("rise")),
            s(25, 40, None, None),
            s(30, 35, Some(2), Some("dip")),
            s(40, 50, Some(1), Some("rise")),
        ],
        episodes: vec![episode(rate, 3, 5, 20, vec![1]), episode(rate, 4, 25, 50, vec![2, 1])],
        contacts: Vec::new(),
        keys: None,
        frame: None,
        bound: None,
        bound_reason: None,
    });
    annotation(take, bodies, true)
}

fn real(rel: &str) -> Option<Take> {
    let path = data(rel);
    if !path.exists() {
        assert!(std::env::var_os("CI").is_none(), "{} missing", path.display());
        eprintln!("skipping {}: not found", path.display());
        return None;
    }
    Some(mocapseg::read::open(&path, &Default::default()).unwrap())
}

/// A BVH: one body per joint, segment lengths varying by joint.
fn bvh_annotation(take: &Take) -> Annotation {
    let s = take.skeleton.as_ref().unwrap();
    let bodies = s
        .joints
        .iter()
        .enumerate()
        .map(|(b, j)| fixed_body(take, &j.name, vec![j.name.clone()], 5 + b % 7, b))
        .collect();
    annotation(take, bodies, true)
}

/// A C3D: bodies of four consecutive markers, named after their first.
fn c3d_annotation(take: &Take) -> Annotation {
    let m = take.markers.as_ref().unwrap();
    let bodies = m
        .labels
        .chunks(4)
        .enumerate()
        .map(|(b, chunk)| {
            fixed_body(take, &format!("cluster {b}: {}", chunk[0]), chunk.to_vec(), 6 + 3 * (b % 5), b)
        })
        .collect();
    annotation(take, bodies, true)
}

struct Written {
    annotated: PathBuf,
    positions: PathBuf,
    document: PathBuf,
}

/// Writes the take with and without the annotation, the expected positions and document; checks in Rust
/// that the annotation only added lines.
fn write_case(dir: &Path, name: &str, take: &Take, annotation: &Annotation) -> Written {
    let plain = dir.join(format!("{name}.plain.usda"));
    let annotated = dir.join(format!("{name}.usda"));
    write_any(take, &plain, &WriteOptions::default()).unwrap();
    write_any(take, &annotated, &WriteOptions { annotation: Some(annotation.clone()), ..Default::default() })
        .unwrap();
    let plain_text = std::fs::read_to_string(&plain).unwrap();
    let annotated_text = std::fs::read_to_string(&annotated).unwrap();
    assert_ne!(plain_text, annotated_text);
    assert_only_adds(name, &plain_text, &annotated_text);
    // Without an annotation, write_any writes exactly what the plain USD writer does.
    let direct = mocapseg::write::usd::to_string(take, &Default::default()).unwrap();
    assert_eq!(plain_text, direct, "{name}: write_any without annotation changed the output");

    let positions = dir.join(format!("{name}.positions.json"));
    std::fs::write(&positions, positions::expected_json(take, true).to_string()).unwrap();
    let document = dir.join(format!("{name}.annotation.json"));
    std::fs::write(&document, serde_json::to_string_pretty(annotation).unwrap()).unwrap();
    Written { annotated, positions, document }
}

/// Every line of `plain` appears in `annotated`, in order (a prim that gains metadata opens its `(` on its
/// `def` line, so that suffix is set aside), and nothing of the animation is among the added lines.
fn assert_only_adds(name: &str, plain: &str, annotated: &str) {
    let norm = |l: &str| -> String {
        let t = l.trim_end();
        if t.trim_start().starts_with("def ") { t.trim_end_matches(" (").to_string() } else { t.to_string() }
    };
    let plain: Vec<String> = plain.lines().map(norm).collect();
    let mut want = plain.iter().peekable();
    let mut added = Vec::new();
    for line in annotated.lines().map(norm) {
        if want.peek().is_some_and(|w| **w == line) {
            want.next();
        } else {
            added.push(line);
        }
    }
    let missing: Vec<&String> = want.collect();
    assert!(
        missing.is_empty(),
        "{name}: {} lines of the plain file are not in the annotated one: {:?}",
        missing.len(),
        missing.first()
    );
    assert!(!added.is_empty());
    for forbidden in ["translations", "rotations", "points", " ids", "extent", "joints ="] {
        assert!(!added.iter().any(|l| l.contains(forbidden)), "{name}: added lines touch {forbidden}");
    }
}

fn run_check(py: &Path, files: &[&Written]) -> (bool, String) {
    let mut cmd = Command::new(py);
    cmd.arg(data("scripts/check_usd.py"));
    for w in files {
        cmd.arg(&w.annotated)
            .arg("--expect-json")
            .arg(&w.positions)
            .arg("--expect-annotation")
            .arg(&w.document);
    }
    let out = cmd.output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    (out.status.success(), text)
}

fn summary(text: &str) -> &str {
    text.lines().rev().find(|l| l.contains(" files, ")).unwrap_or_default()
}

#[test]
fn annotated_usd_validates_and_reads_back() {
    let dir = tools::temp_dir("usd-annotation", "all");
    let mut written = Vec::new();
    let take = synthetic(60);
    let doc = synthetic_annotation(&take);
    let w = write_case(&dir, "synthetic", &take, &doc);
    // Placement: marker bodies on the Points prim with a collection each, joint bodies on the Skeleton.
    let text = std::fs::read_to_string(&w.annotated).unwrap();
    let points = text.split("def Points \"Markers\"").nth(1).unwrap();
    let skeleton = text.split("def Skeleton").nth(1).unwrap().split("def SkelAnimation").next().unwrap();
    assert!(points.contains("\"CollectionAPI:pelvis\", \"CollectionAPI:trunk\"]"), "{points}");
    assert!(points.contains("uniform int64[] mocapseg:pelvis:markerIds = [0, 1, 3]"), "{points}");
    assert!(points.contains("uniform int64[] mocapseg:trunk:markerIds = [4, 5]"));
    assert!(skeleton.contains("int mocapseg:Left_Knee:segment.timeSamples"));
    assert!(skeleton.contains("int mocapseg:Left_Knee_1:segment.timeSamples"));
    assert!(
        skeleton.contains("int mocapseg:jointNames_1:episode.timeSamples"),
        "reserved name must be renamed"
    );
    assert!(text.contains("string annotation = \"{"));
    written.push(w);

    if let Some(take) = real("samples/xia_angry_13_000.bvh") {
        let doc = bvh_annotation(&take);
        assert!(doc.bodies.len() > 20 && doc.bodies.iter().all(|b| b.segments.len() >= 10));
        written.push(write_case(&dir, "xia_angry_13_000", &take, &doc));
    }
    if let Some(take) = real("samples/c3dorg-s03_gait-pig.c3d") {
        let doc = c3d_annotation(&take);
        assert!(doc.bodies.len() > 5);
        written.push(write_case(&dir, "c3dorg-s03_gait-pig", &take, &doc));
    }

    let Some(py) = tools::python() else { return };
    let (ok, out) = run_check(&py, &written.iter().collect::<Vec<_>>());
    println!("{out}");
    assert!(ok, "check_usd.py failed:\n{out}");
    let line = summary(&out);
    assert!(line.starts_with(&format!("{} files, 0 errors, 0 warnings", written.len())), "{line}");
    assert!(line.contains("worst joint error") && line.contains("annotation read back"), "{line}");
    let values: usize =
        line.rsplit("annotation read back: ").next().unwrap().split(' ').next().unwrap().parse().unwrap();
    assert!(values > 1000, "{line}");
    tools::remove_unless_kept(&dir);
}

#[test]
fn checker_fails_on_tampered_files_and_wrong_documents() {
    let Some(py) = tools::python() else { return };
    let dir = tools::temp_dir("usd-annotation", "negative");
    let take = synthetic(60);
    let doc = synthetic_annotation(&take);
    let w = write_case(&dir, "synthetic", &take, &doc);
    let (ok, out) = run_check(&py, &[&w]);
    assert!(ok, "{out}");

    // 1. The expected document says another label for one segment.
    let mut wrong = doc.clone();
    wrong.bodies[0].segments[2].label = Some("other".into());
    let wrong_doc = dir.join("wrong.annotation.json");
    std::fs::write(&wrong_doc, serde_json::to_string(&wrong).unwrap()).unwrap();
    let case =
        Written { annotated: w.annotated.clone(), positions: w.positions.clone(), document: wrong_doc };
    let (ok, out) = run_check(&py, &[&case]);
    assert!(!ok && out.contains("annotation document differs") && out.contains("primitive at 18"), "{out}");

    // 2. One symbol sample changed in the file: the document still matches, the attribute does not.
    let text = std::fs::read_to_string(&w.annotated).unwrap();
    let block = "int mocapseg:pelvis:symbol.timeSamples = {\n";
    let at = text.find(block).unwrap() + block.len();
    let line_end = at + text[at..].find('\n').unwrap();
    let first = text[at..line_end].to_string();
    assert_eq!(first.trim(), "0: 0,", "pelvis is body 3: symbol (0 + 3) % 3");
    let tampered = format!("{}{}{}", &text[..at], first.replace("0: 0,", "0: 2,"), &text[line_end..]);
    let path = dir.join("tampered.usda");
    std::fs::write(&path, tampered).unwrap();
    let case = Written { annotated: path, positions: w.positions.clone(), document: w.document.clone() };
    let (ok, out) = run_check(&py, &[&case]);
    assert!(!ok && out.contains("mocapseg:pelvis:symbol at 0 is 2, expected 0"), "{out}");
    assert!(!out.contains("annotation document differs"), "{out}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn annotation_that_does_not_fit_the_take_is_refused() {
    let take = synthetic(30);
    let dir = tools::temp_dir("usd-annotation", "refused");
    let path = dir.join("x.usda");
    let mut doc = synthetic_annotation(&synthetic(31));
    let e = write_any(&take, &path, &WriteOptions { annotation: Some(doc.clone()), ..Default::default() })
        .unwrap_err()
        .to_string();
    assert!(e.contains("31 frames") && e.contains("30"), "{e}");
    doc.frames = 30;
    doc.bodies.truncate(1);
    doc.whole_body = None;
    let e = write_any(&take, &path, &WriteOptions { annotation: Some(doc), ..Default::default() })
        .unwrap_err()
        .to_string();
    assert!(e.contains("segment 3") && e.contains("[27, 31)"), "{e}");
    assert!(!path.exists(), "a refused write must leave no file");
    let _ = std::fs::remove_dir_all(&dir);
}
