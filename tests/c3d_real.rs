//! Every real C3D file in `../shared/data/c3d` reads, with the facts MANIFEST.tsv states about it
//! (counted independently of this crate when the corpus was assembled), and C3D → C3D → read gives the
//! same data back.

#[path = "support/shared_data.rs"]
mod shared_data;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use mocapseg::Take;
use mocapseg::read::c3d;
use mocapseg::take::UpAxis;

fn data_dir() -> Option<PathBuf> {
    shared_data::root_with("MANIFEST.tsv")
}

/// MANIFEST rows for C3D files: file name → (notes, facts as key=value).
fn manifest(dir: &Path) -> BTreeMap<String, (String, BTreeMap<String, String>)> {
    let text = std::fs::read_to_string(dir.join("MANIFEST.tsv")).expect("MANIFEST.tsv reads");
    let mut out = BTreeMap::new();
    for line in text.lines().skip(1) {
        let cols: Vec<&str> = line.split('\t').collect();
        let (Some(file), Some(notes)) = (cols.first(), cols.get(5)) else { continue };
        let Some(name) = file.strip_prefix("c3d/") else { continue };
        let facts_part = notes.split("||").nth(1).unwrap_or("");
        let mut facts = BTreeMap::new();
        for item in facts_part.split(';').flat_map(|s| s.split(' ')) {
            if let Some((k, v)) = item.trim().split_once('=') {
                facts.insert(k.to_string(), v.to_string());
            }
        }
        out.insert(name.to_string(), (notes.to_string(), facts));
    }
    out
}

fn num(s: &str) -> f64 {
    let t: String = s.chars().take_while(|c| c.is_ascii_digit() || *c == '.' || *c == '-').collect();
    t.parse().unwrap_or_else(|_| panic!("number in {s:?}"))
}

fn check_facts(name: &str, take: &Take, notes: &str, facts: &BTreeMap<String, String>) {
    let f = |k: &str| facts.get(k).unwrap_or_else(|| panic!("{name}: MANIFEST has no {k}")).as_str();
    let points = num(f("points")) as usize;
    assert_eq!(take.markers.as_ref().map_or(0, |m| m.count()), points, "{name}: points");
    let rate = num(f("rate"));
    assert!((take.frame_rate - rate).abs() < 1e-4 * rate, "{name}: rate {} vs {rate}", take.frame_rate);
    assert_eq!(take.frames, num(f("frames")) as usize, "{name}: frames");
    assert_eq!(take.first_frame, num(f("first_frame")) as i64, "{name}: first frame");
    let proc = f("proc").split('(').next().unwrap_or("").to_ascii_lowercase();
    assert_eq!(take.source.processor.as_deref(), Some(proc.as_str()), "{name}: processor");
    assert_eq!(take.source.storage.as_deref(), Some(f("storage")), "{name}: storage");
    let scale = num(f("scale"));
    let ours = take.source.point_scale.unwrap_or(f64::NAN);
    assert!((ours - scale).abs() <= 1e-4 * scale.abs(), "{name}: scale {ours} vs {scale}");
    match f("units").trim_matches('\'') {
        "None" => assert_eq!(take.source.unit_origin, "guess", "{name}: unit origin"),
        u => {
            assert_eq!(take.source.unit, u, "{name}: unit");
            assert_eq!(take.source.unit_origin, "file");
        }
    }
    match f("analog") {
        "0" => assert!(take.analog.is_none(), "{name}: no analog expected"),
        a => {
            let (c, r) = a.split_once('@').expect("analog=C@RHz");
            let an = take.analog.as_ref().unwrap_or_else(|| panic!("{name}: analog expected"));
            assert_eq!(an.labels.len(), num(c) as usize, "{name}: analog channels");
            assert!((an.rate - num(r)).abs() < 1e-3, "{name}: analog rate {} vs {r}", an.rate);
            let per_frame = (an.rate / take.frame_rate).round() as usize;
            assert_eq!(an.data.len(), take.frames * per_frame * an.labels.len(), "{name}: analog samples");
        }
    }
    let count = |origin: &str| take.events.iter().filter(|e| e.origin == origin).count();
    if let Some(h) = facts.get("header_events") {
        assert_eq!(count("header"), num(h) as usize, "{name}: header events");
    }
    if let Some(p) = facts.get("EVENT_param_events") {
        if notes.contains("corrupted parameter section") {
            // The EVENT records of this file are overwritten by point data: skipped, with a warning.
            assert!(take.warnings.iter().any(|w| w.contains("skipped")), "{name}: {:?}", take.warnings);
        } else {
            assert_eq!(count("parameters"), num(p) as usize, "{name}: EVENT events");
        }
    }
    if let Some(m) = &take.markers {
        let invalid = m.residuals().filter(|r| *r < 0.0).count();
        let (stated, total) = f("invalid_samples").split_once('/').expect("invalid_samples=a/b");
        // The manifest counts over the frames the data section holds (data_frames), which can exceed the
        // stated count by one (TESTBPI, Xsens): compare counts only where they agree.
        let whole = num(f("data_frames")) as usize == take.frames;
        if whole {
            assert_eq!(m.sample_count(), num(total) as usize, "{name}: samples");
        }
        // The manifest counts residual words < 0; we also make NaN coordinates gaps (float files only).
        if !whole {
            assert!(invalid <= num(stated) as usize, "{name}: invalid samples {invalid} > {stated}");
        } else if take.source.storage.as_deref() == Some("int") {
            assert_eq!(invalid, num(stated) as usize, "{name}: invalid samples");
        } else {
            assert!(invalid >= num(stated) as usize, "{name}: invalid samples {invalid} < {stated}");
        }
        for (p, r) in m.positions().zip(m.residuals()) {
            assert_eq!(r < 0.0, p[0].is_nan(), "{name}: a gap is NaN, a valid point is not");
        }
    }
    let groups: BTreeSet<String> = take.parameters.iter().map(|g| g.name.clone()).collect();
    let stated: BTreeSet<String> =
        f("groups").split(',').filter(|s| !s.is_empty()).map(str::to_string).collect();
    assert_eq!(groups, stated, "{name}: parameter groups");
}

#[test]
fn every_real_c3d_reads_with_the_manifest_facts() {
    let Some(dir) = data_dir() else { return };
    let rows = manifest(&dir);
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir.join("c3d"))
        .expect("c3d dir")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("c3d")))
        .collect();
    files.sort();
    assert!(files.len() >= 24, "expected the 24-file corpus, found {}", files.len());
    for path in &files {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let take = c3d::open(path).unwrap_or_else(|e| panic!("{e}"));
        // The in-memory reader and the streaming one agree.
        let bytes = std::fs::read(path).unwrap();
        let again = c3d::read(path, &bytes).unwrap();
        assert!(same_bits(&take, &again), "{name}: read and open differ");
        let (notes, facts) = rows.get(&name).unwrap_or_else(|| panic!("{name} is not in MANIFEST.tsv"));
        check_facts(&name, &take, notes, facts);
    }
    eprintln!("{} C3D files read with their MANIFEST facts", files.len());
}

fn same_bits(a: &Take, b: &Take) -> bool {
    let pos = |t: &Take| {
        t.markers.as_ref().map(|m| m.positions().flat_map(|p| p.map(f32::to_bits)).collect::<Vec<_>>())
    };
    pos(a) == pos(b)
        && a.frames == b.frames
        && a.events == b.events
        && a.parameters == b.parameters
        && a.analog == b.analog
        && a.warnings == b.warnings
}

/// C3D → C3D → read: the same points (to storage precision), gaps, residuals, camera masks, labels,
/// analog, events and parameters.
#[test]
fn every_real_c3d_round_trips() {
    let Some(dir) = data_dir() else { return };
    let mut n = 0;
    for entry in std::fs::read_dir(dir.join("c3d")).expect("c3d dir") {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "c3d") {
            continue;
        }
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let a = c3d::open(&path).unwrap();
        let bytes = mocapseg::write::c3d::to_bytes(&a).unwrap_or_else(|e| panic!("{name}: {e}"));
        let b = c3d::read(Path::new(&name), &bytes).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_round_trip(&name, &a, &b);
        n += 1;
    }
    assert!(n >= 24);
}

fn assert_round_trip(name: &str, a: &Take, b: &Take) {
    // Reading our own file raises no warning but the spec notes about the data itself.
    for w in &b.warnings {
        assert!(w.contains("(0, 0, 0)") || w.contains("are invalid"), "{name}: warning on our own file: {w}");
    }
    assert_eq!(b.frames, a.frames, "{name}: frames");
    assert_eq!(b.frame_rate as f32, a.frame_rate as f32, "{name}: rate");
    assert_eq!(b.first_frame, a.first_frame, "{name}: first frame");
    assert_eq!(b.source.unit, a.source.unit, "{name}: unit");
    assert_eq!(b.source.up_axis, a.source.up_axis, "{name}: up axis");
    assert_eq!(b.source.storage, a.source.storage, "{name}: storage");
    assert_eq!(b.source.point_scale.map(|s| s as f32), a.source.point_scale.map(|s| s as f32), "{name}");
    match (&a.markers, &b.markers) {
        (None, None) => {}
        (Some(ma), Some(mb)) => {
            assert_eq!(mb.labels, ma.labels, "{name}: labels");
            assert_eq!(mb.descriptions, ma.descriptions, "{name}: descriptions");
            let scale = a.source.point_scale.unwrap().abs();
            let mpu = a.source.metres_per_unit;
            let int = a.source.storage.as_deref() == Some("int");
            for i in 0..ma.sample_count() {
                assert_eq!(ma.residual(i) < 0.0, mb.residual(i) < 0.0, "{name}: gap at sample {i}");
                if ma.residual(i) < 0.0 {
                    assert!(mb.position(i)[0].is_nan(), "{name}: gap is NaN");
                    continue;
                }
                assert!(
                    (ma.residual(i) - mb.residual(i)).abs() <= 1e-3 * scale as f32,
                    "{name}: residual {i}"
                );
                assert_eq!(ma.camera_mask(i), mb.camera_mask(i), "{name}: camera mask {i}");
                for c in 0..3 {
                    let (x, y) = (ma.position(i)[c] as f64, mb.position(i)[c] as f64);
                    // Int: the same 16-bit value, so only float rounding; float: 2 ulps of f32.
                    let tol = if int { 1e-3 * scale * mpu } else { 0.0 } + 2.5e-7 * x.abs().max(1e-30);
                    assert!((x - y).abs() <= tol, "{name}: sample {i} axis {c}: {x} vs {y}");
                }
            }
        }
        _ => panic!("{name}: markers present on one side only"),
    }
    match (&a.analog, &b.analog) {
        (None, None) => {}
        (Some(x), Some(y)) => {
            assert_eq!(y.labels, x.labels, "{name}: analog labels");
            assert_eq!(y.units, x.units, "{name}: analog units");
            assert_eq!(y.data.len(), x.data.len(), "{name}: analog samples");
            let c = x.labels.len();
            for (i, (u, v)) in x.data.iter().zip(&y.data).enumerate() {
                let step = (x.scales[i % c] * x.gen_scale).abs() as f32;
                let tol = 1e-3 * step + 2.5e-7 * u.abs();
                assert!((u - v).abs() <= tol, "{name}: analog sample {i}: {u} vs {v}");
            }
        }
        _ => panic!("{name}: analog present on one side only"),
    }
    assert_eq!(b.events.len(), a.events.len(), "{name}: events");
    for (e, f) in a.events.iter().zip(&b.events) {
        assert_eq!(
            (&e.label, &e.context, &e.origin, &e.description),
            (&f.label, &f.context, &f.origin, &f.description)
        );
        assert!((e.time - f.time).abs() < 1e-5, "{name}: event time {} vs {}", e.time, f.time);
    }
    // Every group passes through, but the rotation data we do not carry.
    let names = |t: &Take| -> BTreeSet<String> {
        t.parameters
            .iter()
            .map(|g| g.name.clone())
            .filter(|n| n != "ROTATION" && n != "DATA_BLOCKS")
            .collect()
    };
    let (ga, gb) = (names(a), names(b));
    assert!(ga.is_subset(&gb), "{name}: groups {ga:?} vs {gb:?}");
    assert_eq!(b.source.up_axis == UpAxis::Z, a.source.up_axis == UpAxis::Z);
}
