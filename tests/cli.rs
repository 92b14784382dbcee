//! The command line as a user meets it: the real binary run on the shipped samples, its outputs, its exit
//! codes and its one-line errors.

use std::path::Path;

#[path = "support/cli.rs"]
mod cli_support;
use cli_support::{bin, run, sample, stderr, tmp};

#[test]
fn inspect_json_has_the_documented_fields() {
    let o = run(bin().args(["inspect", "--json"]).arg(sample("c3dorg-s03_gait-pig.c3d")));
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["format"], "c3d");
    assert_eq!(v["frame_rate"], 50.0);
    assert_eq!(v["frames"], 142);
    assert_eq!(v["first_frame"], 1);
    assert_eq!(v["markers"].as_array().unwrap().len(), 77);
    assert!(v["markers"][0].as_str().unwrap().starts_with("A22:"));
    let events = v["events"].as_array().unwrap();
    assert_eq!(events.len(), 9);
    for e in events {
        assert!(e["label"].is_string() && e["context"].is_string() && e["time"].is_f64());
    }
    assert!(events.iter().any(|e| e["label"] == "Foot Strike" && e["context"] == "Left"));

    let o = run(bin().args(["inspect", "--json"]).arg(sample("xia_angry_13_000.bvh")));
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["format"], "bvh");
    assert_eq!(v["frames"], 140);
    assert_eq!(v["joints"].as_array().unwrap().len(), 31);
    assert_eq!(v["joints"][0], "Hips");
    assert!((v["frame_rate"].as_f64().unwrap() - 120.005).abs() < 0.01);
}

#[test]
fn convert_writes_every_format_and_reads_back() {
    let d = tmp("convert");
    for input in ["xia_angry_13_000.bvh", "kt_optitrack_tennis_serve.c3d"] {
        for ext in ["glb", "gltf", "usda", "bvh", "c3d"] {
            let out = d.join(format!("{input}.{ext}"));
            let o = run(bin().arg("convert").arg(sample(input)).arg("-o").arg(&out));
            if input.ends_with(".c3d") && ext == "bvh" {
                // markers have no skeleton to write as BVH: a clear refusal, nothing written
                assert_eq!(o.status.code(), Some(1));
                assert!(stderr(&o).contains("mocapseg:"), "{}", stderr(&o));
                assert!(!out.exists());
                continue;
            }
            assert!(o.status.success(), "{input} -> {ext}: {}", stderr(&o));
            let len = std::fs::metadata(&out).unwrap().len();
            assert!(len > 100, "{input} -> {ext}: {len} bytes");
            if ext == "bvh" || ext == "c3d" {
                let o = run(bin().args(["inspect", "--json"]).arg(&out));
                assert!(o.status.success(), "{}", stderr(&o));
                let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
                let frames = if input.ends_with(".bvh") { 140 } else { 1092 };
                assert_eq!(v["frames"], frames, "{input} -> {ext}");
            }
        }
        assert!(d.join(format!("{input}.bin")).exists(), ".gltf has its .bin beside it");
    }
    // no temporary files left behind
    let leftovers: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn bad_input_is_one_line_naming_the_file_and_place() {
    let d = tmp("bad");
    let bad = d.join("broken.bvh");
    let good = std::fs::read_to_string(sample("xia_angry_13_000.bvh")).unwrap();
    // drop the last value of the 5th motion row: a row with too few values
    let mut lines: Vec<String> = good.lines().map(str::to_owned).collect();
    let motion = lines.iter().position(|l| l.trim_start().starts_with("Frame Time")).unwrap();
    let row = motion + 5;
    let mut values: Vec<&str> = lines[row].split_whitespace().collect();
    values.pop();
    lines[row] = values.join(" ");
    std::fs::write(&bad, lines.join("\n")).unwrap();
    let out = d.join("broken.glb");
    let o = run(bin().arg("convert").arg(&bad).arg("-o").arg(&out));
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("broken.bvh") && err.contains(&format!("line {}", row + 1)), "{err}");
    assert!(!out.exists());
}

#[test]
fn usage_errors_exit_2_and_inputs_are_never_overwritten() {
    let o = run(bin().args(["convert", "--no-such-flag"]));
    assert_eq!(o.status.code(), Some(2));
    let d = tmp("overwrite");
    let input = d.join("take.c3d");
    std::fs::copy(sample("c3dorg-s03_gait-pig.c3d"), &input).unwrap();
    let before = std::fs::read(&input).unwrap();
    let o = run(bin().arg("convert").arg(&input).arg("-o").arg(d.join(".").join("take.c3d")));
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("overwrite"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&input).unwrap(), before);
    let o = run(bin().arg("convert").arg(&input).arg("-o").arg(d.join("take.xyz")));
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains(".xyz"), "{}", stderr(&o));
}

#[test]
fn batch_converts_the_rest_when_one_file_is_bad() {
    let d = tmp("batch");
    let lib = d.join("library");
    std::fs::create_dir_all(lib.join("sub")).unwrap();
    std::fs::copy(sample("xia_angry_13_000.bvh"), lib.join("a.bvh")).unwrap();
    std::fs::copy(sample("c3dorg-s03_gait-pig.c3d"), lib.join("sub/b.c3d")).unwrap();
    std::fs::write(lib.join("sub/c.c3d"), b"not a c3d file at all").unwrap();
    std::fs::write(lib.join("notes.txt"), b"ignored").unwrap();
    let out = d.join("out");
    let o = run(bin().arg("batch").arg(&lib).arg("-o").arg(&out).args(["--to", "glb", "--json"]));
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert_eq!(err.lines().filter(|l| l.contains("c.c3d")).count(), 1, "{err}");
    assert!(out.join("a.glb").exists() && out.join("sub/b.glb").exists());
    assert!(!out.join("sub/c.glb").exists());
    let reports: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let reports = reports.as_array().unwrap();
    assert_eq!(reports.len(), 3);
    assert_eq!(reports.iter().filter(|r| r["ok"] == true).count(), 2);

    // shards partition the list
    let mut seen = 0;
    for i in 1..=2 {
        let o = run(bin().arg("batch").arg(&lib).arg("-o").arg(d.join(format!("s{i}"))).args([
            "--to",
            "usda",
            "--json",
            "--shard",
            &format!("{i}/2"),
        ]));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        seen += v.as_array().unwrap().len();
    }
    assert_eq!(seen, 3);
}

#[test]
fn episodes_text_scores_against_the_spaces() {
    let d = tmp("episodes");
    // 600 words drawn at random (fixed LCG) from a small vocabulary, 8 to a line
    let vocab = ["the", "cat", "sat", "on", "mat", "dog", "ran", "to", "big", "red", "ball", "and"];
    let mut state: u64 = 12345;
    let mut text = String::new();
    for i in 0..600 {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        text.push_str(vocab[(state >> 33) as usize % vocab.len()]);
        text.push(if i % 8 == 7 { '\n' } else { ' ' });
    }
    let f = d.join("t.txt");
    std::fs::write(&f, &text).unwrap();
    let o = run(bin().args(["episodes", "--score", "--json", "--window", "4", "--text"]).arg(&f));
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let symbols = text.chars().filter(|c| !c.is_whitespace()).count();
    assert_eq!(v["symbols"], symbols);
    let b = &v["boundary"];
    for k in ["precision", "recall", "f"] {
        let x = b[k].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&x), "{k} = {x}");
    }
    let cuts: Vec<usize> =
        v["cuts"].as_array().unwrap().iter().map(|c| c.as_u64().unwrap() as usize).collect();
    assert!(cuts.windows(2).all(|w| w[0] < w[1]) && cuts.iter().all(|&c| c > 0 && c < symbols));
    // words from a small vocabulary in random order: most true boundaries are found
    assert!(b["f"].as_f64().unwrap() > 0.8, "{b}");
    let missing = run(bin().args(["episodes", "--text"]).arg(Path::new("/no/such/file.txt")));
    assert_eq!(missing.status.code(), Some(1));
}

#[test]
fn segment_json_is_contiguous_covers_the_take_and_has_k_segments() {
    for (input, k) in [("xia_angry_13_000.bvh", 5), ("kt_optitrack_tennis_serve.c3d", 7)] {
        let o = run(bin().arg("segment").arg(sample(input)).args(["--segments", &k.to_string(), "--json"]));
        assert!(o.status.success(), "{input}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let frames = v["frames"].as_u64().unwrap() as usize;
        let bodies = v["bodies"].as_array().unwrap();
        assert!(!bodies.is_empty());
        for b in bodies {
            // rotation bodies take --model's newton; translation bodies (the root's path) their own model
            assert!(b["name"].is_string() && (b["model"] == "newton" || b["model"] == "translation"), "{b}");
            assert!(b["solver"] == "k", "{b}");
            let segs = b["segments"].as_array().unwrap();
            assert_eq!(segs.len(), k, "{input} {}", b["name"]);
            let mut at = 0;
            let mut total = 0.0;
            for s in segs {
                assert_eq!(s["start"].as_u64().unwrap() as usize, at);
                let end = s["end"].as_u64().unwrap() as usize;
                assert!(end > at);
                at = end;
                total += s["error"].as_f64().unwrap();
            }
            assert_eq!(at, frames);
            let t = b["total_error"].as_f64().unwrap();
            assert!((t - total).abs() <= 1e-9 * t.abs().max(1.0), "{t} vs {total}");
        }
    }
    // a bound that cannot be split further is still met: every segment's L-inf error within it
    let o = run(bin().arg("segment").arg(sample("xia_angry_13_000.bvh")).args([
        "--max-error-linf",
        "0.01",
        "--json",
    ]));
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for b in v["bodies"].as_array().unwrap() {
        for s in b["segments"].as_array().unwrap() {
            assert!(s["error_linf"].as_f64().unwrap() <= 0.01 + 1e-12, "{s}");
        }
    }
    let o = run(bin().arg("segment").arg(sample("xia_angry_13_000.bvh")).args([
        "--segments",
        "3",
        "--max-error",
        "1",
    ]));
    assert_eq!(o.status.code(), Some(2), "two solvers are a usage error");
}

#[test]
fn segment_reads_csv_signals_with_l2() {
    let d = tmp("signal");
    let f = d.join("s.csv");
    let mut csv = String::from("a,b\n");
    for i in 0..60 {
        let level = [0.0, 5.0, -3.0][i / 20];
        csv.push_str(&format!("{},{}\n", level, 2.0 * level));
    }
    std::fs::write(&f, csv).unwrap();
    let o = run(bin().arg("segment").arg(&f).args(["--model", "l2", "--segments", "3", "--json"]));
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let segs = v["bodies"][0]["segments"].as_array().unwrap();
    let cuts: Vec<u64> = segs.iter().map(|s| s["end"].as_u64().unwrap()).collect();
    assert_eq!(cuts, [20, 40, 60]);
    assert!(v["bodies"][0]["total_error"].as_f64().unwrap() < 1e-9);
    std::fs::write(&f, "a,b\n1,2\n3,x\n").unwrap();
    let o = run(bin().arg("segment").arg(&f).args(["--model", "l2", "--segments", "1"]));
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("line 3"), "{}", stderr(&o));
}

/// A file whose content is not its extension (a BVH named `.c3d`, a TRC named `.bvh`) is read by its
/// content, with one warning line that says so; a file whose name agrees gets none (issue 25).
#[test]
fn content_that_is_not_its_extension_is_read_with_one_warning() {
    let d = tmp("misnamed");
    let cases = [
        (
            sample("xia_angry_13_000.bvh"),
            "xia.c3d",
            "bvh",
            "the content is BVH whatever the name says (.c3d names C3D): read by its content",
        ),
        (
            sample("c3dorg-s03_gait-pig.c3d"),
            "gait.bvh",
            "c3d",
            "the content is C3D whatever the name says (.bvh names BVH): read by its content",
        ),
        (
            root_file("tests/producers/trc/cortex_padded_counts.trc"),
            "gait.glb",
            "trc",
            "the content is TRC whatever the name says (.glb names glTF): read by its content",
        ),
    ];
    for (src, name, format, warning) in cases {
        let misnamed = d.join(name);
        std::fs::copy(&src, &misnamed).unwrap();
        let o = run(bin().args(["inspect", "--json"]).arg(&misnamed));
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["format"], format, "{name}");
        let lines: Vec<String> =
            stderr(&o).lines().filter(|l| l.contains("whatever the name says")).map(str::to_string).collect();
        assert_eq!(lines, [format!("mocapseg: warning: {}: {warning}", misnamed.display())], "{name}");
        // the same file under its own name: no such warning
        let o = run(bin().args(["inspect", "--json"]).arg(&src));
        assert!(o.status.success() && !stderr(&o).contains("whatever the name says"), "{}", stderr(&o));
    }
}

fn root_file(rel: &str) -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// `batch --help` names every format a folder search takes, and says what it does with an ASF (issue 25:
/// it named .bvh, .c3d and .trc only, while the search takes them all; the search itself is the unit test
/// `a_folder_search_finds_every_input_format` in src/cli/batch.rs).
#[test]
fn batch_help_names_every_format_a_folder_search_takes() {
    for args in [&["batch", "--help"][..], &["--help"][..]] {
        let o = run(bin().args(args));
        assert!(o.status.success(), "{}", stderr(&o));
        let help = String::from_utf8_lossy(&o.stdout).replace('\n', " ");
        for ext in [".c3d", ".bvh", ".trc", ".amc", ".fbx", ".glb", ".gltf", ".asf"] {
            assert!(help.contains(ext), "{args:?}: {ext} missing from the help: {help}");
        }
    }
}
