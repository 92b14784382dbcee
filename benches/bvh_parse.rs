//! Parses a 10,000-frame, 31-joint BVH (the motion rows of ../shared/data/bvh/cmu_01_01_mb.bvh repeated)
//! with our reader (`read::bvh::read`, which also builds the Take: quaternions, metres) and with bvh_anim
//! 0.4 (`from_bytes`, which only stores the numbers), both on one thread, then prints both medians and the
//! ratio.
//!
//! `cargo bench --bench bvh_parse` (add `-- --quick` for a shorter criterion pass).

use std::path::Path;
use std::time::{Duration, Instant};

use criterion::Criterion;
use mocapseg::read::ReadOptions;

const FRAMES: usize = 10_000;

fn corpus() -> Option<Vec<u8>> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/bvh/cmu_01_01_mb.bvh");
    let Ok(text) = std::fs::read_to_string(&p) else {
        eprintln!("skipping: {} is absent", p.display());
        return None;
    };
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let motion = lines.iter().position(|l| l.starts_with("MOTION"))?;
    let rows = &lines[motion + 3..];
    let mut out = String::with_capacity(text.len() * FRAMES / rows.len() + 4096);
    for l in &lines[..=motion] {
        out.push_str(l);
    }
    out.push_str(&format!("Frames: {FRAMES}\r\n"));
    out.push_str(lines[motion + 2]);
    for f in 0..FRAMES {
        out.push_str(rows[f % rows.len()]);
    }
    Some(out.into_bytes())
}

fn ours(bytes: &[u8]) -> usize {
    let t = mocapseg::read::bvh::read(
        Path::new("bench.bvh"),
        bytes,
        &ReadOptions { bvh_unit: Some("cmu".into()), ..Default::default() },
    )
    .expect("our reader");
    t.frames
}

fn theirs(bytes: &[u8]) -> usize {
    bvh_anim::from_bytes(bytes).expect("bvh_anim").num_frames()
}

fn median(mut f: impl FnMut() -> usize, runs: usize) -> Duration {
    let mut v: Vec<Duration> = (0..runs)
        .map(|_| {
            let t = Instant::now();
            std::hint::black_box(f());
            t.elapsed()
        })
        .collect();
    v.sort();
    v[v.len() / 2]
}

fn main() {
    let Some(bytes) = corpus() else { return };
    assert_eq!(ours(&bytes), FRAMES);
    assert_eq!(theirs(&bytes), FRAMES);
    let mut c =
        Criterion::default().configure_from_args().sample_size(10).warm_up_time(Duration::from_secs(1));
    let mut g = c.benchmark_group(format!("bvh_parse_{FRAMES}_frames_31_joints_{}_bytes", bytes.len()));
    g.bench_function("mocapseg", |b| b.iter(|| ours(std::hint::black_box(&bytes))));
    g.bench_function("bvh_anim_0_4", |b| b.iter(|| theirs(std::hint::black_box(&bytes))));
    g.finish();
    c.final_summary();
    // Side by side, interleaved so both see the same machine load.
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for _ in 0..5 {
        a.push(median(|| ours(&bytes), 5));
        b.push(median(|| theirs(&bytes), 5));
    }
    a.sort();
    b.sort();
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    let (a, b) = (a[2], b[2]);
    println!(
        "bvh_parse: {:.1} MB, {FRAMES} frames: mocapseg median {:.2} ms, bvh_anim 0.4 median {:.2} ms, ratio {:.2}x",
        bytes.len() as f64 / 1e6,
        ms(a),
        ms(b),
        b.as_secs_f64() / a.as_secs_f64()
    );
}
