//! Readers: a file in, a [`Take`] out, with every format quirk resolved (see `crate::take`).
//!
//! [`open`] picks the reader from the file's first bytes and its extension ([`detect`]). Each format is one
//! module; adding one is a module, a [`detect`] rule and one arm in [`read_bytes`].

use std::path::Path;

use crate::take::Format;
use crate::{Error, Result, Take};

pub mod bvh;
pub mod c3d;

/// Options a reader needs from the user.
#[derive(Debug, Clone, Default)]
pub struct ReadOptions {
    /// BVH carries no unit: "m", "cm", "mm", "in", "cmu" (CMU/ASF units, 0.0254/0.45 m) or a number of
    /// metres per unit; `None` guesses from the skeleton's size (see `read::bvh`).
    pub bvh_unit: Option<String>,
    /// C3D: read samples flagged invalid as valid points (see [`c3d::Options::ignore_residual`]).
    pub c3d_ignore_residual: bool,
}

impl ReadOptions {
    fn c3d(&self) -> c3d::Options {
        c3d::Options { ignore_residual: self.c3d_ignore_residual }
    }
}

/// Reads a C3D or BVH file into a Take.
pub fn open(path: &Path, options: &ReadOptions) -> Result<Take> {
    if has_extension(path, "c3d") {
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
        _ => Err(Error::Unsupported {
            file: path.to_path_buf(),
            message: format!("not a C3D or BVH file ({} bytes)", bytes.len()),
        }),
    }
}

/// The format of a file, from its content first and its extension second.
pub fn detect(path: &Path, bytes: &[u8]) -> Option<Format> {
    let text = bytes.strip_prefix(&[0xEF, 0xBB, 0xBF]).unwrap_or(bytes);
    let start = text.iter().position(|c| !c.is_ascii_whitespace()).unwrap_or(text.len());
    if text.get(start..start + 9).is_some_and(|w| w.eq_ignore_ascii_case(b"HIERARCHY")) {
        return Some(Format::Bvh);
    }
    // C3D: the header's second byte is 0x50 (parameter section key).
    if bytes.len() >= 512 && bytes.get(1) == Some(&0x50) {
        return Some(Format::C3d);
    }
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext.as_deref() {
        Some("bvh") => Some(Format::Bvh),
        Some("c3d") => Some(Format::C3d),
        _ => None,
    }
}

fn has_extension(path: &Path, ext: &str) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case(ext))
}
