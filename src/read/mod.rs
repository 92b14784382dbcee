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
    /// glTF and FBX: the animation (take, FBX animation stack) to read, by name; `None` reads the first.
    pub take: Option<String>,
}

impl ReadOptions {
    fn c3d(&self) -> c3d::Options {
        c3d::Options { ignore_residual: self.c3d_ignore_residual }
    }
}

/// The most iterations [`rotation_of`] spends; a rotation, or a rotation times a moderate scale, converges
/// in a handful.
const ROTATION_ITERATIONS: usize = 100;

/// The rotation nearest a 3×3 basis, by nalgebra's iteration (`Rotation3::from_matrix`, what
/// `UnitQuaternion::from_matrix` runs) with its iterations bounded: unbounded, it took 12.7 s on a damaged
/// FBX's badly scaled bind matrix (fuzz finding 17) and never ends on some others (finding 3). The identity
/// for a basis that is not finite.
pub(crate) fn rotation_of(basis: &nalgebra::Matrix3<f64>) -> nalgebra::UnitQuaternion<f64> {
    use nalgebra::{Rotation3, UnitQuaternion};
    if !basis.iter().all(|v| v.is_finite()) {
        return UnitQuaternion::identity();
    }
    let r = Rotation3::from_matrix_eps(basis, f64::EPSILON, ROTATION_ITERATIONS, Rotation3::identity());
    UnitQuaternion::from_rotation_matrix(&r)
}

/// Reads a capture (C3D, BVH, TRC, ASF/AMC, glTF, FBX) into a Take.
pub fn open(path: &Path, options: &ReadOptions) -> Result<Take> {
    if sniff_file(path)? == Some(Format::C3d) {
        return c3d::open_with(path, &options.c3d()); // streams the data: peak memory near the Take's size
    }
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    read_bytes(path, &bytes, options)
}

/// Reads a file already in memory (`path` names it in messages and picks the format by extension when
/// the content does not tell).
pub fn read_bytes(path: &Path, bytes: &[u8], options: &ReadOptions) -> Result<Take> {
    match detect(path, bytes) {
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
