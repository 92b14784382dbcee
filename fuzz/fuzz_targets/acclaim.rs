//! The ASF/AMC reader from arbitrary bytes. Without a NUL byte the input is an ASF (`read_asf`); with one,
//! the bytes before the first NUL are the ASF and those after it the AMC (`read_amc`), so that the fuzzer
//! mutates both halves of a motion. No panic, no allocation out of proportion to the input.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use mocapseg::read::acclaim;

mod common;

fuzz_target!(|data: &[u8]| {
    let asf_path = Path::new("fuzz.asf");
    let take = match data.iter().position(|&b| b == 0) {
        None => acclaim::read_asf(asf_path, data),
        Some(cut) => acclaim::read_amc(asf_path, &data[..cut], Path::new("fuzz.amc"), &data[cut + 1..]),
    };
    match take {
        Ok(take) => {
            let s = take.skeleton.as_ref().expect("an ASF/AMC take has a skeleton");
            let n = take.frames * s.joints.len();
            assert_eq!((s.translations.len(), s.rotations.len()), (n, n), "samples per frame and joint");
            for (i, j) in s.joints.iter().enumerate() {
                assert!(j.parent.is_none_or(|p| p < i), "a joint before its parent");
            }
            assert!(
                s.rotations.iter().all(|q| q.coords.iter().all(|v| v.is_finite())),
                "a rotation not finite"
            );
        }
        // the ASF or the AMC, whichever is at fault
        Err(e) => common::check_refusal(&e, "fuzz.a", common::Where::Line),
    }
});
