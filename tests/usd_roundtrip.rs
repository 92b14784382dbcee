//! USD round trip against Pixar's usd-core: synthetic takes (the readers are written elsewhere) are written
//! as `.usda` with the expected positions from the Take's own forward kinematics beside them, then
//! `scripts/check_usd.py` opens each with usd-core, runs every registered validator, recomputes world
//! joint transforms with UsdSkel and compares points/ids per time. The checker must also fail on a
//! wrong expectation and on a broken file, so a silent oracle cannot pass.

#[path = "support/positions.rs"]
mod positions;
#[path = "support/synthetic.rs"]
mod synthetic;
#[path = "support/tools.rs"]
mod tools;

use std::path::{Path, PathBuf};
use std::process::Command;

use mocapseg::Take;
use mocapseg::take::{Format, Joint, Markers, Skeleton, Source};
use mocapseg::write::usd::{self, UsdOptions};
use nalgebra::{UnitQuaternion, Vector3};
use synthetic::joint;

fn source(name: &str, format: Format) -> Source {
    Source {
        unit: "cm".into(),
        metres_per_unit: 0.01,
        software: Some("synthetic \"quoted\"\nline".into()),
        ..synthetic::source(format, name, 120.0)
    }
}

fn empty_take(name: &str, frames: usize, rate: f64) -> Take {
    Take { frame_rate: rate, ..synthetic::empty_take(source(name, Format::Bvh), frames) }
}

/// Animates every joint: a different rotation on each joint at each frame, the root and one non-root
/// joint translating.
fn animate(joints: Vec<Joint>, frames: usize) -> Skeleton {
    synthetic::skeleton(joints, frames, |f, j, joint| {
        let t = f as f64 * 0.05;
        let k = j as f64 + 1.0;
        let mut offset = joint.offset;
        if j == 0 {
            offset += Vector3::new(0.8 * t.sin(), 0.05 * (3.0 * t).cos(), 0.3 * t);
        } else if j % 3 == 2 {
            offset += Vector3::new(0.02 * (t * k).sin(), 0.01 * t, -0.015 * (t + k).cos());
        }
        let rotation = UnitQuaternion::from_euler_angles(
            0.7 * (t + 0.3 * k).sin() + 0.1 * k,
            1.1 * (0.7 * t * k).cos(),
            -0.9 * (1.3 * t + k).sin(),
        );
        (offset, rotation)
    })
}

/// Names that must be made into unique, valid path elements.
fn awkward_skeleton(frames: usize) -> Skeleton {
    let joints = vec![
        joint("mixamorig:Hips", None, [0.0, 0.95, 0.0], &[]),
        joint("Spine", Some(0), [0.0, 0.1, 0.01], &[]),
        joint("Spine", Some(0), [0.0, 0.12, -0.02], &[("Spine", [0.0, 0.1, 0.0])]),
        joint("Left Arm", Some(1), [0.15, 0.2, 0.0], &[]),
        joint("Schädel 頭", Some(1), [0.0, 0.25, 0.0], &[("Kopf_end", [0.0, 0.12, 0.0])]),
        joint("1st finger", Some(3), [0.25, 0.0, 0.0], &[]),
        joint(
            "mixamorig:Hand.L",
            Some(5),
            [0.05, 0.0, 0.01],
            &[("tip", [0.03, 0.0, 0.0]), ("tip", [0.0, 0.03, 0.0])],
        ),
        joint("", Some(0), [-0.1, -0.05, 0.0], &[]),
        joint("Left Arm", Some(3), [0.0, -0.2, 0.0], &[]),
    ];
    animate(joints, frames)
}

/// Markers with gaps at the start, in the middle and at the end, a never-valid marker, and a NaN
/// position marked valid (treated as a gap).
fn markers(frames: usize, count: usize) -> Markers {
    let labels = (0..count).map(|k| if k == 1 { "A22:LASI \"x\"".into() } else { format!("M{k}") }).collect();
    let markers = synthetic::markers(labels, frames, |f, k| {
        let gap = match k % 5 {
            0 => f < 3,
            1 => (frames / 3..frames / 3 + 4).contains(&f),
            2 => f + 2 >= frames,
            3 => true,
            _ => false,
        };
        let t = f as f32 * 0.02 + k as f32;
        let p = [0.5 * t.sin() + k as f32 * 0.01, 1.0 + 0.2 * t.cos(), -0.3 * t + 1234.5];
        if gap {
            None
        } else if k == 4 && f == frames / 2 {
            Some(([f32::NAN, 0.0, 0.0], 0.0))
        } else {
            Some((p, 0.5))
        }
    });
    Markers {
        descriptions: (0..count).map(|k| if k == 2 { "left\tknee".into() } else { String::new() }).collect(),
        ..markers
    }
}

struct Case {
    name: &'static str,
    take: Take,
    options: UsdOptions,
}

fn cases() -> Vec<Case> {
    let mut out = Vec::new();

    let mut both = empty_take("walk: mixed (1).bvh", 60, 120.0);
    both.skeleton = Some(awkward_skeleton(60));
    both.markers = Some(markers(60, 11));
    both.events.push(mocapseg::take::Event {
        label: "Foot Strike".into(),
        context: "Left".into(),
        time: 0.25,
        description: String::new(),
        origin: "parameters".into(),
    });
    out.push(Case { name: "both", take: both, options: UsdOptions::default() });

    let mut no_sites = empty_take("no_sites.bvh", 25, 30.0);
    no_sites.skeleton = Some(awkward_skeleton(25));
    out.push(Case {
        name: "no_sites",
        take: no_sites,
        options: UsdOptions { end_sites: false, ..Default::default() },
    });

    let mut c3d = empty_take("gait.c3d", 40, 100.0);
    c3d.source = source("gait.c3d", Format::C3d);
    c3d.first_frame = 63;
    c3d.markers = Some(markers(40, 17));
    out.push(Case { name: "markers", take: c3d, options: UsdOptions::default() });

    let mut zero_markers = empty_take("theia.c3d", 12, 85.0);
    zero_markers.markers = Some(markers(12, 0));
    out.push(Case { name: "zero_markers", take: zero_markers, options: UsdOptions::default() });

    let mut one = empty_take("one.bvh", 1, 24.0);
    one.skeleton = Some(awkward_skeleton(1));
    one.markers = Some(markers(1, 6));
    out.push(Case { name: "one_frame", take: one, options: UsdOptions::default() });

    let mut none = empty_take("0frames.bvh", 0, 30.0);
    none.skeleton = Some(awkward_skeleton(0));
    none.markers = Some(markers(0, 3));
    out.push(Case { name: "zero_frames", take: none, options: UsdOptions::default() });

    // Sizes the real files reach: 78 joints in one long chain plus branches, 171 markers mostly gaps.
    let mut big = empty_take("big.bvh", 30, 1000.0);
    let joints: Vec<Joint> = (0..78)
        .map(|j| {
            let parent = if j == 0 { None } else { Some(if j % 4 == 0 { j / 2 } else { j - 1 }) };
            joint(&format!("mixamorig:J{}", j % 40), parent, [0.01, 0.02, -0.005 * (j % 3) as f64], &[])
        })
        .collect();
    big.skeleton = Some(animate(joints, 30));
    let mut many = markers(30, 171);
    for f in 0..30 {
        for k in 20..171 {
            let i = many.index(f, k);
            many.float_mut().residuals[i] = -1.0;
            many.float_mut().positions[i] = [f32::NAN; 3];
        }
    }
    big.markers = Some(many);
    out.push(Case { name: "big", take: big, options: UsdOptions::default() });
    out
}

/// Runs the checker; returns (success, stdout).
fn check(py: &Path, pairs: &[(PathBuf, PathBuf)]) -> (bool, String) {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/check_usd.py");
    let mut cmd = Command::new(py);
    cmd.arg(script);
    for (usda, json) in pairs {
        cmd.arg(usda).arg("--expect-json").arg(json);
    }
    let out = cmd.output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    (out.status.success(), text)
}

fn write_case(dir: &Path, case: &Case) -> (PathBuf, PathBuf) {
    let usda = dir.join(format!("{}.usda", case.name));
    let json = dir.join(format!("{}.json", case.name));
    usd::write(&case.take, &usda, &case.options).unwrap();
    let expected = positions::expected_json(&case.take, case.options.end_sites);
    std::fs::write(&json, expected.to_string()).unwrap();
    (usda, json)
}

#[test]
fn usd_core_validates_and_round_trips_every_case() {
    let Some(py) = tools::python() else { return };
    let dir = tools::temp_dir("usd", "roundtrip");
    let pairs: Vec<(PathBuf, PathBuf)> = cases().iter().map(|c| write_case(&dir, c)).collect();
    let (ok, text) = check(&py, &pairs);
    println!("{text}");
    assert!(ok, "check_usd.py failed:\n{text}");
    let summary = text.lines().rev().find(|l| l.contains(" files, ")).unwrap_or_default();
    assert!(summary.starts_with(&format!("{} files, 0 errors, 0 warnings", pairs.len())), "{summary}");
    // The worst joint error is printed; it must be a real comparison, not an empty one.
    assert!(summary.contains("worst joint error"), "{summary}");
    tools::remove_unless_kept(&dir);
}

#[test]
fn checker_fails_on_a_wrong_expectation_or_a_broken_file() {
    let Some(py) = tools::python() else { return };
    let dir = tools::temp_dir("usd", "negative");
    let all = cases();
    let case = all.iter().find(|c| c.name == "both").unwrap();
    let (usda, json) = write_case(&dir, case);

    // 1. One joint of one frame 0.1 mm away from where the Take puts it.
    let mut expected = positions::expected_json(&case.take, true);
    let x = expected["joints"][17][5][0].as_f64().unwrap();
    expected["joints"][17][5][0] = (x + 1e-4).into();
    let wrong = dir.join("wrong_joint.json");
    std::fs::write(&wrong, expected.to_string()).unwrap();
    let (ok, text) = check(&py, &[(usda.clone(), wrong)]);
    assert!(!ok && text.contains("joint position error"), "{text}");

    // 2. A marker that the Take has at a frame, expected as a gap.
    let mut expected = positions::expected_json(&case.take, true);
    expected["markers"][10][4] = serde_json::Value::Null;
    let wrong = dir.join("wrong_marker.json");
    std::fs::write(&wrong, expected.to_string()).unwrap();
    let (ok, text) = check(&py, &[(usda.clone(), wrong)]);
    assert!(!ok && text.contains("ids"), "{text}");

    // 3. A translations sample one joint short.
    let original = std::fs::read_to_string(&usda).unwrap();
    let sample = original.lines().find(|l| l.trim_start().starts_with("5: [(") && l.matches('(').count() > 4);
    let sample = sample.unwrap().to_string();
    let cut = sample.rfind(", (").unwrap();
    let broken_text = original.replacen(&sample, &format!("{}],", &sample[..cut]), 1);
    assert_ne!(broken_text, original);
    let broken = dir.join("broken.usda");
    std::fs::write(&broken, broken_text).unwrap();
    let (ok, text) = check(&py, &[(broken, json)]);
    assert!(!ok && text.contains("12 values for 13 joints"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}
