//! Readers: a file in, a [`Take`] out, with every format quirk resolved (see `crate::take`).
//!
//! [`open`] picks the reader from the file's first bytes and its extension ([`detect`]). Each format is one
//! module; adding one is a module, a [`detect`] rule and one arm in [`read_bytes`].

use std::path::Path;

use crate::take::Format;
use crate::{Error, Result, Take};

pub mod acclaim;
pub mod bvh;
pub mod c3d;
pub mod c3d_rotation;
pub mod fbx;
pub mod gltf;
pub mod trc;

/// Options a reader needs from the user.
#[derive(Debug, Clone, Default)]
pub struct ReadOptions {
    /// BVH carries no unit: "m", "cm", "mm", "in", "cmu" (CMU/ASF units, 0.0254/0.45 m) or a number of
    /// metres per unit; `None` guesses from the skeleton's size (see `read::bvh`).
    pub bvh_unit: Option<String>,
    /// The ASF skeleton of an AMC motion; `None` looks beside the AMC ([`acclaim::asf_beside`]).
    pub asf: Option<std::path::PathBuf>,
    /// C3D: read samples flagged invalid as valid points (see [`c3d::Options::ignore_residual`]).
    pub c3d_ignore_residual: bool,
    /// glTF and FBX: the animation (take, FBX animation stack) to read, by name; `None` reads glTF's
    /// first, FBX's first that moves the skeleton (see `read::fbx`).
    pub take: Option<String>,
}

impl ReadOptions {
    fn c3d(&self) -> c3d::Options {
        c3d::Options { ignore_residual: self.c3d_ignore_residual }
    }
}

/// The most iterations [`rotation_of`] spends on its eigenproblem; a 4×4 symmetric matrix takes a
/// handful.
const ROTATION_ITERATIONS: usize = 100;

/// The rotation nearest a 3×3 basis `m` (the proper rotation R that maximises tr(Rᵀm), which is the
/// nearest in the Frobenius norm): the unit eigenvector of the largest eigenvalue of Horn's symmetric
/// 4×4 matrix of `m` (Horn 1987, "Closed-form solution of absolute orientation using unit quaternions",
/// section 4), by nalgebra's symmetric eigensolver with its iterations bounded. Any basis gets an
/// answer: a scaled, sheared, reflected or rank-deficient one too (then one of the nearest). The identity
/// for a basis that is zero or not finite, or if the eigensolver does not converge.
///
/// Not nalgebra's `Rotation3::from_matrix` (what `UnitQuaternion::from_matrix` runs): its iteration took
/// 12.7 s on one damaged FBX bind matrix (fuzz finding 17), and on a rank-1 basis its perturbation step
/// cannot change the distance it tests and never ends, whatever its iteration bound (finding 19).
pub(crate) fn rotation_of(m: &nalgebra::Matrix3<f64>) -> nalgebra::UnitQuaternion<f64> {
    use nalgebra::{Matrix4, Quaternion, SymmetricEigen, UnitQuaternion};
    let size = m.amax();
    if !(size.is_finite() && size > 0.0) {
        return UnitQuaternion::identity();
    }
    // The answer for c·m is that for m (c > 0); entries of at most 1 keep the arithmetic in range.
    let s = m.transpose() / size; // Horn's S: s[(a, b)] = Σ a_a b_b for the rotation taking a to b
    let (xx, xy, xz) = (s[(0, 0)], s[(0, 1)], s[(0, 2)]);
    let (yx, yy, yz) = (s[(1, 0)], s[(1, 1)], s[(1, 2)]);
    let (zx, zy, zz) = (s[(2, 0)], s[(2, 1)], s[(2, 2)]);
    #[rustfmt::skip]
    let n = Matrix4::new(
        xx + yy + zz, yz - zy,       zx - xz,       xy - yx,
        yz - zy,      xx - yy - zz,  xy + yx,       zx + xz,
        zx - xz,      xy + yx,       -xx + yy - zz, yz + zy,
        xy - yx,      zx + xz,       yz + zy,       -xx - yy + zz,
    );
    let Some(eigen) = SymmetricEigen::try_new(n, f64::EPSILON, ROTATION_ITERATIONS) else {
        return UnitQuaternion::identity();
    };
    let q = eigen.eigenvectors.column(eigen.eigenvalues.imax()).into_owned();
    let q = Quaternion::new(q[0], q[1], q[2], q[3]);
    if !(q.norm() > 0.5 && q.coords.iter().all(|v| v.is_finite())) {
        return UnitQuaternion::identity();
    }
    UnitQuaternion::new_normalize(q)
}

/// Reads a capture (C3D, BVH, TRC, ASF/AMC, glTF, FBX) into a Take.
pub fn open(path: &Path, options: &ReadOptions) -> Result<Take> {
    if sniff_file(path)? == Some(Format::C3d) {
        // streams the data: peak memory near the Take's size
        let mut take = c3d::open_with(path, &options.c3d())?;
        take.warnings.extend(name_disagrees(path, Format::C3d));
        return Ok(take);
    }
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    read_bytes(path, &bytes, options)
}

/// Reads a file already in memory (`path` names it in messages and picks the format by extension when
/// the content does not tell). A file whose content is one format and whose extension names another
/// (a BVH named `.c3d`) is read by its content, with a warning that says so (issue 25): the name is
/// likely a mistake the user wants to know about, and the content is what can be read.
pub fn read_bytes(path: &Path, bytes: &[u8], options: &ReadOptions) -> Result<Take> {
    let format = detect(path, bytes);
    let mut take = read_detected(path, bytes, options, format)?;
    take.warnings.extend(format.and_then(|f| name_disagrees(path, f)));
    Ok(take)
}

/// The format a file's extension names (`.bvh`, `.c3d`, `.trc`, `.asf`/`.amc`, `.glb`/`.gltf`, `.fbx`),
/// in any letter case; `None` for any other extension.
pub fn format_of_name(path: &Path) -> Option<Format> {
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext.as_deref() {
        Some("bvh") => Some(Format::Bvh),
        Some("c3d") => Some(Format::C3d),
        Some("trc") => Some(Format::Trc),
        Some("asf" | "amc") => Some(Format::Acclaim),
        Some("glb" | "gltf") => Some(Format::Gltf),
        Some("fbx") => Some(Format::Fbx),
        _ => None,
    }
}

/// The warning for a file read as `format` whose extension names another format; `None` when they agree
/// or the extension names none.
fn name_disagrees(path: &Path, format: Format) -> Option<String> {
    let named = format_of_name(path).filter(|&n| n != format)?;
    let ext = path.extension().map(|e| e.to_string_lossy().into_owned()).unwrap_or_default();
    Some(format!(
        "the content is {} whatever the name says (.{ext} names {}): read by its content",
        format.name(),
        named.name()
    ))
}

fn read_detected(path: &Path, bytes: &[u8], options: &ReadOptions, format: Option<Format>) -> Result<Take> {
    match format {
        Some(Format::Bvh) => bvh::read(path, bytes, options),
        Some(Format::C3d) => c3d::read_with(path, bytes, &options.c3d()),
        Some(Format::Trc) => trc::read(path, bytes),
        Some(Format::Acclaim) => read_acclaim(path, bytes, options),
        Some(Format::Gltf) => gltf::read(path, bytes, options.take.as_deref()),
        Some(Format::Fbx) => fbx::read(path, bytes, options.take.as_deref()),
        _ => Err(Error::Unsupported {
            file: path.to_path_buf(),
            message: format!("not a C3D, BVH, TRC, ASF, AMC, glTF or FBX file ({} bytes)", bytes.len()),
        }),
    }
}

/// The format of a file, from its content first and its extension second.
pub fn detect(path: &Path, bytes: &[u8]) -> Option<Format> {
    if gltf::sniff(bytes) {
        return Some(Format::Gltf);
    }
    if fbx::sniff(bytes) {
        return Some(Format::Fbx);
    }
    let text = bytes.strip_prefix(&[0xEF, 0xBB, 0xBF]).unwrap_or(bytes);
    let start = text.iter().position(|c| !c.is_ascii_whitespace()).unwrap_or(text.len());
    if text.get(start..start + 9).is_some_and(|w| w.eq_ignore_ascii_case(b"HIERARCHY")) {
        return Some(Format::Bvh);
    }
    // C3D: the header's second byte is 0x50 (parameter section key).
    if bytes.len() >= 512 && bytes.get(1) == Some(&0x50) {
        return Some(Format::C3d);
    }
    if trc::sniff(bytes) {
        return Some(Format::Trc);
    }
    if acclaim::sniff(bytes).is_some() {
        return Some(Format::Acclaim);
    }
    format_of_name(path)
}

/// An ASF (the skeleton alone, its rest pose) or an AMC with its ASF (`options.asf`, else the one beside it).
fn read_acclaim(path: &Path, bytes: &[u8], options: &ReadOptions) -> Result<Take> {
    let amc = match acclaim::sniff(bytes) {
        Some(kind) => kind == acclaim::Kind::Amc,
        None => path.extension().is_some_and(|e| e.eq_ignore_ascii_case("amc")),
    };
    if !amc {
        return acclaim::read_asf(path, bytes);
    }
    let Some(asf) = options.asf.clone().or_else(|| acclaim::asf_beside(path)) else {
        return Err(Error::Unsupported {
            file: path.to_path_buf(),
            message: "an AMC needs its ASF skeleton: none found beside it (same subject prefix, e.g. 01_02.amc -> 01.asf); give one with --asf PATH".into(),
        });
    };
    let asf_bytes = std::fs::read(&asf).map_err(|e| Error::io(&asf, e))?;
    acclaim::read_amc(&asf, &asf_bytes, path, bytes)
}

/// The format of a file on disk from its first 512 bytes (content first, then extension), without
/// reading the rest.
fn sniff_file(path: &Path) -> Result<Option<Format>> {
    use std::io::Read;
    let mut head = Vec::with_capacity(512);
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    file.take(512).read_to_end(&mut head).map_err(|e| Error::io(path, e))?;
    Ok(detect(path, &head))
}

/// The most (frame, joint or marker) samples a reader that bakes keys onto frames (glTF, FBX) makes from a
/// file of `file_len` bytes: 8 per byte (a file keyed densely stores 16 or more bytes per sample; a
/// key-reduced one far fewer) plus ten million, so that a file that asks for absurd frames is refused
/// before it is allocated.
pub(crate) fn sample_limit(file_len: usize) -> u64 {
    8 * file_len as u64 + 10_000_000
}

/// The takes a file holds, by name, for the formats that hold several (glTF animations, FBX animation stacks); `None` for the
/// others.
pub fn takes(path: &Path) -> Result<Option<Vec<String>>> {
    if sniff_file(path)? == Some(Format::C3d) {
        return Ok(None);
    }
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    match detect(path, &bytes) {
        Some(Format::Gltf) => gltf::takes(path, &bytes).map(Some),
        Some(Format::Fbx) => fbx::takes(path, &bytes).map(Some),
        _ => Ok(None),
    }
}

/// The take a read with `take` (`--take`) uses, by name, and why, for the formats that hold several
/// (`None` for the others and for a file with none): glTF reads the named animation, else the first; FBX
/// the named stack, else the first that moves the skeleton ([`fbx::take_read`]).
pub fn take_read(path: &Path, take: Option<&str>) -> Result<Option<(String, String)>> {
    if sniff_file(path)? == Some(Format::C3d) {
        return Ok(None);
    }
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    match detect(path, &bytes) {
        Some(Format::Gltf) => {
            let names = gltf::takes(path, &bytes)?;
            Ok(match take {
                Some(w) => names.iter().any(|n| n == w).then(|| (w.to_string(), "named by --take".into())),
                None => names.first().map(|n| (n.clone(), "the first animation".into())),
            })
        }
        Some(Format::Fbx) => fbx::take_read(path, &bytes, take),
        _ => Ok(None),
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
    use proptest::prelude::*;

    use super::rotation_of;

    fn rotation(axis: [f64; 3], angle: f64) -> UnitQuaternion<f64> {
        let axis = Vector3::from(axis);
        if axis.norm() < 1e-3 {
            return UnitQuaternion::identity();
        }
        UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle)
    }

    proptest! {
        /// A rotation times a symmetric positive-definite stretch (any scale, any shear) has that
        /// rotation as its polar factor, the nearest rotation: so the answer is known without nalgebra's
        /// own iteration.
        #[test]
        fn the_polar_factor_of_a_rotation_times_a_stretch(
            axis in prop::array::uniform3(-1.0f64..1.0),
            angle in -3.1f64..3.1,
            stretch in prop::array::uniform3(0.05f64..20.0),
            shear in prop::array::uniform3(-0.3f64..0.3),
            scale in prop::sample::select(vec![1e-200, 1e-6, 1.0, 1e6, 1e200]),
        ) {
            let r = rotation(axis, angle);
            // P = Q D Qᵀ with D > 0: symmetric positive definite
            let q = rotation(shear, 1.0).to_rotation_matrix().into_inner();
            let p = q * Matrix3::from_diagonal(&Vector3::from(stretch)) * q.transpose();
            let m = r.to_rotation_matrix().into_inner() * p * scale;
            let got = rotation_of(&m);
            prop_assert!(got.angle_to(&r) < 1e-7, "{} rad off", got.angle_to(&r));
        }
    }

    #[test]
    fn every_basis_gets_a_unit_rotation() {
        let cases = [
            Matrix3::zeros(),
            Matrix3::from_diagonal(&Vector3::new(1.0, 0.0, 0.0)), // rank 1: nalgebra's iteration never ends
            Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 0.0)),
            Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0)), // a reflection
            Matrix3::from_element(1.0),
            Matrix3::from_element(f64::MAX),
            Matrix3::from_element(f64::MIN_POSITIVE),
            Matrix3::from_element(f64::NAN),
            Matrix3::from_element(f64::INFINITY),
        ];
        for m in cases {
            let q = rotation_of(&m);
            assert!((q.norm() - 1.0).abs() < 1e-12 && q.coords.iter().all(|v| v.is_finite()), "{m}: {q}");
        }
        // a rank-2 basis that spans the x-y plane as the identity does: the identity
        let q = rotation_of(&Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 0.0)));
        assert!(q.angle() < 1e-12, "{}", q.angle());
        // the old path on an exact rotation, for comparison: the same to rounding
        let r = Rotation3::from_euler_angles(0.3, -1.2, 2.0);
        assert!(rotation_of(r.matrix()).angle_to(&UnitQuaternion::from_rotation_matrix(&r)) < 1e-12);
    }
}
