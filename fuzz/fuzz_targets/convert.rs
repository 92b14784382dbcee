//! A whole `convert` from arbitrary bytes, in memory: the first byte picks the name the input goes by
//! (its extension is what `read::detect` falls back on: .c3d, .bvh, .trc, .asf) and whether the take is
//! analysed first (as `convert --episodes` does: segments, primitives, episodes, which runs the AVX2 /
//! AVX-512F inner loops of `segment`), on takes of at most `ANALYSED_FRAMES` frames so that one input stays
//! well under the one-second timeout; the rest is the file. The take is then written by every writer (GLB,
//! glTF, USD, BVH, C3D, TRC), with the annotation where there is one. No reader or writer may panic; a
//! refusal names the file; and what the BVH, C3D and TRC writers produce reads back.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use mocapseg::analysis::{self, BodySource, ModelChoice, Options, WholeBodyEpisodes};
use mocapseg::read::{self, ReadOptions};
use mocapseg::segment::Solver;
use mocapseg::understand::episodes::VotingExperts;
use mocapseg::understand::primitives::Quantizer;
use mocapseg::write::{bvh, c3d, gltf, trc, usd, usd_annotation};

mod common;

/// The longest take analysed (frames); longer ones are converted without analysis.
const ANALYSED_FRAMES: usize = 120;

/// `convert --episodes` with the command line's defaults (stroke primitives, whole-body cycles; the
/// campaigns in fuzz/README.md ran with `--codebook 8`, the default primitive then).
fn episodes() -> Options {
    Options {
        model: ModelChoice::parse("newton", 2).expect("newton"),
        solver: Solver::MaxErrorLinf(0.02),
        min_len: 2,
        max_len: None,
        bodies: BodySource::Auto,
        only: Vec::new(),
        exclude: Vec::new(),
        strict: false,
        solver_is_default: true,
        primitives: Some(Quantizer::Strokes),
        episodes: Some(VotingExperts::default()),
        whole_body: WholeBodyEpisodes::default(),
    }
}

fuzz_target!(|data: &[u8]| {
    let Some((&mode, bytes)) = data.split_first() else { return };
    let name = ["fuzz.c3d", "fuzz.bvh", "fuzz.trc", "fuzz.asf"][(mode & 3) as usize];
    let analyse = mode & 4 != 0;
    let path = Path::new(name);
    let take = match read::read_bytes(path, bytes, &ReadOptions::default()) {
        Ok(take) => take,
        Err(e) => {
            // what each reader's own target checks, and here: one line naming the file
            common::check_refusal(&e, name, common::Where::Any);
            return;
        }
    };
    let annotation = if analyse && take.frames <= ANALYSED_FRAMES {
        match analysis::analyse_take(&take, &episodes()) {
            Ok((annotation, _)) => Some(annotation),
            Err(mocapseg::Error::NothingToSegment(_)) => None,
            Err(e) => panic!("the analysis fails on a take that read: {e}"),
        }
    } else {
        None
    };

    let gltf_options = gltf::GltfOptions { annotation: annotation.clone(), ..gltf::GltfOptions::default() };
    let _ = gltf::to_glb(&take, &gltf_options);
    let _ = gltf::to_gltf(&take, &gltf_options, "fuzz.bin");
    let mut usd_options = usd::UsdOptions::default();
    if let Some(a) = &annotation
        && let Ok(extras) = usd_annotation::annotation_extras(&take, a)
    {
        usd_options.extras = extras;
    }
    let _ = usd::to_string(&take, &usd_options);

    if let Ok(text) = bvh::to_string(&take) {
        let back = read::bvh::read(Path::new("back.bvh"), text.as_bytes(), &ReadOptions::default());
        assert!(
            back.is_ok(),
            "the BVH written does not read back: {}",
            back.err().map(|e| e.to_string()).unwrap_or_default()
        );
    }
    if let Ok(out) = c3d::to_bytes(&take) {
        let back = read::c3d::read(Path::new("back.c3d"), &out);
        assert!(
            back.is_ok(),
            "the C3D written does not read back: {}",
            back.err().map(|e| e.to_string()).unwrap_or_default()
        );
    }
    if let Ok(text) = trc::to_string(&take, "back.trc") {
        let back = read::trc::read(Path::new("back.trc"), text.as_bytes());
        assert!(
            back.is_ok(),
            "the TRC written does not read back: {}",
            back.err().map(|e| e.to_string()).unwrap_or_default()
        );
    }
});
