//! Contacts on real takes, with the defaults (`segment --json`), against what the files themselves say:
//! the foot strike and foot off events a gait lab put in the C3D (on a take held out of the contacts'
//! tuning), and on a BVH walk, feet that take turns while the hips and hands never touch the floor.

use std::path::{Path, PathBuf};

#[path = "support/cli.rs"]
mod cli_support;
use cli_support::{bin, run, sample, stderr};

fn shared(rel: &str) -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data").join(rel);
    if p.exists() {
        Some(p)
    } else {
        assert!(std::env::var_os("CI").is_none(), "CI must have {}", p.display());
        eprintln!("skipping: {} is absent", p.display());
        None
    }
}

fn segment(path: &Path) -> serde_json::Value {
    let out = run(bin().arg("segment").arg(path).arg("--json"));
    assert!(out.status.success(), "{}: {}", path.display(), stderr(&out));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn inspect(path: &Path) -> serde_json::Value {
    let out = run(bin().arg("inspect").arg(path).arg("--json"));
    assert!(out.status.success(), "{}: {}", path.display(), stderr(&out));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Every start and end of the contacts of the bodies holding one of `markers`, inside the take.
fn contact_ends(doc: &serde_json::Value, markers: &[&str]) -> Vec<i64> {
    let frames = doc["frames"].as_i64().unwrap();
    let mut ends = Vec::new();
    for b in doc["bodies"].as_array().unwrap() {
        let holds = b["markers"].as_array().unwrap().iter().any(|m| markers.contains(&m.as_str().unwrap()));
        if !holds {
            continue;
        }
        for c in b["contacts"].as_array().into_iter().flatten() {
            let (s, e) = (c["start"].as_i64().unwrap(), c["end"].as_i64().unwrap());
            assert!(s < e, "an empty contact {c}");
            ends.extend([s, e].into_iter().filter(|&f| f > 0 && f < frames));
        }
    }
    ends.sort_unstable();
    ends.dedup();
    ends
}

#[test]
fn foot_events_of_a_held_out_gait_take_fall_at_the_ends_of_its_foot_contacts() {
    // c3d.org's Motion Analysis walk: 8 foot events set by the lab, not one of the takes the contacts'
    // speed was chosen on (see src/understand/contacts.rs).
    let Some(path) = shared("c3d/c3dorg-s00_motionanalysis_Walk1.c3d") else { return };
    let info = inspect(&path);
    let doc = segment(&path);
    let (rate, first) = (info["frame_rate"].as_f64().unwrap(), info["first_frame"].as_f64().unwrap());
    let labels: Vec<&str> = info["markers"].as_array().unwrap().iter().map(|m| m.as_str().unwrap()).collect();
    let mut total = (0, 0);
    for side in ["Left", "Right"] {
        // "Left" / "Foot Strike", or as this file writes them, "LHS" / "LTO" in the context
        let s = &side[..1];
        let events: Vec<i64> = info["events"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|e| {
                let (c, l) = (e["context"].as_str().unwrap(), e["label"].as_str().unwrap());
                (c == side && l.starts_with("Foot"))
                    || [format!("{s}HS"), format!("{s}TO")].iter().any(|k| k == c)
            })
            .map(|e| (e["time"].as_f64().unwrap() * rate - (first - 1.0)).round() as i64)
            .collect();
        assert!(events.len() >= 3, "{side}: {} foot events", events.len());
        let feet: Vec<&str> =
            labels.iter().copied().filter(|l| *l == format!("{s}HEE") || *l == format!("{s}TOE")).collect();
        assert!(!feet.is_empty(), "{side}: no heel or toe marker in {labels:?}");
        let ends = contact_ends(&doc, &feet);
        let hit = events.iter().filter(|&&e| ends.iter().any(|&k| (k - e).abs() <= 2)).count();
        // as many contact ends as events, give or take the take's first and last stance
        assert!(
            ends.len() <= events.len() + 2,
            "{side}: {} contact ends for {} events: {ends:?}",
            ends.len(),
            events.len()
        );
        total.0 += hit;
        total.1 += events.len();
        eprintln!("{side}: events {events:?}, contact ends {ends:?}");
    }
    // 8 of 8 when measured; a contact end within 2 frames of at least 7 of them
    assert!(total.0 + 1 >= total.1, "{} of {} foot events at a contact end", total.0, total.1);
}

#[test]
fn a_bvh_walk_plants_each_foot_in_turn_and_nothing_above_the_legs_touches() {
    let path = sample("pymo_AV_8Walk_Meredith_HVHA_Rep1.bvh");
    let doc = segment(&path);
    let contacts = |name: &str| -> Vec<(i64, i64)> {
        let b = doc["bodies"].as_array().unwrap().iter().find(|b| b["name"] == name);
        let b = b.unwrap_or_else(|| panic!("no body {name}"));
        b["contacts"]
            .as_array()
            .into_iter()
            .flatten()
            .map(|c| (c["start"].as_i64().unwrap(), c["end"].as_i64().unwrap()))
            .collect()
    };
    let (left, right) = (contacts("LeftFoot"), contacts("RightFoot"));
    // 1064 frames of walking at 120 Hz: about four strides, so several stances a foot
    assert!(left.len() >= 6 && right.len() >= 6, "left {left:?}, right {right:?}");
    // the feet take turns: between two stances of one foot, the other foot has a stance of its own
    for w in left.windows(2) {
        let (a, b) = (w[0].1, w[1].0);
        assert!(
            right.iter().any(|&(s, e)| s < b && e > a),
            "no right stance between left ones ending {a} and starting {b}"
        );
    }
    // a stance is a stance, not a step: 0.1 to 1.5 s (ends of the take excepted)
    let frames = doc["frames"].as_i64().unwrap();
    let rate = doc["frame_rate"].as_f64().unwrap();
    for &(s, e) in left.iter().chain(&right).filter(|&&(s, e)| s > 0 && e < frames) {
        let secs = (e - s) as f64 / rate;
        assert!((0.1..1.5).contains(&secs), "a stance of {secs:.2} s at {s}..{e}");
    }
    for b in doc["bodies"].as_array().unwrap() {
        let name = b["name"].as_str().unwrap();
        let low = name.contains("Leg") || name.contains("Foot") || name.contains("Toe");
        if !low {
            assert!(
                b["contacts"].as_array().is_none_or(|c| c.is_empty()),
                "{name} touches the floor: {}",
                b["contacts"]
            );
        }
    }
}

#[test]
fn a_seated_pelvis_and_resting_hands_are_not_floor_contacts() {
    // Mixamo's sit-to-stand: seated, the hips and hands are still for a second and more, 0.45 m up
    let Some(path) = shared("bvh/mixamo_mia_sitToStand.bvh") else { return };
    let doc = segment(&path);
    let mut feet = 0;
    for b in doc["bodies"].as_array().unwrap() {
        let name = b["name"].as_str().unwrap();
        let n = b["contacts"].as_array().map_or(0, Vec::len);
        if name.contains("Foot") || name.contains("Toe") {
            feet += n;
        } else if !name.contains("Leg") {
            assert_eq!(n, 0, "{name} touches the floor: {}", b["contacts"]);
        }
    }
    assert!(feet >= 2, "the feet never touch the floor");
}
