//! The glTF/GLB reader from arbitrary bytes: no panic, no allocation out of proportion to the
//! input, a refusal in one line naming the file, and a take whose arrays match its counts.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use mocapseg::read::gltf;

mod common;

fuzz_target!(|data: &[u8]| {
    let name = "fuzz.glb";
    match gltf::read(Path::new(name), data, None) {
        Ok(take) => common::check_take(&take),
        Err(e) => common::check_refusal(&e, name, common::Where::Any),
    }
});
