//! A malformed corpus generated from the real ASF/AMC files: truncations, garbage and flipped bytes, value
//! counts off by one, words and non-finite numbers in place of values. Every case must come back as `Ok`
//! (with arrays that fit the counts) or as an error that names a line; never a panic (`catch_unwind`).

use std::path::Path;

use mocapseg::read::acclaim;

#[path = "support/malformed.rs"]
mod malformed;
#[path = "support/shared_data.rs"]
mod shared_data;
use malformed::{Expect, Holds, Position, Rng};

fn data(name: &str) -> Option<Vec<u8>> {
    shared_data::read(&format!("asfamc/{name}")).map(|(_, b)| b)
}

/// A refusal names the ASF or the AMC and a line; an Ok take holds a skeleton that fits its counts.
const EXPECT: Expect =
    Expect { files: &["s.asf", "s_01.amc"], position: Position::Line, holds: Holds::Skeleton };

/// Reads an ASF (and an AMC with it) under the shared harness (`tests/support/malformed.rs`); returns
/// whether it was refused.
fn check(asf: &[u8], amc: Option<&[u8]>, what: &str) -> bool {
    let (pa, pm) = (Path::new("s.asf"), Path::new("s_01.amc"));
    malformed::check(&EXPECT, what, || match amc {
        Some(m) => acclaim::read_amc(pa, asf, pm, m),
        None => acclaim::read_asf(pa, asf),
    })
}

#[test]
fn asf_truncations_garbage_and_flips() {
    let Some(asf) = data("hdm05_bd.asf") else { return };
    let mut rng = Rng(0xa5f ^ asf.len() as u64);
    let mut refused = 0;
    let starts: Vec<usize> =
        asf.iter().enumerate().filter(|(_, c)| **c == b'\n').map(|(i, _)| i + 1).collect();
    for &cut in &starts {
        refused += usize::from(check(&asf[..cut], None, &format!("ASF cut at byte {cut}")));
    }
    // Cut anywhere before the end of the hierarchy, a bone is missing from it or unfinished.
    assert!(refused > starts.len() / 2, "{refused} of {}", starts.len());
    for _ in 0..200 {
        rng.garbage_and_flips(&asf, "ASF", |m, what| check(m, None, what));
    }
}

#[test]
fn amc_truncations_counts_words_and_flips() {
    let (Some(asf), Some(amc)) = (data("hdm05_bd.asf"), data("hdm05_bd_squat1Reps_001_120.amc")) else {
        return;
    };
    let mut rng = Rng(0xa3c ^ amc.len() as u64);
    for _ in 0..100 {
        let cut = rng.below(amc.len());
        check(&asf, Some(&amc[..cut]), &format!("AMC cut at byte {cut}"));
        rng.garbage_and_flips(&amc, "AMC", |m, what| check(&asf, Some(m), what));
    }
    // A bone line with a value more or less, or a word or a non-finite number in it: refused at its line.
    let text = String::from_utf8_lossy(&amc).into_owned();
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    for _ in 0..30 {
        let r = loop {
            let r = rng.below(lines.len());
            if lines[r].split_whitespace().count() > 1 {
                break r;
            }
        };
        let mut words: Vec<String> = lines[r].split_whitespace().map(String::from).collect();
        match rng.below(3) {
            0 => words.push("1.5".into()),
            1 => {
                words.pop();
            }
            _ => {
                let k = 1 + rng.below(words.len() - 1);
                words[k] = ["abc", "inf", "nan", "1e999"][rng.below(4)].into();
            }
        }
        let mut m: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        m[r] = words.join(" ") + "\r\n";
        let bytes = m.concat().into_bytes();
        let what = format!("AMC line {}: {:?}", r + 1, m[r].trim());
        assert!(check(&asf, Some(&bytes), &what), "{what}: read");
        let e =
            acclaim::read_amc(Path::new("s.asf"), &asf, Path::new("m.amc"), &bytes).unwrap_err().to_string();
        assert!(e.starts_with("m.amc: ") && e.contains(&format!("line {}", r + 1)), "{what}: {e}");
    }
    // Many frame numbers and nothing else: refused before the frames are allocated.
    let mut m = b":DEGREES\n".to_vec();
    for f in 1..200_000 {
        m.extend_from_slice(format!("{f}\n").as_bytes());
    }
    assert!(check(&asf, Some(&m), "frame numbers only"));
}
