//! The malformed-input harness the readers' tests share (`tests/{trc,asfamc,bvh}_malformed.rs`,
//! `tests/gltf_read.rs`, `tests/fbx_read.rs`; the fuzzer's findings also in `c3d_malformed.rs` and
//! `bodies_json_malformed.rs`): a reader, given as a closure, runs under `catch_unwind`; a panic fails the
//! test; an `Ok` take must have arrays that fit its counts; a refusal must be one line that starts with the
//! file's name and names the place its format promises (a line, a byte offset). Also the deterministic
//! mutations (inserted garbage, flipped bits), the proptest edits, and the findings of
//! `tests/malformed/<format>/`. What a format's truncations must give (always refused, refused with a byte,
//! ...) stays in its own test; the real files come from `tests/support/shared_data.rs`.
#![allow(dead_code)] // each test crate uses its own part of it

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use mocapseg::{Error, Place, Take};
use proptest::prelude::*;

/// The files of `tests/malformed/<format>/` (inputs the fuzzer found a reader wrong on) and their bytes, by
/// name; fails when there is none, so that a lost directory cannot pass as an empty one.
pub fn findings(format: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/malformed").join(format);
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|entry| entry.expect("entry").path())
        .collect();
    paths.sort();
    assert!(!paths.is_empty(), "no finding in {}", dir.display());
    paths
        .into_iter()
        .map(|p| {
            let bytes = std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            (p, bytes)
        })
        .collect()
}

/// What a refusal must name after the file.
#[derive(Clone, Copy, Debug)]
pub enum Position {
    /// A line (text formats): a `Parse` error at a line ≥ 1, or a `Limit` or `Unsupported` error whose
    /// message starts with "line ".
    Line,
    /// A byte offset (binary formats): a `Parse` error at a byte, or a `Limit` or `Unsupported` error.
    Byte,
    /// The file only (FBX: ufbx's own errors name no place).
    File,
}

impl Position {
    fn named_by(self, e: &Error) -> bool {
        match (self, e) {
            (Position::Line, Error::Parse { place: Place::Line(l), .. }) => *l >= 1,
            (Position::Line, Error::Limit { message, .. } | Error::Unsupported { message, .. }) => {
                message.starts_with("line ")
            }
            (Position::Byte, Error::Parse { place: Place::Byte(_), .. }) => true,
            (Position::Byte, Error::Limit { .. } | Error::Unsupported { .. }) => true,
            (Position::File, _) => true,
            _ => false,
        }
    }
}

/// What a take read from a mutant must hold.
#[derive(Clone, Copy, Debug)]
pub enum Holds {
    Skeleton,
    Markers,
}

/// What a format's reader promises about a mutant.
#[derive(Clone, Copy, Debug)]
pub struct Expect {
    /// The names the reader is given: a refusal starts with one of them and ": ".
    pub files: &'static [&'static str],
    pub position: Position,
    pub holds: Holds,
}

/// Runs `read` on a mutant described by `what`; fails the test if it panicked, if a refusal is more than
/// one line, starts with no file of `expect` or names no position of `expect`, or if an `Ok` take's
/// arrays do not fit its counts ([`take_fits`]). Returns whether the mutant was refused.
pub fn check(expect: &Expect, what: &str, read: impl FnOnce() -> Result<Take, Error>) -> bool {
    match catch_unwind(AssertUnwindSafe(read)) {
        Err(_) => panic!("reader panicked on {what}"),
        Ok(Ok(take)) => {
            take_fits(&take, expect.holds, what);
            false
        }
        Ok(Err(e)) => {
            let text = e.to_string();
            assert!(expect.position.named_by(&e), "{what}: error names no {:?}: {text}", expect.position);
            assert!(
                expect.files.iter().any(|f| text.starts_with(&format!("{f}: "))),
                "{what}: error names none of {:?}: {text}",
                expect.files
            );
            assert!(!text.contains('\n'), "{what}: more than one line: {text}");
            true
        }
    }
}

/// Fails with `what` unless the take has what `holds` says and its arrays fit its counts: a finite
/// positive rate; a skeleton's samples `frames × joints`, every parent before its child, every rotation
/// finite; markers' positions, residuals and camera masks `frames × markers`, a label a marker, and a
/// sample a gap exactly when its position is not finite.
pub fn take_fits(take: &Take, holds: Holds, what: &str) {
    assert!(take.frame_rate.is_finite() && take.frame_rate > 0.0, "{what}: rate {}", take.frame_rate);
    match holds {
        Holds::Skeleton => assert!(take.skeleton.is_some(), "{what}: no skeleton"),
        Holds::Markers => assert!(take.markers.is_some(), "{what}: no markers"),
    }
    if let Some(sk) = &take.skeleton {
        let n = take.frames * sk.joints.len();
        assert_eq!((sk.translations.len(), sk.rotations.len()), (n, n), "{what}");
        for (i, j) in sk.joints.iter().enumerate() {
            assert!(j.parent.is_none_or(|p| p < i), "{what}: joint order");
        }
        assert!(sk.rotations.iter().all(|q| q.coords.iter().all(|v| v.is_finite())), "{what}: finite");
    }
    if let Some(m) = &take.markers {
        let n = take.frames * m.count();
        assert_eq!(m.lengths(), (n, n, n), "{what}");
        assert_eq!(m.labels.len(), m.count(), "{what}");
        for (p, r) in m.positions().zip(m.residuals()) {
            assert_eq!(r >= 0.0, p.iter().all(|v| v.is_finite()), "{what}: gap and position disagree");
        }
    }
}

/// A small deterministic generator (xorshift) so that a corpus is the same on every run.
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    /// Below `n` (0 when `n` is 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }

    /// `b` with 1 to 8 random bytes inserted at a random place, and that place.
    pub fn garbage(&mut self, b: &[u8]) -> (Vec<u8>, usize) {
        let mut m = b.to_vec();
        let at = self.below(m.len());
        let junk: Vec<u8> = (0..1 + self.below(8)).map(|_| self.next() as u8).collect();
        m.splice(at..at, junk);
        (m, at)
    }

    /// `b` with 1 to 4 random bits flipped.
    pub fn flipped(&mut self, b: &[u8]) -> Vec<u8> {
        let mut m = b.to_vec();
        for _ in 0..1 + self.below(4) {
            let i = self.below(m.len());
            m[i] ^= 1 << self.below(8);
        }
        m
    }

    /// One mutant with garbage inserted and one with flipped bits, each given to `check` with its
    /// description (`{name}: garbage at {at}`, `{name}: flipped bytes`).
    pub fn garbage_and_flips<R>(&mut self, b: &[u8], name: &str, mut check: impl FnMut(&[u8], &str) -> R) {
        let (m, at) = self.garbage(b);
        check(&m, &format!("{name}: garbage at {at}"));
        let m = self.flipped(b);
        check(&m, &format!("{name}: flipped bytes"));
    }
}

/// A proptest case's mutation of a file: each edit `(at, byte, kind)` overwrites (kind 0), inserts (1) or
/// removes (2) the byte at `at` modulo the length; then, when `cut` is a multiple of 3, the file is cut at
/// `cut` modulo its length + 1.
#[derive(Clone, Debug)]
pub struct Mutation {
    pub edits: Vec<(u32, u8, u8)>,
    pub cut: u32,
}

/// 1 to 11 edits and a cut, shrinking as proptest does.
pub fn mutation() -> impl Strategy<Value = Mutation> {
    (proptest::collection::vec((any::<u32>(), any::<u8>(), 0u8..3), 1..12), any::<u32>())
        .prop_map(|(edits, cut)| Mutation { edits, cut })
}

impl Mutation {
    pub fn apply(&self, b: &mut Vec<u8>) {
        for &(at, byte, kind) in &self.edits {
            let i = at as usize % b.len().max(1);
            match kind {
                0 => b[i] = byte,
                1 => b.insert(i, byte),
                _ => {
                    b.remove(i);
                }
            }
        }
        if self.cut.is_multiple_of(3) {
            let n = self.cut as usize % (b.len() + 1);
            b.truncate(n);
        }
    }
}
