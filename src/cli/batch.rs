//! `mocapseg batch`: convert many files in parallel (rayon), one line per failure, exit 1 if any failed.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, bail};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;

use super::{BatchArgs, print_warnings};

#[derive(Serialize)]
struct FileReport {
    input: PathBuf,
    output: Option<PathBuf>,
    ok: bool,
    message: Option<String>,
    warnings: usize,
    seconds: f64,
}

pub fn run(args: &BatchArgs) -> anyhow::Result<ExitCode> {
    let analysis = args.analysis.options(false)?;
    let mut files = Vec::new();
    for root in &args.inputs {
        collect(root, root, &mut files).with_context(|| format!("{}: cannot list", root.display()))?;
    }
    files.sort();
    files.dedup();
    if let Some(shard) = &args.shard {
        let (i, n) = parse_shard(shard)?;
        files = files.into_iter().enumerate().filter(|(k, _)| k % n == i - 1).map(|(_, f)| f).collect();
    }
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("{}: cannot create", args.output.display()))?;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(args.jobs.unwrap_or(0)).build()?;
    let bar = if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        let b = ProgressBar::new(files.len() as u64);
        b.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} {elapsed} {msg}")?);
        b
    } else {
        ProgressBar::hidden()
    };
    // Outputs mirror each input's path below its folder argument; with several arguments, below a folder
    // named after the argument, so that two inputs never write the same output.
    let prefix = args.inputs.len() > 1;
    let mut outputs: Vec<PathBuf> =
        files.iter().map(|(root, input)| output_path(root, input, &args.output, &args.to, prefix)).collect();
    let mut seen = std::collections::HashMap::new();
    for (k, out) in outputs.iter_mut().enumerate() {
        if let Some(first) = seen.insert(out.clone(), k) {
            bail!(
                "{} and {} would both write {}",
                files[first].1.display(),
                files[k].1.display(),
                out.display()
            );
        }
    }
    let reports: Vec<FileReport> = pool.install(|| {
        files
            .par_iter()
            .zip(outputs.par_iter())
            .map(|((_, input), out)| {
                let t0 = Instant::now();
                let out = out.clone();
                let r = convert_one(args, analysis.as_ref(), input, &out);
                bar.inc(1);
                let seconds = t0.elapsed().as_secs_f64();
                match r {
                    Ok(warnings) => FileReport {
                        input: input.clone(),
                        output: Some(out),
                        ok: true,
                        message: None,
                        warnings,
                        seconds,
                    },
                    Err(e) => {
                        bar.suspend(|| eprintln!("mocapseg: {e}"));
                        FileReport {
                            input: input.clone(),
                            output: None,
                            ok: false,
                            message: Some(e.to_string()),
                            warnings: 0,
                            seconds,
                        }
                    }
                }
            })
            .collect()
    });
    bar.finish_and_clear();
    // --report: one page per input and an index, after the conversions (src/cli/report.rs).
    let report_failed = if args.report {
        let items: Vec<(PathBuf, PathBuf)> =
            files.iter().zip(&outputs).map(|((_, input), out)| (input.clone(), out.clone())).collect();
        pool.install(|| super::report::batch_reports(&args.analysis, &args.read, &args.output, &items))?
    } else {
        0
    };
    let failed = reports.iter().filter(|r| !r.ok).count();
    if args.json {
        super::emit(&serde_json::to_string_pretty(&reports)?)?;
    }
    eprintln!(
        "mocapseg: batch: {} converted, {} failed, of {} files",
        reports.len() - failed,
        failed,
        reports.len()
    );
    Ok(if failed == 0 && report_failed == 0 { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

fn convert_one(
    args: &BatchArgs,
    analysis: Option<&mocapseg::analysis::Options>,
    input: &Path,
    out: &Path,
) -> anyhow::Result<usize> {
    mocapseg::write::check_not_input(input, out)?;
    let take = args.read.load(input)?;
    print_warnings(&take);
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create", dir.display()))?;
    }
    super::convert::write_take(&take, out, analysis)?;
    Ok(take.warnings.len())
}

/// Files below `path` with a capture extension, each with the folder argument it was found under.
fn collect(root: &Path, path: &Path, out: &mut Vec<(PathBuf, PathBuf)>) -> std::io::Result<()> {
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

fn is_capture(p: &Path) -> bool {
    matches!(
        p.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()).as_deref(),
        Some("bvh" | "c3d" | "trc" | "amc")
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

fn parse_shard(s: &str) -> anyhow::Result<(usize, usize)> {
    let (i, n) = s.split_once('/').context("--shard takes I/N, e.g. 2/8")?;
    let (i, n): (usize, usize) = (i.trim().parse()?, n.trim().parse()?);
    if n == 0 || i == 0 || i > n {
        bail!("--shard {s}: I must be between 1 and N");
    }
    Ok((i, n))
}
