//! Bodies that see their motion, on real files, with the command line's defaults: a zero-offset joint
//! (CMU's Hips) sees its rotation through axis points and gets its translation, a lone marker is a point
//! in the world rather than a marker measured against itself, a marker set's missing markers and unbuilt
//! bodies are named, model outputs never become bodies, and blanking samples of a real take changes the
//! segmentation only near them and never makes a feasible body infeasible.
//!
//! The sweep over every real file (every body that moves has a real error; every file finishes with the
//! defaults) is `scripts/check_bodies.py`, run by `scripts/check_corpus.sh` with the release binary and
//! independent readers (bvhio, ezc3d / py-c3d).

use std::path::{Path, PathBuf};

use mocapseg::Take;
use mocapseg::analysis::{self, BodySource, ModelChoice, Options, WholeBodyEpisodes};
use mocapseg::annotation::Annotation;
use mocapseg::bodies::MarkerSet;
use mocapseg::read::{ReadOptions, open};
use mocapseg::segment::Solver;

fn data(rel: &str) -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data").join(rel);
    if p.is_file() {
        Some(p)
    } else {
        eprintln!("skipping: {} not found (the shared test corpus is not in this checkout)", p.display());
        None
    }
}

/// The options `mocapseg segment` uses when given none (newton, L∞ 0.02 m, min-len 2, automatic bodies).
fn defaults() -> Options {
    Options {
        model: ModelChoice::Newton,
        solver: Solver::MaxErrorLinf(0.02),
        min_len: 2,
        max_len: None,
        bodies: BodySource::Auto,
        only: Vec::new(),
        exclude: Vec::new(),
        strict: false,
        solver_is_default: true,
        primitives: None,
        episodes: None,
        whole_body: WholeBodyEpisodes::default(),
    }
}

fn read(p: &Path) -> Take {
    open(p, &ReadOptions::default()).expect("reads")
}

fn body<'a>(a: &'a Annotation, name: &str) -> &'a mocapseg::annotation::BodyAnnotation {
    a.bodies.iter().find(|b| b.name == name).unwrap_or_else(|| {
        panic!("no body {name}; bodies: {:?}", a.bodies.iter().map(|b| &b.name).collect::<Vec<_>>())
    })
}

#[test]
fn a_zero_offset_root_sees_its_rotation_and_its_translation() {
    let Some(p) = data("bvh/dme_cmu_example.bvh") else { return };
    let take = read(&p);
    let sk = take.skeleton.as_ref().unwrap();
    let hips = sk.joints.iter().position(|j| j.name == "Hips").unwrap();
    // the premise: every child of Hips sits on it
    assert!(sk.joints.iter().filter(|j| j.parent == Some(hips)).all(|j| j.offset.norm() < 1e-9));
    let options = Options { only: vec!["Hips".into(), "Hips translation".into()], ..defaults() };
    let (a, _) = analysis::analyse_take(&take, &options).unwrap();
    let rot = body(&a, "Hips");
    assert_eq!(rot.markers, ["Hips x axis", "Hips y axis", "Hips z axis"]);
    assert!(
        rot.segments.len() > 1 && rot.total_error > 0.0,
        "Hips: {} segments, error {}",
        rot.segments.len(),
        rot.total_error
    );
    let tr = body(&a, "Hips translation");
    assert_eq!((tr.model.as_str(), tr.frame.as_deref()), ("translation", Some("world")));
    assert!(tr.segments.len() > 1 && tr.total_error > 0.0);
    // its segments meet the default bound
    assert!(tr.segments.iter().chain(&rot.segments).all(|s| s.error_linf <= 0.02 + 1e-12));
}

#[test]
fn lone_markers_are_points_in_the_world_never_measured_against_themselves() {
    for rel in ["c3d/c3dorg-s00_motionanalysis_Walk1.c3d", "c3d/c3dorg-s26_qualisys_Capture0002.c3d"] {
        let Some(p) = data(rel) else { return };
        let take = read(&p);
        let (a, _) = analysis::analyse_take(&take, &defaults()).unwrap();
        let lone: Vec<_> = a.bodies.iter().filter(|b| b.markers.len() == 1).collect();
        assert!(!lone.is_empty(), "{rel}: expected lone markers");
        for b in lone {
            let what = (b.model.as_str(), b.frame.as_deref());
            assert!(
                what == ("translation", Some("world")),
                "{rel}: {} is a one-marker body measured in {what:?}",
                b.name
            );
            assert!(b.total_error > 0.0 && b.segments.len() > 1, "{rel}: {} is blind", b.name);
        }
    }
}

#[test]
fn a_marker_set_names_what_the_take_lacks_and_feet_with_one_marker_still_see() {
    let Some(p) = data("c3d/c3dorg-s03_gait-pig.c3d") else { return };
    let take = read(&p);
    let options = Options { bodies: BodySource::Set(MarkerSet::plug_in_gait()), ..defaults() };
    let (a, _) = analysis::analyse_take(&take, &options).unwrap();
    let says = |kind: &str, body: &str, text: &str| {
        a.warnings
            .iter()
            .any(|w| w.kind == kind && w.body.as_deref() == Some(body) && w.message.contains(text))
    };
    assert!(says("missing-markers", "left_foot", "LHEE"), "{:#?}", a.warnings);
    assert!(says("unbuilt-body", "thorax", "C7"));
    assert!(says("unbuilt-body", "head", "LFHD"));
    for side in ["left_foot", "right_foot"] {
        let foot = body(&a, side);
        assert_eq!(foot.markers.len(), 1);
        // its shank has two markers, no frame: the foot is a point in the world, and it moves
        assert_eq!(foot.frame.as_deref(), Some("world"));
        assert!(foot.segments.len() > 1 && foot.total_error > 0.0, "{side} is blind");
    }
}

#[test]
fn model_outputs_never_become_bodies() {
    let Some(p) = data("c3d/c3dorg-s03_gait-pig.c3d") else { return };
    let take = read(&p);
    let (a, _) = analysis::analyse_take(&take, &defaults()).unwrap();
    for b in &a.bodies {
        for m in &b.markers {
            let k = m.to_ascii_uppercase();
            assert!(
                !["ANGLES", "POWER", "MOMENT", "FORCE"].iter().any(|s| k.ends_with(s)),
                "body {} holds the model output {m}",
                b.name
            );
        }
    }
    assert!(a.warnings.iter().any(|w| w.kind == "excluded-markers" && w.message.contains("LHipAngles")));
}

/// Key frames of every body, by name.
fn key_frames(a: &Annotation) -> Vec<(String, Vec<usize>)> {
    a.bodies.iter().map(|b| (b.name.clone(), b.segments.iter().map(|s| s.start).collect())).collect()
}

#[test]
fn a_blanked_sample_changes_the_segmentation_only_near_it() {
    let Some(p) = data("c3d/cmu_85_02.c3d") else { return };
    let take = read(&p);
    let (before, _) = analysis::analyse_take(&take, &defaults()).unwrap();
    let markers = take.markers.as_ref().unwrap();
    let lkne = markers.labels.iter().position(|l| l.ends_with("LKNE")).expect("LKNE");
    for frame in [100usize, 400] {
        let mut blanked = take.clone();
        let m = blanked.markers.as_mut().unwrap();
        let i = m.index(frame, lkne);
        m.float_mut().positions[i] = [f32::NAN; 3];
        m.float_mut().residuals[i] = -1.0;
        // the explicit bound too, as the case: it must stay feasible
        for options in [defaults(), Options { solver_is_default: false, ..defaults() }] {
            let (after, _) = analysis::analyse_take(&blanked, &options).unwrap();
            assert!(
                after.warnings.iter().all(|w| w.kind != "infeasible-bound" && w.kind != "fallback-bound")
                    || before.warnings.iter().any(|w| w.kind == "fallback-bound"),
                "blanking frame {frame} made a body infeasible: {:#?}",
                after.warnings
            );
            let (kb, ka) = (key_frames(&before), key_frames(&after));
            assert_eq!(kb.len(), ka.len(), "the same bodies");
            let near = (take.frame_rate * 1.0).round() as usize; // one second either side
            for ((name, b), (_, a)) in kb.iter().zip(&ka) {
                let far = |v: &Vec<usize>| -> Vec<usize> {
                    v.iter().copied().filter(|&k| k.abs_diff(frame) > near).collect()
                };
                assert_eq!(far(b), far(a), "{name}: key frames away from frame {frame} moved");
            }
        }
    }
}
