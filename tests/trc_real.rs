//! Every real TRC file in `../shared/data/trc` read by our reader and by trc-data-reader (a published,
//! independent TRC reader; `scripts/trc_oracle.py` dumps what it reads), compared number by number; the
//! values BTK's own tests expect (quoted in MANIFEST.tsv) and the blank-cell counts MANIFEST states; and
//! TRC → TRC → read giving the same take back, as C3D → TRC → read does for the C3D files.
//!
//! trc-data-reader splits rows on white space, so in a row with empty cells it fills the first markers with
//! the values present; rows are therefore compared as the sequence of values present (ours: the valid
//! markers' coordinates in column order), which also checks that every gap is where a value is absent. It
//! reads no marker where the header says `NumMarkers 0` (the BTK "nomarkers" file): that file is checked
//! against BTK's values only.

#[path = "support/shared_data.rs"]
mod shared_data;
#[path = "support/tools.rs"]
mod tools;

use std::path::{Path, PathBuf};

use mocapseg::Take;
use mocapseg::read::{ReadOptions, trc};

fn data_dir() -> Option<PathBuf> {
    shared_data::path("trc")
}

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "trc"))
        .collect();
    v.sort();
    v
}

/// A marker's position at a frame in the file's unit and axes, or None at a gap.
fn source_xyz(take: &Take, f: usize, k: usize) -> Option<[f64; 3]> {
    let m = take.markers.as_ref().unwrap();
    if !m.valid(f, k) {
        return None;
    }
    let p = m.position(m.index(f, k)).map(f64::from);
    Some(take.source.up_axis.from_y_up(p).map(|v| v / take.source.metres_per_unit))
}

#[test]
fn every_trc_file_agrees_with_trc_data_reader() {
    let Some(dir) = data_dir() else { return };
    let Some(py) = tools::python() else { return };
    let mut worst_all = 0.0f64;
    let mut compared_all = 0usize;
    for path in files(&dir) {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let take = mocapseg::read::open(&path, &ReadOptions::default()).unwrap();
        let out = tools::run_script(&py, "trc_oracle.py", &path);
        if !out.status.success()
            && tools::tool_missing(&format!("trc-data-reader ({})", String::from_utf8_lossy(&out.stderr)))
        {
            return;
        }
        let o: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let rate = o["header"]["DataRate"].as_f64().unwrap();
        assert_eq!(take.frame_rate, rate, "{name}: rate");
        let frames = o["frames"].as_array().unwrap();
        assert_eq!(take.frames, frames.len(), "{name}: frames");
        assert_eq!(take.first_frame, frames[0].as_i64().unwrap(), "{name}: first frame");
        assert_eq!(take.source.unit, o["header"]["Units"].as_str().unwrap(), "{name}: unit");
        let m = take.markers.as_ref().unwrap();
        let theirs_markers = o["header"]["NumMarkers"].as_u64().unwrap() as usize;
        let (mut worst, mut compared) = (0.0f64, 0usize);
        for (f, row) in o["rows"].as_array().unwrap().iter().enumerate() {
            let theirs: Vec<f64> = row.as_array().unwrap().iter().filter_map(|v| v.as_f64()).collect();
            let ours: Vec<f64> = (0..m.count().min(theirs_markers))
                .filter_map(|k| source_xyz(&take, f, k))
                .flatten()
                .collect();
            assert_eq!(ours.len(), theirs.len(), "{name}: frame {f}: values present");
            for (a, b) in ours.iter().zip(&theirs) {
                let d = (a - b).abs();
                // The Take holds f32 metres: half an f32 step relative, plus the unit's rounding.
                assert!(d <= 1e-7 * b.abs() + 1e-9, "{name}: frame {f}: {a} vs {b}");
                worst = worst.max(d);
            }
            compared += ours.len();
        }
        eprintln!(
            "{name}: {compared} values compared with trc-data-reader, worst difference {worst:.3e} {}",
            take.source.unit
        );
        worst_all = worst_all.max(worst);
        compared_all += compared;
    }
    eprintln!("all TRC files: {compared_all} values, worst difference {worst_all:.3e} mm");
    assert!(compared_all > 70_000, "{compared_all}");
}

#[test]
fn btk_expectations_and_manifest_counts() {
    let Some(dir) = data_dir() else { return };
    let read = |n: &str| trc::read(&dir.join(n), &std::fs::read(dir.join(n)).unwrap()).unwrap();
    let close =
        |a: Option<[f64; 3]>, b: [f64; 3]| a.is_some_and(|a| (0..3).all(|i| (a[i] - b[i]).abs() < 1e-4));

    let t = read("btk_motek_ballet_reduced.trc");
    assert!((source_xyz(&t, 82, 40).unwrap()[2] - -112.24601).abs() < 1e-4);
    let t = read("btk_kaydara_Knee.trc");
    let m = t.markers.as_ref().unwrap();
    assert_eq!(m.count(), 71);
    assert_eq!(m.labels[0], "genou1_ NewMarker");
    assert_eq!(m.labels[3], "genou1_NewMarker3");
    assert!((source_xyz(&t, 83, 1).unwrap()[0] - 301.65476).abs() < 1e-4);
    assert!(source_xyz(&t, 82, 70).is_none());
    let gaps = |t: &Take| t.markers.as_ref().unwrap().residuals().filter(|r| *r < 0.0).count();
    assert_eq!(3 * gaps(&t), 10386, "Knee: blank cells");
    let t = read("osim_mokka_dataWithBlanksForMissingMarkers.trc");
    assert_eq!((t.frames, t.markers.as_ref().unwrap().count()), (464, 40));
    assert_eq!(3 * gaps(&t), 45015, "Mokka: blank cells");
    let t = read("osim_dataWithNaNsOfDifferentCases.trc");
    assert_eq!(3 * gaps(&t), 15, "NaN spellings");
    let t = read("btk_nomarkers_10002-20130731010438-Unnamed.trc");
    assert_eq!((t.frames, t.markers.as_ref().unwrap().count()), (1313, 37));
    assert!(close(source_xyz(&t, 0, 0), [-352.45120, 985.40039, 288.96054]));
    assert!(t.warnings.iter().any(|w| w.contains("NumMarkers is 0")));
    let t = read("osim_subject01_walk1.trc");
    assert_eq!(
        (t.frames, t.frame_rate, t.markers.as_ref().unwrap().labels[2].as_str()),
        (151, 60.0, "V.Sacral")
    );
}

/// Positions equal bit for bit (NaN at the same gaps), residual signs equal, labels, rate and first frame.
fn same_markers(name: &str, a: &Take, b: &Take) {
    let (ma, mb) = (a.markers.as_ref().unwrap(), b.markers.as_ref().unwrap());
    assert_eq!((a.frames, a.frame_rate, a.first_frame), (b.frames, b.frame_rate, b.first_frame), "{name}");
    assert_eq!(ma.labels.iter().map(|l| l.trim()).collect::<Vec<_>>(), mb.labels, "{name}: labels");
    for i in 0..ma.sample_count() {
        assert_eq!(ma.residual(i) < 0.0, mb.residual(i) < 0.0, "{name}: gap at sample {i}");
        if ma.residual(i) >= 0.0 {
            assert_eq!(ma.position(i), mb.position(i), "{name}: sample {i}");
        }
    }
}

#[test]
fn trc_and_c3d_written_as_trc_read_back_the_same() {
    let Some(dir) = data_dir() else { return };
    let out = tools::out_dir("trc_roundtrip");
    for path in files(&dir) {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let take = mocapseg::read::open(&path, &ReadOptions::default()).unwrap();
        let dst = out.join(&name);
        mocapseg::write::write_any(&take, &dst, &Default::default()).unwrap();
        let back = mocapseg::read::open(&dst, &ReadOptions::default()).unwrap();
        same_markers(&name, &take, &back);
        assert!(back.warnings.is_empty(), "{name}: {:?}", back.warnings);
    }
    let c3d = dir.join("../c3d");
    for name in ["cmu_85_02.c3d", "c3dorg-s00_vicon_pyCGM2_CGM24_Walking01.c3d", "c3dorg-s02_pc_int.c3d"] {
        let take = mocapseg::read::open(&c3d.join(name), &ReadOptions::default()).unwrap();
        let dst = out.join(name).with_extension("trc");
        mocapseg::write::write_any(&take, &dst, &Default::default()).unwrap();
        let back = mocapseg::read::open(&dst, &ReadOptions::default()).unwrap();
        assert_eq!(back.source.up_axis, mocapseg::take::UpAxis::Y);
        same_markers(name, &take, &back);
    }
    // A skeleton without markers: its joints' world positions.
    let bvh = dir.join("../bvh/xia_angry_13_000.bvh");
    let take = mocapseg::read::open(&bvh, &ReadOptions::default()).unwrap();
    let dst = out.join("xia.trc");
    mocapseg::write::write_any(&take, &dst, &Default::default()).unwrap();
    let back = mocapseg::read::open(&dst, &ReadOptions::default()).unwrap();
    let sk = take.skeleton.as_ref().unwrap();
    let m = back.markers.as_ref().unwrap();
    assert_eq!(m.count(), sk.joints.len());
    for f in [0, take.frames / 2, take.frames - 1] {
        for (k, p) in sk.world_positions(f).iter().enumerate() {
            let q = m.position(m.index(f, k));
            assert!((0..3).all(|a| (q[a] as f64 - p[a]).abs() < 1e-6), "frame {f} joint {k}");
        }
    }
}
