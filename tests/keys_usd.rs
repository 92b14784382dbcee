//! Sparse keys in USD (`convert IN -o OUT.usda --key-error D`) on real files of every input format (BVH,
//! C3D, TRC, ASF/AMC, FBX, glTF): the real binary writes the key-per-frame `.usda` and the sparse one, and
//! `scripts/check_usd_keys.py` reads both with usd-core. At every frame, every joint's world position
//! (UsdSkel's `ComputeJointWorldTransforms`, USD's own interpolation of the time samples) and every
//! marker's position (the Points prim's `points` and `ids` read at the frame) in the sparse file lies within
//! D of the dense file's, and so it does by the script's own reading (the authored samples only, its own
//! slerp, lerp, hold and forward kinematics). The visible markers are the dense file's at every frame; every
//! UsdValidation validator finds nothing; the sparse file has fewer time samples. The same check with a
//! bound below the error the keys reach must fail, so a silent checker cannot pass.

use std::path::Path;
use std::process::Command;

#[path = "support/cli.rs"]
mod cli_support;
#[path = "support/shared_data.rs"]
mod shared_data;
#[path = "support/tools.rs"]
mod tools;

/// Real files, at least one per input format, skeletons and markers, with gaps and without.
const FILES: &[&str] = &[
    "bvh/xia_angry_13_000.bvh",
    "bvh/cmu_131_01_bvh11.bvh",
    "c3d/cmu_85_02.c3d",
    "c3d/c3dorg-s03_gait-pig.c3d",
    "trc/osim_subject01_walk1.trc",
    "asfamc/hdm05_bd_squat1Reps_001_120.amc",
    "fbx/ufbx_maya_game_sausage_7500_binary_wiggle.fbx",
    "gltf/khronos_CesiumMan.glb",
];

use cli_support::convert_ok as convert;
use shared_data::required as data;

/// `check_usd_keys.py DENSE SPARSE --bound D --json`: (exit success, its JSON summary when it printed one,
/// everything it printed).
fn check(py: &Path, dense: &Path, sparse: &Path, bound: f64) -> (bool, Option<serde_json::Value>, String) {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/check_usd_keys.py");
    let o = Command::new(py)
        .arg(script)
        .arg(dense)
        .arg(sparse)
        .arg("--bound")
        .arg(bound.to_string())
        .arg("--json")
        .output()
        .expect("python runs");
    let text = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    let summary =
        String::from_utf8_lossy(&o.stdout).lines().last().and_then(|l| serde_json::from_str(l).ok());
    (o.status.success(), summary, text)
}

fn samples(v: &serde_json::Value) -> u64 {
    v.as_object().unwrap().values().map(|n| n.as_u64().unwrap()).sum()
}

fn holds(bound: f64, prefix: &str) {
    let Some(py) = tools::python() else { return };
    let dir = tools::temp_dir("keys_usd", prefix);
    let mut failed_on_purpose = false;
    for rel in FILES {
        let Some(input) = data(rel) else { continue };
        let stem = rel.replace('/', "_");
        let (dense, sparse) =
            (dir.join(format!("{stem}.dense.usda")), dir.join(format!("{stem}.sparse.usda")));
        convert(&input, &dense, &[]);
        convert(&input, &sparse, &["--key-error", &bound.to_string()]);
        let (ok, summary, text) = check(&py, &dense, &sparse, bound);
        println!("{rel}: {}", text.trim_end());
        assert!(ok, "{rel}: {text}");
        let summary = summary.expect("a JSON summary");
        let worst = &summary["worst"];
        let (usd, own) = (worst["usd"].as_f64().unwrap(), worst["own"].as_f64().unwrap());
        assert!(usd <= bound && own <= bound, "{rel}: worst {usd} (usd-core), {own} (own) over {bound}");
        if let Some(e) = worst.get("dense own vs usd").and_then(|v| v.as_f64()) {
            assert!(e < 1e-5, "{rel}: the script's own FK is {e} m from UsdSkel's on the dense file");
        }
        let (d, s) = (samples(&summary["dense_samples"]), samples(&summary["sparse_samples"]));
        if bound >= 0.005 {
            assert!(s < d, "{rel}: {s} time samples, the dense file has {d}");
        } else {
            assert!(s <= d, "{rel}: {s} time samples, the dense file has {d}");
        }
        // the same check with a bound below what the keys reach must fail
        if usd.max(own) > 1e-6 {
            let (ok, _, text) = check(&py, &dense, &sparse, usd.max(own) / 2.0);
            assert!(
                !ok && text.contains("worst position error"),
                "{rel}: the checker passed a tighter bound"
            );
            failed_on_purpose = true;
        }
    }
    assert!(failed_on_purpose || FILES.iter().all(|r| data(r).is_none()), "no file reached any error");
    tools::remove_unless_kept(&dir);
}

#[test]
fn usd_world_positions_stay_within_1_mm_at_every_frame() {
    holds(0.001, "1mm");
}

#[test]
fn usd_world_positions_stay_within_5_mm_at_every_frame_with_fewer_samples() {
    holds(0.005, "5mm");
}
