//! The Theia3D C3D file's ROTATION group read as a skeleton, against ezc3d's reading of the same 4×4
//! matrices (`scripts/c3d_rotations_oracle.py`): after forward kinematics through the skeleton we build,
//! every segment's world rotation and position, mapped back to the lab's axes and unit, at every frame where
//! it is tracked (its ancestors tracked or not). Also: the untracked frames are where ezc3d has NaN, the hierarchy
//! follows Theia3D's names, and the file converts to a GLB with an animation.

#[path = "support/tools.rs"]
mod tools;

use std::path::Path;

use mocapseg::read::ReadOptions;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

#[test]
fn theia_rotations_agree_with_ezc3d() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/c3d/kt_theia_C3DRotationExample.c3d");
    if !path.is_file() {
        eprintln!("skipping: {} is absent", path.display());
        return;
    }
    let Some(py) = tools::python() else { return };
    let take = mocapseg::read::open(&path, &ReadOptions::default()).unwrap();
    let out = tools::run_script(&py, "c3d_rotations_oracle.py", &path);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let o: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let sk = take.skeleton.as_ref().expect("a skeleton from the ROTATION group");
    let labels: Vec<String> =
        o["labels"].as_array().unwrap().iter().map(|v| v.as_str().unwrap().to_string()).collect();
    assert_eq!(sk.joints.len(), labels.len());
    assert_eq!(take.frames, o["frames"].as_u64().unwrap() as usize);
    assert_eq!(take.frame_rate, o["rate"].as_f64().unwrap());
    // Joint of each ezc3d segment, by name.
    let joint: Vec<usize> = labels
        .iter()
        .map(|l| {
            sk.joints.iter().position(|j| format!("{}_4X4", j.name) == *l).unwrap_or_else(|| panic!("{l}"))
        })
        .collect();
    let name = |j: usize| sk.joints[j].name.as_str();
    let parent = |j: usize| sk.joints[j].parent.map(name);
    assert_eq!(parent(joint[1]), Some("worldbody"));
    for (child, p) in [("l_toes", "l_foot"), ("r_hand", "r_larm"), ("head", "neck"), ("r_clavicle", "torso")]
    {
        let j = sk.joints.iter().position(|x| x.name == child).unwrap();
        assert_eq!(parent(j), Some(p), "{child}");
    }
    let lab = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -std::f64::consts::FRAC_PI_2);
    let mpu = take.source.metres_per_unit;
    let matrices = o["matrices"].as_array().unwrap();
    let (mut worst_r, mut worst_t, mut compared, mut untracked) = (0.0f64, 0.0f64, 0usize, 0usize);
    let mut r_hand_337 = None;
    for (f, row) in matrices.iter().enumerate() {
        let world = sk.world_at(f);
        let tracked: Vec<bool> = row.as_array().unwrap().iter().map(|m| !m.is_null()).collect();
        untracked += tracked.iter().filter(|t| !**t).count();
        for (k, m) in row.as_array().unwrap().iter().enumerate() {
            let j = joint[k];
            // Every frame where this segment is tracked, its ancestors tracked or not (issue 25: at frames
            // 336-337 the pelvis is untracked and the upper body tracked; r_hand was 9.7 mm off at 337).
            if !tracked[k] {
                continue;
            }
            let m: Vec<f64> = m.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
            let theirs_r = Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
            let theirs_t = Vector3::new(m[3], m[7], m[11]);
            let (q, p) = world[j];
            let ours_r = (lab.inverse() * q).to_rotation_matrix().into_inner();
            let ours_t = Vector3::from(mocapseg::take::UpAxis::Z.from_y_up([p.x, p.y, p.z])) / mpu;
            worst_r = worst_r.max((ours_r - theirs_r).abs().max());
            worst_t = worst_t.max((ours_t - theirs_t).norm());
            if labels[k] == "r_hand_4X4" && f == 337 {
                r_hand_337 = Some((ours_t - theirs_t).norm());
            }
            compared += 1;
        }
    }
    let r_hand_337 = r_hand_337.expect("r_hand is tracked at frame 337");
    eprintln!(
        "Theia ROTATION vs ezc3d: {compared} segment-frames, worst rotation element {worst_r:.2e}, worst position {worst_t:.2e} mm; {untracked} untracked; r_hand at frame 337 {r_hand_337:.2e} mm"
    );
    assert!(r_hand_337 < 1e-3, "r_hand at frame 337: {r_hand_337} mm from ezc3d's matrix");
    // ezc3d: 5 frames of each leg segment and of the pelvis, 3 of each upper-body segment.
    assert_eq!(untracked, 78);
    assert!(compared > 20 * 330, "{compared}");
    // f32 matrices, re-orthonormalised: rotation elements to 1e-5, positions (about 1000 mm) to 1e-3 mm.
    assert!(worst_r < 1e-5 && worst_t < 1e-3, "{worst_r} {worst_t}");

    let dir = tools::out_dir("c3d_rotation");
    let glb = dir.join("theia.glb");
    mocapseg::write::write_any(&take, &glb, &Default::default()).unwrap();
    let doc = gltf::Gltf::open(&glb).unwrap();
    let anim = doc.animations().next().expect("an animation");
    assert!(anim.channels().count() >= 20);
}
