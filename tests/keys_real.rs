//! Sparse keys (`convert --key-error D`) on real files of every input format (BVH, C3D, TRC, ASF/AMC, FBX,
//! glTF): the real binary writes the key-per-frame export and the sparse one; the `gltf` crate reads both
//! back, and our own forward kinematics (tests/support/gltf_read.rs: the spec's LINEAR lerp and slerp, STEP,
//! node TRS, the scene's hierarchy) poses every node at every source frame's time. Every node's world
//! position (joints, end sites, markers) in the sparse file stays within D of the dense file's, and the
//! sparse file keeps fewer keys, all at source frames. The Khronos glTF-Validator finds no error and no
//! warning in the sparse files.

use std::path::{Path, PathBuf};
use std::process::Command;

#[path = "support/cli.rs"]
mod cli_support;
#[path = "support/gltf_read.rs"]
mod gltf_read;
#[path = "support/shared_data.rs"]
mod shared_data;
#[path = "support/tools.rs"]
mod tools;

use gltf_read::{Loaded, load_glb, load_gltf, origin, pose, read_animation, static_trs, world};

/// Real files, at least one per input format, long and short, skeletons and markers.
const FILES: &[&str] = &[
    "bvh/cmu_01_01_mb.bvh",
    "bvh/xia_angry_13_000.bvh",
    "bvh/cmu_131_01_bvh11.bvh",
    "c3d/cmu_85_02.c3d",
    "c3d/c3dorg-s03_gait-pig.c3d",
    "trc/osim_subject01_walk1.trc",
    "asfamc/cmu_01_01.amc",
    "fbx/cmu_01_01_isaacgym_blender.fbx",
    "fbx/ufbx_maya_game_sausage_7500_binary_wiggle.fbx",
    "gltf/khronos_CesiumMan.glb",
    "gltf/khronos_Fox_bevy.glb",
];

use cli_support::convert_ok as convert;
use shared_data::required as data;

fn load(path: &Path) -> Loaded {
    if path.extension().is_some_and(|e| e == "gltf") {
        load_gltf(path)
    } else {
        load_glb(&std::fs::read(path).unwrap())
    }
}

/// (worst world distance over every node and every dense key time, dense keys, sparse keys).
fn compare(dense: &Path, sparse: &Path) -> (f64, usize, usize) {
    let (d, s) = (load(dense), load(sparse));
    let (dc, sc) = (read_animation(&d, 0), read_animation(&s, 0));
    let (ds, ss) = (static_trs(&d), static_trs(&s));
    assert_eq!(ds.len(), ss.len(), "{}: the same nodes", sparse.display());
    let times = dc[0].times.clone();
    assert!(dc.iter().all(|c| c.times == times), "the dense export keys every channel at every frame");
    for c in &sc {
        assert!(
            c.times.iter().all(|t| times.binary_search_by(|x| x.total_cmp(t)).is_ok()),
            "{}: a sparse key off the source frames",
            sparse.display()
        );
        assert_eq!((c.times.first(), c.times.last()), (times.first(), times.last()), "keys span the take");
    }
    let mut worst = 0.0f64;
    for &t in &times {
        let (wd, ws) = (world(&d, &pose(&ds, &dc, f64::from(t))), world(&s, &pose(&ss, &sc, f64::from(t))));
        for (a, b) in wd.iter().zip(&ws) {
            if let (Some(a), Some(b)) = (a, b) {
                worst = worst.max((origin(a) - origin(b)).norm());
            }
        }
    }
    let keys = |c: &[gltf_read::Sampled]| c.iter().map(|c| c.times.len()).sum::<usize>();
    (worst, keys(&dc), keys(&sc))
}

/// The sparse files of every real file, at `bound`, as .glb (and the first also as .gltf).
fn sparse_files(prefix: &str, bound: f64) -> Vec<(String, PathBuf, PathBuf)> {
    let dir = tools::temp_dir("keys_real", prefix);
    let mut out = Vec::new();
    for (i, rel) in FILES.iter().enumerate() {
        let Some(input) = data(rel) else { continue };
        let stem = rel.replace('/', "_");
        let dense = dir.join(format!("{stem}.dense.glb"));
        convert(&input, &dense, &[]);
        let ext = if i == 0 { "gltf" } else { "glb" };
        let sparse = dir.join(format!("{stem}.sparse.{ext}"));
        convert(&input, &sparse, &["--key-error", &bound.to_string()]);
        out.push((rel.to_string(), dense, sparse));
    }
    out
}

fn holds(bound: f64, prefix: &str) -> Vec<PathBuf> {
    let mut written = Vec::new();
    for (rel, dense, sparse) in sparse_files(prefix, bound) {
        let (worst, dense_keys, sparse_keys) = compare(&dense, &sparse);
        println!(
            "{rel}: {sparse_keys} of {dense_keys} keys, worst {:.4} mm (bound {} mm)",
            worst * 1e3,
            bound * 1e3
        );
        assert!(worst <= bound, "{rel}: a world position {worst} m from the dense export, over {bound}");
        assert!(sparse_keys < dense_keys, "{rel}: {sparse_keys} keys, the dense export has {dense_keys}");
        written.push(sparse);
    }
    written
}

#[test]
fn every_world_position_stays_within_1_mm_at_every_frame() {
    holds(0.001, "1mm");
}

#[test]
fn every_world_position_stays_within_5_mm_at_every_frame_and_validates() {
    let files = holds(0.005, "5mm");
    tools::khronos_validator_finds_nothing(&files);
}

/// `segment --key-error D --json` gives every body the keys the GLB holds on the channels that move it
/// (read back by the `gltf` crate): a joint's body its rotation channel's key count and times, its
/// translation body its translation's, a marker body the sum over its markers' translation channels; the
/// worst error each body reports is within D; and `convert --episodes --key-error D` carries the same
/// keys in its annotation.
#[test]
fn segment_json_gives_each_body_the_keys_the_file_holds() {
    let dir = tools::temp_dir("keys_real", "segment");
    let d = 0.002;
    for rel in ["bvh/xia_angry_13_000.bvh", "c3d/c3dorg-s03_gait-pig.c3d"] {
        let Some(input) = data(rel) else { continue };
        let o = Command::new(env!("CARGO_BIN_EXE_mocapseg"))
            .arg("segment")
            .arg(&input)
            .args(["--json", "--key-error", &d.to_string()])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let glb = dir.join(format!("{}.glb", rel.replace('/', "_")));
        convert(&input, &glb, &["--key-error", &d.to_string(), "--episodes"]);
        let loaded = load(&glb);
        let channels = read_animation(&loaded, 0);
        let names: Vec<String> = loaded.doc.nodes().map(|n| n.name().unwrap_or("").to_string()).collect();
        let keys_of = |node: &str, property: gltf::animation::Property| -> Option<&gltf_read::Sampled> {
            channels.iter().find(|c| names[c.node] == node && c.property == property)
        };
        let mut checked = 0;
        for body in doc["bodies"].as_array().unwrap() {
            let name = body["name"].as_str().unwrap();
            let keys = &body["keys"];
            assert!(keys.is_object(), "{rel}: body {name} has no keys");
            let (count, frames) =
                (keys["keys"].as_u64().unwrap() as usize, keys["frames"].as_array().unwrap());
            assert!(keys["error"].as_f64().unwrap() <= d, "{rel}: {name}: {}", keys["error"]);
            let frame = body["frame"].as_str().unwrap_or("");
            use gltf::animation::Property::{Rotation, Translation};
            let want = if frame == "skeleton" {
                keys_of(name, Rotation).map(|c| c.times.len())
            } else if frame == "world" && rel.ends_with(".bvh") {
                keys_of(name.strip_suffix(" translation").unwrap(), Translation).map(|c| c.times.len())
            } else if frame != "world" {
                let markers = body["markers"].as_array().unwrap();
                Some(
                    markers
                        .iter()
                        .map(|m| keys_of(m.as_str().unwrap(), Translation).map_or(2, |c| c.times.len()))
                        .sum(),
                )
            } else {
                None // a marker body's translation: its markers' keys, checked on the body itself
            };
            if let Some(want) = want {
                assert_eq!(count, want, "{rel}: body {name}: {count} keys, the file holds {want}");
                checked += 1;
            }
            assert!(!frames.is_empty() && frames.len() <= count, "{rel}: {name}: {} frames", frames.len());
        }
        assert!(checked > 3, "{rel}: only {checked} bodies checked");
        // the export's annotation carries the same keys as segment's (same defaults, plus episodes)
        let json = loaded.doc.animations().next().unwrap().extras().as_ref().map(|r| r.get().to_string());
        let extras: serde_json::Value = serde_json::from_str(&json.expect("extras")).unwrap();
        let exported = extras["mocapseg"]["bodies"].as_array().unwrap();
        for (a, b) in doc["bodies"].as_array().unwrap().iter().zip(exported) {
            assert_eq!(a["keys"], b["keys"], "{rel}: {}", a["name"]);
        }
    }
}
