//! The ASF/AMC reader on the real CMU and HDM05 files, and against an independent conversion: CMU 01_01 is
//! also in `../shared/data/bvh/cmu_01_01_mb.bvh`, a BVH made from the same ASF/AMC by another program
//! (MotionBuilder-friendly names, an added T-pose frame 0: its frame i is AMC frame number i). Every
//! joint's world position after forward kinematics, ours from the AMC and ours from that BVH (the BVH reader
//! is itself proved against bvhio), bone by bone, every frame.
//!
//! That conversion makes one choice of its own: the children of a bone with several children start at that
//! bone's start, not its end (offset 0: thorax → lowerneck and the clavicles, the wrists → hand and thumb),
//! so the bone's own length is dropped. The test checks that every other rest offset is the ASF's, then
//! gives our take the same zero offsets before comparing positions.

#[path = "support/shared_data.rs"]
mod shared_data;

use std::path::PathBuf;

use mocapseg::read::ReadOptions;

fn data_dir() -> Option<PathBuf> {
    shared_data::root_with("asfamc")
}

/// ASF bone → the BVH joint at the same place (the joint at the bone's start).
const BONES: [(&str, &str); 31] = [
    ("root", "Hips"),
    ("lhipjoint", "LHipJoint"),
    ("lfemur", "LeftUpLeg"),
    ("ltibia", "LeftLeg"),
    ("lfoot", "LeftFoot"),
    ("ltoes", "LeftToeBase"),
    ("rhipjoint", "RHipJoint"),
    ("rfemur", "RightUpLeg"),
    ("rtibia", "RightLeg"),
    ("rfoot", "RightFoot"),
    ("rtoes", "RightToeBase"),
    ("lowerback", "LowerBack"),
    ("upperback", "Spine"),
    ("thorax", "Spine1"),
    ("lowerneck", "Neck"),
    ("upperneck", "Neck1"),
    ("head", "Head"),
    ("lclavicle", "LeftShoulder"),
    ("lhumerus", "LeftArm"),
    ("lradius", "LeftForeArm"),
    ("lwrist", "LeftHand"),
    ("lhand", "LeftFingerBase"),
    ("lfingers", "LeftHandIndex1"),
    ("lthumb", "LThumb"),
    ("rclavicle", "RightShoulder"),
    ("rhumerus", "RightArm"),
    ("rradius", "RightForeArm"),
    ("rwrist", "RightHand"),
    ("rhand", "RightFingerBase"),
    ("rfingers", "RightHandIndex1"),
    ("rthumb", "RThumb"),
];

#[test]
fn cmu_01_01_amc_matches_its_bvh_conversion_joint_by_joint() {
    let Some(dir) = data_dir() else { return };
    let amc = mocapseg::read::open(&dir.join("asfamc/cmu_01_01.amc"), &ReadOptions::default()).unwrap();
    let opts = ReadOptions { bvh_unit: Some("cmu".into()), ..Default::default() };
    let bvh = mocapseg::read::open(&dir.join("bvh/cmu_01_01_mb.bvh"), &opts).unwrap();
    assert_eq!(amc.frames + 1, bvh.frames);
    assert_eq!(amc.first_frame, 1);
    let (sa, sb) = (amc.skeleton.as_ref().unwrap(), bvh.skeleton.as_ref().unwrap());
    let index =
        |names: Vec<&str>, n: &str| names.iter().position(|j| *j == n).unwrap_or_else(|| panic!("{n}"));
    let pairs: Vec<(usize, usize)> = BONES
        .iter()
        .map(|(a, b)| {
            (
                index(sa.joints.iter().map(|j| j.name.as_str()).collect(), a),
                index(sb.joints.iter().map(|j| j.name.as_str()).collect(), b),
            )
        })
        .collect();
    assert_eq!(pairs.len(), sa.joints.len());
    let mut sa = sa.clone();
    let mut zeroed = Vec::new();
    for &(a, b) in &pairs {
        let (oa, ob) = (sa.joints[a].offset, sb.joints[b].offset);
        if ob.norm() == 0.0 && oa.norm() > 0.0 {
            let p = sa.joints[a].parent.unwrap();
            zeroed.push(format!("{}<-{}", sa.joints[a].name, sa.joints[p].name));
            sa.joints[a].offset = ob;
            for f in 0..amc.frames {
                let i = sa.index(f, a);
                sa.translations[i] = ob;
            }
        } else {
            // The BVH prints 5 decimals in CMU units.
            assert!((oa - ob).norm() < 1e-4 * 0.0565, "{}: offset {oa:?} vs {ob:?}", sa.joints[a].name);
        }
    }
    zeroed.sort();
    assert_eq!(
        zeroed,
        [
            "lclavicle<-thorax",
            "lhand<-lwrist",
            "lowerneck<-thorax",
            "lthumb<-lwrist",
            "rclavicle<-thorax",
            "rhand<-rwrist",
            "rthumb<-rwrist"
        ]
    );
    let sa = &sa;
    let (mut worst, mut at, mut sum, mut n) = (0.0f64, (0, ""), 0.0, 0usize);
    for f in 0..amc.frames {
        let (pa, pb) = (sa.world_positions(f), sb.world_positions(f + 1));
        for (k, &(a, b)) in pairs.iter().enumerate() {
            let d = (pa[a] - pb[b]).norm();
            sum += d;
            n += 1;
            if d > worst {
                worst = d;
                at = (f, BONES[k].0);
            }
        }
    }
    eprintln!(
        "cmu_01_01: {} frames x {} joints, worst {:.3e} m (frame {}, {}), mean {:.3e} m",
        amc.frames,
        pairs.len(),
        worst,
        at.0,
        at.1,
        sum / n as f64
    );
    // The BVH prints 5 to 6 decimals in CMU units (0.056 m): a few of its last digits along a chain.
    assert!(worst < 2e-5, "worst {worst} m at frame {} {}", at.0, at.1);
}

#[test]
fn every_pair_reads_with_its_skeleton_found_beside_it() {
    let Some(dir) = data_dir() else { return };
    for (amc, asf, frames) in [
        ("cmu_01_01.amc", "cmu_01.asf", 2751),
        ("cmu_11_01.amc", "cmu_11.asf", 597),
        ("hdm05_bd_squat1Reps_001_120.amc", "hdm05_bd.asf", 140),
    ] {
        let p = dir.join("asfamc").join(amc);
        assert_eq!(mocapseg::read::acclaim::asf_beside(&p), Some(dir.join("asfamc").join(asf)), "{amc}");
        let t = mocapseg::read::open(&p, &ReadOptions::default()).unwrap();
        assert_eq!((t.frames, t.first_frame, t.frame_rate), (frames, 1, 120.0), "{amc}");
        let sk = t.skeleton.as_ref().unwrap();
        assert_eq!(sk.joints.len(), 31, "{amc}");
        assert!((t.source.metres_per_unit - 0.0254 / 0.45).abs() < 1e-15);
        // A person: hips to head about 0.5-0.8 m at frame 0.
        let p0 = sk.world_positions(0);
        let head = sk.joints.iter().position(|j| j.name == "head").unwrap();
        let h = (p0[head] - p0[0]).norm();
        assert!((0.4..0.9).contains(&h), "{amc}: hips to head {h} m");
        // The same AMC with --asf naming another subject's skeleton reads too (same bones).
        let opts = ReadOptions { asf: Some(dir.join("asfamc/cmu_11.asf")), ..Default::default() };
        let o = mocapseg::read::open(&p, &opts).unwrap();
        assert_eq!(o.frames, frames);
    }
    // An ASF alone: its rest pose.
    let t = mocapseg::read::open(&dir.join("asfamc/hdm05_bd.asf"), &ReadOptions::default()).unwrap();
    assert_eq!(t.frames, 1);
}
