//! The glTF reader (`read::gltf`) against independent readings of the same files:
//! - **Round trip**: every BVH (samples/ and ../shared/data/bvh) → Take → our GLB → Take → GLB. The two
//!   GLBs, read with the `gltf` crate, have the same nodes (names, TRS within 1e-6) and the same animation
//!   (every channel's key times and values within 1e-6; a quaternion and its negation are equal), and
//!   the Take read back poses every joint within 1e-5 m of the BVH's own forward kinematics (the GLB
//!   stores f32).
//! - **Markers**: C3D files (samples/ and six of ../shared/data/c3d) → our GLB → Take: the same labels,
//!   descriptions, rate and first frame, gaps identical, seen positions within 1e-6 m, and GLB → Take →
//!   GLB within 1e-6.
//! - **Khronos samples** (../shared/data/gltf: CesiumMan, Fox as GLB and as .gltf + .bin, SimpleSkin with
//!   data: URIs): every joint's world position at every frame within 1e-4 m of forward kinematics over
//!   the file's nodes by the `gltf` crate and tests/support/gltf_read.rs, each take of the Fox by
//!   `--take`.
//! - **Malformed**: truncations, flipped bytes, inserted garbage and crafted damage of real GLBs: `Ok`
//!   with arrays that fit, or one line naming a byte offset; never a panic.

use std::path::{Path, PathBuf};

use mocapseg::Take;
use mocapseg::read::{ReadOptions, gltf as reader};
use mocapseg::take::Format;
use mocapseg::write::gltf::{GltfOptions, to_glb};

#[path = "support/gltf_read.rs"]
mod gltf_read;
#[path = "support/malformed.rs"]
mod malformed;
#[path = "support/shared_data.rs"]
mod shared_data;
use malformed::{Expect, Holds, Position, Rng};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn shared(dir: &str) -> Option<PathBuf> {
    shared_data::path(dir)
}

/// The `samples`, then the first `most` files of ../shared/data/<ext>/ (by name) that end in `.<ext>`.
fn files(samples: [&str; 2], ext: &str, most: usize) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = samples.iter().map(|s| root().join("samples").join(s)).collect();
    if let Some(dir) = shared(ext) {
        let mut more: Vec<PathBuf> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
        more.sort();
        files.extend(more.into_iter().filter(|p| p.extension().is_some_and(|e| e == ext)).take(most));
    }
    files
}

fn bvh_files() -> Vec<PathBuf> {
    files(["xia_angry_13_000.bvh", "pymo_AV_8Walk_Meredith_HVHA_Rep1.bvh"], "bvh", usize::MAX)
}

/// Largest distance between the two takes' joint world positions over every frame.
fn worst_position(a: &Take, b: &Take) -> f64 {
    let (sa, sb) = (a.skeleton.as_ref().unwrap(), b.skeleton.as_ref().unwrap());
    let mut worst = 0.0f64;
    for f in 0..a.frames {
        for (p, q) in sa.world_positions(f).iter().zip(sb.world_positions(f)) {
            worst = worst.max((p - q).norm());
        }
    }
    worst
}

/// Compares two of our GLBs with the `gltf` crate: nodes and the first animation. Returns the largest
/// difference in any TRS component or key value.
fn glb_difference(a: &[u8], b: &[u8]) -> f64 {
    use gltf_read::{Values, load_glb, read_animation};
    let (la, lb) = (load_glb(a), load_glb(b));
    let (na, nb): (Vec<_>, Vec<_>) = (la.doc.nodes().collect(), lb.doc.nodes().collect());
    assert_eq!(na.len(), nb.len(), "node count");
    let mut worst = 0.0f64;
    for (x, y) in na.iter().zip(&nb) {
        assert_eq!(x.name(), y.name());
        assert_eq!(
            x.children().map(|c| c.index()).collect::<Vec<_>>(),
            y.children().map(|c| c.index()).collect::<Vec<_>>()
        );
        let (tx, rx, sx) = x.transform().decomposed();
        let (ty, ry, sy) = y.transform().decomposed();
        for (u, v) in tx.iter().chain(&sx).zip(ty.iter().chain(&sy)) {
            worst = worst.max((u - v).abs() as f64);
        }
        worst = worst.max(quat_difference(rx, ry));
    }
    assert_eq!(la.doc.animations().count(), lb.doc.animations().count(), "animation count");
    if la.doc.animations().count() == 0 {
        return worst;
    }
    let (ca, cb) = (read_animation(&la, 0), read_animation(&lb, 0));
    assert_eq!(ca.len(), cb.len(), "channel count");
    for (x, y) in ca.iter().zip(&cb) {
        assert_eq!((x.node, x.property, x.step), (y.node, y.property, y.step));
        assert_eq!(x.times.len(), y.times.len());
        for (u, v) in x.times.iter().zip(&y.times) {
            worst = worst.max((u - v).abs() as f64);
        }
        match (&x.values, &y.values) {
            (Values::Vec3(u), Values::Vec3(v)) => {
                for (p, q) in u.iter().zip(v) {
                    worst = worst.max(p.iter().zip(q).map(|(s, t)| (s - t).abs() as f64).fold(0.0, f64::max));
                }
            }
            (Values::Quat(u), Values::Quat(v)) => {
                for (p, q) in u.iter().zip(v) {
                    worst = worst.max(quat_difference(*p, *q));
                }
            }
            _ => panic!("channel kinds differ"),
        }
    }
    worst
}

/// Largest component difference between two quaternions, q and -q being the same rotation.
fn quat_difference(p: [f32; 4], q: [f32; 4]) -> f64 {
    let d = |s: f32| p.iter().zip(&q).map(|(a, b)| (a - s * b).abs() as f64).fold(0.0, f64::max);
    d(1.0).min(d(-1.0))
}

#[test]
fn our_glb_round_trips_through_the_take() {
    let (mut worst_glb, mut worst_fk, mut files) = (0.0f64, 0.0f64, 0);
    for path in bvh_files() {
        let source = mocapseg::read::open(&path, &ReadOptions::default()).unwrap();
        let glb = to_glb(&source, &GltfOptions::default()).unwrap();
        let name = PathBuf::from(path.file_stem().unwrap()).with_extension("glb");
        let take = reader::read(&name, &glb, None).unwrap();
        assert_eq!(take.source.format, Format::Gltf);
        assert_eq!(
            (take.frames, take.frame_rate, take.first_frame),
            (source.frames, source.frame_rate, source.first_frame)
        );
        assert_eq!(
            (&take.source.unit, take.source.metres_per_unit),
            (&source.source.unit, source.source.metres_per_unit)
        );
        let (s, t) = (source.skeleton.as_ref().unwrap(), take.skeleton.as_ref().unwrap());
        assert_eq!(s.joints.len(), t.joints.len());
        for (a, b) in s.joints.iter().zip(&t.joints) {
            assert_eq!((&a.name, a.parent), (&b.name, b.parent), "{}", path.display());
            assert_eq!(a.end_sites.len(), b.end_sites.len());
            for (x, y) in a.end_sites.iter().zip(&b.end_sites) {
                assert_eq!((&x.name, x.named), (&y.name, y.named));
                assert!((x.offset - y.offset).norm() < 1e-5);
            }
        }
        let fk = worst_position(&source, &take);
        assert!(fk < 1e-5, "{}: joints {fk} m from the BVH's FK", path.display());
        let again = to_glb(&take, &GltfOptions::default()).unwrap();
        let d = glb_difference(&glb, &again);
        assert!(d < 1e-6, "{}: GLB → Take → GLB differs by {d}", path.display());
        // and the second reading is the first
        let twice = reader::read(&name, &again, None).unwrap();
        assert!(worst_position(&take, &twice) < 1e-6);
        worst_glb = worst_glb.max(d);
        worst_fk = worst_fk.max(fk);
        files += 1;
    }
    eprintln!(
        "glTF round trip: {files} BVH files, GLB → Take → GLB worst difference {worst_glb:.2e}, joints worst {worst_fk:.2e} m from the BVH's FK"
    );
}

#[test]
fn our_marker_glb_round_trips_through_the_take() {
    let files = files(["c3dorg-s03_gait-pig.c3d", "kt_optitrack_tennis_serve.c3d"], "c3d", 6);
    let (mut worst, mut worst_glb, mut n) = (0.0f64, 0.0f64, 0);
    for path in files {
        let source = mocapseg::read::open(&path, &ReadOptions::default()).unwrap();
        let Some(sm) = source.markers.as_ref().filter(|m| m.count() > 0 && source.frames > 0) else {
            continue;
        };
        let glb = to_glb(&source, &GltfOptions::default()).unwrap();
        let take = reader::read(Path::new("m.glb"), &glb, None).unwrap();
        assert_eq!(
            (take.frames, take.frame_rate, take.first_frame),
            (source.frames, source.frame_rate, source.first_frame),
            "{}",
            path.display()
        );
        let tm = take.markers.as_ref().expect("markers read back");
        assert_eq!((&tm.labels, &tm.descriptions), (&sm.labels, &sm.descriptions), "{}", path.display());
        for f in 0..source.frames {
            for k in 0..sm.count() {
                let i = sm.index(f, k);
                let seen = sm.residual(i) >= 0.0 && sm.position(i).iter().all(|c| c.is_finite());
                assert_eq!(tm.valid(f, k), seen, "{} frame {f} marker {k}", path.display());
                if seen {
                    let d = (0..3)
                        .map(|c| (sm.position(i)[c] - tm.position(i)[c]).abs() as f64)
                        .fold(0.0, f64::max);
                    worst = worst.max(d);
                } else {
                    assert!(tm.position(i).iter().all(|c| c.is_nan()));
                }
            }
        }
        let again = to_glb(&take, &GltfOptions::default()).unwrap();
        worst_glb = worst_glb.max(glb_difference(&glb, &again));
        n += 1;
    }
    assert!(n >= 2 && worst < 1e-6 && worst_glb < 1e-6, "{n} files, markers {worst}, GLB {worst_glb}");
    eprintln!(
        "glTF marker round trip: {n} C3D files, markers worst {worst:.2e} m, GLB → Take → GLB worst {worst_glb:.2e}, gaps identical"
    );
}

/// Joint world positions of `take` at every frame against FK of the file by the `gltf` crate.
fn against_gltf_crate(path: &Path, take_name: Option<&str>, index: usize) -> (usize, f64) {
    use gltf_read::{origin, pose, read_animation, static_trs};
    let bytes = std::fs::read(path).unwrap();
    let take = reader::read(path, &bytes, take_name).unwrap();
    let loaded = load_any(path, &bytes);
    let channels = read_animation(&loaded, index);
    let statics = static_trs(&loaded);
    let nodes: Vec<gltf::Node> = loaded.doc.nodes().collect();
    let sk = take.skeleton.as_ref().unwrap();
    let node_of = joint_nodes(&nodes, sk);
    let t0 = channels.iter().map(|c| c.times[0] as f64).fold(f64::INFINITY, f64::min);
    let mut worst = 0.0f64;
    for f in 0..take.frames {
        let local = pose(&statics, &channels, t0 + f as f64 / take.frame_rate);
        // FK from every parentless node (SimpleSkin names no scene)
        let mut w: Vec<Option<nalgebra::Matrix4<f64>>> = vec![None; nodes.len()];
        let mut stack: Vec<(usize, nalgebra::Matrix4<f64>)> = (0..nodes.len())
            .filter(|&n| !nodes.iter().any(|p| p.children().any(|c| c.index() == n)))
            .map(|n| (n, nalgebra::Matrix4::identity()))
            .collect();
        while let Some((n, parent)) = stack.pop() {
            let m = parent * local[n].matrix();
            w[n] = Some(m);
            stack.extend(nodes[n].children().map(|c| (c.index(), m)));
        }
        let ours = sk.world_positions(f);
        for (j, &n) in node_of.iter().enumerate() {
            let theirs = origin(&w[n].expect("joint in the scene"));
            worst = worst.max((ours[j] - theirs).norm());
        }
    }
    (take.frames, worst)
}

/// A .gltf whose buffers are base64 data: URIs, through the `gltf` crate.
/// The file as the `gltf` crate loads it: a GLB, a .gltf with data URIs, or one with files beside it.
fn load_any(path: &Path, bytes: &[u8]) -> gltf_read::Loaded {
    if bytes.starts_with(b"glTF") {
        gltf_read::load_glb(bytes)
    } else if bytes.windows(5).any(|w| w == b"data:") {
        load_data_uris(bytes)
    } else {
        gltf_read::load_gltf(path)
    }
}

/// The node of each of the skeleton's joints: the node of its name, else the one its `node<i>` name
/// gives.
fn joint_nodes(nodes: &[gltf::Node], sk: &mocapseg::take::Skeleton) -> Vec<usize> {
    sk.joints
        .iter()
        .map(|j| match nodes.iter().position(|n| n.name() == Some(j.name.as_str())) {
            Some(n) => n,
            None => {
                j.name.strip_prefix("node").and_then(|i| i.parse().ok()).expect("joint named after its node")
            }
        })
        .collect()
}

fn load_data_uris(bytes: &[u8]) -> gltf_read::Loaded {
    let g = gltf::Gltf::from_slice(bytes).expect("the gltf crate parses it");
    let buffers = g
        .document
        .buffers()
        .map(|b| match b.source() {
            gltf::buffer::Source::Uri(uri) => {
                let text = &uri[uri.find(";base64,").expect("base64 data URI") + 8..];
                let alphabet = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
                let sextets: Vec<u32> = text
                    .bytes()
                    .take_while(|&c| c != b'=')
                    .map(|c| alphabet.iter().position(|&a| a == c).unwrap() as u32)
                    .collect();
                let mut out = Vec::new();
                for chunk in sextets.chunks(4) {
                    let v = chunk.iter().enumerate().fold(0u32, |acc, (i, s)| acc | s << (18 - 6 * i));
                    out.extend(&v.to_be_bytes()[1..chunk.len()]);
                }
                out
            }
            gltf::buffer::Source::Bin => panic!("no BIN chunk in a .gltf"),
        })
        .collect();
    gltf_read::Loaded { doc: g.document, buffers }
}

#[test]
fn khronos_samples_agree_with_the_gltf_crate() {
    let Some(dir) = shared("gltf") else { return };
    let cases: [(&str, Option<&str>, usize, usize); 7] = [
        ("khronos_CesiumMan.glb", None, 0, 49),
        ("khronos_Fox_bevy.glb", None, 0, 83),
        ("khronos_Fox_bevy.glb", Some("Walk"), 1, 18),
        // Run's keys are 1/24 s apart but for one gap of 0.2 s, after which 8 of its 25 keys lie 0.2 frame
        // off a 24 Hz grid: 120 Hz holds every key (issue 25; 29 frames at 24 Hz before)
        ("khronos_Fox_bevy.glb", Some("Run"), 2, 140),
        ("khronos_Fox_sep/Fox.gltf", Some("Survey"), 0, 83),
        ("khronos_Fox_sep/Fox.gltf", Some("Run"), 2, 140),
        ("khronos_SimpleSkin_bevy.gltf", None, 0, 12),
    ];
    let mut worst = 0.0f64;
    for (file, take, index, frames) in cases {
        let (n, d) = against_gltf_crate(&dir.join(file), take, index);
        eprintln!("{file} {take:?}: {n} frames, worst joint {d:.2e} m");
        assert_eq!(n, frames, "{file} {take:?}");
        assert!(d < 1e-4, "{file} {take:?}: {d} m");
        worst = worst.max(d);
    }
    let fox = std::fs::read(dir.join("khronos_Fox_bevy.glb")).unwrap();
    assert_eq!(reader::takes(Path::new("Fox.glb"), &fox).unwrap(), ["Survey", "Walk", "Run"]);
    let e = reader::read(Path::new("Fox.glb"), &fox, Some("Jump")).unwrap_err().to_string();
    assert!(e.contains("no take named \"Jump\"") && e.contains("Survey, Walk, Run"), "{e}");
    eprintln!("Khronos samples: 4 files, 7 takes, worst joint {worst:.2e} m from the gltf crate's FK");
}

/// Every distinct key time of animation `index` of a file (issue 25: resampling lost the keys that lay off
/// the inferred grid): the number of key times, how many no frame of our take lies on (within 0.001
/// frame), and the worst joint position (m) and world rotation (rad) of that frame against forward
/// kinematics of the file at the key time by the `gltf` crate (where the key's own value holds).
fn at_key_times(
    path: &Path,
    bytes: &[u8],
    take_name: Option<&str>,
    index: usize,
) -> (usize, usize, f64, f64) {
    use gltf_read::{origin, pose, read_animation, static_trs};
    let take = reader::read(path, bytes, take_name).unwrap();
    let loaded = load_any(path, bytes);
    let channels = read_animation(&loaded, index);
    let statics = static_trs(&loaded);
    let nodes: Vec<gltf::Node> = loaded.doc.nodes().collect();
    let sk = take.skeleton.as_ref().unwrap();
    let node_of = joint_nodes(&nodes, sk);
    let mut times: Vec<f64> = channels.iter().flat_map(|c| c.times.iter().map(|&t| t as f64)).collect();
    times.sort_by(f64::total_cmp);
    times.dedup_by(|b, a| (*b - *a).abs() < 1e-6);
    let t0 = times[0];
    let (mut off, mut worst_p, mut worst_r) = (0usize, 0.0f64, 0.0f64);
    for &t in &times {
        let at = (t - t0) * take.frame_rate;
        let f = at.round();
        if (at - f).abs() > 1e-3 || f < 0.0 || f as usize >= take.frames {
            off += 1;
        }
        let f = (f.max(0.0) as usize).min(take.frames - 1);
        let local = pose(&statics, &channels, t);
        let mut w: Vec<Option<nalgebra::Matrix4<f64>>> = vec![None; nodes.len()];
        let mut stack: Vec<(usize, nalgebra::Matrix4<f64>)> = (0..nodes.len())
            .filter(|&n| !nodes.iter().any(|p| p.children().any(|c| c.index() == n)))
            .map(|n| (n, nalgebra::Matrix4::identity()))
            .collect();
        while let Some((n, parent)) = stack.pop() {
            let m = parent * local[n].matrix();
            w[n] = Some(m);
            stack.extend(nodes[n].children().map(|c| (c.index(), m)));
        }
        let ours = sk.world_at(f);
        for (j, &n) in node_of.iter().enumerate() {
            let m = w[n].expect("joint in the scene");
            worst_p = worst_p.max((ours[j].1 - origin(&m)).norm());
            let mut basis = m.fixed_view::<3, 3>(0, 0).into_owned();
            for mut c in basis.column_iter_mut() {
                let norm = c.norm();
                c /= norm;
            }
            let theirs = nalgebra::UnitQuaternion::from_matrix(&basis);
            worst_r = worst_r.max(ours[j].0.angle_to(&theirs));
        }
    }
    (times.len(), off, worst_p, worst_r)
}

/// The real glTF files, and a skinned chain whose keys lie off the grid of their smallest gap (a rotation
/// keyed at 0, 0.3, 0.5 and 1 s: smallest gap 0.2 s, so a 5 Hz grid misses 0.3 s by half a frame), at
/// every key time: each key is a frame of the take, and the take's joints there are the file's.
#[test]
fn every_source_key_is_a_frame_with_its_value() {
    /// (what, path, bytes, take, animation index)
    type Case = (String, PathBuf, Vec<u8>, Option<&'static str>, usize);
    let mut cases: Vec<Case> = Vec::new();
    if let Some(dir) = shared("gltf") {
        for (file, take, index) in [
            ("khronos_CesiumMan.glb", None, 0),
            ("khronos_Fox_bevy.glb", None, 0),
            ("khronos_Fox_bevy.glb", Some("Walk"), 1),
            ("khronos_Fox_bevy.glb", Some("Run"), 2),
            ("khronos_Fox_sep/Fox.gltf", Some("Survey"), 0),
            ("khronos_Fox_sep/Fox.gltf", Some("Run"), 2),
            ("khronos_SimpleSkin_bevy.gltf", None, 0),
        ] {
            let p = dir.join(file);
            let b = std::fs::read(&p).unwrap();
            cases.push((format!("{file} {take:?}"), p, b, take, index));
        }
    }
    cases.push(("irregular keys".into(), PathBuf::from("irregular.gltf"), irregular_gltf(), None, 0));
    for (name, path, bytes, take, index) in &cases {
        let (keys, off, p, r) = at_key_times(path, bytes, *take, *index);
        eprintln!("{name}: {keys} key times, {off} off the frames, worst joint {p:.2e} m, {r:.2e} rad");
        assert_eq!(off, 0, "{name}: {off} of {keys} key times fall between frames");
        assert!(p < 1e-5 && r < 1e-4, "{name}: {p} m, {r} rad from the file at its key times");
    }
    let t = reader::read(Path::new("irregular.gltf"), &irregular_gltf(), None).unwrap();
    assert_eq!((t.frame_rate, t.frames), (10.0, 11), "the grid of 0.1 s holds every key");
    assert!(t.warnings.iter().all(|w| !w.contains("off the")), "{:?}", t.warnings);
}

/// A two-joint skinned chain as a .gltf with a data: URI: the child's rotation keyed at 0, 0.3, 0.5, 1 s
/// (about Z, 0, 40, 10, 90 degrees), the root's translation at 0, 0.5, 1 s.
fn irregular_gltf() -> Vec<u8> {
    let rot_t = [0.0f32, 0.3, 0.5, 1.0];
    let rot = [0.0f32, 40.0, 10.0, 90.0].map(|d| {
        let h = (d as f64).to_radians() / 2.0;
        [0.0, 0.0, h.sin() as f32, h.cos() as f32]
    });
    let tr_t = [0.0f32, 0.5, 1.0];
    let tr = [[0.0f32, 1.0, 0.0], [0.2, 1.1, 0.0], [0.5, 1.0, 0.1]];
    let ibm: Vec<f32> = [[1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]; 2]
        .iter()
        .flat_map(|m: &[f32; 16]| m.to_vec())
        .collect();
    let mut buf: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut put = |floats: &[f32], buf: &mut Vec<u8>| {
        let at = buf.len();
        for v in floats {
            buf.extend(v.to_le_bytes());
        }
        views.push(serde_json::json!({"buffer": 0, "byteOffset": at, "byteLength": floats.len() * 4}));
        views.len() - 1
    };
    let v_rt = put(&rot_t, &mut buf);
    let v_r = put(&rot.concat(), &mut buf);
    let v_tt = put(&tr_t, &mut buf);
    let v_t = put(&tr.concat(), &mut buf);
    let v_ibm = put(&ibm, &mut buf);
    let b64 = {
        let alphabet = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let mut out = String::new();
        for chunk in buf.chunks(3) {
            let n = chunk.iter().enumerate().fold(0u32, |acc, (i, &b)| acc | (b as u32) << (16 - 8 * i));
            for i in 0..4 {
                out.push(if i <= chunk.len() {
                    alphabet[(n >> (18 - 6 * i) & 63) as usize] as char
                } else {
                    '='
                });
            }
        }
        out
    };
    let doc = serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [
            {"name": "root", "translation": [0.0, 1.0, 0.0], "children": [1]},
            {"name": "child", "translation": [0.0, 0.5, 0.0]}
        ],
        "skins": [{"joints": [0, 1], "inverseBindMatrices": 4}],
        "accessors": [
            {"bufferView": v_rt, "componentType": 5126, "count": 4, "type": "SCALAR", "min": [0.0], "max": [1.0]},
            {"bufferView": v_r, "componentType": 5126, "count": 4, "type": "VEC4"},
            {"bufferView": v_tt, "componentType": 5126, "count": 3, "type": "SCALAR", "min": [0.0], "max": [1.0]},
            {"bufferView": v_t, "componentType": 5126, "count": 3, "type": "VEC3"},
            {"bufferView": v_ibm, "componentType": 5126, "count": 2, "type": "MAT4"}
        ],
        "bufferViews": views,
        "buffers": [{"byteLength": buf.len(), "uri": format!("data:application/octet-stream;base64,{b64}")}],
        "animations": [{
            "name": "irregular",
            "samplers": [
                {"input": 0, "output": 1, "interpolation": "LINEAR"},
                {"input": 2, "output": 3, "interpolation": "LINEAR"}
            ],
            "channels": [
                {"sampler": 0, "target": {"node": 1, "path": "rotation"}},
                {"sampler": 1, "target": {"node": 0, "path": "translation"}}
            ]
        }]
    });
    serde_json::to_vec(&doc).unwrap()
}

// ----- malformed input -----

/// A refusal names the mutant and a byte offset; an Ok take holds a skeleton that fits its counts.
const EXPECT: Expect = Expect { files: &["mutant.glb"], position: Position::Byte, holds: Holds::Skeleton };

/// Reads `bytes` under the shared harness (`tests/support/malformed.rs`); returns whether it was refused.
fn check(bytes: &[u8], what: &str) -> bool {
    malformed::check(&EXPECT, what, || reader::read(Path::new("mutant.glb"), bytes, None))
}

fn corpus() -> Vec<(String, Vec<u8>)> {
    let bvh = root().join("samples/xia_angry_13_000.bvh");
    let take = mocapseg::read::open(&bvh, &ReadOptions::default()).unwrap();
    let mut files = vec![("xia.glb".to_string(), to_glb(&take, &GltfOptions::default()).unwrap())];
    if let Some(dir) = shared("gltf") {
        for f in ["khronos_CesiumMan.glb", "khronos_Fox_bevy.glb", "khronos_SimpleSkin_bevy.gltf"] {
            files.push((f.to_string(), std::fs::read(dir.join(f)).unwrap()));
        }
    }
    files
}

#[test]
fn truncations_garbage_and_flips() {
    for (name, b) in corpus() {
        assert!(!check(&b, &name), "{name} itself must read");
        let mut rng = Rng(0x61f7 ^ b.len() as u64);
        for cut in (0..64.min(b.len())).step_by(3) {
            assert!(check(&b[..cut], &format!("{name} cut at byte {cut}")), "{name}: cut at {cut} read");
        }
        for _ in 0..40 {
            let cut = rng.below(b.len());
            assert!(check(&b[..cut], &format!("{name} cut at byte {cut}")), "{name}: cut at {cut} read");
            rng.garbage_and_flips(&b, &name, check);
        }
    }
}

fn error(bytes: &[u8]) -> String {
    reader::read(Path::new("bad.glb"), bytes, None).unwrap_err().to_string()
}

/// A GLB made of `json` and a BIN chunk.
fn glb(json: &str, bin: &[u8]) -> Vec<u8> {
    let mut j = json.as_bytes().to_vec();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let total = 12 + 8 + j.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    let mut out = b"glTF".to_vec();
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    out.extend((j.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(j);
    if !bin.is_empty() {
        out.extend((bin.len() as u32).to_le_bytes());
        out.extend(b"BIN\0");
        out.extend(bin);
    }
    out
}

#[test]
fn damage_is_named_with_its_byte_offset() {
    let take =
        mocapseg::read::open(&root().join("samples/xia_angry_13_000.bvh"), &ReadOptions::default()).unwrap();
    let good = to_glb(&take, &GltfOptions::default()).unwrap();
    let mut v = good.clone();
    v[4] = 1;
    assert_eq!(error(&v), "bad.glb: byte 4: GLB version: expected 2, found 1");
    let e = error(&good[..good.len() - 10]);
    assert!(e.starts_with("bad.glb: byte 8: GLB length: the header says"), "{e}");
    let mut v = good.clone();
    v[16..20].copy_from_slice(b"XSON");
    assert_eq!(
        error(&v),
        "bad.glb: byte 16: GLB first chunk: expected type JSON (0x4E4F534A), found 0x4E4F5358"
    );
    // JSON syntax: the offset is the bad character's
    let e = error(&glb("{\"asset\": {\"version\": \"2.0\"}, \"nodes\": [x]}", b""));
    assert!(e.starts_with(&format!("bad.glb: byte {}: glTF JSON: ", 20 + 40)), "{e}");
    // An accessor past its view
    let json = r#"{"asset":{"version":"2.0"},"nodes":[{"name":"a"}],
      "buffers":[{"byteLength":8}],"bufferViews":[{"buffer":0,"byteLength":8}],
      "accessors":[{"bufferView":0,"componentType":5126,"count":2,"type":"SCALAR"},
                   {"bufferView":0,"componentType":5126,"count":2,"type":"VEC4"}],
      "animations":[{"channels":[{"sampler":0,"target":{"node":0,"path":"rotation"}}],
                     "samplers":[{"input":0,"output":1}]}]}"#;
    let bin = [0u8, 0, 0, 0, 0, 0, 128, 63];
    let file = glb(json, &bin);
    let bin_at = file.len() - 8;
    let e = error(&file);
    assert!(
        e.starts_with(&format!(
            "bad.glb: byte {bin_at}: accessors[1] (animations[0].samplers[0].output): 2 elements of 16 bytes"
        )),
        "{e}"
    );
    // A stride shorter than an element (which would read one place over and over, for any count)
    let strided = json.replace(
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":8}]",
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":8},{\"buffer\":0,\"byteLength\":8,\"byteStride\":4}]",
    )
    .replace("{\"bufferView\":0,\"componentType\":5126,\"count\":2,\"type\":\"VEC4\"}", "{\"bufferView\":1,\"componentType\":5126,\"count\":2,\"type\":\"VEC4\"}");
    let e = error(&glb(&strided, &bin));
    assert!(e.contains("bufferViews[1].byteStride 4: expected at least the 16 bytes"), "{e}");
    // Decreasing key times
    let json2 = json.replace("\"count\":2,\"type\":\"VEC4\"", "\"count\":0,\"type\":\"VEC4\"");
    let e = error(&glb(&json2, &[0, 0, 128, 63, 0, 0, 0, 0]));
    assert!(e.contains("key 1 at 0 s is before key 0 at 1 s: expected increasing times"), "{e}");
    // A buffer shorter than it says
    let e = error(&glb(&json.replace("\"byteLength\":8}]", "\"byteLength\":80}]"), &bin));
    assert!(e.contains("buffers[0]: byteLength 80, expected that many bytes, found 8"), "{e}");
    // An absurd key span
    let mut far = Vec::new();
    for t in [0.0f32, 1e-4, 1e6] {
        far.extend(t.to_le_bytes());
    }
    far.extend([0u8; 48]);
    let json3 = json
        .replace("\"byteLength\":8}]", "\"byteLength\":60}]")
        .replace("\"count\":2,\"type\":\"SCALAR\"", "\"count\":3,\"type\":\"SCALAR\"")
        .replace("\"count\":2,\"type\":\"VEC4\"", "\"count\":3,\"type\":\"VEC4\",\"byteOffset\":12")
        .replace("{\"buffer\":0,\"byteLength\":8}", "{\"buffer\":0,\"byteLength\":60}");
    let e = error(&glb(&json3, &far));
    assert!(e.contains("expected at most 100 per key"), "{e}");
}

// ----- the command line: --take and the takes inspect lists -----

#[test]
fn inspect_lists_the_takes_and_take_chooses_one() {
    let bin = env!("CARGO_BIN_EXE_mocapseg");
    let run = |args: &[&str]| std::process::Command::new(bin).args(args).output().unwrap();
    // --take on a file with one take is a usage error (exit 2), whatever the format
    let bvh = root().join("samples/xia_angry_13_000.bvh");
    let out = run(&["inspect", bvh.to_str().unwrap(), "--take", "x"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--take applies to glTF and FBX files"));
    let Some(dir) = shared("gltf") else { return };
    let fox = dir.join("khronos_Fox_bevy.glb");
    let out = run(&["inspect", fox.to_str().unwrap(), "--take", "Walk", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["takes"], serde_json::json!(["Survey", "Walk", "Run"]));
    assert_eq!((v["frames"].as_u64(), v["format"].as_str()), (Some(18), Some("gltf")));
    let out = run(&["inspect", fox.to_str().unwrap(), "--take", "Jump"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("no take named \"Jump\": the file has Survey, Walk, Run"), "{err}");
}

/// The fuzzer's findings (`fuzz/`, target `gltf`; files in `tests/malformed/gltf/`): refused in one line
/// naming the glTF file (a buffer URI that names no file was refused naming only that file).
#[test]
fn fuzz_findings_are_refused_naming_the_gltf() {
    const FINDING: Expect =
        Expect { files: &["finding.gltf"], position: Position::Byte, holds: Holds::Skeleton };
    for (p, bytes) in malformed::findings("gltf") {
        let refused = malformed::check(&FINDING, &p.display().to_string(), || {
            reader::read(Path::new("finding.gltf"), &bytes, None)
        });
        assert!(refused, "{}: read, expected a refusal", p.display());
    }
}
