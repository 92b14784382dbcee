//! `mocapseg library`: one vocabulary of motions over many takes (`mocapseg::library`).
//!
//! - `build INPUT... -o DIR`: every take analysed (in parallel, every core; `--shard` takes one shard of
//!   the sorted list), summarised (`DIR/summaries.jsonl`, one take a line), and the vocabulary built
//!   from the summaries (`DIR/library.json`, `DIR/index.html`). `--base DIR` assigns the new takes to an
//!   existing library's motions without analysing its takes again; `--names FILE` names motions by
//!   exemplar clips; `--to FMT` also exports each take as `convert --episodes` would (`--key-error D`:
//!   with sparse keys, as `convert --key-error`), its activity clips
//!   named after their motions; `--report` writes each take's report page.
//! - `merge DIR... -o DIR`: the vocabulary from shards' summaries alone.
//! - `query DIR --like FILE[:START-END]`: the library's clips closest to a clip of a file.
//!
//! A take that fails joins the library as `status: failed` with its one-line error; the rest go on, and
//! the exit code is 1.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use rayon::prelude::*;

use mocapseg::library::summary::{Descriptor, TakeSummary};
use mocapseg::library::{self, Clip, Library, NamedClip, Params};

use super::values::Shard;
use super::{LibraryBuildArgs, LibraryMergeArgs, LibraryQueryArgs, usage};

/// The summaries' file name in a library's folder.
pub const SUMMARIES: &str = "summaries.jsonl";
/// The library document's file name.
pub const LIBRARY: &str = "library.json";

/// `library build`.
pub fn build(args: &LibraryBuildArgs) -> anyhow::Result<ExitCode> {
    args.read.check()?;
    let mut analysis_args = args.analysis.clone();
    analysis_args.episodes = true;
    let options = analysis_args.options(true)?.expect("required");
    if args.analysis.rate.is_some() {
        return Err(usage("--rate applies to CSV/NPY signals; a library holds captures"));
    }
    args.fill.check()?;
    if let (Some(d), None) = (args.key_error, &args.to) {
        return Err(usage(format!("--key-error {d} applies to --to (the exported takes)")));
    }
    if args.shard_count.is_some() && args.shard != Some(Shard::Auto) {
        return Err(usage("--shard-count applies to --shard auto"));
    }
    if args.motion_distance.is_some() && args.base.is_some() {
        return Err(usage("--motion-distance: a library grown with --base keeps its base's"));
    }
    let base = match &args.base {
        Some(dir) => Some(read_library(dir)?),
        None => None,
    };
    let names = match &args.names {
        Some(f) => read_names(f)?,
        None => Vec::new(),
    };
    let mut files = Vec::new();
    for root in &args.inputs {
        super::batch::collect(root, root, &mut files)
            .with_context(|| format!("{}: cannot list", root.display()))?;
    }
    let mut files: Vec<PathBuf> = files.into_iter().map(|(_, f)| f).collect();
    files.sort();
    files.dedup();
    let mut files = super::batch::this_shard(files, args.shard, args.shard_count)?;
    if let Some(b) = &base {
        files.retain(|f| !b.takes.iter().any(|t| t.input == f.to_string_lossy()));
    }
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("{}: cannot create", args.output.display()))?;
    let started = std::time::Instant::now();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(args.jobs.unwrap_or(0)).build()?;
    let terminal = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let bar = super::batch::progress_bar(files.len(), terminal)?;
    let bytes: u64 = files.iter().map(|f| std::fs::metadata(f).map(|m| m.len()).unwrap_or(0)).sum();
    let summaries: Vec<TakeSummary> = pool.install(|| {
        files
            .par_iter()
            .map(|f| {
                let s = summarise(args, &options, f);
                bar.inc(1);
                if s.status == "failed" {
                    bar.suspend(|| eprintln!("mocapseg: {}", s.message.as_deref().unwrap_or("failed")));
                }
                s
            })
            .collect()
    });
    bar.finish_and_clear();
    let analysed = started.elapsed().as_secs_f64();
    write_summaries(&args.output, &summaries)?;
    let mut params = Params::default();
    if let Some(d) = args.motion_distance {
        params.threshold = d;
    }
    let mut lib = library::build(&summaries, base.as_ref(), &names, &params);
    // Exports and report pages need the motions, so they come after the vocabulary.
    let mut failed_exports = 0;
    if args.to.is_some() || args.report {
        let done: Vec<(usize, anyhow::Result<Exported>)> = pool.install(|| {
            files
                .par_iter()
                .filter_map(|f| {
                    let input = f.to_string_lossy().into_owned();
                    let k = lib.takes.iter().position(|t| t.input == input && t.status == "ok")?;
                    Some((k, export(args, &options, f, &lib, k)))
                })
                .collect()
        });
        for (k, r) in done {
            match r {
                Ok((out, report)) => {
                    lib.takes[k].output = out;
                    lib.takes[k].report = report;
                }
                Err(e) => {
                    failed_exports += 1;
                    eprintln!("mocapseg: {e}");
                }
            }
        }
    }
    for w in &lib.warnings {
        eprintln!("mocapseg: warning: {w}");
    }
    // What the humanoid map leaves out, in one line (each take's map and its unmapped bodies are in
    // library.json; `inspect` prints a take's).
    let unmapped: Vec<&TakeSummary> = summaries.iter().filter(|s| !s.unmapped().is_empty()).collect();
    if let Some(first) = unmapped.first() {
        let none = unmapped.iter().filter(|s| s.map.iter().all(|m| m.part.is_none())).count();
        eprintln!(
            "mocapseg: warning: library: {} of {} takes have bodies the humanoid map leaves out ({} map none: they join alone), e.g. {}: {}",
            unmapped.len(),
            summaries.len(),
            none,
            first.input,
            first.unmapped().iter().take(4).copied().collect::<Vec<_>>().join(", ")
        );
    }
    write_library(&args.output, &lib)?;
    let failed = summaries.iter().filter(|s| s.status == "failed").count();
    let secs = started.elapsed().as_secs_f64();
    eprintln!(
        "mocapseg: library: {} takes ({} failed), {} motions, {} clips; {:.2} s ({:.2} s analysing, {:.1} MB/s)",
        lib.takes.len(),
        lib.takes.iter().filter(|t| t.status == "failed").count(),
        lib.motions.len(),
        lib.motions.iter().map(|m| m.clips).sum::<usize>(),
        secs,
        analysed,
        bytes as f64 / 1e6 / analysed.max(1e-9)
    );
    Ok(if failed > 0 || failed_exports > 0 { ExitCode::from(1) } else { ExitCode::SUCCESS })
}

/// Where a take's export and report page were written (relative to the library's folder).
type Exported = (Option<String>, Option<String>);

/// One take's summary, or its failure.
fn summarise(args: &LibraryBuildArgs, options: &mocapseg::analysis::Options, f: &Path) -> TakeSummary {
    let input = f.to_string_lossy().into_owned();
    let mut take = match args.read.load(f) {
        Ok(t) => t,
        Err(e) => return TakeSummary::failed(&input, "failed", e.to_string()),
    };
    // the summary sees what the export will hold: the filled samples as data with --fill-gaps
    if let Some((_, notes)) = args.fill.apply(&mut take, f) {
        for n in notes {
            eprintln!("mocapseg: warning: {n}");
        }
    }
    match mocapseg::analysis::analyse_take(&take, options) {
        Ok((annotation, _)) => mocapseg::analysis::summarise(&take, options, &annotation, &input),
        Err(mocapseg::Error::NothingToSegment(why)) => {
            let mut s = TakeSummary::failed(&input, "empty", why);
            s.frame_rate = take.frame_rate;
            s.frames = take.frames;
            s
        }
        Err(e) => TakeSummary::failed(&input, "failed", e.to_string()),
    }
}

/// Exports take `k` of the library as `convert --episodes` would, its activities labelled with their
/// motions; and its report page. Paths relative to the library's folder.
fn export(
    args: &LibraryBuildArgs,
    options: &mocapseg::analysis::Options,
    f: &Path,
    lib: &Library,
    k: usize,
) -> anyhow::Result<Exported> {
    let mut take = args.read.load(f)?;
    let filled = args.fill.apply(&mut take, f).map(|(filled, _)| filled);
    let (mut annotation, _) = mocapseg::analysis::analyse_take(&take, options)?;
    if let Some(filled) = filled {
        annotation.filled = filled; // the export and the report flag what was filled
    }
    let entry = &lib.takes[k];
    if let Some(wb) = annotation.whole_body.as_mut() {
        for a in &mut wb.activities {
            if let Some(m) = entry.activities.iter().find(|x| x.start == a.start && x.end == a.end) {
                a.motion = Some(m.motion);
                a.label = m.label.chars().take(64).collect();
            }
        }
    }
    let stem = export_stem(k, f);
    let mut out = None;
    if let Some(to) = &args.to {
        let rel = format!("takes/{stem}.{to}");
        let path = args.output.join(&rel);
        if let Some(d) = path.parent() {
            std::fs::create_dir_all(d)?;
        }
        mocapseg::write::check_not_input(f, &path)?;
        let mut w =
            mocapseg::write::WriteOptions { annotation: Some(annotation.clone()), ..Default::default() };
        if let Some(d) = args.key_error {
            let format = mocapseg::write::OutputFormat::from_path(&path)?;
            w.keys = Some(mocapseg::write::sparse_keys(&take, format, d)?);
        }
        mocapseg::write::write_any(&take, &path, &w)?;
        out = Some(rel);
    }
    let mut report = None;
    if args.report {
        let rel = format!("reports/{stem}.html");
        let path = args.output.join(&rel);
        if let Some(d) = path.parent() {
            std::fs::create_dir_all(d)?;
        }
        let curves = mocapseg::analysis::error_curves(&take, options, &annotation, super::report::curve_ks)?;
        mocapseg::write::report::write_html(&path, &take, &annotation, &curves)?;
        report = Some(rel);
    }
    Ok((out, report))
}

/// A file name for a take's export: its index and its file stem, so that two takes of one name differ.
fn export_stem(k: usize, f: &Path) -> String {
    let stem: String = f
        .file_stem()
        .map(|s| {
            s.to_string_lossy()
                .chars()
                .map(|c| if c.is_alphanumeric() || "-_.".contains(c) { c } else { '_' })
                .collect()
        })
        .unwrap_or_default();
    format!("{k:05}-{stem}")
}

/// Writes the summaries, one take a line (atomically); with a base, its takes' summaries are not repeated
/// (they were written in the base's folder).
fn write_summaries(dir: &Path, summaries: &[TakeSummary]) -> anyhow::Result<()> {
    let mut text = Vec::new();
    for s in summaries {
        serde_json::to_writer(&mut text, s)?;
        text.write_all(b"\n")?;
    }
    mocapseg::write::atomic_write(&dir.join(SUMMARIES), &text)?;
    Ok(())
}

/// Writes `library.json` and `index.html`, atomically.
fn write_library(dir: &Path, lib: &Library) -> anyhow::Result<()> {
    let json = serde_json::to_string_pretty(lib)?;
    mocapseg::write::atomic_write(&dir.join(LIBRARY), json.as_bytes())?;
    let page = mocapseg::write::library_page::html(lib);
    mocapseg::write::atomic_write(&dir.join("index.html"), page.as_bytes())?;
    Ok(())
}

/// Reads a library's `library.json`.
pub fn read_library(dir: &Path) -> anyhow::Result<Library> {
    let path = dir.join(LIBRARY);
    let text = std::fs::read_to_string(&path).with_context(|| format!("{}: cannot read", path.display()))?;
    let lib: Library = serde_json::from_str(&text).map_err(|e| {
        anyhow::anyhow!(
            "{}: line {}, column {}: not a mocapseg library: {e}",
            path.display(),
            e.line(),
            e.column()
        )
    })?;
    if lib.version != library::VERSION {
        anyhow::bail!(
            "{}: library version {} (this mocapseg reads {})",
            path.display(),
            lib.version,
            library::VERSION
        );
    }
    Ok(lib)
}

/// Reads `--names`: one name a line, `NAME<TAB>INPUT[:START-END]` (frames, 0-based, half-open; the whole
/// take without a range); `#` starts a comment.
pub fn read_names(path: &Path) -> anyhow::Result<Vec<NamedClip>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read", path.display()))?;
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.trim_end();
        if line.trim().is_empty() || line.trim_start().starts_with('#') {
            continue;
        }
        let Some((name, clip)) = line.split_once('\t') else {
            anyhow::bail!("{}: line {}: expected NAME<TAB>INPUT[:START-END]", path.display(), n + 1);
        };
        let clip = parse_clip(clip.trim())
            .map_err(|e| anyhow::anyhow!("{}: line {}: {e}", path.display(), n + 1))?;
        let name = name.trim();
        if name.is_empty() || name.chars().count() > 64 {
            anyhow::bail!("{}: line {}: a name of 1 to 64 characters was expected", path.display(), n + 1);
        }
        out.push(NamedClip { name: name.to_string(), clip });
    }
    Ok(out)
}

/// `INPUT[:START-END]`: a path, and frames `[START, END)` (the whole take: `0-usize::MAX`).
pub fn parse_clip(s: &str) -> Result<Clip, String> {
    if let Some((path, range)) = s.rsplit_once(':')
        && let Some((a, b)) = range.split_once('-')
        && let (Ok(a), Ok(b)) = (a.trim().parse::<usize>(), b.trim().parse::<usize>())
    {
        if b <= a {
            return Err(format!("{s}: the range {a}-{b} is empty (frames START-END, END after START)"));
        }
        return Ok(Clip { input: path.to_string(), start: a, end: b });
    }
    Ok(Clip { input: s.to_string(), start: 0, end: usize::MAX })
}

/// `library merge`.
pub fn merge(args: &LibraryMergeArgs) -> anyhow::Result<ExitCode> {
    let started = std::time::Instant::now();
    let names = match &args.names {
        Some(f) => read_names(f)?,
        None => Vec::new(),
    };
    let mut summaries: Vec<TakeSummary> = Vec::new();
    for dir in &args.inputs {
        let path = dir.join(SUMMARIES);
        let text =
            std::fs::read_to_string(&path).with_context(|| format!("{}: cannot read", path.display()))?;
        for (n, line) in text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty()) {
            let s: TakeSummary = serde_json::from_str(line).map_err(|e| {
                anyhow::anyhow!("{}: line {}: not a take summary: {e}", path.display(), n + 1)
            })?;
            summaries.push(s);
        }
    }
    summaries.sort_by(|a, b| a.input.cmp(&b.input));
    summaries.dedup_by(|a, b| a.input == b.input);
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("{}: cannot create", args.output.display()))?;
    write_summaries(&args.output, &summaries)?;
    let mut params = Params::default();
    if let Some(d) = args.motion_distance {
        params.threshold = d;
    }
    let lib = library::build(&summaries, None, &names, &params);
    for w in &lib.warnings {
        eprintln!("mocapseg: warning: {w}");
    }
    write_library(&args.output, &lib)?;
    eprintln!(
        "mocapseg: library merge: {} takes from {} folders, {} motions; {:.3} s",
        lib.takes.len(),
        args.inputs.len(),
        lib.motions.len(),
        started.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}

/// `library query`.
pub fn query(args: &LibraryQueryArgs) -> anyhow::Result<ExitCode> {
    let lib = read_library(&args.library)?;
    let clip = parse_clip(&args.like).map_err(usage)?;
    let path = PathBuf::from(&clip.input);
    args.read.check()?;
    let mut analysis_args = args.analysis.clone();
    analysis_args.episodes = true;
    let options = analysis_args.options(true)?.expect("required");
    let take = args.read.load(&path)?;
    let (annotation, _) = mocapseg::analysis::analyse_take(&take, &options)?;
    let (start, end) = (clip.start.min(take.frames), clip.end.min(take.frames));
    if end <= start {
        anyhow::bail!(
            "{}: the range {}-{} is outside the take ({} frames)",
            clip.input,
            clip.start,
            clip.end,
            take.frames
        );
    }
    // The query clip as an activity of its own: the take's summary over [start, end).
    let mut one = annotation.clone();
    if let Some(wb) = one.whole_body.as_mut() {
        wb.activities.retain(|_| false);
        wb.activities.push(mocapseg::annotation::ActivityAnnotation {
            id: 0,
            start,
            end,
            start_time: start as f64 / take.frame_rate.max(1e-9),
            end_time: end as f64 / take.frame_rate.max(1e-9),
            label: String::new(),
            episodes: Vec::new(),
            motion: None,
        });
    }
    let summary = mocapseg::analysis::summarise(&take, &options, &one, &clip.input);
    let Some(q) = summary.activities.first().map(|a| a.descriptor.clone()) else {
        anyhow::bail!("{}: nothing to compare (no activity could be described)", clip.input);
    };
    let hits = nearest_clips(&lib, &q, args.top);
    if args.json {
        super::emit(&serde_json::to_string_pretty(&serde_json::json!({
            "like": {"input": clip.input, "start": start, "end": end},
            "clips": hits,
        }))?)?;
    } else {
        println!("clips of {} most like {}:{}-{}", args.library.display(), clip.input, start, end);
        for h in &hits {
            println!(
                "{:.3}  {}:{}-{}  motion {} ({})",
                h["score"].as_f64().unwrap_or(0.0),
                h["input"].as_str().unwrap_or(""),
                h["start"],
                h["end"],
                h["motion"],
                h["name"].as_str().unwrap_or("")
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The `top` clips of the library nearest `q`, most similar first, as JSON objects.
fn nearest_clips(lib: &Library, q: &Descriptor, top: usize) -> Vec<serde_json::Value> {
    // Clips keep no descriptor in library.json: compare with their motion's centre, and rank the clips
    // of each motion by their own score.
    let mut by_motion: Vec<(f64, u32)> = lib
        .motions
        .iter()
        .filter_map(|m| q.distance(&m.centre, &lib.settings.scale, lib.settings.missing).map(|d| (d, m.id)))
        .collect();
    by_motion.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = Vec::new();
    for (d, id) in by_motion {
        let name = lib.motions.iter().find(|m| m.id == id).map(|m| m.name.clone()).unwrap_or_default();
        let mut clips: Vec<(&str, &library::TakeActivity)> = lib
            .takes
            .iter()
            .flat_map(|t| t.activities.iter().filter(|a| a.motion == id).map(move |a| (t.input.as_str(), a)))
            .collect();
        clips.sort_by(|a, b| b.1.score.total_cmp(&a.1.score));
        for (input, a) in clips {
            out.push(serde_json::json!({
                "input": input, "start": a.start, "end": a.end, "motion": id, "name": name,
                "score": 1.0 / (1.0 + d), "fit": a.score,
            }));
            if out.len() >= top {
                return out;
            }
        }
    }
    out
}
