//! A malformed corpus generated from the real BVH files: truncations, wrong value counts, absurd frame
//! counts, garbage and flipped bytes, non-UTF-8 names, NaN/inf. Every case must come back as `Ok` (with
//! consistent arrays) or as an error that names a line; never a panic (checked with `catch_unwind`). A
//! proptest adds random mutations.

use std::path::Path;

use mocapseg::read::ReadOptions;
use proptest::prelude::*;

#[path = "support/malformed.rs"]
mod malformed;
#[path = "support/shared_data.rs"]
mod shared_data;
use malformed::{Expect, Holds, Position, Rng};

fn data(name: &str) -> Option<Vec<u8>> {
    shared_data::read(&format!("bvh/{name}")).map(|(_, b)| b)
}

#[derive(Default, Debug)]
struct Tally {
    ok: usize,
    err: usize,
}

/// A refusal names the mutant and a line; an Ok take holds a skeleton that fits its counts.
const EXPECT: Expect = Expect { files: &["mutant.bvh"], position: Position::Line, holds: Holds::Skeleton };

/// Reads `bytes` under the shared harness (`tests/support/malformed.rs`), which fails the test with `what`;
/// counts the outcome in `tally`.
fn check(bytes: &[u8], what: &str, tally: &mut Tally) {
    let opts = ReadOptions { bvh_unit: None, ..Default::default() };
    if malformed::check(&EXPECT, what, || mocapseg::read::bvh::read(Path::new("mutant.bvh"), bytes, &opts)) {
        tally.err += 1;
    } else {
        tally.ok += 1;
    }
}

fn line_starts(b: &[u8]) -> Vec<usize> {
    std::iter::once(0).chain(b.iter().enumerate().filter(|(_, c)| **c == b'\n').map(|(i, _)| i + 1)).collect()
}

#[test]
fn truncations_at_every_line_of_a_small_file_and_sampled_in_large_ones() {
    let mut tally = Tally::default();
    for (name, every) in [
        ("bandai1_walk_normal_002.bvh", true),
        ("mixamo_warrok_run.bvh", true),
        ("cmu_131_01_bvh11.bvh", false),
        ("mixamo_mia_sitToStand.bvh", false),
        // Large enough for the two-half parallel path, so its fallback is exercised too.
        ("cmu_01_01_mb.bvh", false),
    ] {
        let Some(b) = data(name) else { return };
        let starts = line_starts(&b);
        let mut rng = Rng(0x1234_5678 ^ b.len() as u64);
        let cuts: Vec<usize> = if every {
            // Every line start, and the middle of every line.
            starts.windows(2).flat_map(|w| [w[0], (w[0] + w[1]) / 2]).collect()
        } else {
            (0..if b.len() > 1_000_000 { 40 } else { 150 }).map(|_| rng.below(b.len())).collect()
        };
        for cut in cuts {
            check(&b[..cut], &format!("{name} cut at byte {cut}"), &mut tally);
        }
    }
    // Cutting a real file anywhere but after its last row must be refused: cuts are many, Ok ones few.
    assert!(tally.err > 10 * tally.ok, "{tally:?}");
}

#[test]
fn value_counts_frames_garbage_flips_names_and_non_finite_values() {
    let mut tally = Tally::default();
    for name in ["bandai1_walk_normal_002.bvh", "mixamo_beta_walking.bvh", "20tab_mocapbank.bvh"] {
        let Some(b) = data(name) else { return };
        let text = String::from_utf8(b.clone()).unwrap();
        let lines: Vec<&str> = text.split_inclusive('\n').collect();
        let motion = lines.iter().position(|l| l.starts_with("MOTION")).unwrap();
        let first_row = motion + 3;
        let mut rng = Rng(0xdead_beef ^ b.len() as u64);
        let join = |ls: &[String]| ls.concat().into_bytes();
        let owned: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        let mut errors_expected = 0;
        for _ in 0..20 {
            // Drop or add one value in a random row.
            let r = first_row + rng.below(lines.len() - first_row);
            let mut m = owned.clone();
            let mut vals: Vec<&str> = m[r].split_whitespace().collect();
            if rng.next() & 1 == 0 {
                vals.remove(rng.below(vals.len()));
            } else {
                vals.insert(rng.below(vals.len()), "1.5");
            }
            m[r] = vals.join(" ") + "\n";
            let before = tally.err;
            check(&join(&m), &format!("{name}: row {r} with a value more or less"), &mut tally);
            assert_eq!(tally.err, before + 1, "{name}: a row with a wrong count must be refused");
            errors_expected += 1;
            // NaN / inf in a row.
            let mut m = owned.clone();
            let mut vals: Vec<String> = m[r].split_whitespace().map(String::from).collect();
            let k = rng.below(vals.len());
            vals[k] = ["nan", "inf", "-inf", "NaN", "1e400"][rng.below(5)].to_string();
            m[r] = vals.join(" ") + "\n";
            let before = tally.err;
            check(&join(&m), &format!("{name}: non-finite in row {r}"), &mut tally);
            assert_eq!(tally.err, before + 1, "{name}: a non-finite value must be refused");
        }
        // Absurd frame counts.
        for frames in ["4000000000", "18446744073709551615", "99999999999999999999999", "-5", "1e9"] {
            let mut m = owned.clone();
            m[motion + 1] = format!("Frames: {frames}\n");
            let before = tally.err;
            check(&join(&m), &format!("{name}: Frames: {frames}"), &mut tally);
            assert_eq!(tally.err, before + 1, "{name}: Frames: {frames} must be refused");
        }
        // Garbage bytes inserted, bytes flipped.
        for _ in 0..60 {
            rng.garbage_and_flips(&b, name, |m, what| check(m, what, &mut tally));
        }
        // A non-UTF-8 byte in every joint name: read, with a warning per name.
        let mut m = owned.clone();
        let mut names = 0;
        for l in m.iter_mut().take(motion) {
            if let Some(rest) = l.trim_start().strip_prefix("JOINT ") {
                *l = format!("JOINT \u{1}{rest}").replace('\u{1}', "\u{fffd}");
                names += 1;
            }
        }
        let mut bytes = join(&m);
        // Turn each U+FFFD (EF BF BD) into a lone 0xFF: invalid UTF-8.
        let mut i = 0;
        while i + 3 <= bytes.len() {
            if bytes[i..i + 3] == [0xEF, 0xBF, 0xBD] {
                bytes.splice(i..i + 3, [0xFF]);
            }
            i += 1;
        }
        let t = mocapseg::read::bvh::read(Path::new("n.bvh"), &bytes, &ReadOptions::default()).unwrap();
        assert_eq!(t.warnings.iter().filter(|w| w.contains("not UTF-8")).count(), names, "{name}");
        assert!(errors_expected > 0);
    }
    eprintln!("{tally:?}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, .. ProptestConfig::default() })]
    #[test]
    fn random_mutations_never_panic(m in malformed::mutation()) {
        let Some(mut b) = data("bandai1_walk_normal_002.bvh") else { return Ok(()) };
        m.apply(&mut b);
        let mut tally = Tally::default();
        check(&b, "a random mutation", &mut tally);
    }
}
