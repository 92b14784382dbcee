//! Stroke primitives and whole-body cycles on a real walk, with the CLI's defaults (`segment --episodes
//! --json` on `samples/pymo_AV_8Walk_Meredith_HVHA_Rep1.bvh`), against what the file itself says: the
//! hip's flexion channel, read here from the BVH text, independently of the library.

use serde_json::Value;

#[path = "support/cli.rs"]
mod cli_support;
use cli_support::{bin, root, run, stderr};

const WALK: &str = "samples/pymo_AV_8Walk_Meredith_HVHA_Rep1.bvh";

fn segment(path: &str) -> Value {
    let out = run(bin().args(["segment", path, "--episodes", "--json"]).current_dir(root()));
    assert!(out.status.success(), "{}", stderr(&out));
    serde_json::from_slice(&out.stdout).expect("JSON")
}

/// One rotation channel of one joint, per frame (degrees), parsed from the BVH text.
fn channel(path: &str, joint: &str, name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(root().join(path)).expect("read");
    let (head, motion) = text.split_once("MOTION").expect("MOTION");
    let mut current = String::new();
    let mut column = None;
    let mut count = 0usize;
    let mut tokens = head.split_whitespace();
    while let Some(t) = tokens.next() {
        match t {
            "ROOT" | "JOINT" => current = tokens.next().unwrap_or_default().to_string(),
            "CHANNELS" => {
                let n: usize = tokens.next().and_then(|x| x.parse().ok()).expect("channel count");
                for _ in 0..n {
                    let c = tokens.next().expect("channel");
                    if current == joint && c == name {
                        column = Some(count);
                    }
                    count += 1;
                }
            }
            _ => {}
        }
    }
    let column = column.expect("the channel exists");
    motion
        .lines()
        .skip(3)
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split_whitespace().nth(column).and_then(|x| x.parse().ok()).expect("number"))
        .collect()
}

/// Reversals of a signal by more than `delta` (a zig-zag with hysteresis), counted.
fn reversals(x: &[f64], delta: f64) -> usize {
    let (mut ext, mut dir, mut n) = (x[0], 0i8, 0usize);
    for &v in &x[1..] {
        match dir {
            0 if (v - x[0]).abs() >= delta => {
                dir = if v > x[0] { 1 } else { -1 };
                ext = v;
            }
            1 if v >= ext => ext = v,
            -1 if v <= ext => ext = v,
            1 if ext - v >= delta => {
                n += 1;
                dir = -1;
                ext = v;
            }
            -1 if v - ext >= delta => {
                n += 1;
                dir = 1;
                ext = v;
            }
            _ => {}
        }
    }
    n
}

fn body<'a>(doc: &'a Value, name: &str) -> &'a Value {
    doc["bodies"].as_array().expect("bodies").iter().find(|b| b["name"] == name).expect("body")
}

/// The body's primitive occurrences: runs of adjacent segments with one symbol.
fn runs(b: &Value) -> Vec<(u64, u64, u64)> {
    let mut out: Vec<(u64, u64, u64)> = Vec::new();
    for g in b["segments"].as_array().expect("segments") {
        let (s, e, sym) =
            (g["start"].as_u64().unwrap(), g["end"].as_u64().unwrap(), g["symbol"].as_u64().unwrap());
        match out.last_mut() {
            Some(r) if r.2 == sym => r.1 = e,
            _ => out.push((s, e, sym)),
        }
    }
    out
}

#[test]
fn a_hip_swings_forward_and_back_once_per_reversal_of_its_flexion() {
    let doc = segment(WALK);
    assert_eq!(doc["settings"]["primitives"], "strokes");
    for name in ["LeftUpLeg", "RightUpLeg"] {
        let b = body(&doc, name);
        let r = runs(b);
        // two directions, alternating
        let kinds: std::collections::BTreeSet<u64> = r.iter().map(|x| x.2).collect();
        assert_eq!(kinds.len(), 2, "{name}: {r:?}");
        assert!(r.windows(2).all(|w| w[0].2 != w[1].2));
        // as many strokes as the flexion channel (X rotation) has reversals of more than 10°, ±1
        let flexion = channel(WALK, name, "Xrotation");
        let expected = reversals(&flexion, 10.0) + 1;
        assert!(r.len().abs_diff(expected) <= 1, "{name}: {} strokes, {expected} in the file", r.len());
        // the labels are words without tempo, and name the sagittal swing
        let labels: std::collections::BTreeSet<&str> =
            b["segments"].as_array().unwrap().iter().map(|g| g["label"].as_str().unwrap()).collect();
        assert_eq!(
            labels,
            [format!("{name} swings back"), format!("{name} swings forward")]
                .iter()
                .map(String::as_str)
                .collect(),
            "{name}"
        );
    }
}

#[test]
fn whole_body_episodes_are_cycles_that_repeat() {
    let doc = segment(WALK);
    let wb = &doc["whole_body"];
    let eps = wb["episodes"].as_array().expect("episodes");
    let rate = doc["frame_rate"].as_f64().unwrap();
    assert!(eps.len() >= 8, "{} episodes in 8 strides", eps.len());
    // contiguous, covering the take, at least 0.25 s unless an activity is shorter
    let frames = doc["frames"].as_u64().unwrap();
    assert_eq!(eps[0]["start"], 0);
    assert_eq!(eps.last().unwrap()["end"].as_u64(), Some(frames));
    assert!(eps.windows(2).all(|w| w[0]["end"] == w[1]["start"]));
    // one stride or one step each: between 0.25 and 2 s (median)
    let mut secs: Vec<f64> =
        eps.iter().map(|e| e["end_time"].as_f64().unwrap() - e["start_time"].as_f64().unwrap()).collect();
    secs.sort_by(f64::total_cmp);
    let median = secs[secs.len() / 2];
    assert!((0.25..2.0).contains(&median), "median {median} s at {rate} Hz");
    // the repeats share ids: most episodes are in an id that recurs
    let mut count = std::collections::BTreeMap::new();
    for e in eps {
        *count.entry(e["id"].as_u64().unwrap()).or_insert(0) += 1;
    }
    let repeated = eps.iter().filter(|e| count[&e["id"].as_u64().unwrap()] > 1).count();
    assert!(2 * repeated >= eps.len(), "{repeated} of {} in a repeated id: {count:?}", eps.len());
    // ids in order of first appearance
    let mut seen = Vec::new();
    for e in eps {
        let id = e["id"].as_u64().unwrap();
        if !seen.contains(&id) {
            assert_eq!(id, seen.len() as u64);
            seen.push(id);
        }
    }
    // every activity lists episodes that exist and overlap it
    for a in wb["activities"].as_array().expect("activities") {
        for id in a["episodes"].as_array().unwrap() {
            assert!(eps.iter().any(|e| e["id"] == *id
                && e["start"].as_u64() < a["end"].as_u64()
                && e["end"].as_u64() > a["start"].as_u64()));
        }
    }
}
