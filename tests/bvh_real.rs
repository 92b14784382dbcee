//! Every real BVH file in ../shared/data/bvh: reads, matches what MANIFEST.tsv says about it (joints, end
//! sites, channels, frames, frame time), and survives BVH -> BVH -> read with the same local rotations and
//! translations to print precision. (World positions against an independent reader, bvhio, are checked by
//! `scripts/compare_bvh.py`.)

#[path = "support/shared_data.rs"]
mod shared_data;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use mocapseg::Take;
use mocapseg::read::ReadOptions;

fn data_dir() -> Option<PathBuf> {
    shared_data::root_with("bvh")
}

/// MANIFEST facts per BVH file name: `joints=55 (+15 End Sites); channels=168 {6: 1, 3: 54}; ...`.
struct Facts {
    joints: usize,
    end_sites: Option<usize>,
    channels: Option<usize>,
    per_joint: Option<BTreeMap<usize, usize>>,
    frames: usize,
    frame_time: f64,
}

fn number_after(text: &str, key: &str) -> f64 {
    let at = text.find(key).unwrap_or_else(|| panic!("MANIFEST lacks {key} in {text}")) + key.len();
    let s: String = text[at..].chars().take_while(|c| c.is_ascii_digit() || *c == '.').collect();
    s.parse().unwrap_or_else(|_| panic!("bad {key} in MANIFEST: {s}"))
}

fn manifest(dir: &Path) -> BTreeMap<String, Facts> {
    let text = std::fs::read_to_string(dir.join("MANIFEST.tsv")).expect("MANIFEST.tsv");
    let mut out = BTreeMap::new();
    for line in text.lines() {
        let Some(name) = line.split('\t').next().and_then(|f| f.strip_prefix("bvh/")) else { continue };
        let facts = line.split("||").nth(1).expect("facts column");
        // Some rows (the CMU exercise conversions) state joints, frames and frame time only.
        let per_joint = facts.find("channels=").map(|at| {
            let hist = &facts[at..];
            let hist = &hist[hist.find('{').unwrap() + 1..hist.find('}').unwrap()];
            hist.split(',')
                .map(|kv| {
                    let (k, v) = kv.split_once(':').unwrap();
                    (k.trim().parse().unwrap(), v.trim().parse().unwrap())
                })
                .collect()
        });
        out.insert(
            name.to_string(),
            Facts {
                joints: number_after(facts, "joints=") as usize,
                end_sites: facts.contains("(+").then(|| number_after(facts, "(+") as usize),
                channels: facts.contains("channels=").then(|| number_after(facts, "channels=") as usize),
                per_joint,
                frames: number_after(facts, "frames=") as usize,
                frame_time: number_after(facts, "frame_time="),
            },
        );
    }
    out
}

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir.join("bvh"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "bvh"))
        .collect();
    v.sort();
    v
}

#[test]
fn every_file_reads_and_matches_the_manifest() {
    let Some(dir) = data_dir() else { return };
    let facts = manifest(&dir);
    let files = files(&dir);
    assert_eq!(files.len(), facts.len(), "files and MANIFEST entries");
    for path in &files {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let f = &facts[&name];
        let take = mocapseg::read::open(path, &ReadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        let sk = take.skeleton.as_ref().unwrap();
        assert_eq!(sk.joints.len(), f.joints, "{name}: joints");
        if let Some(e) = f.end_sites {
            assert_eq!(sk.joints.iter().map(|j| j.end_sites.len()).sum::<usize>(), e, "{name}: end sites");
        }
        if let Some(c) = f.channels {
            assert_eq!(sk.joints.iter().map(|j| j.channels.len()).sum::<usize>(), c, "{name}: channels");
        }
        if let Some(per_joint) = &f.per_joint {
            let mut hist = BTreeMap::new();
            for j in &sk.joints {
                *hist.entry(j.channels.len()).or_insert(0usize) += 1;
            }
            assert_eq!(&hist, per_joint, "{name}: channels per joint");
        }
        assert_eq!(take.frames, f.frames, "{name}: frames");
        let ft = 1.0 / take.frame_rate;
        assert!((ft - f.frame_time).abs() <= 1e-6 * ft, "{name}: frame time {ft} vs {}", f.frame_time);
        assert_eq!(sk.translations.len(), take.frames * f.joints);
        assert!(sk.rotations.iter().all(|q| (q.norm() - 1.0).abs() < 1e-12), "{name}: unit quaternions");
        assert!(take.warnings.is_empty(), "{name}: {:?}", take.warnings);
        // Every real file is a person: the guessed unit must make it person-sized (hips to head and feet
        // within 0.5-3 m of span).
        let p = sk.world_positions(0);
        let (lo, hi) = p.iter().fold((f64::MAX, f64::MIN), |(lo, hi), q| (lo.min(q.y), hi.max(q.y)));
        let extent =
            p.iter().map(|a| p.iter().map(|b| (a - b).norm()).fold(0.0, f64::max)).fold(0.0, f64::max);
        assert!(
            (0.5..3.0).contains(&extent),
            "{name}: {} gives a {extent} m figure ({lo}..{hi})",
            take.source.unit
        );
    }
}

fn worst_differences(a: &Take, b: &Take) -> (f64, f64) {
    let (sa, sb) = (a.skeleton.as_ref().unwrap(), b.skeleton.as_ref().unwrap());
    let mut rot: f64 = 0.0;
    let mut pos: f64 = 0.0;
    for (qa, qb) in sa.rotations.iter().zip(&sb.rotations) {
        rot = rot.max(qa.angle_to(qb));
    }
    for (ta, tb) in sa.translations.iter().zip(&sb.translations) {
        pos = pos.max((ta - tb).amax() / a.source.metres_per_unit);
    }
    (rot, pos)
}

#[test]
fn bvh_to_bvh_round_trip_is_lossless_to_print_precision() {
    let Some(dir) = data_dir() else { return };
    let mut report = Vec::new();
    for path in files(&dir) {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let a = mocapseg::read::open(&path, &ReadOptions::default()).unwrap();
        let text = mocapseg::write::bvh::to_string(&a).unwrap();
        let opts = ReadOptions { bvh_unit: Some(a.source.unit.clone()), ..Default::default() };
        let b = mocapseg::read::read_bytes(Path::new("back.bvh"), text.as_bytes(), &opts).unwrap();
        let (sa, sb) = (a.skeleton.as_ref().unwrap(), b.skeleton.as_ref().unwrap());
        assert_eq!(b.frames, a.frames, "{name}");
        assert_eq!(b.frame_rate, a.frame_rate, "{name}: frame rate");
        assert_eq!(sb.joints.len(), sa.joints.len(), "{name}");
        for (ja, jb) in sa.joints.iter().zip(&sb.joints) {
            assert_eq!((&ja.name, ja.parent, &ja.channels), (&jb.name, jb.parent, &jb.channels), "{name}");
            assert_eq!(ja.end_sites.len(), jb.end_sites.len(), "{name}");
            assert!((ja.offset - jb.offset).amax() <= 1e-12 * (1.0 + ja.offset.amax()), "{name}: offset");
        }
        let (rot, pos) = worst_differences(&a, &b);
        // Angles print to 9 decimals of a degree (5e-10 deg = 8.7e-12 rad per angle, three per joint).
        assert!(rot < 3e-11, "{name}: rotation differs by {rot} rad");
        assert!(pos < 1e-9, "{name}: translation differs by {pos} source units");
        // A second trip gives the same text: the writer is at a fixed point after one trip.
        let again = mocapseg::write::bvh::to_string(&b).unwrap();
        assert!(again == text, "{name}: second round trip changed the text");
        report.push(format!("{name}: rot {rot:.2e} rad, pos {pos:.2e} units"));
    }
    eprintln!("{}", report.join("\n"));
}

#[test]
fn writer_refuses_a_take_without_a_skeleton_and_writes_atomically() {
    let Some(dir) = data_dir() else { return };
    let path = dir.join("bvh/bandai1_walk_normal_002.bvh");
    let mut take = mocapseg::read::open(&path, &ReadOptions::default()).unwrap();
    let out = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("bvh_real-writer.bvh");
    mocapseg::write::bvh::write(&take, &out).unwrap();
    let back = mocapseg::read::open(&out, &ReadOptions { bvh_unit: Some("cm".into()), ..Default::default() })
        .unwrap();
    assert_eq!(back.frames, take.frames);
    std::fs::remove_file(&out).unwrap();
    take.skeleton = None;
    match mocapseg::write::bvh::write(&take, &out) {
        Err(mocapseg::Error::Unsupported { file, message }) => {
            assert_eq!(file, out);
            assert!(message.contains("no") && message.contains("skeleton"), "{message}");
        }
        other => panic!("expected Unsupported, got {other:?}"),
    }
    assert!(!out.exists());
}
