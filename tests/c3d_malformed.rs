//! A generated corpus of damaged C3D files, made from real ones: truncations at every section boundary and
//! at many offsets, wrong counts, absurd frame counts, garbage, non-UTF-8 labels and flipped bytes. Every
//! mutant reads to `Ok` (maybe with warnings) or to an `Err` that names a byte offset, never a panic
//! (checked with `catch_unwind`); every `Ok` take writes back (or refuses cleanly) and its output reads.
//! Proptest adds random mutations.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use mocapseg::read::c3d;

#[path = "support/malformed.rs"]
mod malformed;
#[path = "support/shared_data.rs"]
mod shared_data;

fn data_dir() -> Option<PathBuf> {
    shared_data::path("c3d")
}

/// Small real files covering every processor, both storages, a late parameter section, stale records and
/// a corrupt section.
const SEEDS: &[&str] = &[
    "c3dorg-s02_pc_int.c3d",
    "c3dorg-s02_dec_real.c3d",
    "c3dorg-s02_sgi_int.c3d",
    "c3dorg-s02_sgi_real.c3d",
    "c3dorg-s16_simi_basketball.c3d",
    "c3dorg-s08_TESTBPI_paramblock11.c3d",
    "c3dorg-s18_bad_parameter_section.c3d",
];

#[derive(Default, Debug)]
struct Tally {
    ok: usize,
    err: usize,
    ok_with_warnings: usize,
    written: usize,
}

/// Reads one mutant; panics (failing the test) if the reader or writer panics or an error has no offset.
fn check(name: &str, what: &str, bytes: &[u8], tally: &mut Tally) {
    let path = Path::new("mutant.c3d");
    let result = catch_unwind(AssertUnwindSafe(|| c3d::read(path, bytes)));
    let result = match result {
        Ok(r) => r,
        Err(_) => panic!("{name}: reader panicked on mutant {what}"),
    };
    match result {
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.contains("byte "), "{name} {what}: error without a byte offset: {msg}");
            tally.err += 1;
        }
        Ok(take) => {
            tally.ok += 1;
            tally.ok_with_warnings += !take.warnings.is_empty() as usize;
            let written = catch_unwind(AssertUnwindSafe(|| mocapseg::write::c3d::to_bytes(&take)));
            match written {
                Err(_) => panic!("{name}: writer panicked on the take of mutant {what}"),
                Ok(Err(_)) => {}
                Ok(Ok(out)) => {
                    let back = catch_unwind(AssertUnwindSafe(|| c3d::read(path, &out)));
                    match back {
                        Ok(Ok(b)) => {
                            assert_eq!(b.frames, take.frames, "{name} {what}: frames after writing");
                            tally.written += 1;
                        }
                        Ok(Err(e)) => panic!("{name} {what}: our own output does not read: {e}"),
                        Err(_) => panic!("{name} {what}: reader panicked on our own output"),
                    }
                }
            }
        }
    }
}

fn boundaries(bytes: &[u8]) -> Vec<usize> {
    let mut cuts = vec![0, 1, 2, 3, 4, 10, 100, 300, 511, 512, 513, 516, 517];
    let pblock = bytes[0] as usize;
    let pstart = pblock.saturating_sub(1) * 512;
    let data_block = u16::from_le_bytes([bytes[16], bytes[17]]) as usize;
    let dbe = u16::from_be_bytes([bytes[16], bytes[17]]) as usize;
    for base in [pstart, (data_block.max(1) - 1) * 512, (dbe.max(1) - 1) * 512] {
        for d in [0usize, 1, 2, 3, 4, 5, 6, 511, 512, 513] {
            cuts.push(base + d);
            cuts.push(base.saturating_sub(d));
        }
    }
    // Every block boundary and, between them, every 97th byte.
    cuts.extend((0..bytes.len()).step_by(512));
    cuts.extend((0..bytes.len()).step_by(97));
    cuts.push(bytes.len() - 1);
    cuts.sort_unstable();
    cuts.dedup();
    cuts.retain(|&c| c < bytes.len());
    cuts
}

#[test]
fn generated_corpus_never_panics() {
    let Some(dir) = data_dir() else { return };
    let mut tally = Tally::default();
    let mut mutants = 0usize;
    for name in SEEDS {
        let original = std::fs::read(dir.join(name)).expect("seed file");
        let mut run = |what: String, bytes: &[u8]| {
            mutants += 1;
            check(name, &what, bytes, &mut tally);
        };
        // Truncations.
        for cut in boundaries(&original) {
            run(format!("truncated at {cut}"), &original[..cut]);
        }
        // Wrong counts in the header: points, analog, first/last frame, scale, data start, rate, events,
        // in both byte orders.
        for word in [1usize, 2, 3, 4, 5, 7, 8, 9, 10, 11, 12, 150, 151] {
            for v in [0u16, 1, 2, 0x7fff, 0x8000, 0xfffe, 0xffff, 0x0101] {
                let mut b = original.clone();
                let o = 2 * (word - 1);
                b[o..o + 2].copy_from_slice(&v.to_le_bytes());
                run(format!("header word {word} = {v:#x}"), &b);
            }
        }
        // Flipped and overwritten bytes through the header and the parameter section.
        let pblock = original[0] as usize;
        let pend = ((pblock.max(1) - 1) * 512 + original[(pblock.max(1) - 1) * 512 + 2] as usize * 512 + 512)
            .min(original.len());
        for pos in (0..pend).step_by(5) {
            for v in [original[pos] ^ 0xff, 0x00, 0x80, 0xff] {
                if v == original[pos] {
                    continue;
                }
                let mut b = original.clone();
                b[pos] = v;
                run(format!("byte {pos} = {v:#x}"), &b);
            }
        }
        // Non-UTF-8 labels: every byte of a 16-byte window in the parameter section set to 0xe9 (Latin-1 é)
        // or 0xc3 (a lone UTF-8 lead byte).
        let pstart = (pblock.max(1) - 1) * 512;
        for start in (pstart + 4..pend.saturating_sub(16)).step_by(64) {
            for v in [0xe9u8, 0xc3] {
                let mut b = original.clone();
                b[start..start + 16].iter_mut().for_each(|x| *x = v);
                run(format!("bytes {start}..+16 = {v:#x}"), &b);
            }
        }
        // Garbage: a pseudo-random body after a valid-looking first two bytes, and after the header.
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        for k in 0..20 {
            let mut b: Vec<u8> = (0..original.len() / (k + 1)).map(|_| next() as u8).collect();
            if b.len() > 1 {
                b[1] = 0x50;
            }
            run(format!("garbage {k}"), &b);
            let mut c = original.clone();
            for x in c.iter_mut().skip(512) {
                *x = next() as u8;
            }
            run(format!("garbage after header {k}"), &c);
        }
    }
    eprintln!("{mutants} mutants: {tally:?}");
    assert!(mutants > 5000, "corpus too small: {mutants}");
    assert!(tally.ok > 0 && tally.err > 0, "both outcomes expected: {tally:?}");
}

mod random {
    use super::*;
    use proptest::prelude::*;

    fn seed(name: &str) -> Option<Vec<u8>> {
        data_dir().map(|d| std::fs::read(d.join(name)).expect("seed"))
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]
        #[test]
        fn random_mutations_never_panic(
            which in 0usize..SEEDS.len(),
            edits in proptest::collection::vec((0usize..16_384, any::<u8>()), 1..40),
            cut in proptest::option::of(0usize..100_000),
        ) {
            let Some(mut bytes) = seed(SEEDS[which]) else { return Ok(()) };
            for (pos, v) in edits {
                let p = pos % bytes.len();
                bytes[p] = v;
            }
            if let Some(c) = cut {
                bytes.truncate(c % (bytes.len() + 1));
            }
            let mut tally = Tally::default();
            check(SEEDS[which], "random", &bytes, &mut tally);
        }
    }
}

/// A header whose parameter-section pointer (byte 0) names a block of data: refused with one error naming
/// the cause, not read as garbage parameters with a string of warnings (issue #14).
#[test]
fn a_lost_parameter_section_is_refused_naming_it() {
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/c3dorg-s03_gait-pig.c3d");
    let mut bytes = std::fs::read(sample).unwrap();
    assert!(c3d::read(Path::new("pig.c3d"), &bytes).is_ok());
    bytes[0] ^= 0xff;
    let e = c3d::read(Path::new("pig.c3d"), &bytes).unwrap_err().to_string();
    assert!(e.starts_with("pig.c3d: byte 0: the parameter section cannot be found"), "{e}");
    assert!(!e.contains('\n'), "{e}");
}

/// A header whose parameter-section pointer names a block past the end of the file (a fuzz finding: a 3-KB
/// file then claimed 60,453 markers from its header alone, and the TRC writer took over a second on it):
/// refused in one line naming the cause; the file cut before its parameter section likewise.
#[test]
fn a_header_pointing_past_the_end_is_refused() {
    let e = c3d::read(
        Path::new("f.c3d"),
        &std::fs::read(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/malformed/c3d/fuzz-header-past-the-end.c3d"),
        )
        .unwrap(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("f.c3d: byte 0: the parameter section cannot be found"), "{e}");
    assert!(e.contains("past the end of the file (3238 bytes, 7 blocks)") && !e.contains('\n'), "{e}");
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/c3dorg-s03_gait-pig.c3d");
    let bytes = std::fs::read(sample).unwrap();
    let e = c3d::read(Path::new("cut.c3d"), &bytes[..512]).unwrap_err().to_string();
    assert!(e.contains("the parameter section cannot be found") && e.contains("past the end"), "{e}");
}

/// Fuzz finding 10: a count held in a float parameter past what 16 bits hold, in a take of no frames, so
/// that the data section's length bounds nothing. `ROTATION:USED` 3e7 made 30 million joints (32 s and
/// 10 GB; 1e12 aborted on a 24-TB allocation): the rotations are left, with a warning naming the count;
/// `POINT:USED` 3e7 is refused in one line. Rotations of a take of no frames are left too, and its
/// points and channels past their labels.
#[test]
fn counts_past_sixteen_bits_are_not_believed() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/malformed/c3d");
    let bytes = std::fs::read(dir.join("fuzz-rotation-count-3e7.c3d")).unwrap();
    let take = c3d::read(Path::new("r.c3d"), &bytes).unwrap();
    assert!(take.skeleton.is_none() || take.skeleton.as_ref().is_some_and(|s| s.joints.is_empty()));
    assert!(
        take.warnings.iter().any(|w| w.contains("ROTATION:USED 30000000 is not a segment count")),
        "{:?}",
        take.warnings
    );
    // Fuzz finding 12: 32,277 segments (21 labels) and no frame to pose them; every writer then took
    // 0.45 s in the fuzzer's instrumented build. No frames: no rotations.
    let bytes = std::fs::read(dir.join("fuzz-rotation-segments-without-frames.c3d")).unwrap();
    let take = c3d::read(Path::new("r.c3d"), &bytes).unwrap();
    assert!(take.skeleton.is_none() && take.frames == 0);
    assert!(
        take.warnings
            .iter()
            .any(|w| w == "ROTATION: 32277 segments but the take has no frames: rotations not read"),
        "{:?}",
        take.warnings
    );
    // Fuzz finding 13: a header of 65,499 points, no labels and no frames; no point is made up.
    let bytes = std::fs::read(dir.join("fuzz-points-without-frames.c3d")).unwrap();
    let take = c3d::read(Path::new("p.c3d"), &bytes).unwrap();
    assert!(take.markers.as_ref().is_none_or(|m| m.count() == 0) && take.frames == 0);
    assert!(
        take.warnings.iter().any(|w| w
            == "the take has no frames, and POINT:LABELS names 0 of its 65499 points; kept the named ones"),
        "{:?}",
        take.warnings
    );
    assert!(
        take.warnings
            .iter()
            .any(|w| w.ends_with("guessed mm from no coordinate to judge by, so the C3D default"))
    );
    let bytes = std::fs::read(dir.join("fuzz-point-count-3e7.c3d")).unwrap();
    let e = c3d::read(Path::new("p.c3d"), &bytes).unwrap_err().to_string();
    assert!(e.starts_with("p.c3d: byte 2: POINT:USED 30000000 is not a point count"), "{e}");
    assert!(!e.contains('\n'), "{e}");
}

/// Every sample flagged invalid although the coordinates are real (Simi): no motion and a warning naming
/// the option; with the option, the coordinates are points and a warning says so.
#[test]
fn flagged_samples_are_read_only_when_asked() {
    let Some(d) = data_dir() else { return };
    let path = d.join("c3dorg-s16_simi_basketball.c3d");
    let plain = c3d::open(&path).unwrap();
    let m = plain.markers.as_ref().unwrap();
    assert!(m.residuals().all(|r| r < 0.0));
    assert!(plain.warnings.iter().any(|w| w.contains("--ignore-residual")), "{:?}", plain.warnings);
    let read = c3d::open_with(&path, &c3d::Options { ignore_residual: true }).unwrap();
    let m = read.markers.as_ref().unwrap();
    let valid = m.residuals().filter(|r| *r >= 0.0).count();
    assert!(valid > m.sample_count() / 2, "{valid} of {}", m.sample_count());
    assert!(m.positions().zip(m.residuals()).all(|(p, r)| r < 0.0 || p.iter().all(|v| v.is_finite())));
    assert!(read.warnings.iter().any(|w| w.contains("read as valid points")), "{:?}", read.warnings);
}

/// The files of `tests/malformed/c3d/`: inputs the fuzzer (`fuzz/`, targets `c3d` and `convert`) found the
/// reader wrong on: each reads, or is refused with a byte offset, in well under the fuzzer's second (here
/// 5 s, for a test build on a loaded machine), and every writer takes what it reads.
#[test]
fn fuzz_findings_read_quickly_or_are_refused() {
    for (p, bytes) in malformed::findings("c3d") {
        let name = p.display().to_string();
        let start = std::time::Instant::now();
        let (tx, rx) = std::sync::mpsc::channel();
        let worker = std::thread::spawn(move || {
            let mut tally = Tally::default();
            check(&name, "fuzz finding", &bytes, &mut tally);
            if let Ok(take) = c3d::read(Path::new("finding.c3d"), &bytes) {
                let _ = mocapseg::write::gltf::to_glb(&take, &Default::default());
                let _ = mocapseg::write::usd::to_string(&take, &Default::default());
                let _ = mocapseg::write::bvh::to_string(&take);
                let _ = mocapseg::write::trc::to_string(&take, "finding.trc");
            }
            let _ = tx.send(());
        });
        let done = rx.recv_timeout(std::time::Duration::from_secs(5));
        assert!(done.is_ok(), "{}: not read and written within 5 s", p.display());
        worker.join().expect("no panic");
        eprintln!("{}: {:.2} s", p.display(), start.elapsed().as_secs_f64());
    }
}

/// Found while the Take came to keep integer samples as the file's words (session 9, by reading the fuzz
/// corpus's C3D inputs with the builds before and after, not by the fuzzer): this int file's `POINT:SCALE`
/// (about 1e36) takes every coordinate past f32. Each sample is then a gap, as in float storage, and not
/// an infinite point with a valid residual; the take says that no sample is valid.
#[test]
fn an_int_coordinate_scaled_past_f32_is_a_gap() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/malformed/c3d/int-scale-past-f32.c3d");
    let take = c3d::read(&path, &std::fs::read(&path).unwrap()).unwrap();
    assert_eq!(take.source.storage.as_deref(), Some("int"));
    malformed::take_fits(&take, malformed::Holds::Markers, "int-scale-past-f32.c3d");
    let m = take.markers.as_ref().unwrap();
    assert_eq!(m.sample_count(), 37);
    assert!(m.residuals().all(|r| r < 0.0) && m.positions().all(|p| p.iter().all(|v| v.is_nan())));
    assert!(take.warnings.iter().any(|w| w.contains("all 37 samples are invalid")), "{:?}", take.warnings);
}
