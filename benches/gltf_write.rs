//! Write speed of the glTF writer on synthetic takes the size of the real ones: a CMU-sized skeleton
//! (31 joints, 7 end sites, 5000 frames), a Vicon gait file (171 markers, 493 frames, most of them with
//! gaps or never seen), and the longest C3D (2 markers, 5065 frames at 1000 Hz).
//! Run: `cargo bench --bench gltf_write`.

use criterion::{Criterion, criterion_group, criterion_main};
use mocapseg::Take;
use mocapseg::take::{EndSite, Format, Joint, Source};
use mocapseg::write::gltf::{GltfOptions, to_glb, to_gltf};
use nalgebra::{UnitQuaternion, Vector3};

#[path = "../tests/support/synthetic.rs"]
mod synthetic;

fn take(frames: usize, rate: f64) -> Take {
    let source = Source {
        unit: "cm".into(),
        metres_per_unit: 0.01,
        ..synthetic::source(Format::Bvh, "bench.bvh", rate)
    };
    synthetic::empty_take(source, frames)
}

fn skeleton_take(joints: usize, frames: usize) -> Take {
    let joint_list: Vec<Joint> = (0..joints)
        .map(|j| Joint {
            name: format!("Joint{j}"),
            parent: if j == 0 { None } else { Some((j - 1) / 2) },
            offset: Vector3::new(0.01, 0.1, 0.02),
            channels: Vec::new(),
            end_sites: if j + 7 >= joints {
                vec![EndSite {
                    name: format!("Joint{j}_end"),
                    offset: Vector3::new(0.0, 0.1, 0.0),
                    named: false,
                }]
            } else {
                Vec::new()
            },
        })
        .collect();
    let mut take = take(frames, 120.0);
    take.skeleton = Some(synthetic::skeleton(joint_list, frames, |f, j, joint| {
        let t = f as f64 / 120.0;
        let root = if j == 0 { Vector3::new(t.sin(), 0.9, t) } else { Vector3::zeros() };
        (joint.offset + root, UnitQuaternion::from_euler_angles(t.sin(), (t + j as f64).cos(), 0.3 * t))
    }));
    take
}

fn marker_take(markers: usize, frames: usize, rate: f64) -> Take {
    let mut take = take(frames, rate);
    take.source.format = Format::C3d;
    let labels = (0..markers).map(|m| format!("A22:M{m}")).collect();
    take.markers = Some(synthetic::markers(labels, frames, |f, m| {
        let seen = m < 60 || (m < 120 && (f / 10 + m) % 3 != 0);
        seen.then_some(([m as f32 * 0.01, 1.0, f as f32 * 0.001], 1.0))
    }));
    take
}

fn bench(c: &mut Criterion) {
    let options = GltfOptions::default();
    let cmu = skeleton_take(31, 5000);
    c.bench_function("glb 31 joints x 5000 frames", |b| b.iter(|| to_glb(&cmu, &options).unwrap()));
    c.bench_function("gltf 31 joints x 5000 frames", |b| {
        b.iter(|| to_gltf(&cmu, &options, "x.bin").unwrap())
    });
    let mixamo = skeleton_take(78, 250);
    c.bench_function("glb 78 joints x 250 frames", |b| b.iter(|| to_glb(&mixamo, &options).unwrap()));
    let vicon = marker_take(171, 493, 100.0);
    c.bench_function("glb 171 markers x 493 frames", |b| b.iter(|| to_glb(&vicon, &options).unwrap()));
    let kinarm = marker_take(2, 5065, 1000.0);
    c.bench_function("glb 2 markers x 5065 frames", |b| b.iter(|| to_glb(&kinarm, &options).unwrap()));
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
