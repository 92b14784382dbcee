//! The `--bodies FILE` marker-set JSON from arbitrary bytes (`MarkerSet::from_json`), and every set it
//! accepts applied to a real marker take (the first 30 frames of `samples/c3dorg-s03_gait-pig.c3d`, a
//! Plug-in Gait capture) with `bodies::marker_bodies`. No panic; a refusal names the file.
#![no_main]

use std::path::Path;
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use mocapseg::Take;
use mocapseg::bodies::{MarkerSet, marker_bodies};

mod common;

fn take() -> &'static Take {
    static T: OnceLock<Take> = OnceLock::new();
    T.get_or_init(|| {
        let bytes = include_bytes!("../../samples/c3dorg-s03_gait-pig.c3d");
        let mut take = mocapseg::read::c3d::read(Path::new("gait-pig.c3d"), bytes).expect("the sample reads");
        let frames = take.frames.min(30);
        take.frames = frames;
        if let Some(m) = take.markers.as_mut() {
            let n = frames * m.count();
            let f = m.float_mut();
            f.positions.truncate(n);
            f.residuals.truncate(n);
            f.camera_masks.truncate(n);
        }
        take
    })
}

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    match MarkerSet::from_json(Path::new("fuzz.json"), &text) {
        Ok(set) => {
            let built = marker_bodies(take(), &set, &[]);
            // one body per body of the set, and the root's translation
            assert!(built.bodies.len() <= set.bodies.len() + 1, "more bodies than the set names");
        }
        Err(e) => common::check_refusal(&e, "fuzz.json", common::Where::Line),
    }
});
