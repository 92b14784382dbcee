//! The FBX reader (`read::fbx`, ufbx) on the real files in ../shared/data/fbx (skipped when absent):
//! stacks listed and chosen by `--take`, frame counts, rates and first frames as GlobalSettings and the
//! stacks state them (see MANIFEST.tsv), units and up axes, the same Maya scene as ASCII 6.1 and binary
//! 7.5 posed alike; and a malformed corpus (truncations, flipped bytes, inserted garbage) that must come
//! back `Ok` with arrays that fit or as one line naming the file, never a panic. The agreement with
//! Blender's importer is `scripts/check_readers_blender.sh`. And the fuzz seeds (fuzz/seeds/fbx) read alike in
//! their three encodings.

use std::path::{Path, PathBuf};

use mocapseg::Take;
use mocapseg::read::fbx;
use mocapseg::take::UpAxis;

#[path = "support/malformed.rs"]
mod malformed;
#[path = "support/shared_data.rs"]
mod shared_data;
use malformed::{Expect, Holds, Position, Rng};

fn data(name: &str) -> Option<(PathBuf, Vec<u8>)> {
    shared_data::read(&format!("fbx/{name}"))
}

fn read(name: &str, take: Option<&str>) -> Option<Take> {
    let (p, b) = data(name)?;
    Some(fbx::read(&p, &b, take).unwrap())
}

#[test]
fn stacks_rates_frames_units() {
    // (file, take, frames, rate, first frame, unit, up, joints)
    type Case<'a> = (&'a str, Option<&'a str>, usize, f64, i64, &'a str, UpAxis, usize);
    let cases: [Case; 9] = [
        ("cmu_01_01_isaacgym_blender.fbx", None, 2752, 120.0, 0, "cm", UpAxis::Y, 38),
        // by default the first stack that moves: Skeleton|Spin (Skeleton|Base's 36 curves hold still)
        ("ufbx_blender_279_sausage_7400_binary.fbx", None, 20, 24.0, 0, "m", UpAxis::Y, 4),
        ("ufbx_blender_279_sausage_7400_binary.fbx", Some("Skeleton|Base"), 2, 24.0, 0, "m", UpAxis::Y, 4),
        ("ufbx_blender_279_sausage_7400_binary.fbx", Some("Skeleton|Spin"), 20, 24.0, 0, "m", UpAxis::Y, 4),
        ("ufbx_blender_279_sausage_7400_binary.fbx", Some("Skeleton|Wiggle"), 20, 24.0, 0, "m", UpAxis::Y, 4),
        ("ufbx_max_transformed_skin_7500_ascii.fbx", None, 101, 30.0, 0, "cm", UpAxis::Z, 5),
        ("ufbx_maya_game_sausage_6100_ascii_wiggle.fbx", None, 20, 24.0, 1, "cm", UpAxis::Y, 4),
        ("ufbx_maya_game_sausage_7500_binary_wiggle.fbx", Some("wiggle"), 20, 24.0, 1, "cm", UpAxis::Y, 4),
        ("ufbx_motionbuilder_sausage_rrss_7700_ascii.fbx", None, 121, 24.0, 0, "cm", UpAxis::Y, 4),
    ];
    for (file, take, frames, rate, first, unit, up, joints) in cases {
        let Some(t) = read(file, take) else { return };
        let s = t.skeleton.as_ref().unwrap();
        assert_eq!((t.frames, t.frame_rate, t.first_frame), (frames, rate, first), "{file} {take:?}");
        assert_eq!((t.source.unit.as_str(), t.source.up_axis), (unit, up), "{file}");
        assert_eq!(s.joints.len(), joints, "{file}");
        assert!(s.joints.iter().enumerate().all(|(j, joint)| joint.parent.is_none_or(|p| p < j)));
        // it moves (Spin turns a vertical chain about its own axis: the rotations move, not the positions)
        let a = s.world_at(0);
        let moved = (0..t.frames)
            .flat_map(|f| {
                s.world_at(f).into_iter().zip(a.clone()).map(|(p, q)| (p.1 - q.1).norm() + p.0.angle_to(&q.0))
            })
            .fold(0.0, f64::max);
        assert!(t.frames < 3 || moved > 1e-3, "{file} {take:?}: nothing moves ({moved})");
    }
    // Rest offsets from the bind pose (bones 1.9 m apart up the chain), not from the static transforms
    // (which hold an animated pose in this file: Middle is at (1.13, 1.53, 0) there)
    let Some(t) = read("ufbx_blender_279_sausage_7400_binary.fbx", None) else { return };
    let s = t.skeleton.as_ref().unwrap();
    for (joint, length) in [("Middle", 1.9), ("Top", 1.9)] {
        let j = s.joints.iter().find(|j| j.name == joint).unwrap();
        assert!((j.offset.norm() - length).abs() < 1e-5, "{joint}: {}", j.offset);
        assert!(j.offset.x.abs() < 1e-5 && j.offset.z.abs() < 1e-5, "{joint}: {}", j.offset);
    }
    let Some((p, b)) = data("ufbx_blender_279_sausage_7400_binary.fbx") else { return };
    assert_eq!(fbx::takes(&p, &b).unwrap(), ["Skeleton|Base", "Skeleton|Spin", "Skeleton|Wiggle"]);
    let e = fbx::read(&p, &b, Some("Jump")).unwrap_err().to_string();
    assert!(
        e.ends_with("no take named \"Jump\": the file has Skeleton|Base, Skeleton|Spin, Skeleton|Wiggle"),
        "{e}"
    );
}

/// The most any joint moves from its pose at frame 0: metres plus radians (Spin turns a vertical chain
/// about its own axis, so its rotations move and its positions hardly).
fn motion(t: &Take) -> f64 {
    let s = t.skeleton.as_ref().unwrap();
    let a = s.world_at(0);
    (0..t.frames)
        .flat_map(|f| {
            s.world_at(f).into_iter().zip(a.clone()).map(|(p, q)| (p.1 - q.1).norm() + p.0.angle_to(&q.0))
        })
        .fold(0.0, f64::max)
}

/// A Mixamo download holds `Take 001` (still) before `mixamo.com` (the motion): by default the motion is
/// read, and `take_read` (what `inspect` prints) says which stack and why (issue 25). The scene is
/// `tests/producers/fbx/mixamo-like-bin-7400.fbx` (scripts/mixamo_like_fbx.py: a real Blender 2.79 file's
/// skeleton and first two stacks, renamed as Mixamo names them); the real Blender file itself, whose
/// first stack holds still too, is held to the same rule in `stacks_rates_frames_units`.
#[test]
fn a_mixamo_like_file_reads_the_stack_that_moves() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/producers/fbx/mixamo-like-bin-7400.fbx");
    let b = std::fs::read(&p).unwrap();
    assert_eq!(fbx::takes(&p, &b).unwrap(), ["Take 001", "mixamo.com"]);
    let default = fbx::read(&p, &b, None).unwrap();
    let named = fbx::read(&p, &b, Some("mixamo.com")).unwrap();
    let still = fbx::read(&p, &b, Some("Take 001")).unwrap();
    assert_eq!(default.skeleton, named.skeleton, "the default is mixamo.com");
    assert_eq!(default.frames, 20);
    assert!(motion(&default) > 0.1, "mixamo.com moves: {}", motion(&default));
    assert!(motion(&still) < 1e-9, "Take 001 holds still: {}", motion(&still));
    let joints: Vec<&str> =
        default.skeleton.as_ref().unwrap().joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(joints, ["mixamorig:Bottom", "mixamorig:Middle", "mixamorig:Top"]);
    let (name, why) = fbx::take_read(&p, &b, None).unwrap().unwrap();
    assert_eq!(name, "mixamo.com");
    assert!(
        why.contains("the first animation stack that moves the skeleton")
            && why.contains("Take 001 holds still"),
        "{why}"
    );
    let (name, why) = fbx::take_read(&p, &b, Some("Take 001")).unwrap().unwrap();
    assert_eq!((name.as_str(), why.as_str()), ("Take 001", "named by --take"));
}

#[test]
fn the_same_maya_scene_as_ascii_61_and_binary_75_poses_alike() {
    let (Some(a), Some(b)) = (
        read("ufbx_maya_game_sausage_6100_ascii_wiggle.fbx", None),
        read("ufbx_maya_game_sausage_7500_binary_wiggle.fbx", None),
    ) else {
        return;
    };
    let (sa, sb) = (a.skeleton.as_ref().unwrap(), b.skeleton.as_ref().unwrap());
    let names = |s: &mocapseg::take::Skeleton| s.joints.iter().map(|j| j.name.clone()).collect::<Vec<_>>();
    assert_eq!(names(sa), names(sb));
    let mut worst = 0.0f64;
    for f in 0..a.frames {
        for (p, q) in sa.world_positions(f).iter().zip(sb.world_positions(f)) {
            worst = worst.max((p - q).norm());
        }
    }
    assert!(worst < 1e-5, "{worst} m");
}

/// A refusal names the mutant (ufbx's own errors name no place); an Ok take holds a skeleton that fits its
/// counts.
const EXPECT: Expect = Expect { files: &["mutant.fbx"], position: Position::File, holds: Holds::Skeleton };

/// Reads `bytes` under the shared harness (`tests/support/malformed.rs`); returns whether it was refused.
fn check(bytes: &[u8], what: &str) -> bool {
    malformed::check(&EXPECT, what, || fbx::read(Path::new("mutant.fbx"), bytes, None))
}

#[test]
fn truncations_garbage_and_flips() {
    let mut rng = Rng(0x5eed);
    for name in [
        "ufbx_maya_game_sausage_7500_binary_wiggle.fbx",
        "ufbx_blender_279_sausage_7400_binary.fbx",
        "ufbx_motionbuilder_sausage_rrss_7700_ascii.fbx",
    ] {
        let Some((_, b)) = data(name) else { return };
        for _ in 0..25 {
            let cut = rng.below(b.len());
            let refused = check(&b[..cut], &format!("{name} cut at {cut}"));
            if b.starts_with(b"Kaydara") {
                assert!(refused, "{name}: cut at {cut} read");
                let e = fbx::read(Path::new("cut.fbx"), &b[..cut], None).unwrap_err();
                assert!(
                    matches!(e, mocapseg::Error::Parse { place: mocapseg::Place::Byte(_), .. }),
                    "{name} cut at {cut}: {e}"
                );
            }
            rng.garbage_and_flips(&b, name, check);
        }
    }
    let e = fbx::read(Path::new("v.fbx"), b"Kaydara FBX Binary  \0\x1a\0\x01\0\0\0", None)
        .unwrap_err()
        .to_string();
    assert_eq!(e, "v.fbx: byte 23: FBX version: expected 6000..8000, found 1");
}

/// The fuzzer's findings (`fuzz/`, target `fbx`; files in `tests/malformed/fbx/`): refused in one line
/// naming the file, never a panic (a property length near 2⁶⁴ overflowed the record's end).
/// The slow ones (`fuzz-slow-*`, damaged files that still read) are
/// `fuzz_findings_that_read_do_so_quickly`'s.
#[test]
fn fuzz_findings_are_refused_in_one_line() {
    for (p, bytes) in malformed::findings("fbx").into_iter().filter(|(p, _)| !slow_finding(p)) {
        assert!(check(&bytes, &p.display().to_string()), "{}: read although malformed", p.display());
    }
}

fn slow_finding(p: &Path) -> bool {
    p.file_name().is_some_and(|n| n.to_string_lossy().starts_with("fuzz-slow-"))
}

/// Fuzz findings 17 and 19: mutated ASCII FBX files whose bind matrices are far from a rotation times a
/// scale. nalgebra's rotation iteration took 12.7 s on the first (17, AddressSanitizer campaign), and
/// never ended on the second (19), whatever its bound on iterations. They read within a second now
/// (`read::rotation_of` solves Horn's eigenproblem), into takes whose rotations are finite, and every
/// writer takes them.
#[test]
fn fuzz_findings_that_read_do_so_quickly() {
    let slow: Vec<_> = malformed::findings("fbx").into_iter().filter(|(p, _)| slow_finding(p)).collect();
    assert!(!slow.is_empty());
    for (p, bytes) in slow {
        let start = std::time::Instant::now();
        let take = fbx::read(&p, &bytes, None).unwrap_or_else(|e| panic!("{e}"));
        let skeleton = take.skeleton.as_ref().expect("a skeleton");
        assert!(skeleton.rotations.iter().all(|q| q.coords.iter().all(|v| v.is_finite())), "{}", p.display());
        mocapseg::write::gltf::to_glb(&take, &Default::default()).unwrap_or_else(|e| panic!("{e}"));
        let seconds = start.elapsed().as_secs_f64();
        assert!(seconds < 1.0, "{}: {seconds:.2} s", p.display());
    }
}

/// The `fbx` fuzz target's seeds (fuzz/seeds/fbx), which `scripts/small_fbx.py` cut from real binary FBX
/// files: each scene written three ways by that independent writer (binary records, the same with
/// deflated arrays, ASCII), which ufbx reads by three paths. The three read to the same take, bit for
/// bit, with a skeleton and more than one frame (so the seeds reach the reader's evaluation, not only its
/// refusals).
#[test]
fn the_fuzz_seeds_read_alike_as_binary_deflated_and_ascii() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/seeds/fbx");
    let mut seeds: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path().to_string_lossy().into_owned())
        .filter(|p| p.ends_with(".fbx"))
        .collect();
    seeds.sort();
    let scenes: Vec<&str> = seeds.iter().filter_map(|p| p.strip_suffix("-ascii.fbx")).collect();
    assert!(scenes.len() >= 5, "{} ASCII seeds", scenes.len());
    for stem in scenes {
        let a = PathBuf::from(format!("{stem}-ascii.fbx"));
        let (bin, zip) = (format!("{stem}-bin-"), format!("{stem}-zip-"));
        let encoded: Vec<&String> =
            seeds.iter().filter(|p| p.starts_with(&bin) || p.starts_with(&zip)).collect();
        assert_eq!(encoded.len(), 2, "{stem}: {encoded:?}");
        let take =
            |p: &Path| fbx::read(p, &std::fs::read(p).unwrap(), None).unwrap_or_else(|e| panic!("{e}"));
        let t = take(&a);
        assert!(t.frames > 1, "{}: {} frames", a.display(), t.frames);
        assert!(!t.skeleton.as_ref().unwrap().joints.is_empty(), "{}", a.display());
        for p in encoded {
            let p = Path::new(p);
            let u = take(p);
            assert_eq!(
                (u.frames, u.frame_rate, u.first_frame, &u.skeleton),
                (t.frames, t.frame_rate, t.first_frame, &t.skeleton),
                "{} against {}",
                p.display(),
                a.display()
            );
        }
    }
}
