//! A malformed corpus generated from the real ASF/AMC files: truncations, garbage and flipped bytes, value
//! counts off by one, words and non-finite numbers in place of values. Every case must come back as `Ok`
//! (with arrays that fit the counts) or as an error that names a line; never a panic (`catch_unwind`).

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use mocapseg::Error;
use mocapseg::read::acclaim;

fn data(name: &str) -> Option<Vec<u8>> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/asfamc").join(name);
    match std::fs::read(&p) {
        Ok(b) => Some(b),
        Err(_) => {
            eprintln!("skipping: {} is absent", p.display());
            None
        }
    }
}

/// Reads an ASF (and an AMC with it); fails on a panic, an error naming no line, or arrays that do not fit.
/// Returns whether it was refused.
fn check(asf: &[u8], amc: Option<&[u8]>, what: &str) -> bool {
    let (pa, pm) = (PathBuf::from("s.asf"), PathBuf::from("s_01.amc"));
    let r = catch_unwind(AssertUnwindSafe(|| match amc {
        Some(m) => acclaim::read_amc(&pa, asf, &pm, m),
        None => acclaim::read_asf(&pa, asf),
    }));
    match r {
        Err(_) => panic!("reader panicked on {what}"),
        Ok(Ok(take)) => {
            let sk = take.skeleton.as_ref().expect("skeleton");
            let n = take.frames * sk.joints.len();
            assert_eq!((sk.translations.len(), sk.rotations.len()), (n, n), "{what}");
            for (i, j) in sk.joints.iter().enumerate() {
                assert!(j.parent.is_none_or(|p| p < i), "{what}: joint order");
            }
            assert!(sk.rotations.iter().all(|q| q.coords.iter().all(|v| v.is_finite())), "{what}: finite");
            false
        }
        Ok(Err(e)) => {
            let ok = match &e {
                Error::Parse { place: mocapseg::Place::Line(l), .. } => *l >= 1,
                Error::Limit { message, .. } | Error::Unsupported { message, .. } => {
                    message.starts_with("line ")
                }
                _ => false,
            };
            assert!(ok, "{what}: error names no line: {e}");
            assert!(!e.to_string().contains('\n'), "{what}: {e}");
            true
        }
    }
}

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
        let mut m = asf.clone();
        let at = rng.below(m.len());
        let junk: Vec<u8> = (0..1 + rng.below(8)).map(|_| rng.next() as u8).collect();
        m.splice(at..at, junk);
        check(&m, None, &format!("ASF garbage at {at}"));
        let mut m = asf.clone();
        for _ in 0..1 + rng.below(4) {
            let i = rng.below(m.len());
            m[i] ^= 1 << rng.below(8);
        }
        check(&m, None, "ASF flipped bytes");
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
        let mut m = amc.clone();
        let at = rng.below(m.len());
        let junk: Vec<u8> = (0..1 + rng.below(8)).map(|_| rng.next() as u8).collect();
        m.splice(at..at, junk);
        check(&asf, Some(&m), &format!("AMC garbage at {at}"));
        let mut m = amc.clone();
        for _ in 0..1 + rng.below(4) {
            let i = rng.below(m.len());
            m[i] ^= 1 << rng.below(8);
        }
        check(&asf, Some(&m), "AMC flipped bytes");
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
