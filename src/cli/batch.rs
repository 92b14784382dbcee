//! `mocapseg batch`: convert many files in parallel (rayon); a bad file is one line and the rest go on.
//!
//! What a run does, in order (each step one function below):
//! 1. **Plan** ([`plan`]): the inputs (files, or folders searched recursively for `.c3d` `.bvh` `.trc`
//!    `.amc` `.fbx` `.glb` `.gltf` in any letter case, [`is_capture`]; an `.asf` only when named), sorted;
//!    this task's shard (`--shard I/N`: every N-th file; `--shard auto`: the job scheduler's array index, see
//!    `values::from_env`); each input's output path ([`output_paths`]): its path below its folder argument,
//!    with the output extension. **Collisions**: inputs that would write the same output (`nan.bvh` and
//!    `nan.c3d` → `nan.glb`) each keep their input extension instead (`nan.bvh.glb`, `nan.c3d.glb`); an
//!    output that still collides fails alone, and the run goes on.
//! 2. **Prepare**: temporary files that interrupted runs left beside this run's outputs
//!    (`.NAME.PID.N.tmp`, from a process that no longer exists) are removed ([`remove_stale_temps`]);
//!    the manifest is read ([`Manifest`]).
//! 3. **Resume**: an output is skipped when the manifest says it was written from this input with the same
//!    options (format, reading and analysis options, mocapseg version), the input has the same length,
//!    and the output exists and is not older than the input. `--force` redoes every file.
//! 4. **Convert** ([`convert_one`]), each file getting a status: `ok`; `partial` (the input was cut short:
//!    the output holds what was read); `empty` (nothing to animate: no frames, no skeleton and no markers,
//!    or every marker sample flagged invalid), with the reason; `failed`, with the one-line error;
//!    `skipped` (step 3). With `--strict`, warnings, `partial` and `empty` are failures and nothing is
//!    written for them. Outputs are written atomically (never a partial file under a final name).
//! 5. **Report**: each finished file is appended to the manifest `mocapseg-manifest.jsonl` in the output
//!    folder (one JSON object per line, with its warning texts), so a killed run resumes where it stopped;
//!    on a terminal a progress bar, otherwise one line per file as it finishes; a last line with the
//!    counts, seconds and MB/s of input; `--json` prints every file's report on stdout. Exit 1 if any
//!    file failed.

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;
use std::time::Instant;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::values::{self, Shard};
use super::{BatchArgs, path_warnings, usage};

/// The manifest's file name, in the output folder.
pub const MANIFEST: &str = "mocapseg-manifest.jsonl";

/// What became of one file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
enum Status {
    Ok,
    Partial,
    Empty,
    Failed,
    Skipped,
}

impl Status {
    fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Partial => "partial",
            Status::Empty => "empty",
            Status::Failed => "failed",
            Status::Skipped => "skipped",
        }
    }
}

/// One file's report: a line of the manifest and an element of `--json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct FileReport {
    input: PathBuf,
    output: Option<PathBuf>,
    status: Status,
    /// True when an output was written (status `ok`, `partial` or `empty`; `skipped` after one of them):
    /// what scripts that read the outputs select on. `status` says how good it is.
    ok: bool,
    /// Why a file failed, is partial, empty or skipped.
    message: Option<String>,
    /// The reader's and the analysis's warnings, each naming the input.
    warnings: Vec<String>,
    seconds: f64,
    /// Bytes of input read.
    bytes: u64,
    /// The input's length when converted (for resume).
    input_len: u64,
    /// The options it was converted with (for resume).
    options: String,
}

pub fn run(args: &BatchArgs) -> anyhow::Result<ExitCode> {
    args.read.check()?;
    args.fill.check()?;
    let analysis = args.analysis.options(false)?;
    if args.analysis.rate.is_some() {
        return Err(usage("--rate applies to CSV/NPY signals; batch reads captures, which state their rate"));
    }
    if let Some(d) = args.key_error
        && !matches!(args.to.as_str(), "glb" | "gltf" | "usda")
    {
        return Err(usage(format!(
            "--key-error {d} applies to --to glb, gltf and usda; {} keeps a key at every frame",
            args.to
        )));
    }
    if let Some(m @ ("l2" | "poly")) = args.analysis.model.as_deref() {
        return Err(usage(format!(
            "--model {m} is for CSV/NPY signals; batch reads captures (newton or linear)"
        )));
    }
    if args.shard_count.is_some() && args.shard != Some(Shard::Auto) {
        return Err(usage("--shard-count applies to --shard auto"));
    }
    let started = Instant::now();
    let (files, outputs) = plan(args)?;
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("{}: cannot create", args.output.display()))?;
    let removed = remove_stale_temps(&outputs);
    if removed > 0 {
        eprintln!("mocapseg: batch: removed {removed} temporary files left by interrupted runs");
    }
    for (flag, given, applies) in [
        ("--bodies", args.analysis.bodies.is_some(), "C3D"),
        ("--bvh-unit", args.read.bvh_unit.is_some(), "BVH"),
        ("--ignore-residual", args.read.ignore_residual, "C3D"),
        ("--take", args.read.take.is_some(), "glTF and FBX"),
    ] {
        if given {
            eprintln!("mocapseg: batch: {flag} applies to the {applies} files only");
        }
    }
    let options = options_fingerprint(args);
    let manifest = Manifest::open(&args.output)?;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(args.jobs.unwrap_or(0)).build()?;
    let terminal = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let bar = progress_bar(files.len(), terminal)?;
    let reports: Vec<FileReport> = pool.install(|| {
        files
            .par_iter()
            .zip(outputs.par_iter())
            .map(|(input, out)| {
                let report = match manifest.done(input, out.as_ref().ok(), &options, args.force) {
                    Some(r) => r,
                    None => {
                        let r = convert_one(args, analysis.as_ref(), input, out, &options, &bar);
                        manifest.append(&r);
                        r
                    }
                };
                bar.inc(1);
                if !terminal || report.status == Status::Failed {
                    bar.suspend(|| eprintln!("{}", progress_line(&report)));
                }
                report
            })
            .collect()
    });
    bar.finish_and_clear();
    // --report: one page per input and an index, after the conversions (src/cli/report.rs).
    let report_failed = if args.report {
        let items: Vec<(PathBuf, PathBuf)> = files
            .iter()
            .zip(&outputs)
            .filter_map(|(input, out)| Some((input.clone(), out.clone().ok()?)))
            .collect();
        pool.install(|| {
            super::report::batch_reports(&args.analysis, &args.read, &args.output, &items, args.key_error)
        })?
    } else {
        0
    };
    if args.json {
        super::emit(&serde_json::to_string_pretty(&reports)?)?;
    }
    eprintln!("{}", summary(&reports, started.elapsed().as_secs_f64()));
    let failed = reports.iter().any(|r| r.status == Status::Failed);
    Ok(if failed || report_failed > 0 { ExitCode::from(1) } else { ExitCode::SUCCESS })
}

/// A progress bar of `len` steps on a terminal (stderr), else a hidden one. Shared with `library build`.
pub(super) fn progress_bar(len: usize, terminal: bool) -> anyhow::Result<ProgressBar> {
    Ok(if terminal {
        let b = ProgressBar::new(len as u64);
        b.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} {elapsed} {msg}")?);
        b
    } else {
        ProgressBar::hidden()
    })
}

/// This task's shard of a sorted list: `--shard I/N` keeps every N-th item from the I-th; `auto` takes I
/// and N from the scheduler's environment (`values::from_env`). Shared with `library build`.
pub(super) fn this_shard<T>(
    items: Vec<T>,
    shard: Option<Shard>,
    count: Option<usize>,
) -> anyhow::Result<Vec<T>> {
    let (i, n) = match shard {
        None => return Ok(items),
        Some(Shard::Fixed { i, n }) => (i, n),
        Some(Shard::Auto) => values::from_env(|k| std::env::var(k).ok(), count).map_err(usage)?,
    };
    Ok(items.into_iter().enumerate().filter(|(k, _)| k % n == i - 1).map(|(_, f)| f).collect())
}

/// The inputs of this task (sorted, sharded) and each one's output, or why it has none.
/// An input's output path, or why it has none (a collision).
type Output = Result<PathBuf, String>;

fn plan(args: &BatchArgs) -> anyhow::Result<(Vec<PathBuf>, Vec<Output>)> {
    let mut files = Vec::new();
    for root in &args.inputs {
        collect(root, root, &mut files).with_context(|| format!("{}: cannot list", root.display()))?;
    }
    files.sort();
    files.dedup();
    let files = this_shard(files, args.shard, args.shard_count)?;
    let outputs = output_paths(&files, &args.output, &args.to, args.inputs.len() > 1);
    Ok((files.into_iter().map(|(_, f)| f).collect(), outputs))
}

/// Each input's output: its path below its folder argument (with several arguments, below a folder named
/// after the argument), with extension `ext`. Inputs that would share an output keep their own extension
/// in its name (`nan.bvh.glb`); one that still shares it gets an error.
fn output_paths(files: &[(PathBuf, PathBuf)], out_dir: &Path, ext: &str, prefix: bool) -> Vec<Output> {
    let plain: Vec<PathBuf> =
        files.iter().map(|(root, input)| output_path(root, input, out_dir, ext, prefix)).collect();
    let mut count: HashMap<&Path, usize> = HashMap::new();
    for p in &plain {
        *count.entry(p.as_path()).or_default() += 1;
    }
    let named: Vec<PathBuf> = plain
        .iter()
        .zip(files)
        .map(|(p, (_, input))| {
            if count[p.as_path()] < 2 {
                return p.clone();
            }
            let own = input.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            p.with_file_name(format!("{own}.{ext}"))
        })
        .collect();
    let mut first: HashMap<&Path, usize> = HashMap::new();
    named
        .iter()
        .enumerate()
        .map(|(k, p)| match first.get(p.as_path()) {
            Some(&j) => Err(format!(
                "{} and {} would both write {}; rename one",
                files[j].1.display(),
                files[k].1.display(),
                p.display()
            )),
            None => {
                first.insert(p.as_path(), k);
                Ok(p.clone())
            }
        })
        .collect()
}

/// Converts one file and says what became of it.
fn convert_one(
    args: &BatchArgs,
    analysis: Option<&mocapseg::analysis::Options>,
    input: &Path,
    out: &Output,
    options: &str,
    bar: &ProgressBar,
) -> FileReport {
    let t0 = Instant::now();
    let input_len = std::fs::metadata(input).map(|m| m.len()).unwrap_or(0);
    let mut report = FileReport {
        input: input.to_path_buf(),
        output: None,
        status: Status::Failed,
        ok: false,
        message: None,
        warnings: Vec::new(),
        seconds: 0.0,
        bytes: 0,
        input_len,
        options: options.to_string(),
    };
    let result = (|| -> anyhow::Result<(Status, Option<String>)> {
        let out = out.as_ref().map_err(|e| anyhow::anyhow!("{e}"))?;
        mocapseg::write::check_not_input(input, out)?;
        let mut take = args.read.load(input)?;
        // a folder mixes formats: a skeleton, which has no gaps, is converted as it is
        let filled = args.fill.apply(&mut take, input);
        let mut gait_notes = Vec::new();
        let gait = args.gait.apply(&mut take, input, true, &mut gait_notes)?;
        report.bytes = input_len;
        report.warnings = path_warnings(&take, input);
        report.warnings.extend(gait_notes);
        let (status, reason) = classify(&take);
        let strict = args.analysis.strict;
        if strict && status != Status::Ok {
            anyhow::bail!("{}: --strict: {}: {}", input.display(), status.name(), reason.unwrap_or_default());
        }
        let (mut write_options, notes) = super::convert::annotate(&take, input, analysis)?;
        if let Some(d) = args.key_error {
            let format = mocapseg::write::OutputFormat::from_path(out)?;
            write_options.keys = Some(mocapseg::write::sparse_keys(&take, format, d)?);
        }
        report.warnings.extend(notes);
        if let Some((filled, fill_notes)) = filled {
            super::fill::annotate(&mut write_options, &take, filled);
            report.warnings.extend(fill_notes);
        }
        if let Some(events) = gait {
            super::gait::annotate(&mut write_options, &take, events);
        }
        if strict && let Some(w) = report.warnings.first() {
            let n = report.warnings.len();
            anyhow::bail!(
                "{}: --strict: {n} warning{}, the first: {w}",
                input.display(),
                if n == 1 { "" } else { "s" }
            );
        }
        if let Some(dir) = out.parent() {
            std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create", dir.display()))?;
        }
        mocapseg::write::write_any(&take, out, &write_options)?;
        report.output = Some(out.clone());
        // printed once written: a failure is its one line (the manifest keeps the warnings either way)
        for w in &report.warnings {
            bar.suspend(|| eprintln!("mocapseg: warning: {w}"));
        }
        Ok((status, reason))
    })();
    match result {
        Ok((status, reason)) => {
            report.status = status;
            report.ok = true;
            report.message = reason;
        }
        Err(e) => report.message = Some(e.to_string()),
    }
    report.seconds = t0.elapsed().as_secs_f64();
    report
}

/// A take's status before writing, with the reason when it is not `ok`.
fn classify(take: &mocapseg::Take) -> (Status, Option<String>) {
    let valid = take.markers.as_ref().map(|m| m.residuals().filter(|r| *r >= 0.0).count());
    let empty = if take.frames == 0 {
        Some("no frames".to_string())
    } else if take.skeleton.is_none() && take.markers.as_ref().is_none_or(|m| m.count() == 0) {
        Some("no skeleton and no markers: nothing to animate".to_string())
    } else if take.skeleton.is_none() && valid == Some(0) {
        Some(
            "every marker sample is flagged invalid (residual word < 0); --ignore-residual reads them".into(),
        )
    } else {
        None
    };
    if let Some(why) = empty {
        return (Status::Empty, Some(why));
    }
    match take.warnings.iter().find(|w| mocapseg::read::c3d::is_truncation(w)) {
        Some(w) => (Status::Partial, Some(w.clone())),
        None => (Status::Ok, None),
    }
}

/// The line printed when a file finishes (without a terminal, or on failure).
fn progress_line(r: &FileReport) -> String {
    let out = r.output.as_ref().map(|o| format!(" -> {}", o.display())).unwrap_or_default();
    match r.status {
        Status::Failed => format!("mocapseg: {}", r.message.as_deref().unwrap_or("failed")),
        Status::Ok => format!("mocapseg: batch: ok {}{out} ({:.2} s)", r.input.display(), r.seconds),
        Status::Skipped => {
            format!("mocapseg: batch: skipped {}{out} (done before with the same options)", r.input.display())
        }
        s => format!(
            "mocapseg: batch: {} {}{out}: {}",
            s.name(),
            r.input.display(),
            r.message.as_deref().unwrap_or("")
        ),
    }
}

/// The last line: files, each status, seconds, MB/s of input read.
fn summary(reports: &[FileReport], seconds: f64) -> String {
    let n = |s: Status| reports.iter().filter(|r| r.status == s).count();
    let bytes: u64 = reports.iter().filter(|r| r.status != Status::Skipped).map(|r| r.bytes).sum();
    format!(
        "mocapseg: batch: {} files, {} ok, {} partial, {} empty, {} failed, {} skipped, {seconds:.2} s, {:.1} MB/s",
        reports.len(),
        n(Status::Ok),
        n(Status::Partial),
        n(Status::Empty),
        n(Status::Failed),
        n(Status::Skipped),
        bytes as f64 / 1e6 / seconds.max(1e-9)
    )
}

/// What decides whether an output is up to date besides its input: the version, the output format and
/// every reading and analysis option (not `--jobs`, `--json`, `--shard`, `--force`).
fn options_fingerprint(args: &BatchArgs) -> String {
    // --key-error and --fill-gaps only when given, so that the manifests of earlier runs still match
    let keys = args.key_error.map(|d| format!(" --key-error {d}")).unwrap_or_default();
    let mut fill = if args.fill.fill_gaps { format!(" {:?}", args.fill) } else { String::new() };
    if args.gait.gait_events {
        fill.push_str(" --gait-events");
    }
    format!(
        "mocapseg {} --to {}{keys} {:?} {:?}{fill}",
        env!("CARGO_PKG_VERSION"),
        args.to,
        args.read,
        args.analysis
    )
}

/// The manifest: what earlier runs into this output folder did, one JSON line per finished file, appended
/// as files finish (a line cut by a kill is ignored when read).
struct Manifest {
    earlier: HashMap<PathBuf, FileReport>,
    file: Mutex<std::fs::File>,
    path: PathBuf,
}

impl Manifest {
    fn open(dir: &Path) -> anyhow::Result<Manifest> {
        let path = dir.join(MANIFEST);
        let text = match std::fs::read(&path) {
            Ok(b) => String::from_utf8_lossy(&b).into_owned(),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
            Err(e) => return Err(e).with_context(|| format!("{}: cannot read", path.display())),
        };
        let mut earlier = HashMap::new();
        for line in text.lines() {
            if let Ok(r) = serde_json::from_str::<FileReport>(line)
                && let Some(out) = &r.output
            {
                earlier.insert(out.clone(), r);
            }
        }
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .with_context(|| format!("{}: cannot open", path.display()))?;
        if !text.is_empty() && !text.ends_with('\n') {
            file.write_all(b"\n").with_context(|| format!("{}: cannot write", path.display()))?;
        }
        Ok(Manifest { earlier, file: Mutex::new(file), path })
    }

    /// The skipped report of a file done before with the same options, if it was and `force` is off.
    fn done(&self, input: &Path, out: Option<&PathBuf>, options: &str, force: bool) -> Option<FileReport> {
        let out = out?;
        let r = self.earlier.get(out).filter(|_| !force)?;
        let input_meta = std::fs::metadata(input).ok()?;
        let out_meta = std::fs::metadata(out).ok()?;
        let fresh = match (out_meta.modified(), input_meta.modified()) {
            (Ok(o), Ok(i)) => o >= i,
            _ => false,
        };
        let same = r.input == input && r.options == options && r.input_len == input_meta.len();
        let written = matches!(r.status, Status::Ok | Status::Partial | Status::Empty | Status::Skipped);
        (same && fresh && written).then(|| FileReport {
            status: Status::Skipped,
            message: Some(format!("done before with the same options ({:?}); --force redoes it", r.status)),
            seconds: 0.0,
            bytes: 0,
            ..r.clone()
        })
    }

    /// Appends a report as one line (one write, so that lines of concurrent runs do not interleave).
    fn append(&self, r: &FileReport) {
        let Ok(mut line) = serde_json::to_string(r) else { return };
        line.push('\n');
        let mut f = self.file.lock().unwrap_or_else(|e| e.into_inner());
        if let Err(e) = f.write_all(line.as_bytes()) {
            eprintln!("mocapseg: warning: {}: cannot append: {e}", self.path.display());
        }
    }
}

/// Removes the temporary files (`.NAME.PID.N.tmp`, see `mocapseg::write::atomic_write`) that a process
/// which no longer runs left beside this run's outputs; returns how many. Only this run's output names
/// are touched, so concurrent array tasks (other outputs) are left alone.
fn remove_stale_temps(outputs: &[Output]) -> usize {
    let mut names: HashMap<PathBuf, Vec<String>> = HashMap::new();
    for out in outputs.iter().flatten() {
        let (Some(dir), Some(name)) = (out.parent(), out.file_name()) else { continue };
        let name = name.to_string_lossy().into_owned();
        let e = names.entry(dir.to_path_buf()).or_default();
        if out.extension().is_some_and(|x| x == "gltf") {
            e.push(format!("{}.bin", name.trim_end_matches(".gltf")));
        }
        e.push(name);
    }
    let me = std::process::id();
    let mut removed = 0;
    for (dir, mine) in names {
        let mine: std::collections::HashSet<String> = mine.into_iter().collect();
        let Ok(entries) = std::fs::read_dir(&dir) else { continue };
        for e in entries.flatten() {
            let file = e.file_name().to_string_lossy().into_owned();
            let Some((name, pid)) = temp_owner(&file) else { continue };
            if mine.contains(name) && pid != me && !alive(pid) && std::fs::remove_file(e.path()).is_ok() {
                removed += 1;
            }
        }
    }
    removed
}

/// `(NAME, PID)` of a temporary name `.NAME.PID.N.tmp`.
fn temp_owner(file: &str) -> Option<(&str, u32)> {
    let rest = file.strip_prefix('.')?.strip_suffix(".tmp")?;
    let (rest, n) = rest.rsplit_once('.')?;
    let (name, pid) = rest.rsplit_once('.')?;
    n.parse::<u64>().ok()?;
    Some((name, pid.parse().ok()?))
}

/// Whether a process runs here (Linux: /proc; elsewhere a temporary name's owner is taken as gone only
/// when it is not this process).
fn alive(pid: u32) -> bool {
    Path::new("/proc/self").exists() && Path::new(&format!("/proc/{pid}")).exists()
}

/// Files below `path` with a capture extension, each with the folder argument it was found under.
pub(super) fn collect(root: &Path, path: &Path, out: &mut Vec<(PathBuf, PathBuf)>) -> std::io::Result<()> {
    if path.is_dir() {
        let mut entries: Vec<_> = std::fs::read_dir(path)?.collect::<Result<_, _>>()?;
        entries.sort_by_key(|e| e.path());
        for e in entries {
            collect(root, &e.path(), out)?;
        }
    } else if root == path || is_capture(path) {
        let base = if root == path {
            path.parent().unwrap_or(Path::new("")).to_path_buf()
        } else {
            root.to_path_buf()
        };
        out.push((base, path.to_path_buf()));
    }
    Ok(())
}

/// Whether a folder search takes this file: every input format's extension, any letter case, except
/// `.asf`: in a folder an ASF is the skeleton that the AMCs beside it are read with, and converted alone it
/// would add a rest pose per subject that nobody asked for (an ASF named on the command line is converted).
fn is_capture(p: &Path) -> bool {
    matches!(
        p.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()).as_deref(),
        Some("bvh" | "c3d" | "trc" | "amc" | "glb" | "gltf" | "fbx")
    )
}

fn output_path(root: &Path, input: &Path, out_dir: &Path, ext: &str, prefix: bool) -> PathBuf {
    let rel = input.strip_prefix(root).unwrap_or(input);
    let mut out = out_dir.to_path_buf();
    if let Some(name) = root.file_name().filter(|_| prefix && input != root) {
        out.push(name);
    }
    out.join(rel).with_extension(ext)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temp_names_give_their_owner() {
        assert_eq!(temp_owner(".nan.glb.1234.0.tmp"), Some(("nan.glb", 1234)));
        assert_eq!(temp_owner(".a.b.c.usda.7.12.tmp"), Some(("a.b.c.usda", 7)));
        assert_eq!(temp_owner("nan.glb"), None);
        assert_eq!(temp_owner(".nan.glb.x.0.tmp"), None);
    }

    #[test]
    fn colliding_outputs_keep_their_input_extension() {
        let f = |p: &str| (PathBuf::from("lib"), PathBuf::from(p));
        let files = [f("lib/nan.bvh"), f("lib/nan.c3d"), f("lib/other.bvh"), f("lib/x/nan.bvh")];
        let outs = output_paths(&files, Path::new("out"), "glb", false);
        let outs: Vec<PathBuf> = outs.into_iter().map(Result::unwrap).collect();
        assert_eq!(
            outs,
            ["out/nan.bvh.glb", "out/nan.c3d.glb", "out/other.glb", "out/x/nan.glb"].map(PathBuf::from)
        );
        // a second-order collision fails alone
        let files = [f("lib/a.bvh"), f("lib/a.c3d"), f("lib/a.bvh.bvh")];
        let outs = output_paths(&files, Path::new("out"), "bvh", false);
        assert!(outs[0].is_ok() && outs[1].is_ok());
        assert!(outs[2].as_ref().unwrap_err().contains("would both write"), "{outs:?}");
    }

    /// What a folder search finds: every input format, in any letter case and in subfolders, in sorted
    /// order; not an ASF (the skeleton of the AMCs beside it), nor other files. A file named on the command
    /// line is taken whatever its extension (read by its content).
    #[test]
    fn a_folder_search_finds_every_input_format() {
        let dir = std::env::temp_dir().join(format!("mocapseg-collect-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let names = [
            "a.c3d",
            "b.bvh",
            "c.trc",
            "d.amc",
            "d.asf",
            "e.fbx",
            "f.glb",
            "g.gltf",
            "h.C3D",
            "i.BVH",
            "j.Fbx",
            "k.GLTF",
            "notes.txt",
            "readme",
            "l.bin",
            "m.usda",
            "sub/n.trc",
            "sub/o.AMC",
        ];
        for n in names {
            let p = dir.join(n);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(&p, b"").unwrap();
        }
        let mut found = Vec::new();
        collect(&dir, &dir, &mut found).unwrap();
        let found: Vec<String> = found
            .iter()
            .map(|(base, p)| {
                assert_eq!(base, &dir);
                p.strip_prefix(&dir).unwrap().to_string_lossy().into_owned()
            })
            .collect();
        assert_eq!(
            found,
            [
                "a.c3d",
                "b.bvh",
                "c.trc",
                "d.amc",
                "e.fbx",
                "f.glb",
                "g.gltf",
                "h.C3D",
                "i.BVH",
                "j.Fbx",
                "k.GLTF",
                "sub/n.trc",
                "sub/o.AMC"
            ]
        );
        let named = dir.join("d.asf");
        let mut found = Vec::new();
        collect(&named, &named, &mut found).unwrap();
        assert_eq!(found, [(dir.clone(), named)]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
