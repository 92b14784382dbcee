//! TRC as its producers write it: one small file per header layout seen in real files
//! (`tests/producers/trc`, written for this test from the headers of the files named below; the numbers are
//! ours). Each is read with the defaults and must give its two markers at their coordinates, in metres.
//!
//! - `opensim_rajagopal_two_spaces.trc`: OpenSim's models repository (`Pipelines/Rajagopal/ExpData/
//!   static_walk_1.trc`): `PathFileType  4\t(X/Y/Z) <dir>`, two spaces, a tab, a space (issue 25: refused
//!   at line 1 before).
//! - `opencap_pose2sim_lstm.trc`: OpenCap's `numpy2TRC` (opencap-core `utils.py`), which Pose2Sim's marker
//!   augmenter also writes (`..._LSTM.trc` in Pose2Sim's demo): the same first line, metres, rows ending
//!   with a tab (refused at line 1 before).
//! - `matlab_values_two_tabs_apart.trc`: a MATLAB `writeTRCFile` in public gait-retraining code: the same
//!   first line and the header values two tabs apart under keys one tab apart (refused at line 1, then at
//!   line 3, `NumFrames '100.0'`, before).
//! - `mokka_btk_trailing_tabs.trc`: BTK's `TRCFileIO::Write` (Mokka) and MOTEK/FiLMBOX: every header line
//!   ending with a tab, a gap as three empty cells, rows ending with a space (read before too).
//! - `cortex_padded_counts.trc`: Motion Analysis Cortex/EVaRT (BTK's `Gait.trc`): `NumFrames` padded with
//!   spaces, rows ending with a tab (read before too).
//! - `pose2sim_triangulation.trc`: Pose2Sim's triangulation (`Demo/opensim/Balancing_for_IK.trc`): frames
//!   from 0, no blank line before the data (read before too).

use std::path::PathBuf;

use mocapseg::read::{ReadOptions, open};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/producers/trc").join(name)
}

/// Reads `name` with the defaults and checks its markers: the first at (100 + f, 1000, -50) mm and the
/// second at (200, 900 + f, 25.5) mm in frame f (both scaled by `unit` metres), the second a gap at `gap`.
fn check(name: &str, labels: [&str; 2], rate: f64, first_frame: i64, gap: Option<usize>) {
    let take = open(&fixture(name), &ReadOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
    let m = take.markers.as_ref().unwrap_or_else(|| panic!("{name}: no markers"));
    assert_eq!(m.labels, labels, "{name}");
    assert_eq!((take.frames, take.frame_rate, take.first_frame), (3, rate, first_frame), "{name}");
    let expect = |f: usize, k: usize| -> [f64; 3] {
        let f = f as f64;
        if k == 0 { [0.100 + f * 1e-3, 1.0, -0.050] } else { [0.200, 0.900 + f * 1e-3, 0.0255] }
    };
    for f in 0..3 {
        for k in 0..2 {
            if gap == Some(f) && k == 1 {
                assert!(!m.valid(f, k), "{name}: frame {f} marker {k} should be a gap");
                continue;
            }
            let got = m.position(f * 2 + k);
            let want = expect(f, k);
            for a in 0..3 {
                assert!(
                    (got[a] as f64 - want[a]).abs() < 1e-6,
                    "{name}: frame {f} marker {k}: {got:?}, expected {want:?}"
                );
            }
        }
    }
    assert!(
        take.warnings.iter().all(|w| !w.contains("NumFrames") && !w.contains("NumMarkers")),
        "{name}: {:?}",
        take.warnings
    );
}

#[test]
fn opensim_rajagopal_first_line_with_two_spaces() {
    check("opensim_rajagopal_two_spaces.trc", ["R.Shoulder", "L.Shoulder"], 100.0, 1, None);
}

#[test]
fn opencap_and_pose2sim_augmenter() {
    check("opencap_pose2sim_lstm.trc", ["RHip", "r.ASIS_study"], 60.0, 1, None);
}

#[test]
fn matlab_header_values_two_tabs_apart() {
    check("matlab_values_two_tabs_apart.trc", ["C7", "CLAV"], 100.0, 1, None);
}

#[test]
fn mokka_btk_trailing_tabs_and_spaces() {
    check("mokka_btk_trailing_tabs.trc", ["RFHD", "LBHD"], 100.0, 1, Some(1));
}

#[test]
fn cortex_padded_header_counts() {
    check("cortex_padded_counts.trc", ["R.Shoulder", "R.Offset"], 100.0, 1, Some(1));
}

#[test]
fn pose2sim_triangulation_from_frame_zero() {
    check("pose2sim_triangulation.trc", ["RHip", "RKnee"], 60.0, 0, None);
}

/// A header value left empty is still an empty value: the MATLAB rule (non-empty values one per key)
/// must not shift the others onto the wrong keys when one is missing.
#[test]
fn an_empty_header_value_does_not_shift_the_others() {
    let s = "PathFileType\t4\t(X/Y/Z)\tt\nDataRate\tCameraRate\tNumFrames\tUnits\n100\t\t1\tmm\nFrame#\tTime\tA\n\t\tX1\tY1\tZ1\n1\t0\t1\t2\t3\n";
    let take = mocapseg::read::trc::read(std::path::Path::new("t.trc"), s.as_bytes()).unwrap();
    // shifted, NumFrames would be `mm` (refused) and the unit the default
    assert_eq!((take.frame_rate, take.source.unit.as_str()), (100.0, "mm"));
    assert!(take.warnings.is_empty(), "{:?}", take.warnings);
}
