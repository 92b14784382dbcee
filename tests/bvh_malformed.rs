//! A malformed corpus generated from the real BVH files: truncations, wrong value counts, absurd frame
//! counts, garbage and flipped bytes, non-UTF-8 names, NaN/inf. Every case must come back as `Ok` (with
//! consistent arrays) or as an error that names a line; never a panic (checked with `catch_unwind`). A
//! proptest adds random mutations.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use mocapseg::Error;
use mocapseg::read::ReadOptions;
use proptest::prelude::*;

fn data(name: &str) -> Option<Vec<u8>> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/bvh").join(name);
    match std::fs::read(&p) {
        Ok(b) => Some(b),
        Err(_) => {
            eprintln!("skipping: {} is absent", p.display());
            None
        }
    }
}

#[derive(Default, Debug)]
struct Tally {
    ok: usize,
    err: usize,
}

/// Reads `bytes`; panics (failing the test) with `what` if the reader panicked, or if an error names no
/// line, or if an Ok take's arrays do not fit its counts.
fn check(bytes: &[u8], what: &str, tally: &mut Tally) {
    let path = PathBuf::from("mutant.bvh");
    let opts = ReadOptions { bvh_unit: None, ..Default::default() };
    let r = catch_unwind(AssertUnwindSafe(|| mocapseg::read::bvh::read(&path, bytes, &opts)));
    match r {
        Err(_) => panic!("reader panicked on {what}"),
        Ok(Ok(take)) => {
            let sk = take.skeleton.as_ref().expect("skeleton");
            assert_eq!(sk.translations.len(), take.frames * sk.joints.len(), "{what}");
            assert_eq!(sk.rotations.len(), take.frames * sk.joints.len(), "{what}");
            assert!(take.frame_rate.is_finite() && take.frame_rate > 0.0, "{what}");
            for (i, j) in sk.joints.iter().enumerate() {
                assert!(j.parent.is_none_or(|p| p < i), "{what}: joint order");
            }
            tally.ok += 1;
        }
        Ok(Err(e)) => {
            let names_line = match &e {
                Error::Parse { place: mocapseg::Place::Line(l), .. } => *l >= 1,
                Error::Limit { message, .. } => message.starts_with("line "),
                _ => false,
            };
            assert!(names_line, "{what}: error names no line: {e}");
            tally.err += 1;
        }
    }
}

fn line_starts(b: &[u8]) -> Vec<usize> {
    std::iter::once(0).chain(b.iter().enumerate().filter(|(_, c)| **c == b'\n').map(|(i, _)| i + 1)).collect()
}

/// A small deterministic generator (xorshift) so the corpus is the same on every run.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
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
            let mut m = b.clone();
            let at = rng.below(m.len());
            let n = 1 + rng.below(8);
            let junk: Vec<u8> = (0..n).map(|_| rng.next() as u8).collect();
            m.splice(at..at, junk);
            check(&m, &format!("{name}: garbage at {at}"), &mut tally);
            let mut m = b.clone();
            for _ in 0..1 + rng.below(4) {
                let i = rng.below(m.len());
                m[i] ^= 1 << rng.below(8);
            }
            check(&m, &format!("{name}: flipped bytes"), &mut tally);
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
    fn random_mutations_never_panic(
        edits in proptest::collection::vec((any::<u32>(), any::<u8>(), 0u8..3), 1..12),
        cut in any::<u32>(),
    ) {
        let Some(mut b) = data("bandai1_walk_normal_002.bvh") else { return Ok(()) };
        for (at, byte, kind) in edits {
            let i = at as usize % b.len().max(1);
            match kind {
                0 => b[i] = byte,
                1 => b.insert(i, byte),
                _ => { b.remove(i); }
            }
        }
        if cut % 3 == 0 {
            let n = cut as usize % (b.len() + 1);
            b.truncate(n);
        }
        let mut tally = Tally::default();
        check(&b, "a random mutation", &mut tally);
    }
}
