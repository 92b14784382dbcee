//! The BVH reader from arbitrary bytes, with the unit guessed and with a unit given: no panic, no
//! allocation out of proportion to the input, and a take whose counts agree with each other.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use mocapseg::read::{ReadOptions, bvh};

mod common;

fuzz_target!(|data: &[u8]| {
    for unit in [None, Some("cm".to_string())] {
        let options = ReadOptions { bvh_unit: unit, ..ReadOptions::default() };
        match bvh::read(Path::new("fuzz.bvh"), data, &options) {
            Ok(take) => {
                let s = take.skeleton.as_ref().expect("a BVH take has a skeleton");
                let n = take.frames * s.joints.len();
                assert_eq!((s.translations.len(), s.rotations.len()), (n, n), "samples per frame and joint");
                assert!(
                    take.frame_rate.is_finite() && take.frame_rate > 0.0,
                    "frame rate {}",
                    take.frame_rate
                );
                for (i, j) in s.joints.iter().enumerate() {
                    assert!(j.parent.is_none_or(|p| p < i), "a joint before its parent");
                }
            }
            Err(e) => common::check_refusal(&e, "fuzz.bvh", common::Where::Line),
        }
    }
});
