//! Measures the USD writer on a synthetic take of real-file size:
//! `cargo run --release --example usd_speed [FRAMES] [JOINTS] [MARKERS] [KEEP.usda]` (default 5000 31 171).
//! Prints the time to build the text and to write it atomically, and the size; with KEEP.usda the file is
//! written there and kept (for timing `scripts/check_usd.py` on it).

use std::time::Instant;

use mocapseg::take::{Format, Joint, Source};
use mocapseg::write::usd::{self, UsdOptions};
use nalgebra::{UnitQuaternion, Vector3};

#[path = "../tests/support/synthetic.rs"]
mod synthetic;

fn main() {
    let arg =
        |i: usize, default: usize| std::env::args().nth(i).and_then(|a| a.parse().ok()).unwrap_or(default);
    let (frames, joints, markers) = (arg(1, 5000), arg(2, 31), arg(3, 171));
    let joint_list: Vec<Joint> = (0..joints)
        .map(|j| {
            let parent = if j == 0 { None } else { Some((j - 1) / 2) };
            synthetic::joint(&format!("mixamorig:Joint{j}"), parent, [0.01 * j as f64, 0.1, -0.02], &[])
        })
        .collect();
    let skeleton = synthetic::skeleton(joint_list, frames, |f, j, joint| {
        let t = f as f64 * 0.01 + j as f64;
        (
            joint.offset + Vector3::new(t.sin() * 0.1, 0.0, t.cos() * 0.1),
            UnitQuaternion::from_euler_angles(t.sin(), 0.5 * t.cos(), 0.3 * t),
        )
    });
    let labels = (0..markers).map(|k| format!("M{k}")).collect();
    let markers_block = synthetic::markers(labels, frames, |f, k| {
        let gap = k % 4 == 3 || (f / 50 + k) % 9 == 0;
        let t = f as f32 * 0.01 + k as f32;
        (!gap).then(|| ([t.sin(), 1.0 + t.cos(), 0.001 * t], 0.4))
    });
    let source = Source {
        unit: "cm".into(),
        metres_per_unit: 0.01,
        ..synthetic::source(Format::Bvh, "speed.bvh", 1000.0)
    };
    let mut take = synthetic::empty_take(source, frames);
    take.skeleton = Some(skeleton);
    take.markers = Some(markers_block);
    let options = UsdOptions::default();
    let mut skeleton_only = take.clone();
    skeleton_only.markers = None;
    let start = Instant::now();
    let text = usd::to_string(&skeleton_only, &options).expect("synthetic take is valid");
    let skel_time = start.elapsed();
    let start = Instant::now();
    let text_all = usd::to_string(&take, &options).expect("synthetic take is valid");
    let all_time = start.elapsed();
    let keep = std::env::args().nth(4).map(std::path::PathBuf::from);
    let path = keep.clone().unwrap_or_else(|| {
        std::env::temp_dir().join(format!("mocapseg-usd-speed-{}.usda", std::process::id()))
    });
    let start = Instant::now();
    usd::write(&take, &path, &options).expect("temp dir is writable");
    let write_time = start.elapsed();
    if keep.is_none() {
        let _ = std::fs::remove_file(&path);
    }
    println!(
        "{frames} frames x {joints} joints: to_string {:.1} ms ({:.1} MB); + {markers} markers: to_string {:.1} ms \
         ({:.1} MB), write (atomic, synced) {:.1} ms",
        skel_time.as_secs_f64() * 1e3,
        text.len() as f64 / 1e6,
        all_time.as_secs_f64() * 1e3,
        text_all.len() as f64 / 1e6,
        write_time.as_secs_f64() * 1e3
    );
}
