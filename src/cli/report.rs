//! `mocapseg report`: the analysis of one take (as `segment` does it, episodes on by default) and its
//! error–K curves, written as one self-contained HTML page (`mocapseg::write::report`), and optionally a
//! static SVG timeline. Also the per-input reports and the index page of `batch --report`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, bail};
use mocapseg::analysis::{self, Options};
use mocapseg::write::report::{self, IndexEntry};

use super::{AnalysisArgs, ReportArgs, print_warnings};

/// The Ks of the error–K curve of a body segmented into K segments: up to twice K and at least K + 10,
/// so that the curve shows the knee and what more segments would buy (the grid pass's cost is in its
/// edges, which a larger K does not add to: measured on cmu_01_01_mb, Kmax from K + 10 to 3K costs the
/// same); exact from K/2 up where affordable, so that the chosen K and its neighbourhood are the true
/// OPT(K), which the chosen segmentation's error can never be below.
pub fn curve_ks(b: &mocapseg::annotation::BodyAnnotation) -> std::ops::RangeInclusive<usize> {
    let k = b.segments.len().max(1);
    k.div_ceil(2)..=(2 * k).max(k + 10)
}

pub fn run(args: &ReportArgs) -> anyhow::Result<ExitCode> {
    if matches!(
        args.input.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()).as_deref(),
        Some("csv" | "npy")
    ) {
        bail!("{}: a report needs a take (.c3d or .bvh), not a signal", args.input.display());
    }
    for out in std::iter::once(&args.output).chain(args.svg.as_ref()) {
        mocapseg::write::check_not_input(&args.input, out)?;
    }
    let options = report_options(&args.analysis, !args.no_episodes)?;
    let t0 = Instant::now();
    let take = args.read.load(&args.input)?;
    print_warnings(&take, &args.input);
    let made = make(&take, &options, args.key_error)?;
    super::print_analysis_warnings(&args.input, &made.annotation);
    mocapseg::write::atomic_write(&args.output, made.html.as_bytes())?;
    if let Some(svg) = &args.svg {
        report::write_svg(svg, &take, &made.annotation)?;
    }
    eprintln!(
        "mocapseg: report: {} ({:.1} MB), analysis {:.2} s, error–K curves {:.2} s, total {:.2} s",
        args.output.display(),
        made.html.len() as f64 / 1e6,
        made.analysis_seconds,
        made.curve_seconds,
        t0.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}

/// The analysis options of a report: `segment`'s, with episodes unless told otherwise.
fn report_options(a: &AnalysisArgs, episodes: bool) -> anyhow::Result<Options> {
    let mut a = a.clone();
    a.episodes |= episodes;
    a.options(true)?.context("no analysis asked")
}

struct Made {
    annotation: mocapseg::annotation::Annotation,
    html: String,
    analysis_seconds: f64,
    curve_seconds: f64,
}

/// `key_error`: each body also gets the sparse keys `--key-error D` keeps (drawn on the error plot).
fn make(take: &mocapseg::Take, options: &Options, key_error: Option<f64>) -> anyhow::Result<Made> {
    let t0 = Instant::now();
    let (mut annotation, _) = analysis::analyse_take(take, options)?;
    if let Some(d) = key_error {
        let keys = mocapseg::segment::keys::key_frames(take, d)?;
        analysis::annotate_keys(take, &mut annotation, &keys);
    }
    let analysis_seconds = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let curves = analysis::error_curves(take, options, &annotation, curve_ks)?;
    let curve_seconds = t1.elapsed().as_secs_f64();
    let html = report::html(take, &annotation, &curves)?;
    Ok(Made { annotation, html, analysis_seconds, curve_seconds })
}

/// `batch --report`: a report beside each output (`OUTPUT.html`) and `index.html` in the output folder.
/// Each input is read and analysed again here, on its own, so that the conversion loop stays as it is.
/// Returns how many reports failed.
pub fn batch_reports(
    analysis: &AnalysisArgs,
    read: &super::InputArgs,
    out_dir: &Path,
    items: &[(PathBuf, PathBuf)],
    key_error: Option<f64>,
) -> anyhow::Result<usize> {
    use rayon::prelude::*;
    let options = report_options(analysis, true)?;
    let entries: Vec<IndexEntry> = items
        .par_iter()
        .map(|(input, out)| {
            let page = out.with_extension("html");
            let rel = page.strip_prefix(out_dir).unwrap_or(&page).to_string_lossy().replace('\\', "/");
            let r = (|| -> anyhow::Result<mocapseg::annotation::Annotation> {
                mocapseg::write::check_not_input(input, &page)?;
                let take = read.load(input)?;
                let made = make(&take, &options, key_error)?;
                if let Some(dir) = page.parent() {
                    std::fs::create_dir_all(dir)
                        .with_context(|| format!("{}: cannot create", dir.display()))?;
                }
                mocapseg::write::atomic_write(&page, made.html.as_bytes())?;
                Ok(made.annotation)
            })();
            let input_name = input.display().to_string();
            match r {
                Ok(a) => IndexEntry {
                    input: input_name,
                    report: Some(rel),
                    status: "ok".into(),
                    message: (!a.warnings.is_empty())
                        .then(|| format!("{} analysis warnings", a.warnings.len())),
                    frames: Some(a.frames),
                    bodies: Some(a.bodies.len()),
                    segments: Some(a.bodies.iter().map(|b| b.segments.len()).sum()),
                    episodes: a.whole_body.as_ref().map(|w| w.episodes.len()),
                },
                Err(e) => {
                    eprintln!("mocapseg: report: {e}");
                    IndexEntry {
                        input: input_name,
                        report: None,
                        status: "failed".into(),
                        message: Some(e.to_string()),
                        frames: None,
                        bodies: None,
                        segments: None,
                        episodes: None,
                    }
                }
            }
        })
        .collect();
    let failed = entries.iter().filter(|e| e.status != "ok").count();
    let index = out_dir.join("index.html");
    mocapseg::write::atomic_write(&index, report::index_html("mocapseg batch reports", &entries).as_bytes())?;
    Ok(failed)
}
