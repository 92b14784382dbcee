//! Round trips over every real capture in ../shared/data/{bvh,c3d}, with numbers asserted:
//! - BVH → GLB (in memory) → the `gltf` crate → each channel's own keys by index (the writer keys every
//!   frame, so no interpolation) → world positions by forward kinematics over the node hierarchy, against
//!   the Take's own FK (`Skeleton::world_at`) for every joint and end site at every frame: < 1e-5 m;
//! - C3D → GLB: every marker node's world position against the Take's position (< 1e-5 m), and its scale
//!   exactly 0 where the Take's sample is a gap and exactly 1 where it is not;
//! - BVH → BVH: local rotations (angle between quaternions) and translations back to print precision;
//! - C3D → C3D: positions within storage precision (float: ≤ 1 ulp of the f32 metres; int: ≤ scale/2),
//!   identical gaps, residuals, camera masks, labels, events and analog channels.
//!
//! Prints one line per file and a table of the worst figure per check; fails on any bound. The glTF reading
//! and FK are `tests/support/gltf_read.rs`, shared with `tests/gltf_roundtrip.rs`. Python oracles over the
//! same files are `scripts/check_corpus.sh`'s.

#[path = "support/gltf_read.rs"]
mod gltf_read;

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use gltf_read::{Loaded, load_glb, node_tag, origin, pose_at_key, read_animation, static_trs, world};
use mocapseg::Take;
use mocapseg::read::ReadOptions;
use mocapseg::write::gltf::GltfOptions;
use rayon::prelude::*;

/// World positions through glTF, metres.
const GLTF_TOLERANCE: f64 = 1e-5;
/// BVH angles print to 9 decimals of a degree: 5e-10° (8.7e-12 rad) per angle, three per joint.
const BVH_ROTATION_TOLERANCE: f64 = 3e-11;
/// BVH translations print to 10 significant digits, in source units.
const BVH_TRANSLATION_TOLERANCE: f64 = 1e-9;
/// A skeleton from another format written to BVH: 10 significant digits, three angles per joint.
const OTHER_BVH_ROTATION_TOLERANCE: f64 = 3e-9;
const OTHER_BVH_TRANSLATION_TOLERANCE: f64 = 1e-6;
/// C3D float storage: metres (f32) → source unit (f32) → metres (f32) may round once each way.
const C3D_FLOAT_ULPS: f64 = 1.0;

fn data_files() -> Option<Vec<PathBuf>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data");
    if !dir.join("bvh").is_dir() || !dir.join("c3d").is_dir() {
        assert!(std::env::var_os("CI").is_none(), "CI must have {}", dir.display());
        eprintln!("skipping: {} is absent", dir.display());
        return None;
    }
    let mut files = Vec::new();
    for sub in ["bvh", "c3d"] {
        for e in std::fs::read_dir(dir.join(sub)).expect("read data dir") {
            let p = e.expect("dir entry").path();
            if p.extension().is_some_and(|x| x == "bvh" || x == "c3d") {
                files.push(p);
            }
        }
    }
    files.sort();
    Some(files)
}

/// The worst figures of one file; `None` where a check does not apply.
#[derive(Default, Clone)]
struct Figures {
    name: String,
    frames: usize,
    gltf_joint: Option<f64>,
    gltf_marker: Option<f64>,
    /// (samples whose visibility matched the Take's validity, samples).
    gltf_gaps: Option<(usize, usize)>,
    bvh_rotation: Option<f64>,
    bvh_translation: Option<f64>,
    /// Float storage: worst difference in ulps of the f32 metres.
    c3d_float_ulps: Option<f64>,
    /// Int storage: worst difference as a fraction of the scale (source units).
    c3d_int_scale: Option<f64>,
    c3d_gaps: Option<(usize, usize)>,
    /// Worst analog difference in units of the channel's quantum (`|gen_scale * scale|`).
    c3d_analog: Option<f64>,
    c3d_event_time: Option<f64>,
    /// Valid samples whose camera mask lost bit 7 (see `check_c3d`).
    c3d_mask_bit7: usize,
    problems: Vec<String>,
}

fn tag_index(v: &serde_json::Value) -> Option<usize> {
    v.as_u64().and_then(|x| usize::try_from(x).ok())
}

/// Joint, end-site and marker nodes by the writer's `extras.mocapseg` tags.
struct NodeMap {
    joint: HashMap<usize, usize>,
    end_site: HashMap<(usize, usize), usize>,
    marker: HashMap<usize, usize>,
}

fn node_map(loaded: &Loaded) -> NodeMap {
    let mut map = NodeMap { joint: HashMap::new(), end_site: HashMap::new(), marker: HashMap::new() };
    for node in loaded.doc.nodes() {
        let tag = node_tag(&node);
        if let Some(j) = tag_index(&tag["joint"]) {
            map.joint.insert(j, node.index());
        } else if let (Some(j), Some(k)) = (tag_index(&tag["end_site"][0]), tag_index(&tag["end_site"][1])) {
            map.end_site.insert((j, k), node.index());
        } else if let Some(m) = tag_index(&tag["marker"]) {
            map.marker.insert(m, node.index());
        }
    }
    map
}

/// The writer's validity: residual ≥ 0 and a finite position.
fn take_valid(m: &mocapseg::take::Markers, i: usize) -> bool {
    m.residual(i) >= 0.0 && m.position(i).iter().all(|c| c.is_finite())
}

fn check_gltf(take: &Take, fig: &mut Figures) {
    let bytes = match mocapseg::write::gltf::to_glb(take, &GltfOptions::default()) {
        Ok(b) => b,
        Err(e) => return fig.problems.push(format!("GLB write failed: {e}")),
    };
    let loaded = load_glb(&bytes);
    let channels = if take.frames > 0 && loaded.doc.animations().len() > 0 {
        read_animation(&loaded, 0)
    } else {
        Vec::new()
    };
    for c in &channels {
        if c.times.len() != take.frames {
            fig.problems.push(format!("a channel has {} keys for {} frames", c.times.len(), take.frames));
            return;
        }
        for (f, &t) in c.times.iter().enumerate() {
            // Frame f at f / rate seconds, to f32 precision (one ulp: 3.8e-6 s at 32 s).
            let want = f as f64 / take.frame_rate;
            if (f64::from(t) - want).abs() > ulp(want as f32) {
                fig.problems.push(format!("key {f} at {t} s, frame at {} s", f as f64 / take.frame_rate));
                return;
            }
        }
    }
    let nodes = node_map(&loaded);
    let statics = static_trs(&loaded);
    let (mut joint, mut marker, mut gaps, mut samples) = (0.0f64, 0.0f64, 0usize, 0usize);
    for f in 0..take.frames {
        let local = pose_at_key(&statics, &channels, f);
        let w = world(&loaded, &local);
        let at = |n: Option<&usize>| n.and_then(|&n| w[n].as_ref()).map(origin);
        if let Some(s) = &take.skeleton {
            for (j, (r, p)) in s.world_at(f).iter().enumerate() {
                let Some(got) = at(nodes.joint.get(&j)) else {
                    return fig.problems.push(format!("joint {j} has no node in the scene"));
                };
                joint = joint.max((got - p).norm());
                for (k, site) in s.joints[j].end_sites.iter().enumerate() {
                    let Some(got) = at(nodes.end_site.get(&(j, k))) else {
                        return fig.problems.push(format!("end site {j}/{k} has no node in the scene"));
                    };
                    joint = joint.max((got - (p + r * site.offset)).norm());
                }
            }
        }
        if let Some(m) = &take.markers {
            for k in 0..m.count() {
                let Some(&n) = nodes.marker.get(&k) else {
                    return fig.problems.push(format!("marker {k} has no node"));
                };
                let i = m.index(f, k);
                let valid = take_valid(m, i);
                let s = local[n].s;
                samples += 1;
                if valid && s == nalgebra::Vector3::repeat(1.0) || !valid && s == nalgebra::Vector3::zeros() {
                    gaps += 1;
                }
                if valid && let Some(got) = at(Some(&n)) {
                    let want = m.position(i).map(f64::from);
                    marker = marker.max((got.coords - nalgebra::Vector3::from(want)).norm());
                }
            }
        }
    }
    if take.skeleton.is_some() {
        fig.gltf_joint = Some(joint);
    }
    if take.markers.is_some() {
        fig.gltf_marker = Some(marker);
        fig.gltf_gaps = Some((gaps, samples));
    }
}

fn check_bvh(a: &Take, fig: &mut Figures) {
    let text = match mocapseg::write::bvh::to_string(a) {
        Ok(t) => t,
        Err(e) => return fig.problems.push(format!("BVH write failed: {e}")),
    };
    let opts = ReadOptions { bvh_unit: Some(a.source.unit.clone()), ..Default::default() };
    let b = match mocapseg::read::read_bytes(Path::new("back.bvh"), text.as_bytes(), &opts) {
        Ok(b) => b,
        Err(e) => return fig.problems.push(format!("written BVH does not read back: {e}")),
    };
    let (Some(sa), Some(sb)) = (&a.skeleton, &b.skeleton) else {
        return fig.problems.push("BVH read back without a skeleton".into());
    };
    // A skeleton from another format (a C3D ROTATION group) has no channel layout of its own, and its rate
    // comes back through the printed frame time (10 significant digits).
    let from_bvh = a.source.format == mocapseg::take::Format::Bvh;
    let rate_ok = if from_bvh {
        b.frame_rate == a.frame_rate
    } else {
        (b.frame_rate / a.frame_rate - 1.0).abs() < 1e-9
    };
    if b.frames != a.frames || !rate_ok {
        fig.problems.push(format!("BVH back: {} frames at {} Hz", b.frames, b.frame_rate));
    }
    let same = |x: &mocapseg::take::Joint, y: &mocapseg::take::Joint| {
        (&x.name, x.parent, x.end_sites.len()) == (&y.name, y.parent, y.end_sites.len())
            && (!from_bvh || x.channels == y.channels)
    };
    if sa.joints.len() != sb.joints.len() || !sa.joints.iter().zip(&sb.joints).all(|(x, y)| same(x, y)) {
        return fig.problems.push("BVH back: joints, parents, channels or end sites differ".into());
    }
    let rot = sa.rotations.iter().zip(&sb.rotations).map(|(x, y)| x.angle_to(y)).fold(0.0, f64::max);
    let pos = sa
        .translations
        .iter()
        .zip(&sb.translations)
        .map(|(x, y)| (x - y).amax() / a.source.metres_per_unit)
        .fold(0.0, f64::max);
    if !from_bvh {
        // The writer prints 10 significant digits: an angle near 180° to 5e-8°, a translation of a few
        // thousand units to 5e-7. (From a BVH source the numbers come back as printed, checked below.)
        if rot > OTHER_BVH_ROTATION_TOLERANCE || pos > OTHER_BVH_TRANSLATION_TOLERANCE {
            fig.problems.push(format!(
                "BVH back from {:?}: rotation {rot:e} rad, translation {pos:e} units",
                a.source.format
            ));
        }
        return;
    }
    fig.bvh_rotation = Some(rot);
    fig.bvh_translation = Some(pos);
}

/// Distance from `x` to the next f32 away from zero.
fn ulp(x: f32) -> f64 {
    let a = x.abs();
    f64::from(f32::from_bits(a.to_bits() + 1)) - f64::from(a)
}

fn check_c3d(a: &Take, fig: &mut Figures) {
    let bytes = match mocapseg::write::c3d::to_bytes(a) {
        Ok(b) => b,
        Err(e) => return fig.problems.push(format!("C3D write failed: {e}")),
    };
    let b = match mocapseg::read::read_bytes(Path::new("back.c3d"), &bytes, &ReadOptions::default()) {
        Ok(b) => b,
        Err(e) => return fig.problems.push(format!("written C3D does not read back: {e}")),
    };
    if (b.frames, b.frame_rate, b.first_frame) != (a.frames, a.frame_rate, a.first_frame) {
        fig.problems.push(format!(
            "C3D back: {} frames at {} Hz from {}, source {} at {} from {}",
            b.frames, b.frame_rate, b.first_frame, a.frames, a.frame_rate, a.first_frame
        ));
    }
    let count = |t: &Take| t.markers.as_ref().map_or(0, |m| m.count());
    if let (Some(ma), Some(mb)) = (&a.markers, &b.markers) {
        if ma.labels != mb.labels {
            fig.problems.push("C3D back: labels differ".into());
        }
        if ma.sample_count() != mb.sample_count() {
            return fig.problems.push("C3D back: sample counts differ".into());
        }
        let float = a.source.storage.as_deref() != Some("int");
        let scale = a.source.point_scale.unwrap_or(1.0).abs();
        let (mut worst, mut same_gaps, mut residuals, mut masks, mut mask_bit7) = (0.0f64, 0, 0, 0, 0usize);
        for i in 0..ma.sample_count() {
            let (va, vb) = (take_valid(ma, i), take_valid(mb, i));
            same_gaps += usize::from(va == vb);
            residuals += usize::from(ma.residual(i) != mb.residual(i) && (va || vb));
            // Float files keep all 8 mask bits (the residual word is a float there). In an int file the
            // residual word is an int16 whose bit 15 marks a gap, so only there may a valid sample's mask
            // bit 7 be lost; anything else is a difference.
            let (ka, kb) = (ma.camera_mask(i), mb.camera_mask(i));
            let bit7_lost = !float && ka & 0x80 != 0 && kb == ka & 0x7f;
            masks += usize::from(ka != kb && !bit7_lost);
            mask_bit7 += usize::from(bit7_lost);
            if va && vb {
                for (x, y) in ma.position(i).iter().zip(&mb.position(i)) {
                    let d = (f64::from(*x) - f64::from(*y)).abs();
                    let e = if float {
                        d / ulp(x.abs().max(y.abs()))
                    } else {
                        d / a.source.metres_per_unit / scale
                    };
                    worst = worst.max(e);
                }
            }
        }
        if float {
            fig.c3d_float_ulps = Some(worst);
        } else {
            fig.c3d_int_scale = Some(worst);
        }
        fig.c3d_gaps = Some((same_gaps, ma.sample_count()));
        fig.c3d_mask_bit7 = mask_bit7;
        if residuals > 0 {
            fig.problems.push(format!("C3D back: {residuals} residuals differ"));
        }
        if masks > 0 {
            fig.problems.push(format!("C3D back: {masks} camera masks differ"));
        }
    } else if count(a) != count(&b) {
        fig.problems.push(format!("C3D back: {} markers, source {}", count(&b), count(a)));
    }
    // Events: the same labels, contexts, descriptions and origins, in order; times compared.
    let key = |e: &mocapseg::take::Event| {
        (e.label.clone(), e.context.clone(), e.description.clone(), e.origin.clone())
    };
    if a.events.len() != b.events.len() || !a.events.iter().zip(&b.events).all(|(x, y)| key(x) == key(y)) {
        fig.problems.push(format!("C3D back: events differ ({} vs {})", b.events.len(), a.events.len()));
    } else {
        let t = a.events.iter().zip(&b.events).map(|(x, y)| (x.time - y.time).abs()).fold(0.0, f64::max);
        fig.c3d_event_time = Some(t);
    }
    match (&a.analog, &b.analog) {
        (None, None) => {}
        (Some(x), Some(y)) => {
            let head = |g: &mocapseg::take::Analog| (g.rate, g.labels.clone(), g.units.clone(), g.data.len());
            if head(x) != head(y) {
                fig.problems.push("C3D back: analog rate, labels, units or sample count differ".into());
            } else {
                let n = x.labels.len().max(1);
                let mut worst = 0.0f64;
                for (i, (u, v)) in x.data.iter().zip(&y.data).enumerate() {
                    let quantum = (x.gen_scale * x.scales.get(i % n).copied().unwrap_or(1.0)).abs();
                    let d = (f64::from(*u) - f64::from(*v)).abs();
                    worst = worst.max(if quantum > 0.0 { d / quantum } else { d });
                }
                fig.c3d_analog = Some(worst);
            }
        }
        _ => fig.problems.push("C3D back: analog present on one side only".into()),
    }
}

fn check_file(path: &Path) -> Figures {
    let mut fig = Figures {
        name: path.file_name().unwrap_or_default().to_string_lossy().into_owned(),
        ..Default::default()
    };
    let take = match mocapseg::read::open(path, &ReadOptions::default()) {
        Ok(t) => t,
        Err(e) => {
            fig.problems.push(format!("does not read: {e}"));
            return fig;
        }
    };
    fig.frames = take.frames;
    check_gltf(&take, &mut fig);
    if take.skeleton.is_some() {
        check_bvh(&take, &mut fig);
    }
    if take.source.format == mocapseg::take::Format::C3d {
        check_c3d(&take, &mut fig);
    }
    fig
}

fn worst(figs: &[Figures], get: impl Fn(&Figures) -> Option<f64>) -> (f64, usize, String) {
    let mut out = (0.0, 0, String::new());
    for f in figs {
        if let Some(v) = get(f) {
            out.1 += 1;
            if v >= out.0 {
                out = (v, out.1, f.name.clone());
            }
        }
    }
    out
}

fn opt(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.2e}"))
}

fn frac(v: Option<(usize, usize)>) -> String {
    v.map_or("-".into(), |(a, b)| format!("{a}/{b}"))
}

#[test]
fn every_real_file_round_trips_through_gltf_bvh_and_c3d() {
    let Some(files) = data_files() else { return };
    let figs: Vec<Figures> = files.par_iter().map(|p| check_file(p)).collect();

    let mut report = String::new();
    for f in &figs {
        let _ = writeln!(
            report,
            "{:48} {:5} fr | glTF joint {} m, marker {} m, gaps {} | BVH rot {} rad, pos {} u | C3D float \
             {} ulp, int {} scale, gaps {}, analog {} q, events {} s",
            f.name,
            f.frames,
            opt(f.gltf_joint),
            opt(f.gltf_marker),
            frac(f.gltf_gaps),
            opt(f.bvh_rotation),
            opt(f.bvh_translation),
            opt(f.c3d_float_ulps),
            opt(f.c3d_int_scale),
            frac(f.c3d_gaps),
            opt(f.c3d_analog),
            opt(f.c3d_event_time),
        );
        for p in &f.problems {
            let _ = writeln!(report, "    PROBLEM: {p}");
        }
    }

    // The worst figure of every check, its bound and the file it came from.
    type Get = fn(&Figures) -> Option<f64>;
    let gap_misses: Get = |f| f.gltf_gaps.map(|(a, b)| (b - a) as f64);
    let c3d_gap_misses: Get = |f| f.c3d_gaps.map(|(a, b)| (b - a) as f64);
    let checks: [(&str, Get, f64, &str); 10] = [
        ("BVH->GLB world joint error", |f| f.gltf_joint, GLTF_TOLERANCE, "m"),
        ("C3D->GLB marker error", |f| f.gltf_marker, GLTF_TOLERANCE, "m"),
        ("C3D->GLB visibility != validity", gap_misses, 0.0, "samples"),
        ("BVH->BVH local rotation", |f| f.bvh_rotation, BVH_ROTATION_TOLERANCE, "rad"),
        ("BVH->BVH local translation", |f| f.bvh_translation, BVH_TRANSLATION_TOLERANCE, "units"),
        ("C3D->C3D float positions", |f| f.c3d_float_ulps, C3D_FLOAT_ULPS, "ulp"),
        ("C3D->C3D int positions", |f| f.c3d_int_scale, 0.5, "x scale"),
        ("C3D->C3D validity differs", c3d_gap_misses, 0.0, "samples"),
        ("C3D->C3D analog", |f| f.c3d_analog, 0.5, "quanta"),
        ("C3D->C3D event times", |f| f.c3d_event_time, 1e-6, "s"),
    ];
    let mut failures: Vec<String> =
        figs.iter().flat_map(|f| f.problems.iter().map(move |p| format!("{}: {p}", f.name))).collect();
    let _ = writeln!(
        report,
        "\n{:34} {:>10} {:>10} {:>8}  {:6} worst file",
        "check", "worst", "bound", "unit", "files"
    );
    for (name, get, bound, unit) in checks {
        let (w, n, file) = worst(&figs, get);
        let _ = writeln!(report, "{name:34} {w:>10.3e} {bound:>10.1e} {unit:>8}  {n:<6} {file}");
        if w > bound {
            failures.push(format!("{name}: {w:e} {unit} > {bound:e} ({file})"));
        }
    }
    let bit7: usize = figs.iter().map(|f| f.c3d_mask_bit7).sum();
    let _ = writeln!(report, "C3D->C3D camera masks: identical except bit 7 of {bit7} valid samples");
    let glb_gaps: (usize, usize) =
        figs.iter().filter_map(|f| f.gltf_gaps).fold((0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
    let _ = writeln!(
        report,
        "{} files ({} BVH, {} C3D); GLB marker samples with visibility == validity: {}/{}",
        figs.len(),
        figs.iter().filter(|f| f.bvh_rotation.is_some()).count(),
        figs.iter().filter(|f| f.name.ends_with(".c3d")).count(),
        glb_gaps.0,
        glb_gaps.1
    );
    println!("{report}");
    // Every check must have measured something: an empty comparison proves nothing.
    assert!(figs.iter().filter(|f| f.gltf_joint.is_some()).count() >= 10, "too few BVH files compared");
    assert!(figs.iter().filter(|f| f.gltf_marker.is_some()).count() >= 10, "too few C3D files compared");
    assert!(failures.is_empty(), "{} failures:\n{}", failures.len(), failures.join("\n"));
}
