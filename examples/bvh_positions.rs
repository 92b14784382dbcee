//! Prints the world position of every joint at every frame of a BVH file, in the file's own unit, as JSON:
//! `{"unit": .., "metres_per_unit": .., "joints": [names], "frames": N, "positions": [[x, y, z, ...], ...]}`
//! (one array per frame, three numbers per joint in file order). `scripts/compare_bvh.py` compares it with
//! bvhio's forward kinematics.
//!
//! Usage: `cargo run --example bvh_positions -- FILE.bvh [UNIT] [--take NAME]` (any format the readers
//! take; `--take` picks a glTF animation or an FBX stack; `scripts/check_readers_blender.py` uses it)

use std::path::PathBuf;

use mocapseg::read::ReadOptions;

fn main() -> std::process::ExitCode {
    let mut all: Vec<String> = std::env::args().skip(1).collect();
    // `--take NAME` (glTF, FBX): the animation to read
    let take = all.iter().position(|a| a == "--take").map(|i| {
        let name = all.get(i + 1).cloned().unwrap_or_default();
        all.drain(i..(i + 2).min(all.len()));
        name
    });
    let mut args = all.into_iter();
    let Some(path) = args.next().map(PathBuf::from) else {
        eprintln!("usage: bvh_positions FILE [UNIT] [--take NAME]");
        return std::process::ExitCode::from(2);
    };
    let options = ReadOptions { bvh_unit: args.next(), take, ..Default::default() };
    let take = match mocapseg::read::open(&path, &options) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("{e}");
            return std::process::ExitCode::from(1);
        }
    };
    let Some(sk) = &take.skeleton else {
        eprintln!("{}: no skeleton", path.display());
        return std::process::ExitCode::from(1);
    };
    let k = 1.0 / take.source.metres_per_unit;
    let positions: Vec<Vec<f64>> = (0..take.frames)
        .map(|f| sk.world_positions(f).iter().flat_map(|p| [p.x * k, p.y * k, p.z * k]).collect())
        .collect();
    let out = serde_json::json!({
        "unit": take.source.unit,
        "metres_per_unit": take.source.metres_per_unit,
        "joints": sk.joints.iter().map(|j| j.name.as_str()).collect::<Vec<_>>(),
        "frames": take.frames,
        "frame_rate": take.frame_rate,
        "positions": positions,
    });
    println!("{out}");
    std::process::ExitCode::SUCCESS
}
