//! The C3D reader from arbitrary bytes, both ways the project reads one: in memory (`c3d::read_with`) and
//! streamed from disk (`c3d::open_with`, what `read::open` uses), the latter through one scratch file per
//! fuzzing process (`fuzz.c3d` in a directory of its own, so that the take's file name is the same).
//! Neither may panic; a refusal names the file; and the two must agree: both refuse, or
//! both give the same take (samples compared bit for bit, the rest through `Debug`). The in-memory read also
//! runs with `ignore_residual`.
#![no_main]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use mocapseg::Take;
use mocapseg::read::c3d;

mod common;

fn scratch() -> &'static PathBuf {
    static P: OnceLock<PathBuf> = OnceLock::new();
    P.get_or_init(|| {
        // tmpfs where there is one: a write and a read per input on a disk costs more than the reading
        let shm = Path::new("/dev/shm");
        let base = if shm.is_dir() { shm.to_path_buf() } else { std::env::temp_dir() };
        let dir = base.join(format!("mocapseg-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch directory");
        dir.join("fuzz.c3d")
    })
}

fuzz_target!(|data: &[u8]| {
    let name = Path::new("fuzz.c3d");
    let memory = c3d::read_with(name, data, &c3d::Options::default());
    if let Err(e) = &memory {
        common::check_refusal(e, "fuzz.c3d", common::Where::Byte);
    }
    let _ = c3d::read_with(name, data, &c3d::Options { ignore_residual: true });

    std::fs::write(scratch(), data).expect("scratch file");
    let streamed = c3d::open_with(scratch(), &c3d::Options::default());
    match (&memory, &streamed) {
        (Ok(a), Ok(b)) => assert!(same(a, b), "the in-memory and the streamed read give different takes"),
        (Err(_), Err(_)) => {}
        (Ok(_), Err(e)) => panic!("the in-memory read succeeds, the streamed read fails: {e}"),
        (Err(e), Ok(_)) => panic!("the streamed read succeeds, the in-memory read fails: {e}"),
    }
});

/// Whether two takes are the same, bit for bit in the samples (NaN is a missing marker, equal to itself).
fn same(a: &Take, b: &Take) -> bool {
    let bits = |t: &Take| {
        t.markers.as_ref().map(|m| {
            let p: Vec<u32> = m.positions().flatten().map(|v| v.to_bits()).collect();
            let r: Vec<u32> = m.residuals().map(|v| v.to_bits()).collect();
            let c: Vec<u8> = (0..m.sample_count()).map(|i| m.camera_mask(i)).collect();
            (p, r, c)
        })
    };
    let analog = |t: &Take| t.analog.as_ref().map(|a| a.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
    let rest = |t: &Take| {
        let mut t = t.clone();
        if let Some(m) = t.markers.as_mut() {
            m.samples = mocapseg::take::Samples::float(Default::default());
        }
        if let Some(a) = t.analog.as_mut() {
            a.data = Vec::new();
        }
        format!("{t:?}")
    };
    bits(a) == bits(b) && analog(a) == analog(b) && rest(a) == rest(b)
}
