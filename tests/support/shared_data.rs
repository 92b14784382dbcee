//! The shared corpus of real files, `../shared/data` beside the checkout (its MANIFEST.tsv says what each
//! file is). A test that reads it skips, saying what is absent, in a checkout without it; what a test does
//! with the files is its own.
#![allow(dead_code)] // each test crate uses its own part of it

use std::path::{Path, PathBuf};

/// `../shared/data` when `rel` (a folder or a file in it) is there, or `None` (the caller skips).
pub fn root_with(rel: &str) -> Option<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data");
    if root.join(rel).exists() {
        Some(root)
    } else {
        eprintln!("skipping: {} is absent", root.join(rel).display());
        None
    }
}

/// `../shared/data/<rel>` when it is there, or `None` (the caller skips).
pub fn path(rel: &str) -> Option<PathBuf> {
    root_with(rel).map(|root| root.join(rel))
}

/// `../shared/data/<rel>` when it is there, or `None` (the caller skips) outside CI; in CI (`CI` set) a
/// missing file fails the test instead of skipping it.
pub fn required(rel: &str) -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data").join(rel);
    if p.exists() {
        return Some(p);
    }
    assert!(std::env::var_os("CI").is_none(), "CI must have {}", p.display());
    eprintln!("skipping: {} is absent", p.display());
    None
}

/// `../shared/data/<rel>` and its bytes, or `None` (the caller skips).
pub fn read(rel: &str) -> Option<(PathBuf, Vec<u8>)> {
    let p = path(rel)?;
    let bytes = std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    Some((p, bytes))
}
