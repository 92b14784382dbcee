//! The TRC reader from arbitrary bytes: no panic, no allocation out of proportion to the input, and a
//! take whose marker samples are one per frame and marker.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use mocapseg::read::trc;

mod common;

fuzz_target!(|data: &[u8]| {
    match trc::read(Path::new("fuzz.trc"), data) {
        Ok(take) => {
            let m = take.markers.as_ref().expect("a TRC take has markers");
            let n = take.frames * m.count();
            assert_eq!(m.lengths(), (n, n, n), "samples");
            assert!(take.frame_rate.is_finite() && take.frame_rate > 0.0, "frame rate {}", take.frame_rate);
            for (p, r) in m.positions().zip(m.residuals()) {
                assert_eq!(r >= 0.0, p.iter().all(|v| v.is_finite()), "a gap and its position disagree");
            }
        }
        Err(e) => common::check_refusal(&e, "fuzz.trc", common::Where::Line),
    }
});
