//! A malformed corpus generated from the real TRC files: truncations, garbage and flipped bytes, words in
//! number cells, absurd header counts, a missing header. Every case must come back as `Ok` (with arrays
//! that fit the counts) or as an error that names a line; never a panic (checked with `catch_unwind`). A
//! proptest adds random mutations.

use std::path::Path;

use mocapseg::Error;
use proptest::prelude::*;

#[path = "support/malformed.rs"]
mod malformed;
#[path = "support/shared_data.rs"]
mod shared_data;
use malformed::{Expect, Holds, Position, Rng};

fn data(name: &str) -> Option<Vec<u8>> {
    shared_data::read(&format!("trc/{name}")).map(|(_, b)| b)
}

/// A refusal names the mutant and a line; an Ok take holds markers that fit its counts.
const EXPECT: Expect = Expect { files: &["mutant.trc"], position: Position::Line, holds: Holds::Markers };

/// Reads `bytes` under the shared harness (`tests/support/malformed.rs`); returns whether it was refused.
fn check(bytes: &[u8], what: &str) -> bool {
    malformed::check(&EXPECT, what, || mocapseg::read::trc::read(Path::new("mutant.trc"), bytes))
}

const FILES: [&str; 6] = [
    "btk_kaydara_Knee.trc",
    "btk_motek_ballet_reduced.trc",
    "btk_nomarkers_10002-20130731010438-Unnamed.trc",
    "osim_dataWithNaNsOfDifferentCases.trc",
    "osim_mokka_dataWithBlanksForMissingMarkers.trc",
    "osim_subject01_walk1.trc",
];

#[test]
fn truncations_garbage_and_flips() {
    for name in FILES {
        let Some(b) = data(name) else { return };
        let mut rng = Rng(0x7ac3 ^ b.len() as u64);
        // Cut inside the first five lines (the header): always refused.
        let header_end = b.iter().enumerate().filter(|(_, c)| **c == b'\n').nth(3).map(|(i, _)| i).unwrap();
        for cut in (0..header_end).step_by(7) {
            assert!(
                check(&b[..cut], &format!("{name} cut at byte {cut}")),
                "{name}: header cut at {cut} read"
            );
        }
        for _ in 0..60 {
            let cut = rng.below(b.len());
            check(&b[..cut], &format!("{name} cut at byte {cut}"));
            rng.garbage_and_flips(&b, name, check);
        }
    }
}

#[test]
fn words_in_number_cells_and_absurd_counts() {
    for name in FILES {
        let Some(b) = data(name) else { return };
        let text = String::from_utf8(b).unwrap();
        let lines: Vec<String> = text.split_inclusive('\n').map(String::from).collect();
        let first_row =
            lines.iter().position(|l| l.split('\t').next().is_some_and(|c| c.trim() == "1")).unwrap();
        let mut rng = Rng(0xbeef ^ text.len() as u64);
        for _ in 0..10 {
            let r = first_row + rng.below(lines.len() - first_row);
            let mut m = lines.clone();
            let mut cells: Vec<String> = m[r].split('\t').map(String::from).collect();
            let k = 2 + rng.below(cells.len().saturating_sub(3).max(1));
            cells[k] = ["abc", "inf", "-inf", "1e400", "1.2.3"][rng.below(5)].to_string();
            m[r] = cells.join("\t");
            if !m[r].ends_with('\n') {
                m[r].push('\n');
            }
            let what = format!("{name}: {:?} in row {}", cells[k], r + 1);
            assert!(check(m.concat().as_bytes(), &what), "{what}: read");
            let e =
                mocapseg::read::trc::read(Path::new("x.trc"), m.concat().as_bytes()).unwrap_err().to_string();
            assert!(e.contains(&format!("line {}", r + 1)), "{what}: {e}");
        }
        // Absurd header counts: the counts come from the rows, so these read (with a warning).
        for n in ["4000000000", "18446744073709551615", "99999999999999999999999", "-5"] {
            let mut m = lines.clone();
            let keys: Vec<&str> = m[1].split('\t').map(str::trim).collect();
            let mut vals: Vec<String> = m[2].split('\t').map(|s| s.trim().to_string()).collect();
            let i = keys.iter().position(|k| *k == "NumMarkers").unwrap();
            vals[i] = n.to_string();
            m[2] = vals.join("\t") + "\n";
            let refused = check(m.concat().as_bytes(), &format!("{name}: NumMarkers {n}"));
            // A number that is no u64 is refused at line 3; a big one is a warning.
            assert_eq!(refused, n.parse::<u64>().is_err(), "{name}: NumMarkers {n}");
        }
    }
}

#[test]
fn a_wide_row_cannot_make_a_huge_take() {
    // One row with 30 000 markers, then 100 000 short rows: 3e9 samples from 1.2 MB must be refused.
    let mut s =
        String::from("PathFileType\t4\t(X/Y/Z)\tx\nDataRate\tUnits\n100\tmm\nFrame#\tTime\nX1\n\n1\t0");
    s.push_str(&"\t1".repeat(90_000));
    s.push('\n');
    for f in 2..100_000 {
        s.push_str(&format!("{f}\t0\n"));
    }
    let e = mocapseg::read::trc::read(Path::new("w.trc"), s.as_bytes()).unwrap_err();
    assert!(matches!(e, Error::Limit { .. }), "{e}");
}

/// The files of `tests/malformed/trc/`: inputs the fuzzer (`fuzz/`, target `trc`) found the reader wrong
/// on, each refused now with its line.
#[test]
fn fuzz_findings_are_refused_with_their_line() {
    for (p, bytes) in malformed::findings("trc") {
        assert!(check(&bytes, &p.display().to_string()), "{}: read, expected a refusal", p.display());
    }
}

/// Fuzz finding 11 (target `convert`): a take whose first data row is frame -30551019 read, and the TRC
/// written from it (OrigDataStartFrame -30551019) was refused on reading back. A negative start frame is a
/// frame number like the Frame# column's, and the round trip keeps it.
#[test]
fn a_negative_first_frame_writes_and_reads_back() {
    let s = b"PathFileType\t4t\nRaA\tCameraRate\taaSr\n5\t1\t1103\nFrame#\t4\n\x0b-030551019\t4";
    let take = mocapseg::read::trc::read(Path::new("neg.trc"), s).unwrap();
    assert_eq!(take.first_frame, -30551019);
    let text = mocapseg::write::trc::to_string(&take, "back.trc").unwrap();
    assert!(text.lines().nth(2).is_some_and(|l| l.split('\t').nth(6) == Some("-30551019")), "{text}");
    let back = mocapseg::read::trc::read(Path::new("back.trc"), text.as_bytes()).unwrap();
    assert_eq!((back.first_frame, back.frames), (take.first_frame, take.frames));
    let e = mocapseg::read::trc::read(
        Path::new("f.trc"),
        b"PathFileType\t4\nDataRate\tOrigDataStartFrame\n100\t1.5\nFrame#\tTime\n",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("f.trc: line 3: OrigDataStartFrame '1.5': expected a whole frame number"), "{e}");
}

/// The bound is the largest f32 in metres: 1e42 mm (1e39 m) is refused; 1.7e41 mm (1.7e38 m, fuzz finding
/// 14: what the TRC writer wrote from a C3D take's f32 metres) reads, writes and reads back.
#[test]
fn a_coordinate_beyond_f32_is_refused_not_made_infinite() {
    let trc = |v: &str| {
        format!("PathFileType\t4\t(X/Y/Z)\tx\nDataRate\tUnits\n100\tmm\nFrame#\tTime\tA\n\n1\t0\t{v}\t0\t0\n")
    };
    let e = mocapseg::read::trc::read(Path::new("big.trc"), trc("1e42").as_bytes()).unwrap_err().to_string();
    assert!(
        e.contains("big.trc: line 6")
            && e.contains("out of range")
            && e.contains("at most 3.4028234663852886e41"),
        "{e}"
    );
    let take = mocapseg::read::trc::read(Path::new("big.trc"), trc("1.7e41").as_bytes()).unwrap();
    let x = take.markers.as_ref().unwrap().position(0)[0];
    assert!(x.is_finite() && (x as f64 / 1.7e38 - 1.0).abs() < 1e-6, "{x}");
    let text = mocapseg::write::trc::to_string(&take, "back.trc").unwrap();
    let back = mocapseg::read::trc::read(Path::new("back.trc"), text.as_bytes()).unwrap();
    assert_eq!(back.markers.unwrap().position(0)[0], x);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, .. ProptestConfig::default() })]
    #[test]
    fn random_mutations_never_panic(m in malformed::mutation()) {
        let Some(mut b) = data("osim_dataWithNaNsOfDifferentCases.trc") else { return Ok(()) };
        m.apply(&mut b);
        check(&b, "a random mutation");
    }
}
