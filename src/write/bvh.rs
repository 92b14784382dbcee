//! BVH writer: a [`Take`] with a [`Skeleton`] out as a `.bvh` file.
//!
//! What it gives back: the skeleton in the source's unit (`take.source.metres_per_unit`), each joint's
//! channel layout as the source had it ([`Joint::channels`](crate::take::Joint::channels)), end sites (`End Site`, or `End <name>` where
//! the source named them), and per frame the Euler angles for that joint's rotation order decomposed from
//! its quaternion, choosing at every frame the solution (of the two families, each shifted by whole turns)
//! closest to the previous frame's angles, so continuous angle tracks come back continuous rather than
//! wrapped to (-180, 180]. Numbers are printed rounded to 10 significant digits, shortest form: a value
//! the source printed with up to 9 significant digits comes back as the same number. Angles pass through a
//! quaternion (absolute error about 1e-14 degrees), so they are also cut to 9 decimals: an angle below
//! 5e-10 degrees (9e-12 rad) prints as 0.
//!
//! Where the source layout cannot carry the motion it writes more channels rather than lose it: a joint
//! whose translation moves off its offset on an axis without a position channel gets all three position
//! channels; one whose rotation needs axes it has no channel for gets the missing rotation channels after
//! its own. Joints with no channel list in a take that did not come from BVH get the usual defaults: the
//! root `Xposition Yposition Zposition Zrotation Xrotation Yrotation`, the others `Zrotation Xrotation
//! Yrotation`.
//!
//! What it refuses: a take without a skeleton ([`Error::Unsupported`]), a skeleton with more than one root
//! (BVH has one `ROOT`), inconsistent array sizes or a unit that is not a positive number
//! ([`Error::Invalid`]).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::take::{Channel, Format, Skeleton};
use crate::{Error, Result, Take};

/// Writes the take as a BVH file at `path`, atomically.
pub fn write(take: &Take, path: &Path) -> Result<()> {
    let text = to_string(take).map_err(|e| match e {
        Error::Unsupported { message, .. } => Error::Unsupported { file: path.to_path_buf(), message },
        other => other,
    })?;
    crate::write::atomic_write(path, text.as_bytes())
}

/// The take as BVH text.
pub fn to_string(take: &Take) -> Result<String> {
    let Some(sk) = &take.skeleton else {
        return Err(Error::Unsupported {
            file: PathBuf::from(&take.source.file_name),
            message: "BVH holds a skeleton; this take has none (markers only)".into(),
        });
    };
    let nj = sk.joints.len();
    let frames = take.frames;
    if nj == 0 {
        return Err(Error::Unsupported {
            file: PathBuf::from(&take.source.file_name),
            message: "BVH needs at least one joint; this skeleton has none".into(),
        });
    }
    if sk.translations.len() != frames * nj || sk.rotations.len() != frames * nj {
        return Err(Error::Invalid(format!(
            "skeleton arrays hold {} translations and {} rotations, {frames} frames x {nj} joints needs {}",
            sk.translations.len(),
            sk.rotations.len(),
            frames * nj
        )));
    }
    let roots = sk.joints.iter().filter(|j| j.parent.is_none()).count();
    for (i, j) in sk.joints.iter().enumerate() {
        if j.parent.is_some_and(|p| p >= i) {
            return Err(Error::Invalid(format!(
                "joint {i} '{}' has a parent after it (not topological)",
                j.name
            )));
        }
    }
    if roots != 1 || sk.joints[0].parent.is_some() {
        return Err(Error::Unsupported {
            file: PathBuf::from(&take.source.file_name),
            message: format!("BVH has one ROOT; this skeleton has {roots} roots"),
        });
    }
    if let Some(i) = sk.translations.iter().position(|t| !t.iter().all(|x| x.is_finite())) {
        return Err(Error::Invalid(format!("translation {i} of the skeleton is not finite")));
    }
    if let Some(i) = sk.rotations.iter().position(|q| !q.coords.iter().all(|x| x.is_finite())) {
        return Err(Error::Invalid(format!("rotation {i} of the skeleton is not finite")));
    }
    let mpu = take.source.metres_per_unit;
    if !(mpu.is_finite() && mpu > 0.0) {
        return Err(Error::Invalid(format!("metres per unit must be a positive number, found {mpu}")));
    }
    if !(take.frame_rate.is_finite() && take.frame_rate > 0.0) {
        return Err(Error::Invalid(format!(
            "frame rate must be a positive number, found {}",
            take.frame_rate
        )));
    }

    // Per joint: the channel layout and its values, frame-major.
    let from_bvh = take.source.format == Format::Bvh;
    let tracks: Vec<(Vec<Channel>, Vec<f64>)> =
        (0..nj).map(|j| joint_track(sk, j, frames, mpu, from_bvh)).collect();

    let mut out =
        String::with_capacity(64 * nj + frames * 12 * tracks.iter().map(|t| t.0.len()).sum::<usize>());
    out.push_str("HIERARCHY\n");
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); nj];
    let mut depth = vec![0usize; nj];
    for (i, j) in sk.joints.iter().enumerate() {
        if let Some(p) = j.parent {
            children[p].push(i);
            depth[i] = depth[p] + 1;
        }
    }
    enum Step {
        Open(usize),
        Close(usize),
    }
    let mut stack = vec![Step::Open(0)];
    while let Some(step) = stack.pop() {
        match step {
            Step::Open(i) => {
                let joint = &sk.joints[i];
                let ind = "\t".repeat(depth[i]);
                let kw = if joint.parent.is_none() { "ROOT" } else { "JOINT" };
                let _ = writeln!(out, "{ind}{kw} {}", clean_name(&joint.name, i));
                let _ = writeln!(out, "{ind}{{");
                let _ = writeln!(out, "{ind}\tOFFSET {}", vec3(&joint.offset, mpu));
                let channels = &tracks[i].0;
                let names: Vec<&str> = channels.iter().map(|c| channel_name(*c)).collect();
                let sep = if names.is_empty() { "" } else { " " };
                let _ = writeln!(out, "{ind}\tCHANNELS {}{sep}{}", names.len(), names.join(" "));
                stack.push(Step::Close(i));
                for &c in children[i].iter().rev() {
                    stack.push(Step::Open(c));
                }
            }
            Step::Close(i) => {
                let joint = &sk.joints[i];
                let ind = "\t".repeat(depth[i]);
                for (k, e) in joint.end_sites.iter().enumerate() {
                    let head =
                        if e.named { format!("End {}", clean_name(&e.name, k)) } else { "End Site".into() };
                    let _ = writeln!(
                        out,
                        "{ind}\t{head}\n{ind}\t{{\n{ind}\t\tOFFSET {}\n{ind}\t}}",
                        vec3(&e.offset, mpu)
                    );
                }
                let _ = writeln!(out, "{ind}}}");
            }
        }
    }
    let _ = writeln!(out, "MOTION\nFrames: {frames}\nFrame Time: {}", num(1.0 / take.frame_rate));
    for f in 0..frames {
        let mut first = true;
        for (channels, values) in &tracks {
            let n = channels.len();
            for v in &values[f * n..(f + 1) * n] {
                if !first {
                    out.push(' ');
                }
                first = false;
                out.push_str(&num(*v));
            }
        }
        out.push('\n');
    }
    Ok(out)
}

fn clean_name(name: &str, index: usize) -> String {
    let s: String = name.chars().map(|c| if c.is_control() { '_' } else { c }).collect();
    let s = s.trim();
    if s.is_empty() || s == "{" || s == "}" { format!("joint{index}") } else { s.to_string() }
}

fn channel_name(c: Channel) -> &'static str {
    match c {
        Channel::Xposition => "Xposition",
        Channel::Yposition => "Yposition",
        Channel::Zposition => "Zposition",
        Channel::Xrotation => "Xrotation",
        Channel::Yrotation => "Yrotation",
        Channel::Zrotation => "Zrotation",
    }
}

fn position_axis(c: Channel) -> Option<usize> {
    match c {
        Channel::Xposition => Some(0),
        Channel::Yposition => Some(1),
        Channel::Zposition => Some(2),
        _ => None,
    }
}

fn rotation_axis(c: Channel) -> Option<usize> {
    match c {
        Channel::Xrotation => Some(0),
        Channel::Yrotation => Some(1),
        Channel::Zrotation => Some(2),
        _ => None,
    }
}

const ROTATIONS: [Channel; 3] = [Channel::Xrotation, Channel::Yrotation, Channel::Zrotation];
const POSITIONS: [Channel; 3] = [Channel::Xposition, Channel::Yposition, Channel::Zposition];

/// One joint's channel layout (the source's where it can carry the motion) and its values, frame-major.
fn joint_track(sk: &Skeleton, j: usize, frames: usize, mpu: f64, from_bvh: bool) -> (Vec<Channel>, Vec<f64>) {
    let joint = &sk.joints[j];
    let mut channels = joint.channels.clone();
    if channels.is_empty() && !from_bvh {
        channels = if joint.parent.is_none() {
            vec![
                Channel::Xposition,
                Channel::Yposition,
                Channel::Zposition,
                Channel::Zrotation,
                Channel::Xrotation,
                Channel::Yrotation,
            ]
        } else {
            vec![Channel::Zrotation, Channel::Xrotation, Channel::Yrotation]
        };
    }
    // Position channels: all three if any uncovered axis moves off the offset.
    let covered: Vec<usize> = channels.iter().filter_map(|c| position_axis(*c)).collect();
    let moves = (0..frames).any(|f| {
        let t = sk.translations[sk.index(f, j)];
        (0..3).any(|a| {
            !covered.contains(&a) && (t[a] - joint.offset[a]).abs() > 1e-9 * (1.0 + joint.offset[a].abs())
        })
    });
    if moves {
        let rot: Vec<Channel> = channels.iter().copied().filter(|c| rotation_axis(*c).is_some()).collect();
        let mut pos: Vec<Channel> =
            channels.iter().copied().filter(|c| position_axis(*c).is_some()).collect();
        for p in POSITIONS {
            if !pos.contains(&p) {
                pos.push(p);
            }
        }
        channels = pos.into_iter().chain(rot).collect();
    }
    // Rotation channels: the source's order, completed with the missing axes when it cannot carry the
    // rotation.
    let mut order: Vec<usize> = channels.iter().filter_map(|c| rotation_axis(*c)).collect();
    let mut angles = decompose_track(sk, j, frames, &order);
    if angles.is_none() {
        let mut rot: Vec<Channel> =
            channels.iter().copied().filter(|c| rotation_axis(*c).is_some()).collect();
        for r in ROTATIONS {
            if !rot.contains(&r) {
                rot.push(r);
            }
        }
        channels = channels.iter().copied().filter(|c| position_axis(*c).is_some()).chain(rot).collect();
        order = channels.iter().filter_map(|c| rotation_axis(*c)).collect();
        angles = decompose_track(sk, j, frames, &order);
    }
    let angles = angles.unwrap_or_default();
    let n = channels.len();
    let mut values = Vec::with_capacity(frames * n);
    for f in 0..frames {
        let t = sk.translations[sk.index(f, j)];
        let mut r = 0;
        for c in &channels {
            match (position_axis(*c), rotation_axis(*c)) {
                (Some(a), _) => values.push(t[a] / mpu),
                _ => {
                    let v = angles.get(f * order.len() + r).copied().unwrap_or(0.0);
                    values.push(angle_grid(v));
                    r += 1;
                }
            }
        }
    }
    (channels, values)
}

/// Euler angles in degrees for every frame of joint `j` in the given axis order (0..=3 distinct axes,
/// file order), frame-major; None if the order cannot express some frame's rotation.
fn decompose_track(sk: &Skeleton, j: usize, frames: usize, order: &[usize]) -> Option<Vec<f64>> {
    const TOL: f64 = 1e-9; // radians
    if order.is_empty() {
        let ok = (0..frames).all(|f| sk.rotations[sk.index(f, j)].angle() <= TOL);
        return ok.then(Vec::new);
    }
    // Complete the order to three axes; the added ones must come out as zero.
    let mut full: Vec<usize> = order.to_vec();
    for a in 0..3 {
        if !full.contains(&a) {
            full.push(a);
        }
    }
    let full = [full[0], full[1], full[2]];
    let kept = order.len();
    let mut out = Vec::with_capacity(frames * kept);
    let mut prev: Option<[f64; 3]> = None;
    for f in 0..frames {
        let q = sk.rotations[sk.index(f, j)];
        let [a, b, c] = euler_closest(&q, full, prev, kept);
        let e = [a, b, c];
        for x in &e[kept..] {
            // A dropped angle must be a whole turn: anything else is motion this layout cannot carry.
            let r = x.to_radians();
            if (r - std::f64::consts::TAU * (r / std::f64::consts::TAU).round()).abs() > TOL {
                return None;
            }
        }
        out.extend_from_slice(&e[..kept]);
        prev = Some(e);
    }
    Some(out)
}

/// The intrinsic Euler angles (degrees) of `q` for `R = R_order[0](a) * R_order[1](b) * R_order[2](c)`,
/// closest to `prev` (or the principal solution, dropped axes pulled to 0, when there is none). The first
/// `kept` angles follow `prev`; the others are pulled towards zero.
pub fn euler_closest(
    q: &UnitQuaternion<f64>,
    order: [usize; 3],
    prev: Option<[f64; 3]>,
    kept: usize,
) -> [f64; 3] {
    let m: Matrix3<f64> = q.to_rotation_matrix().into_inner();
    let [i, jx, k] = order;
    // Parity: +1 for XYZ, YZX, ZXY.
    let e = if (jx + 3 - i) % 3 == 1 { 1.0 } else { -1.0 };
    let cb = (m[(i, i)] * m[(i, i)] + m[(i, jx)] * m[(i, jx)]).sqrt();
    let b = (e * m[(i, k)]).atan2(cb);
    let prev_deg = prev.unwrap_or([0.0; 3]);
    // Near gimbal lock the third angle is free: keep the previous one.
    let c = if cb > 1e-12 { (-e * m[(i, jx)]).atan2(m[(i, i)]) } else { prev_deg[2].to_radians() };
    // With c known, a comes from column j of M * R_k(-c) = R_i(a) R_j(b).
    let rk = axis_matrix(k, -c);
    let mp = m * rk;
    let a = (e * mp[(k, jx)]).atan2(mp[(jx, jx)]);
    let deg = |x: f64| x.to_degrees();
    let s1 = [deg(a), deg(b), deg(c)];
    let s2 = [deg(a) + 180.0, 180.0 - deg(b), deg(c) + 180.0];
    let target: [f64; 3] = match prev {
        Some(p) => {
            let mut t = p;
            for x in t.iter_mut().skip(kept) {
                *x = 0.0;
            }
            t
        }
        None => {
            let mut t = s1;
            for x in t.iter_mut().skip(kept) {
                *x = 0.0;
            }
            t
        }
    };
    let near = |s: [f64; 3]| -> ([f64; 3], f64) {
        let mut r = s;
        let mut d = 0.0;
        for n in 0..3 {
            r[n] = s[n] + 360.0 * ((target[n] - s[n]) / 360.0).round();
            d += (r[n] - target[n]).powi(2);
        }
        (r, d)
    };
    let (r1, d1) = near(s1);
    let (r2, d2) = near(s2);
    if d2 < d1 { r2 } else { r1 }
}

fn axis_matrix(axis: usize, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    match axis {
        0 => Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
        1 => Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
        _ => Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
    }
}

/// An angle (degrees) rounded to 10 significant digits and at most 9 decimals. The decomposition's
/// absolute error is about 1e-14 degrees whatever the angle, so digits past the 9th decimal are noise; cutting
/// them keeps small angles (0.000005) as the source printed them and a second round trip at a fixed point.
fn angle_grid(v: f64) -> f64 {
    let r: f64 = format!("{v:.9e}").parse().unwrap_or(v);
    format!("{r:.9}").parse().unwrap_or(r)
}

fn vec3(v: &Vector3<f64>, mpu: f64) -> String {
    format!("{} {} {}", num(v.x / mpu), num(v.y / mpu), num(v.z / mpu))
}

/// A number rounded to 10 significant digits, printed in its shortest form (plain for ordinary
/// magnitudes, scientific for very small or large ones). Zero (of either sign) prints as `0`.
pub fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return "0".into();
    }
    let r: f64 = format!("{v:.9e}").parse().unwrap_or(v);
    let a = r.abs();
    if (1e-5..1e16).contains(&a) { format!("{r}") } else { format!("{r:e}") }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn axis_q(axis: usize, deg: f64) -> UnitQuaternion<f64> {
        let v = [Vector3::x_axis(), Vector3::y_axis(), Vector3::z_axis()][axis];
        UnitQuaternion::from_axis_angle(&v, deg.to_radians())
    }

    const ORDERS: [[usize; 3]; 6] = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];

    #[test]
    fn euler_decomposition_recomposes_for_every_order() {
        let mut worst: f64 = 0.0;
        for order in ORDERS {
            for s in 0..500u32 {
                // A deterministic spread of angles, middle angle off gimbal lock.
                let a = (s as f64 * 37.3) % 360.0 - 180.0;
                let b = (s as f64 * 11.7) % 170.0 - 85.0;
                let c = (s as f64 * 53.1) % 360.0 - 180.0;
                let q = axis_q(order[0], a) * axis_q(order[1], b) * axis_q(order[2], c);
                let e = euler_closest(&q, order, None, 3);
                let back = axis_q(order[0], e[0]) * axis_q(order[1], e[1]) * axis_q(order[2], e[2]);
                worst = worst.max(q.angle_to(&back));
                // The principal solution is the one we started from.
                assert!((e[1] - b).abs() < 1e-9, "{order:?} {a} {b} {c} -> {e:?}");
                assert!((e[0] - a).abs() < 1e-9 && (e[2] - c).abs() < 1e-9, "{order:?} {a} {b} {c} -> {e:?}");
            }
        }
        assert!(worst < 1e-12, "worst recomposition error {worst} rad");
    }

    #[test]
    fn euler_follows_the_previous_frame_past_180() {
        let order = [2, 0, 1];
        // A Z track running 170 -> 250 degrees must come back as such, not wrap to -110.
        let mut prev = None;
        for step in 0..=80 {
            let z = 170.0 + step as f64;
            let q = axis_q(2, z) * axis_q(0, 10.0) * axis_q(1, -20.0);
            let e = euler_closest(&q, order, prev, 3);
            if step == 0 {
                prev = Some([z, 10.0, -20.0]);
                continue;
            }
            assert!(
                (e[0] - z).abs() < 1e-9 && (e[1] - 10.0).abs() < 1e-9 && (e[2] + 20.0).abs() < 1e-9,
                "{z}: {e:?}"
            );
            prev = Some(e);
        }
        // The other family: a middle angle past 90 continues as such.
        let mut prev = Some([0.0, 80.0, 0.0]);
        for step in 0..40 {
            let b = 80.0 + step as f64;
            let q = axis_q(2, 0.0) * axis_q(0, b) * axis_q(1, 0.0);
            let e = euler_closest(&q, order, prev, 3);
            assert!((e[1] - b).abs() < 1e-7 && e[0].abs() < 1e-7 && e[2].abs() < 1e-7, "{b}: {e:?}");
            prev = Some(e);
        }
    }

    #[test]
    fn gimbal_lock_still_recomposes() {
        for order in ORDERS {
            for b in [90.0, -90.0] {
                let q = axis_q(order[0], 30.0) * axis_q(order[1], b) * axis_q(order[2], 40.0);
                let e = euler_closest(&q, order, Some([0.0, b, 40.0]), 3);
                let back = axis_q(order[0], e[0]) * axis_q(order[1], e[1]) * axis_q(order[2], e[2]);
                assert!(q.angle_to(&back) < 1e-7, "{order:?} {b}: {e:?}");
            }
        }
    }

    fn take(format: Format, channels: [Vec<Channel>; 2]) -> Take {
        use crate::take::{Joint, Source, UpAxis};
        let [c0, c1] = channels;
        let joints = vec![
            Joint {
                name: "root".into(),
                parent: None,
                offset: Vector3::zeros(),
                channels: c0,
                end_sites: vec![],
            },
            Joint {
                name: "arm".into(),
                parent: Some(0),
                offset: Vector3::new(0.0, 0.5, 0.0),
                channels: c1,
                end_sites: vec![],
            },
        ];
        let frames = 3;
        let mut translations = Vec::new();
        let mut rotations = Vec::new();
        for f in 0..frames {
            let f = f as f64;
            translations.push(Vector3::new(f, 1.0, 0.0));
            rotations.push(axis_q(1, 10.0 * f));
            translations.push(Vector3::new(0.0, 0.5, 0.1 * f));
            rotations.push(axis_q(0, 30.0 * f) * axis_q(2, -5.0 * f));
        }
        Take {
            frame_rate: 100.0,
            frames,
            first_frame: 1,
            skeleton: Some(Skeleton { joints, translations, rotations }),
            markers: None,
            events: vec![],
            analog: None,
            source: Source {
                format,
                file_name: "t".into(),
                unit: "m".into(),
                metres_per_unit: 1.0,
                unit_origin: "option".into(),
                up_axis: UpAxis::Y,
                frame_rate: 100.0,
                first_frame: 1,
                processor: None,
                software: None,
                storage: None,
                point_scale: None,
            },
            parameters: vec![],
            warnings: vec![],
        }
    }

    fn back(t: &Take) -> Take {
        let text = to_string(t).unwrap();
        let o = crate::read::ReadOptions { bvh_unit: Some("m".into()), ..Default::default() };
        crate::read::bvh::read(Path::new("b.bvh"), text.as_bytes(), &o).unwrap()
    }

    fn same_motion(a: &Take, b: &Take) {
        let (sa, sb) = (a.skeleton.as_ref().unwrap(), b.skeleton.as_ref().unwrap());
        for (qa, qb) in sa.rotations.iter().zip(&sb.rotations) {
            assert!(qa.angle_to(qb) < 1e-10, "{qa:?} vs {qb:?}");
        }
        for (ta, tb) in sa.translations.iter().zip(&sb.translations) {
            assert!((ta - tb).amax() < 1e-12, "{ta:?} vs {tb:?}");
        }
    }

    #[test]
    fn layouts_grow_to_carry_the_motion() {
        use Channel::*;
        // No channel lists (not from BVH): defaults, plus positions on the arm because it moves.
        let t = take(Format::C3d, [vec![], vec![]]);
        let b = back(&t);
        let sk = b.skeleton.as_ref().unwrap();
        assert_eq!(
            sk.joints[0].channels,
            vec![Xposition, Yposition, Zposition, Zrotation, Xrotation, Yrotation]
        );
        assert_eq!(
            sk.joints[1].channels,
            vec![Xposition, Yposition, Zposition, Zrotation, Xrotation, Yrotation]
        );
        same_motion(&t, &b);
        // Too few channels for the motion: missing rotation axes after the file's, positions added.
        let t = take(Format::Bvh, [vec![Yrotation, Xposition, Yposition], vec![Zrotation]]);
        let b = back(&t);
        let sk = b.skeleton.as_ref().unwrap();
        // The root never leaves z = 0, its offset's z: no Zposition needed.
        assert_eq!(sk.joints[0].channels, vec![Yrotation, Xposition, Yposition]);
        assert_eq!(
            sk.joints[1].channels,
            vec![Xposition, Yposition, Zposition, Zrotation, Xrotation, Yrotation]
        );
        same_motion(&t, &b);
        // Enough channels: kept exactly, in the file's order.
        let layout =
            [vec![Yrotation, Xposition, Yposition, Zposition], vec![Zposition, Xrotation, Zrotation]];
        let t = take(Format::Bvh, layout.clone());
        let b = back(&t);
        let sk = b.skeleton.as_ref().unwrap();
        assert_eq!([sk.joints[0].channels.clone(), sk.joints[1].channels.clone()], layout);
        same_motion(&t, &b);
    }

    #[test]
    fn refuses_what_bvh_cannot_hold() {
        let mut t = take(Format::Bvh, [vec![], vec![]]);
        t.skeleton.as_mut().unwrap().joints[1].parent = None;
        assert!(
            matches!(to_string(&t), Err(Error::Unsupported { message, .. }) if message.contains("2 roots"))
        );
        let mut t = take(Format::Bvh, [vec![], vec![]]);
        t.source.metres_per_unit = 0.0;
        assert!(matches!(to_string(&t), Err(Error::Invalid(_))));
        let mut t = take(Format::Bvh, [vec![], vec![]]);
        t.skeleton.as_mut().unwrap().translations.pop();
        assert!(matches!(to_string(&t), Err(Error::Invalid(_))));
        let mut t = take(Format::Bvh, [vec![], vec![]]);
        t.skeleton.as_mut().unwrap().translations[2].x = f64::NAN;
        assert!(matches!(to_string(&t), Err(Error::Invalid(m)) if m.contains("not finite")));
    }

    #[test]
    fn numbers_print_short_and_exact() {
        assert_eq!(num(0.0), "0");
        assert_eq!(num(-0.0), "0");
        assert_eq!(num(12.3456 * 0.01 / 0.01), "12.3456");
        assert_eq!(num(-3.88251e-18), "-3.88251e-18");
        assert_eq!(num(1.0 / (1.0 / 0.0333333)), "0.0333333");
        assert_eq!(num(93.9241), "93.9241");
        assert_eq!(num(123456789.0), "123456789");
        for v in [1.5e-7, 6.02214076e23, -0.000123456, 7.0 / 3.0] {
            let back: f64 = num(v).parse().unwrap();
            assert!((back - v).abs() <= v.abs() * 5e-10, "{v} -> {}", num(v));
        }
    }
}
