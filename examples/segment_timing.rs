//! Timing driver for `scripts/bench_segment.sh` (run it with `--release`): one solver on one signal or a
//! synthetic take, printing one JSON line with the seconds (best of `REPEAT` runs) and the result.
//!
//! segment_timing dynp FILE.npy K MIN_SIZE     K-link l2 (ruptures Dynp equivalent, n_bkps = K - 1)
//! segment_timing pelt FILE.npy PEN MIN_SIZE   penalised l2 with PELT (ruptures Pelt equivalent)
//! segment_timing growth                        PELT l2 time for N = 10^3 .. 10^6
//! segment_timing bodies FRAMES BODIES MARKERS MAX_LEN   every body of a synthetic take, newton model

use std::path::Path;
use std::time::Instant;

use mocapseg::bodies::{BodyTrajectories, RigidBody};
use mocapseg::segment::cost::{Constraints, Cost};
use mocapseg::segment::newton::{Newton, NewtonDirect};
use mocapseg::segment::signal::{L2, Signal};
use mocapseg::segment::signal_io::read_signal;
use mocapseg::segment::{self, Model, Request, Solver, solve};

#[path = "../benches/support/piecewise.rs"]
mod piecewise;

fn best_of<T>(repeat: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..repeat.max(1) {
        let t = Instant::now();
        let r = f();
        best = best.min(t.elapsed().as_secs_f64());
        out = Some(r);
    }
    (best, out.expect("at least one run"))
}

fn arg<T: std::str::FromStr>(args: &[String], i: usize, what: &str) -> T {
    args.get(i).and_then(|s| s.parse().ok()).unwrap_or_else(|| panic!("argument {i}: expected {what}"))
}

fn synthetic(n: usize, ch: usize, every: usize) -> Signal {
    piecewise::piecewise_signal(n, ch, every, 12345)
}

/// A synthetic take: `bodies` bodies of `markers` markers, smooth swinging rotations with 1 mm noise.
fn synthetic_bodies(frames: usize, bodies: usize, markers: usize) -> Vec<(RigidBody, BodyTrajectories)> {
    (0..bodies)
        .map(|b| {
            let mut positions = Vec::with_capacity(frames * markers);
            let mut s = 777u64 + b as u64;
            let mut r = move || {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            };
            let pts: Vec<nalgebra::Vector3<f64>> = (0..markers)
                .map(|_| nalgebra::Vector3::new(0.1 * r(), -0.1 - 0.3 * (r() + 0.5), 0.1 * r()))
                .collect();
            let (f1, f2, ph) = (0.004 + 0.01 * (r() + 0.5), 0.002 + 0.004 * (r() + 0.5), 6.0 * r());
            for f in 0..frames {
                let t = f as f64;
                let axis = nalgebra::Vector3::new(1.0, 0.3 * (std::f64::consts::TAU * f2 * t).sin(), 0.2);
                let angle = 0.8 * (std::f64::consts::TAU * f1 * t + ph).sin();
                let rot = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle);
                for p in &pts {
                    let q = rot * p;
                    positions.push([q.x + 1e-3 * r(), q.y + 1e-3 * r(), q.z + 1e-3 * r()]);
                }
            }
            let body = RigidBody {
                name: format!("body{b}"),
                parent: None,
                marker_names: (0..markers).map(|i| format!("m{i}")).collect(),
                joint: None,
                markers: Vec::new(),
                kind: mocapseg::bodies::BodyKind::Rotation,
                frame: "own".into(),
            };
            (body, BodyTrajectories::from_positions(frames, markers, positions))
        })
        .collect()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let repeat: usize = std::env::var("REPEAT").ok().and_then(|s| s.parse().ok()).unwrap_or(3);
    match args.get(1).map(String::as_str) {
        Some("dynp") => {
            let s = read_signal(Path::new(&args[2])).expect("signal");
            let (k, ms): (usize, usize) = (arg(&args, 3, "K"), arg(&args, 4, "min size"));
            let (t, (sol, _)) = best_of(repeat, || {
                let cost = L2::new(&s);
                solve::segments_k(&cost, k, Constraints::new(ms, None)).expect("solvable")
            });
            println!(
                "{}",
                serde_json::json!({"seconds": t, "bkps": sol.bounds[1..], "total": sol.total_error})
            );
        }
        Some("pelt") => {
            let s = read_signal(Path::new(&args[2])).expect("signal");
            let (pen, ms): (f64, usize) = (arg(&args, 3, "penalty"), arg(&args, 4, "min size"));
            let (t, sol) = best_of(repeat, || {
                let cost = L2::new(&s);
                solve::penalised_pelt(&cost, pen, Constraints::new(ms, None)).expect("solvable")
            });
            println!(
                "{}",
                serde_json::json!({"seconds": t, "bkps": sol.bounds[1..], "total": sol.total_error})
            );
        }
        Some("growth") => {
            for n in [1_000usize, 10_000, 100_000, 1_000_000] {
                let s = synthetic(n, 3, 200);
                let (t, sol) = best_of(repeat, || {
                    let cost = L2::new(&s);
                    solve::penalised_pelt(&cost, 10.0, Constraints::new(2, None)).expect("solvable")
                });
                println!("{}", serde_json::json!({"n": n, "seconds": t, "segments": sol.k()}));
            }
        }
        Some("bodies") => {
            let frames: usize = arg(&args, 2, "frames");
            let (nb, m): (usize, usize) = (arg(&args, 3, "bodies"), arg(&args, 4, "markers per body"));
            let max_len: usize = arg(&args, 5, "max_len (0: none)");
            let bodies = synthetic_bodies(frames, nb, m);
            let cons = Constraints::new(3, (max_len > 0).then_some(max_len));
            let k = (frames / 60).max(2);
            for (label, solver) in [
                ("k-link", Solver::K(k)),
                ("penalised", Solver::Penalised(1e-3)),
                ("max-error-linf", Solver::MaxErrorLinf(0.01)),
            ] {
                let req = Request { solver, constraints: cons };
                let (t, res) = best_of(repeat, || segment::segment_bodies(&bodies, Model::Newton, &req));
                let segs: usize = res.iter().map(|r| r.as_ref().map(|s| s.segments.len()).unwrap_or(0)).sum();
                println!(
                    "{}",
                    serde_json::json!({"solver": label, "frames": frames, "bodies": nb, "markers": m,
                        "max_len": max_len, "seconds": t, "segments": segs})
                );
            }
            // Fast vs direct on the first body: per-edge error evaluations per second.
            let (_, traj) = &bodies[0];
            let (fast, direct) = (Newton::new(traj), NewtonDirect::new(traj));
            let (tf, _) = best_of(1, || (0..frames - 60).map(|a| fast.error(a, a + 60)).sum::<f64>());
            let (td, _) = best_of(1, || (0..frames - 60).map(|a| direct.error(a, a + 60)).sum::<f64>());
            println!(
                "{}",
                serde_json::json!({"edge_ns_fast": 1e9 * tf / (frames - 60) as f64,
                    "edge_ns_direct_len60": 1e9 * td / (frames - 60) as f64})
            );
        }
        _ => eprintln!("usage: see the doc comment of examples/segment_timing.rs"),
    }
}
