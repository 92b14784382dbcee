//! The external tools the integration tests run (the project's .venv Python, node_modules) and their
//! scratch directories. A missing tool skips the test with a reason on a developer's machine and fails it
//! in CI, where `scripts/setup.sh` must have installed everything.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// True (skip) when `what` is missing outside CI; panics in CI.
pub fn tool_missing(what: &str) -> bool {
    if std::env::var_os("CI").is_some() {
        panic!("{what} is missing in CI: run scripts/setup.sh");
    }
    eprintln!("skipping: {what} is missing (run scripts/setup.sh)");
    true
}

/// The project's `.venv` Python (with usd-core), or `None` (skip) outside CI when it is absent.
pub fn python() -> Option<PathBuf> {
    let py = Path::new(env!("CARGO_MANIFEST_DIR")).join(".venv/bin/python");
    if py.exists() {
        return Some(py);
    }
    assert!(std::env::var_os("CI").is_none(), "CI must have .venv with usd-core ({})", py.display());
    eprintln!("skipping: {} not found (run scripts/setup.sh)", py.display());
    None
}

/// `py scripts/<script> <arg>` (an oracle that prints what it read), run to its end.
pub fn run_script(py: &Path, script: &str, arg: &Path) -> std::process::Output {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts").join(script);
    std::process::Command::new(py)
        .arg(&script)
        .arg(arg)
        .output()
        .unwrap_or_else(|e| panic!("{} {}: {e}", py.display(), script.display()))
}

/// A fresh, empty directory `target/tmp/{prefix}-{name}` (emptied by the next run, never left behind in the
/// system's temp directory).
pub fn temp_dir(prefix: &str, name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{prefix}-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Removes a test's USD output `dir`, unless `MOCAPSEG_KEEP_USD` is set: then keeps it to look at (usdview,
/// diff) and says where.
pub fn remove_unless_kept(dir: &Path) {
    if std::env::var_os("MOCAPSEG_KEEP_USD").is_some() {
        eprintln!("kept {}", dir.display());
    } else {
        let _ = std::fs::remove_dir_all(dir);
    }
}

/// `CARGO_TARGET_TMPDIR/{name}`, created.
pub fn out_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::create_dir_all(&dir).expect("create test output dir");
    dir
}

/// The Khronos glTF-Validator (`scripts/validate_gltf.mjs`, node_modules/gltf-validator) on `files`: fails
/// unless its summary line says that none has an error or a warning and it exits 0. Skips (see
/// [`tool_missing`]) when node or the validator is missing.
pub fn khronos_validator_finds_nothing(files: &[PathBuf]) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    if !root.join("node_modules/gltf-validator").exists() && tool_missing("node_modules/gltf-validator") {
        return;
    }
    let out = match std::process::Command::new("node")
        .arg(root.join("scripts/validate_gltf.mjs"))
        .args(files)
        .output()
    {
        Ok(o) => o,
        Err(e) => {
            assert!(tool_missing(&format!("node ({e})")));
            return;
        }
    };
    let stdout = String::from_utf8_lossy(&out.stdout);
    println!("{stdout}{}", String::from_utf8_lossy(&out.stderr));
    let summary = stdout.lines().last().unwrap_or("");
    assert!(summary.starts_with(&format!("{} files, 0 errors, 0 warnings", files.len())), "{summary}");
    assert!(out.status.success());
}
