//! Annotated glTF exports, read back: real takes (the BVH and C3D samples shipped in `samples/`) and
//! synthetic ones, each with a made-up annotation (`support/fake_annotation.rs`), written with and without
//! it. Read with the `gltf` crate (an independent reader): `animations[0].extras.mocapseg` deserializes to
//! the very Annotation written; every clip's samplers are windows (byteOffset + count) into the same
//! bufferViews as the whole take's, at its frames; the clips, markers and node extras are the ones the
//! naming rules give, worked out here from the annotation; and the whole take's animation, its accessors
//! and the binary buffer are byte-identical to the un-annotated file's. Then the Khronos validator, and
//! pygltflib (scripts/check_gltf_annotation.py, against the annotation as JSON written here) and trimesh
//! (scripts/check_gltf.py) judge every annotated file.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::process::Command;

use mocapseg::Take;
use mocapseg::annotation::{Annotation, EpisodeAnnotation, SegmentAnnotation};
use mocapseg::read::{ReadOptions, open};
use mocapseg::write::gltf::{self as writer, ClipMode, GltfOptions};
use serde_json::{Value, json};

#[path = "support/fake_annotation.rs"]
mod fake;
#[path = "support/tools.rs"]
mod tools;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn sample(name: &str) -> Take {
    open(&root().join("samples").join(name), &ReadOptions::default()).expect("read sample")
}

/// The JSON chunk and the BIN chunk of a GLB.
fn chunks(glb: &[u8]) -> (Value, Vec<u8>) {
    let json_len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    let json: Value = serde_json::from_slice(&glb[20..20 + json_len]).unwrap();
    let at = 20 + json_len;
    let bin = if glb.len() > at {
        let len = u32::from_le_bytes(glb[at..at + 4].try_into().unwrap()) as usize;
        glb[at + 8..at + 8 + len].to_vec()
    } else {
        Vec::new()
    };
    (json, bin)
}

/// The names the writer gives (`<base>`, `<base> #2`…), worked out by counting repeats; no name here is
/// long enough to be cut.
fn numbered(seen: &mut HashMap<String, usize>, base: String) -> String {
    assert!(base.len() <= 56, "a test name long enough to be cut: {base}");
    let n = seen.entry(base.clone()).and_modify(|n| *n += 1).or_insert(1);
    if *n == 1 { base } else { format!("{base} #{n}") }
}

/// What the clips must be: (name, kind, start, end), from the annotation by the documented rules.
fn expected_clips(a: &Annotation, mode: ClipMode, stem: &str) -> Vec<(String, &'static str, usize, usize)> {
    let whole = a.whole_body.as_ref();
    let mut list: Vec<(String, &EpisodeAnnotation)> = Vec::new();
    match whole.filter(|w| !w.episodes.is_empty()) {
        Some(w) => list.extend(w.episodes.iter().map(|e| (format!("{}:{}", e.id, e.label), e))),
        None => {
            for b in &a.bodies {
                list.extend(b.episodes.iter().map(|e| (format!("{}:{} [{}]", e.id, e.label, b.name), e)));
            }
        }
    }
    let mut seen: HashMap<String, usize> = HashMap::from([(stem.to_string(), 1)]);
    let mut out = Vec::new();
    for x in whole.map(|w| w.activities.as_slice()).unwrap_or(&[]) {
        out.push((numbered(&mut seen, format!("{}:{}", x.id, x.label)), "activity", x.start, x.end));
    }
    for (base, e) in list {
        out.push((numbered(&mut seen, base), "episode", e.start, e.end));
    }
    if mode == ClipMode::EpisodesAndSegments
        && let Some(w) = whole
    {
        for (k, (&[s, e], sym)) in w.intervals.iter().zip(&w.symbols).enumerate() {
            out.push((numbered(&mut seen, format!("seg {k} {}", w.labels[sym])), "segment", s, e));
        }
    }
    out
}

/// What `animations[0].extras.markers` must be, with each marker's kind.
fn expected_markers(take: &Take, a: &Annotation) -> BTreeMap<String, (f64, &'static str)> {
    let mut out = BTreeMap::new();
    let mut seen = HashMap::new();
    if let Some(w) = &a.whole_body {
        for x in &w.activities {
            let name = numbered(&mut seen, format!("{}:{}", x.id, x.label));
            out.insert(name, (x.start as f64 / take.frame_rate, "activity"));
        }
        for e in &w.episodes {
            let name = numbered(&mut seen, format!("{}:{}", e.id, e.label));
            out.insert(name, (e.start as f64 / take.frame_rate, "episode"));
        }
    }
    let mut events: Vec<_> = take.events.iter().collect();
    events.sort_by(|x, y| x.time.total_cmp(&y.time));
    let mut counts: HashMap<(String, String), usize> = HashMap::new();
    for e in events {
        let n = counts.entry((e.context.clone(), e.label.clone())).and_modify(|n| *n += 1).or_insert(1);
        let name = format!("{} {} {n}", e.context, e.label);
        let seconds = e.time - (take.first_frame - 1) as f64 / take.frame_rate;
        assert!(out.insert(name, (seconds, "event")).is_none());
    }
    out
}

/// Writes `take` plain and annotated as GLB, checks everything the module docs promise, and returns the
/// annotated file's path (and writes `<name>.annotation.json` beside it for the Python check).
fn check(take: &Take, annotation: &Annotation, mode: ClipMode, name: &str) -> PathBuf {
    let dir = tools::out_dir("gltf_annotated");
    let plain_path = dir.join(format!("{name} plain.glb"));
    let path = dir.join(format!("{name}.glb"));
    writer::write(take, &plain_path, &GltfOptions::default()).unwrap();
    let options = GltfOptions { clips: mode, ..GltfOptions::default() };
    writer::write_annotated(take, Some(annotation), &path, &options).unwrap();
    std::fs::write(dir.join(format!("{name}.annotation.json")), serde_json::to_string(annotation).unwrap())
        .unwrap();
    let bytes = std::fs::read(&path).unwrap();

    // The gltf crate reads it; the annotation comes back equal.
    let gltf = gltf::Gltf::from_slice(&bytes).expect("gltf crate loads the annotated file");
    let animations: Vec<gltf::Animation> = gltf.animations().collect();
    let extras0: Value =
        serde_json::from_str(animations[0].extras().as_ref().expect("animation 0 has extras").get()).unwrap();
    let back: Annotation = serde_json::from_value(extras0["mocapseg"].clone()).unwrap();
    assert_eq!(&back, annotation, "{name}: annotation changed on the way");

    // Markers.
    let markers: BTreeMap<String, f64> =
        serde_json::from_value(extras0.get("markers").cloned().unwrap_or(json!({}))).unwrap();
    let kinds: BTreeMap<String, String> =
        serde_json::from_value(extras0.get("marker_kinds").cloned().unwrap_or(json!({}))).unwrap();
    let want_markers = expected_markers(take, annotation);
    let times: BTreeMap<String, f64> = want_markers.iter().map(|(k, v)| (k.clone(), v.0)).collect();
    let want_kinds: BTreeMap<String, String> =
        want_markers.iter().map(|(k, v)| (k.clone(), v.1.to_string())).collect();
    assert_eq!(markers, times, "{name}: markers");
    assert_eq!(kinds, want_kinds, "{name}: marker kinds");
    if annotation.whole_body.as_ref().is_some_and(|w| !w.activities.is_empty()) {
        assert!(kinds.values().any(|k| k == "activity"), "{name}: no activity marker");
    }

    // Clips: names, frames, windows into animation 0's views.
    let stem = animations[0].name().unwrap().to_string();
    let want = expected_clips(annotation, mode, &stem);
    assert_eq!(animations.len(), 1 + want.len(), "{name}: clip count");
    let full: Vec<gltf::animation::Sampler> = animations[0].samplers().collect();
    let full_targets: Vec<(usize, String)> = animations[0]
        .channels()
        .map(|c| (c.target().node().index(), format!("{:?}", c.target().property())))
        .collect();
    for (anim, (clip_name, kind, start, end)) in animations[1..].iter().zip(&want) {
        assert_eq!(anim.name(), Some(clip_name.as_str()));
        let extras: Value = serde_json::from_str(anim.extras().as_ref().unwrap().get()).unwrap();
        let clip = &extras["mocapseg"]["clip"];
        assert_eq!(clip["kind"], json!(kind), "{name}: clip {clip_name}");
        assert_eq!(
            (clip["start_frame"].as_u64(), clip["end_frame"].as_u64()),
            (Some(*start as u64), Some(*end as u64))
        );
        assert_eq!(clip["start_time"].as_f64(), Some(*start as f64 / take.frame_rate));
        assert_eq!(clip["end_time"].as_f64(), Some(*end as f64 / take.frame_rate));
        let targets: Vec<(usize, String)> = anim
            .channels()
            .map(|c| (c.target().node().index(), format!("{:?}", c.target().property())))
            .collect();
        assert_eq!(targets, full_targets, "{name}: clip {clip_name} animates other channels");
        for (s, f) in anim.samplers().zip(&full) {
            for (a, b, key) in [(s.input(), f.input(), 4), (s.output(), f.output(), f.output().size())] {
                let (va, vb) = (a.view().unwrap(), b.view().unwrap());
                assert_eq!(va.index(), vb.index(), "{name}: clip {clip_name} uses another view");
                assert_eq!(a.offset(), b.offset() + key * start, "{name}: clip {clip_name} window offset");
                assert_eq!(a.count(), end - start);
            }
        }
    }

    // Node extras: each body's segments on its joint node (BVH) or its own body node.
    let nodes: Vec<gltf::Node> = gltf.nodes().collect();
    for body in &annotation.bodies {
        let joint = take.skeleton.as_ref().and_then(|s| s.joints.iter().position(|j| j.name == body.name));
        let node = match joint {
            Some(_) => nodes.iter().find(|n| n.name() == Some(body.name.as_str())),
            None => nodes.iter().find(|n| n.name() == Some(format!("body:{}", body.name).as_str())),
        };
        let node = node.unwrap_or_else(|| panic!("{name}: no node for body {}", body.name));
        let extras: Value = serde_json::from_str(node.extras().as_ref().unwrap().get()).unwrap();
        let segments: Vec<SegmentAnnotation> =
            serde_json::from_value(extras["mocapseg"]["segments"].clone()).unwrap();
        assert_eq!(segments, body.segments);
        assert_eq!(extras["mocapseg"]["body"], json!(body.name));
        // its floor contacts beside them, as the annotation has them
        assert_eq!(
            extras["mocapseg"]["contacts"],
            json!(body.contacts),
            "{name}: body {} contacts",
            body.name
        );
        // The body's segment boundaries: its own markers, `<k> <label>` at each segment's start.
        let own: BTreeMap<String, f64> = serde_json::from_value(extras["markers"].clone()).unwrap();
        let mut seen = HashMap::new();
        let want: BTreeMap<String, f64> = body
            .segments
            .iter()
            .enumerate()
            .map(|(k, g)| {
                let label = g.label.clone().unwrap_or_default();
                (numbered(&mut seen, format!("{k} {label}")), g.start as f64 / take.frame_rate)
            })
            .collect();
        assert_eq!(own, want, "{name}: body {} markers", body.name);
        if joint.is_some() {
            assert_eq!(extras["mocapseg"]["joint"].as_u64(), joint.map(|j| j as u64));
        } else if let Some(m) = &take.markers {
            let listed: Vec<usize> =
                serde_json::from_value(extras["mocapseg"]["marker_nodes"].clone()).unwrap();
            let names: Vec<String> = listed.iter().map(|&n| nodes[n].name().unwrap().to_string()).collect();
            let known: Vec<String> = body.markers.iter().filter(|l| m.labels.contains(l)).cloned().collect();
            assert_eq!(names, known);
        }
    }

    // The whole take is the same animation as without the annotation, over the same bytes.
    let plain = std::fs::read(&plain_path).unwrap();
    let (pj, pbin) = chunks(&plain);
    let (aj, abin) = chunks(&bytes);
    assert!(pbin == abin, "{name}: the binary buffer differs from the plain file's");
    let strip = |mut a: Value| {
        a.as_object_mut().unwrap().remove("extras");
        a
    };
    assert_eq!(strip(aj["animations"][0].clone()), strip(pj["animations"][0].clone()));
    let plain_accessors = pj["accessors"].as_array().unwrap();
    assert_eq!(&aj["accessors"].as_array().unwrap()[..plain_accessors.len()], plain_accessors.as_slice());
    assert_eq!(aj["bufferViews"], pj["bufferViews"]);
    assert_eq!(aj["skins"], pj["skins"]);
    path
}

fn bvh_take() -> Take {
    sample("xia_angry_13_000.bvh")
}

fn c3d_take() -> Take {
    sample("c3dorg-s03_gait-pig.c3d")
}

/// Every annotated file of this test, under a prefix (tests run in parallel; each writes its own).
fn annotated_files(prefix: &str) -> Vec<PathBuf> {
    let bvh = bvh_take();
    let c3d = c3d_take();
    let mut files = vec![
        check(&bvh, &fake::fake_annotation(&bvh, 40), ClipMode::Episodes, &format!("{prefix} bvh")),
        check(
            &bvh,
            &fake::fake_annotation(&bvh, 25),
            ClipMode::EpisodesAndSegments,
            &format!("{prefix} bvh segs"),
        ),
        check(
            &c3d,
            &fake::fake_annotation(&c3d, 30),
            ClipMode::EpisodesAndSegments,
            &format!("{prefix} c3d"),
        ),
    ];
    // No whole-body sequence: each body's own episodes become clips, named with the body.
    let mut per_body = fake::fake_annotation(&bvh, 40);
    let whole = per_body.whole_body.take().unwrap();
    per_body.bodies[0].episodes = whole.episodes.clone();
    per_body.bodies[3].episodes = whole.episodes[..1].to_vec();
    files.push(check(&bvh, &per_body, ClipMode::EpisodesAndSegments, &format!("{prefix} per body")));
    files
}

#[test]
fn annotation_clips_markers_and_nodes_read_back() {
    let files = annotated_files("read");
    assert_eq!(files.len(), 4);
}

#[test]
fn gltf_text_output_carries_the_same_annotation() {
    let take = c3d_take();
    let annotation = fake::fake_annotation(&take, 30);
    let path = tools::out_dir("gltf_annotated").join("text c3d.gltf");
    writer::write_annotated(&take, Some(&annotation), &path, &GltfOptions::default()).unwrap();
    let document =
        gltf::Gltf::from_slice(&std::fs::read(&path).unwrap()).expect("gltf crate reads the .gltf");
    assert!(path.with_extension("bin").exists());
    let extras: Value =
        serde_json::from_str(document.animations().next().unwrap().extras().as_ref().unwrap().get()).unwrap();
    assert_eq!(serde_json::from_value::<Annotation>(extras["mocapseg"].clone()).unwrap(), annotation);
}

#[test]
fn an_annotation_of_another_take_is_refused() {
    let take = bvh_take();
    let mut annotation = fake::fake_annotation(&take, 40);
    annotation.frames += 1;
    let path = tools::out_dir("gltf_annotated").join("refused.glb");
    let e = writer::write_annotated(&take, Some(&annotation), &path, &GltfOptions::default());
    assert!(matches!(e, Err(mocapseg::Error::Invalid(_))), "{e:?}");
    let mut annotation = fake::fake_annotation(&take, 40);
    annotation.whole_body.as_mut().unwrap().episodes[0].end = take.frames + 5;
    assert!(writer::write_annotated(&take, Some(&annotation), &path, &GltfOptions::default()).is_err());
    assert!(!path.exists());
}

#[test]
fn khronos_validator_reports_no_error_and_no_warning() {
    tools::khronos_validator_finds_nothing(&annotated_files("validated"));
}

#[test]
fn pygltflib_reads_the_annotation_and_trimesh_loads_the_files() {
    let python = root().join(".venv/bin/python");
    if !python.exists() && tools::tool_missing(".venv/bin/python") {
        return;
    }
    let files = annotated_files("python");
    let mut pairs = Vec::new();
    for f in &files {
        pairs.push(f.clone());
        pairs.push(f.with_extension("annotation.json"));
    }
    let run = |script: &str, args: &[PathBuf]| {
        let out = Command::new(&python).arg(root().join(script)).args(args).output().expect("run python");
        let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
        println!("{stdout}{}", String::from_utf8_lossy(&out.stderr));
        (out.status.success(), stdout.lines().last().unwrap_or("").to_string())
    };
    let (ok, summary) = run("scripts/check_gltf_annotation.py", &pairs);
    assert!(ok && summary.starts_with(&format!("{} files, 0 failed", files.len())), "{summary}");
    let (ok, summary) = run("scripts/check_gltf.py", &files);
    assert!(ok && summary.starts_with(&format!("{} files, 0 failed", files.len())), "{summary}");
}
