//! What the command-line tests share: the real binary, the shipped samples, a scratch directory per test
//! binary and name (under cargo's target/tmp, replaced by the next run), and a run's stderr as text.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// The `mocapseg` binary cargo built for the tests.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mocapseg"))
}

/// `mocapseg convert INPUT -o OUTPUT EXTRA...`, which must succeed.
pub fn convert_ok(input: &std::path::Path, output: &std::path::Path, extra: &[&str]) {
    let o =
        bin().arg("convert").arg(input).arg("-o").arg(output).args(extra).output().expect("the binary runs");
    assert!(o.status.success(), "{}: {}", input.display(), String::from_utf8_lossy(&o.stderr));
}

/// The project's root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A file of `samples/`.
pub fn sample(name: &str) -> PathBuf {
    root().join("samples").join(name)
}

/// An empty scratch directory `target/tmp/{test binary}-{name}`. It is emptied by the next run, not left
/// behind: a directory per process id under the system's temp directory left hundreds of megabytes a run,
/// and filled a shared CI disk.
pub fn tmp(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("{}-{name}", env!("CARGO_CRATE_NAME")));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs a command to its end.
pub fn run(cmd: &mut Command) -> Output {
    cmd.output().expect("the binary runs")
}

/// A run's standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}
