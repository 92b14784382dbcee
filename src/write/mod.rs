//! Writers: a [`Take`](crate::Take) out to a file, the format following the output's extension.
//!
//! Every writer builds its output in memory or in a temporary file beside the target and renames it into
//! place ([`atomic_write`]), so a failed write never leaves a half-written file, and an input is never
//! overwritten.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::{Error, Result};

pub mod bvh;
pub mod c3d;
pub mod gltf;
pub mod library_page;
pub mod report;
pub mod trc;
pub mod usd;
pub mod usd_annotation;

/// Writes `bytes` to `path` atomically: a temporary file in the same directory, flushed and synced, then
/// renamed over the target.
pub fn atomic_write(path: &Path, bytes: &[u8]) -> Result<()> {
    atomic_write_with(path, |w| w.write_all(bytes))
}

/// Like [`atomic_write`], with the content produced by a closure that writes into the temporary file.
pub fn atomic_write_with(
    path: &Path,
    fill: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<()> {
    let tmp = temp_path(path);
    let result = (|| -> std::io::Result<()> {
        let file = std::fs::File::create(&tmp)?;
        let mut w = std::io::BufWriter::new(file);
        fill(&mut w)?;
        w.flush()?;
        w.get_ref().sync_all()?;
        drop(w);
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(path, e));
    }
    Ok(())
}

/// A temporary name beside `path`, unique to this process and this call (threads of one batch may write
/// beside each other).
fn temp_path(path: &Path) -> PathBuf {
    static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.{n}.tmp", std::process::id()))
}

/// What a writer may be asked beyond the take itself.
#[derive(Debug, Clone, Default)]
pub struct WriteOptions {
    /// The analysis to carry (segments, primitives, episodes), if any.
    pub annotation: Option<crate::annotation::Annotation>,
    /// Which clips an annotated glTF gets besides the whole take (see [`gltf::ClipMode`]).
    pub clips: gltf::ClipMode,
    /// Sparse keys (glTF: per channel, [`gltf::GltfOptions::keys`]; USD: shared times,
    /// [`usd::UsdOptions::keys`]); `None`: a key at every frame. [`sparse_keys`] chooses them for a format.
    pub keys: Option<crate::segment::keys::KeyFrames>,
}

/// The output formats, by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputFormat {
    Glb,
    Gltf,
    Usda,
    Bvh,
    C3d,
    Trc,
}

impl OutputFormat {
    /// The format an output path's extension names.
    pub fn from_path(path: &Path) -> Result<Self> {
        let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
        Ok(match ext.as_str() {
            "glb" => OutputFormat::Glb,
            "gltf" => OutputFormat::Gltf,
            "usda" => OutputFormat::Usda,
            "bvh" => OutputFormat::Bvh,
            "c3d" => OutputFormat::C3d,
            "trc" => OutputFormat::Trc,
            _ => {
                return Err(Error::Invalid(format!(
                    "{}: unknown output extension '.{ext}': expected .glb, .gltf, .usda, .bvh, .c3d or .trc",
                    path.display()
                )));
            }
        })
    }
}

impl OutputFormat {
    /// How this format holds sparse keys ([`crate::segment::keys::KeyTimes`]): glTF per channel, USD
    /// shared by every joint's (or marker's) values at a time sample; `None` for the formats that keep a
    /// key at every frame (BVH, C3D, TRC: a fixed rate).
    pub fn key_times(self) -> Option<crate::segment::keys::KeyTimes> {
        use crate::segment::keys::KeyTimes;
        match self {
            OutputFormat::Glb | OutputFormat::Gltf => Some(KeyTimes::PerChannel),
            OutputFormat::Usda => Some(KeyTimes::Shared),
            OutputFormat::Bvh | OutputFormat::C3d | OutputFormat::Trc => None,
        }
    }

    /// The extension, without its dot.
    pub fn extension(self) -> &'static str {
        match self {
            OutputFormat::Glb => "glb",
            OutputFormat::Gltf => "gltf",
            OutputFormat::Usda => "usda",
            OutputFormat::Bvh => "bvh",
            OutputFormat::C3d => "c3d",
            OutputFormat::Trc => "trc",
        }
    }
}

/// The sparse keys `--key-error bound` asks of a take written as `format` (see
/// [`OutputFormat::key_times`]); refused for a format that keeps a key at every frame.
pub fn sparse_keys(
    take: &crate::Take,
    format: OutputFormat,
    bound: f64,
) -> Result<crate::segment::keys::KeyFrames> {
    match format.key_times() {
        Some(times) => crate::segment::keys::key_frames_for(take, bound, times),
        None => Err(Error::Invalid(format!(
            "sparse keys are written to .glb, .gltf and .usda; .{} keeps a key at every frame",
            format.extension()
        ))),
    }
}

/// Refuses to write over an input: the output must not be the input file itself (through any path).
pub fn check_not_input(input: &Path, output: &Path) -> Result<()> {
    let same = match (std::fs::canonicalize(input), std::fs::canonicalize(output)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if same {
        return Err(Error::Invalid(format!("{}: refusing to overwrite the input", output.display())));
    }
    Ok(())
}

/// Writes `take` to `path` in the format its extension names.
pub fn write_any(take: &crate::Take, path: &Path, options: &WriteOptions) -> Result<()> {
    let format = OutputFormat::from_path(path)?;
    if let Some(keys) = &options.keys
        && format.key_times() != Some(keys.times)
    {
        return Err(Error::Invalid(format!(
            "{}: sparse keys are written to .glb, .gltf (per channel) and .usda (shared times) only, \
             here {:?} keys (BVH, C3D and TRC keep every frame)",
            path.display(),
            keys.times
        )));
    }
    match format {
        OutputFormat::Glb | OutputFormat::Gltf => {
            let gltf_options = gltf::GltfOptions {
                clips: options.clips,
                keys: options.keys.clone(),
                ..gltf::GltfOptions::default()
            };
            gltf::write_annotated(take, options.annotation.as_ref(), path, &gltf_options)
        }
        OutputFormat::Usda => {
            let mut usd_options = usd::UsdOptions { keys: options.keys.clone(), ..Default::default() };
            if let Some(annotation) = &options.annotation {
                usd_options.extras = usd_annotation::annotation_extras(take, annotation)?;
            }
            usd::write(take, path, &usd_options)
        }
        OutputFormat::Bvh => bvh::write(take, path),
        OutputFormat::C3d => c3d::write(take, path),
        OutputFormat::Trc => trc::write(take, path),
    }
}
