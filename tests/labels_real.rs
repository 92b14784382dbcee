//! Labels on real takes, as a user gets them: `mocapseg segment FILE --episodes --json` with the CLI's
//! defaults, on the shipped samples and on some real captures of ../shared/data (skipped when that corpus
//! is absent). Every label at every level (primitive, whole-body interval, body and whole-body episode,
//! activity) is at most 64 characters and free of axis codes like "+x"; and the annotated glTF of each
//! take names its clips `<id>:<label>` within 63 bytes, every name distinct, with the take's timeline
//! markers at activity and episode starts only (no marker per whole-body interval).
//! `scripts/longest_labels.py` runs the same measure over the whole corpus with the release binary.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

const MAX: usize = 64;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Every label of an annotation, with where it is.
fn labels(doc: &Value) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let text = |v: &Value| v.as_str().map(String::from);
    for body in doc["bodies"].as_array().into_iter().flatten() {
        let name = body["name"].as_str().unwrap_or("?");
        for s in body["segments"].as_array().into_iter().flatten() {
            out.extend(text(&s["label"]).map(|l| (format!("{name} segment"), l)));
        }
        for e in body["episodes"].as_array().into_iter().flatten() {
            out.extend(text(&e["label"]).map(|l| (format!("{name} episode"), l)));
        }
    }
    let whole = &doc["whole_body"];
    for l in whole["labels"].as_object().into_iter().flat_map(|m| m.values()) {
        out.extend(text(l).map(|l| ("whole-body interval".to_string(), l)));
    }
    for e in whole["episodes"].as_array().into_iter().flatten() {
        out.extend(text(&e["label"]).map(|l| ("whole-body episode".to_string(), l)));
    }
    for a in whole["activities"].as_array().into_iter().flatten() {
        out.extend(text(&a["label"]).map(|l| ("activity".to_string(), l)));
    }
    out
}

/// An axis code: a sign followed by x, y or z and then a space or the end ("+x slows", "-y").
fn has_axis_code(label: &str) -> bool {
    let b = label.as_bytes();
    b.windows(2).enumerate().any(|(i, w)| {
        (w[0] == b'+' || w[0] == b'-')
            && matches!(w[1], b'x' | b'y' | b'z')
            && b.get(i + 2).is_none_or(|c| !c.is_ascii_alphanumeric())
            && (i == 0 || b[i - 1] == b' ')
    })
}

fn files() -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> =
        ["xia_angry_13_000.bvh", "c3dorg-s03_gait-pig.c3d", "pymo_AV_8Walk_Meredith_HVHA_Rep1.bvh"]
            .iter()
            .map(|n| root().join("samples").join(n))
            .collect();
    let shared = root().join("../shared/data");
    if shared.exists() {
        for name in [
            "bvh/cmu_01_01_mb.bvh",
            "bvh/20tab_mixamo_test_freebvh.bvh",
            "bvh/accad_Swagger.bvh",
            "bvh/mixamo_beta_walking.bvh",
            "c3d/c3dorg-s00_vicon_pyCGM2_CGM24_Walking01.c3d",
            "c3d/cmu_85_02.c3d",
        ] {
            out.push(shared.join(name));
        }
    } else {
        println!("skipping the ../shared/data captures: the corpus is not in this checkout");
    }
    out
}

#[test]
fn every_label_on_real_takes_is_short_and_in_words() {
    let exe = env!("CARGO_BIN_EXE_mocapseg");
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("labels_real");
    std::fs::create_dir_all(&dir).unwrap();
    let mut longest = (0usize, String::new(), String::new());
    for file in files() {
        let out =
            Command::new(exe).arg("segment").arg(&file).args(["--episodes", "--json"]).output().unwrap();
        assert!(out.status.success(), "{}: {}", file.display(), String::from_utf8_lossy(&out.stderr));
        let doc: Value = serde_json::from_slice(&out.stdout).expect("JSON");
        let all = labels(&doc);
        assert!(all.iter().any(|(w, _)| w.ends_with("segment")), "{}: no primitive label", file.display());
        assert!(
            all.iter().any(|(w, _)| w == "whole-body episode"),
            "{}: no whole-body episode",
            file.display()
        );
        for (what, label) in &all {
            let n = label.chars().count();
            assert!(n <= MAX, "{}: {what} label of {n} characters: {label}", file.display());
            assert!(!label.is_empty(), "{}: empty {what} label", file.display());
            assert!(!has_axis_code(label), "{}: {what} label with an axis code: {label}", file.display());
            if n > longest.0 {
                longest = (n, label.clone(), format!("{} ({what})", file.display()));
            }
        }

        // The annotated glTF: clip names within 63 bytes and distinct, the take's markers few.
        let glb = dir.join(format!("{}.glb", file.file_stem().unwrap().to_string_lossy()));
        let out = Command::new(exe)
            .arg("convert")
            .arg(&file)
            .arg("-o")
            .arg(&glb)
            .arg("--episodes")
            .output()
            .unwrap();
        assert!(out.status.success(), "{}: {}", file.display(), String::from_utf8_lossy(&out.stderr));
        let bytes = std::fs::read(&glb).unwrap();
        let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
        let j: Value = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
        let names: Vec<&str> =
            j["animations"].as_array().unwrap().iter().filter_map(|a| a["name"].as_str()).collect();
        let distinct: std::collections::HashSet<&&str> = names.iter().collect();
        assert_eq!(distinct.len(), names.len(), "{}: clip names repeat", file.display());
        for n in &names[1..] {
            assert!(n.len() <= 63 && n.contains(':'), "{}: clip name {n:?}", file.display());
        }
        let whole = &doc["whole_body"];
        let episodes = whole["episodes"].as_array().map_or(0, Vec::len);
        let activities = whole["activities"].as_array().map_or(0, Vec::len);
        assert_eq!(
            names.len(),
            1 + episodes + activities,
            "{}: one clip per activity and episode",
            file.display()
        );
        let kinds = j["animations"][0]["extras"]["marker_kinds"].as_object().cloned().unwrap_or_default();
        let shown = kinds.values().filter(|k| *k != "event").count();
        assert_eq!(
            shown,
            episodes + activities,
            "{}: take markers are activities and episodes",
            file.display()
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
    println!("longest label: {} characters, {:?}, in {}", longest.0, longest.1, longest.2);
}

#[test]
fn axis_codes_are_recognised() {
    assert!(has_axis_code("LeftKnee +x slows") && has_axis_code("Hips -y") && has_axis_code("+z steady"));
    assert!(
        !has_axis_code("LeftKnee swings back, slowing")
            && !has_axis_code("A-x1 walks")
            && !has_axis_code("3:x")
    );
}
