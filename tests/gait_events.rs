//! `--gait-events` (`mocapseg::gait`): detected foot strikes and foot offs are written into C3D as Vicon
//! writes them and read back by ezc3d, beside the file's own events, which stay as they were; they reach
//! the annotation, glTF markers and USD; a take without feet says so; a skeleton's feet take turns; and on
//! a real gait take held out of the tuning they fall where the lab put its events.

#[path = "support/cli.rs"]
mod cli_support;
#[path = "support/shared_data.rs"]
mod shared_data;
#[path = "support/tools.rs"]
mod tools;

use cli_support::{bin, sample, stderr, tmp};
use serde_json::Value;

/// Runs the binary; its output must succeed.
fn run(args: &[&std::ffi::OsStr]) -> std::process::Output {
    let o = bin().args(args).output().unwrap();
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    o
}

/// ezc3d's EVENT group of a C3D, as JSON: every parameter Vicon Nexus writes, and ezc3d's frame rate and
/// (0-based) first frame.
const EZC3D_EVENTS: &str = r#"
import json, sys, ezc3d
c = ezc3d.c3d(sys.argv[1])
e = c["parameters"]["EVENT"]
out = {k: (e[k]["value"].tolist() if hasattr(e[k]["value"], "tolist") else list(e[k]["value"]))
       for k in ("USED", "CONTEXTS", "LABELS", "DESCRIPTIONS", "TIMES", "SUBJECTS", "ICON_IDS", "GENERIC_FLAGS")}
out["rate"] = c["header"]["points"]["frame_rate"]
out["first"] = c["header"]["points"]["first_frame"]
print(json.dumps(out))
"#;

fn ezc3d_events(py: &std::path::Path, c3d: &std::path::Path) -> Value {
    let o = std::process::Command::new(py).arg("-c").arg(EZC3D_EVENTS).arg(c3d).output().unwrap();
    assert!(o.status.success(), "ezc3d on {}: {}", c3d.display(), stderr(&o));
    serde_json::from_slice(&o.stdout).unwrap()
}

fn strings(v: &Value) -> Vec<String> {
    v.as_array().unwrap().iter().map(|s| s.as_str().unwrap().trim().to_string()).collect()
}

#[test]
fn written_events_read_back_with_ezc3d_beside_the_files_own() {
    let Some(py) = tools::python() else { return };
    let d = tmp("ezc3d");
    let input = sample("c3dorg-s03_gait-pig.c3d");
    let out = d.join("events.c3d");
    run(&["convert".as_ref(), input.as_os_str(), "-o".as_ref(), out.as_os_str(), "--gait-events".as_ref()]);
    let before = ezc3d_events(&py, &input);
    let after = ezc3d_events(&py, &out);
    let n_before = before["LABELS"].as_array().unwrap().len();
    let n = after["USED"][0].as_u64().unwrap() as usize;
    assert_eq!(n_before, 9, "the lab's events of the sample");
    assert!(n > n_before + 4, "{n} events written for the lab's {n_before}");
    for k in ["CONTEXTS", "LABELS", "DESCRIPTIONS", "SUBJECTS", "ICON_IDS", "GENERIC_FLAGS"] {
        assert_eq!(after[k].as_array().unwrap().len(), n, "EVENT:{k}");
    }
    let times = after["TIMES"].as_array().unwrap();
    assert_eq!((times.len(), times[1].as_array().unwrap().len()), (2, n), "EVENT:TIMES is 2 x N");
    // the lab's own come first, exactly as they were
    for k in ["CONTEXTS", "LABELS", "DESCRIPTIONS", "SUBJECTS", "ICON_IDS", "GENERIC_FLAGS"] {
        assert_eq!(after[k].as_array().unwrap()[..n_before], before[k].as_array().unwrap()[..], "EVENT:{k}");
    }
    for row in 0..2 {
        let (a, b) = (times[row].as_array().unwrap(), before["TIMES"][row].as_array().unwrap());
        assert_eq!(a[..n_before], b[..], "EVENT:TIMES row {row}");
    }
    // the detected ones, as Vicon writes them
    let (contexts, labels, descriptions) =
        (strings(&after["CONTEXTS"]), strings(&after["LABELS"]), strings(&after["DESCRIPTIONS"]));
    let icons = after["ICON_IDS"].as_array().unwrap();
    let rate = after["rate"].as_f64().unwrap();
    let frames = 142.0;
    for i in n_before..n {
        assert!(descriptions[i].ends_with("(detected by mocapseg)"), "{}", descriptions[i]);
        assert!(["Left", "Right"].contains(&contexts[i].as_str()), "context {}", contexts[i]);
        let icon = match labels[i].as_str() {
            "Foot Strike" => 1,
            "Foot Off" => 2,
            other => panic!("label {other}"),
        };
        assert_eq!(icons[i].as_i64().unwrap(), icon, "ICON_IDS of a {}", labels[i]);
        let t = 60.0 * times[0][i].as_f64().unwrap() + times[1][i].as_f64().unwrap();
        assert!((0.0..frames / rate).contains(&t), "time {t}");
    }
    for side in ["Left", "Right"] {
        for kind in ["Foot Strike", "Foot Off"] {
            let k = (n_before..n).filter(|&i| contexts[i] == side && labels[i] == kind).count();
            assert!(k >= 2, "{k} detected {side} {kind} in 2.8 s of walking");
        }
    }

    // converting the output again with the option keeps every event and adds none twice
    let again = d.join("again.c3d");
    run(&["convert".as_ref(), out.as_os_str(), "-o".as_ref(), again.as_os_str(), "--gait-events".as_ref()]);
    let twice = ezc3d_events(&py, &again);
    assert_eq!(twice["LABELS"], after["LABELS"]);
    assert_eq!(twice["TIMES"], after["TIMES"]);
}

#[test]
fn inspect_lists_the_files_events_and_the_detected_ones_with_their_source() {
    let input = sample("c3dorg-s03_gait-pig.c3d");
    let o = run(&["inspect".as_ref(), input.as_os_str(), "--json".as_ref(), "--gait-events".as_ref()]);
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let sources: Vec<&str> =
        v["events"].as_array().unwrap().iter().map(|e| e["source"].as_str().unwrap()).collect();
    assert_eq!(sources.iter().filter(|s| **s == "file").count(), 9);
    assert!(sources.iter().filter(|s| **s == "detected").count() >= 8, "{sources:?}");
    // without the option only the file's, and a file mocapseg wrote tells its detected ones apart
    let o = run(&["inspect".as_ref(), input.as_os_str(), "--json".as_ref()]);
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["events"].as_array().unwrap().iter().all(|e| e["source"] == "file"));
    let d = tmp("inspect");
    let out = d.join("events.c3d");
    run(&["convert".as_ref(), input.as_os_str(), "-o".as_ref(), out.as_os_str(), "--gait-events".as_ref()]);
    let o = run(&["inspect".as_ref(), out.as_os_str()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("(9 from the file, "), "{text}");
    assert!(
        text.lines().any(|l| l.contains("Left Foot Strike") && l.trim_end().ends_with("detected")),
        "{text}"
    );
    assert!(text.lines().any(|l| l.contains("Left Foot Strike") && l.trim_end().ends_with("file")), "{text}");
}

fn glb_json(path: &std::path::Path) -> Value {
    let glb = std::fs::read(path).unwrap();
    let len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    serde_json::from_slice(&glb[20..20 + len]).unwrap()
}

#[test]
fn detected_events_reach_the_annotation_gltf_markers_and_usd() {
    let d = tmp("outputs");
    let input = sample("c3dorg-s03_gait-pig.c3d");
    let o = run(&["segment".as_ref(), input.as_os_str(), "--json".as_ref(), "--gait-events".as_ref()]);
    let doc: Value = serde_json::from_slice(&o.stdout).unwrap();
    let events = doc["gait_events"].as_array().unwrap();
    assert!(events.len() >= 8, "{} gait events", events.len());
    for e in events {
        assert_eq!(e["source"], "detected");
        let frame = e["frame"].as_u64().unwrap() as f64;
        assert!((e["time"].as_f64().unwrap() - frame / 50.0).abs() < 1e-9);
    }
    let glb = d.join("events.glb");
    run(&["convert".as_ref(), input.as_os_str(), "-o".as_ref(), glb.as_os_str(), "--gait-events".as_ref()]);
    let g = glb_json(&glb);
    let extras = &g["animations"][0]["extras"];
    assert_eq!(extras["mocapseg"]["gait_events"].as_array().unwrap().len(), events.len());
    let detected: Vec<&String> =
        extras["markers"].as_object().unwrap().keys().filter(|k| k.ends_with("(detected)")).collect();
    assert_eq!(detected.len(), events.len(), "{detected:?}");
    assert!(extras["markers"].get("Left Foot Strike 1").is_some(), "the lab's events stay markers too");
    assert!(detected.iter().all(|k| extras["marker_kinds"][k.as_str()] == "event"));
    let usda = d.join("events.usda");
    run(&["convert".as_ref(), input.as_os_str(), "-o".as_ref(), usda.as_os_str(), "--gait-events".as_ref()]);
    let text = std::fs::read_to_string(&usda).unwrap();
    let origins = text.lines().find(|l| l.contains("string[] origins")).expect("the events' origins");
    assert_eq!(origins.matches("\"detected\"").count(), events.len());
    assert_eq!(origins.matches("\"parameters\"").count(), 9);
    assert!(text.contains("\\\"gait_events\\\":["), "the annotation in customLayerData");
    // without the option nothing is detected
    let o = run(&["segment".as_ref(), input.as_os_str(), "--json".as_ref()]);
    let doc: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(doc.get("gait_events").is_none());
}

#[test]
fn a_take_without_feet_says_so_and_writes_nothing() {
    let d = tmp("nofeet");
    // a skeleton whose joints name no foot: the walk with its joints renamed
    let mut take =
        mocapseg::read::open(&sample("pymo_AV_8Walk_Meredith_HVHA_Rep1.bvh"), &Default::default()).unwrap();
    for (i, j) in take.skeleton.as_mut().unwrap().joints.iter_mut().enumerate() {
        j.name = format!("J{i}");
    }
    let bvh = d.join("joints.bvh");
    mocapseg::write::write_any(&take, &bvh, &Default::default()).unwrap();
    let out = d.join("x.c3d");
    let o = bin()
        .args(["convert".as_ref(), bvh.as_os_str(), "-o".as_ref(), out.as_os_str(), "--gait-events".as_ref()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert_eq!(e.trim().lines().count(), 1, "one line: {e}");
    assert!(
        e.contains("--gait-events") && e.contains("joints.bvh") && e.contains("no joints named foot"),
        "{e}"
    );
    assert!(!out.exists(), "nothing written");
    // markers that name no foot: the tennis serve with its foot markers renamed
    let mut take =
        mocapseg::read::open(&sample("kt_optitrack_tennis_serve.c3d"), &Default::default()).unwrap();
    for (i, l) in take.markers.as_mut().unwrap().labels.iter_mut().enumerate() {
        *l = format!("P{}", i + 1);
    }
    let renamed = d.join("unnamed.c3d");
    mocapseg::write::write_any(&take, &renamed, &Default::default()).unwrap();
    let o = bin()
        .args(["segment".as_ref(), renamed.as_os_str(), "--json".as_ref(), "--gait-events".as_ref()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("unnamed.c3d") && e.contains("no feet") && e.contains("LHEE"), "{e}");
    assert!(o.stdout.is_empty(), "no annotation printed");
    // batch goes on with a warning: the file is converted without events
    let outdir = d.join("batch");
    let o = bin()
        .args([
            "batch".as_ref(),
            renamed.as_os_str(),
            "-o".as_ref(),
            outdir.as_os_str(),
            "--to".as_ref(),
            "c3d".as_ref(),
            "--gait-events".as_ref(),
            "--json".as_ref(),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let report = String::from_utf8_lossy(&o.stdout);
    assert!(report.contains("written without gait events"), "{report}");
}

#[test]
fn on_a_held_out_gait_take_the_events_fall_where_the_lab_put_them() {
    // c3d.org's Motion Analysis walk (60 Hz): 8 foot events set by the lab, not one of the takes
    // src/gait.rs's speeds were chosen on
    let Some(path) = shared_data::path("c3d/c3dorg-s00_motionanalysis_Walk1.c3d") else { return };
    let o = run(&["inspect".as_ref(), path.as_os_str(), "--json".as_ref()]);
    let info: Value = serde_json::from_slice(&o.stdout).unwrap();
    let rate = info["frame_rate"].as_f64().unwrap();
    let first = info["first_frame"].as_f64().unwrap();
    // the lab's codes (Motion Analysis writes them as the context, with an empty label): LHS/RHS a
    // strike, LTO/RTO an off
    let lab: Vec<(String, String, i64)> = info["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|e| {
            let l = format!("{}{}", e["context"].as_str()?, e["label"].as_str()?);
            let side = if l.starts_with('L') { "Left" } else { "Right" };
            let kind = if l.ends_with("HS") { "Foot Strike" } else { "Foot Off" };
            let frame = (e["time"].as_f64()? * rate - (first - 1.0)).round() as i64;
            Some((side.to_string(), kind.to_string(), frame))
        })
        .collect();
    assert_eq!(lab.len(), 8);
    let o = run(&["segment".as_ref(), path.as_os_str(), "--json".as_ref(), "--gait-events".as_ref()]);
    let doc: Value = serde_json::from_slice(&o.stdout).unwrap();
    let found: Vec<(String, String, i64)> = doc["gait_events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            (
                e["context"].as_str().unwrap().into(),
                e["label"].as_str().unwrap().into(),
                e["frame"].as_i64().unwrap(),
            )
        })
        .collect();
    let hit = lab
        .iter()
        .filter(|(s, k, f)| found.iter().any(|(s2, k2, g)| s == s2 && k == k2 && (g - f).abs() <= 2))
        .count();
    eprintln!("lab {lab:?}\nfound {found:?}");
    // no more events than the walk has, give or take the stances cut by the take's ends
    assert!(found.len() <= lab.len() + 3, "{} events found for the lab's {}", found.len(), lab.len());
    assert!(hit >= 7, "{hit} of the lab's 8 events within 2 frames of a detected one");
}

#[test]
fn a_skeletons_feet_take_turns() {
    // the shipped 1064-frame walk (BVH): its LeftFoot/RightFoot and toe joints give the events
    let input = sample("pymo_AV_8Walk_Meredith_HVHA_Rep1.bvh");
    let o = run(&["segment".as_ref(), input.as_os_str(), "--json".as_ref(), "--gait-events".as_ref()]);
    let doc: Value = serde_json::from_slice(&o.stdout).unwrap();
    let events = doc["gait_events"].as_array().unwrap();
    for side in ["Left", "Right"] {
        let kinds: Vec<&str> =
            events.iter().filter(|e| e["context"] == side).map(|e| e["label"].as_str().unwrap()).collect();
        assert!(kinds.len() >= 8, "{side}: {kinds:?}");
        // a foot strikes, leaves, strikes again: never two strikes without an off between them
        assert!(kinds.windows(2).all(|w| w[0] != w[1]), "{side}: {kinds:?}");
    }
}
