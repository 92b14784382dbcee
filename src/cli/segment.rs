//! `mocapseg segment`: optimal segmentation of every rigid body (or of a CSV/NPY signal), printed as a
//! table or as the annotation document (`--json`). Also builds the analysis for `convert`.

use std::path::Path;
use std::process::ExitCode;

use anyhow::{Context, bail};
use mocapseg::analysis::{self, BodySource, ModelChoice, Options, WholeBodyEpisodes};
use mocapseg::annotation::Annotation;
use mocapseg::bodies::MarkerSet;
use mocapseg::segment::Solver;
use mocapseg::understand::episodes::{Mode, VotingExperts};
use mocapseg::understand::primitives::Quantizer;

use super::{AnalysisArgs, SegmentArgs, print_warnings};

pub fn run(args: &SegmentArgs) -> anyhow::Result<ExitCode> {
    let options = args.analysis.options(true)?.context("no analysis asked")?;
    let (annotation, timings) = if is_signal(&args.input) {
        let signal = mocapseg::segment::signal_io::read_signal(&args.input)?;
        let rate = args.analysis.rate.unwrap_or(1.0);
        analysis::analyse_signal(&signal, rate, &options)?
    } else {
        let take = args.read.load(&args.input)?;
        print_warnings(&take);
        match analysis::analyse_take(&take, &options) {
            Ok((annotation, timings)) => {
                super::print_analysis_warnings(&take, &annotation);
                (annotation, timings)
            }
            Err(mocapseg::Error::NothingToSegment(why)) => {
                eprintln!("mocapseg: warning: {why}");
                (analysis::nothing_to_segment(&take, &options, &why)?, Vec::new())
            }
            Err(e) => return Err(e.into()),
        }
    };
    if args.json {
        super::emit(&serde_json::to_string_pretty(&annotation)?)?;
    } else {
        super::emit(&table(&annotation, &timings))?;
    }
    Ok(ExitCode::SUCCESS)
}

fn is_signal(p: &Path) -> bool {
    matches!(
        p.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()).as_deref(),
        Some("csv" | "npy")
    )
}

fn table(a: &Annotation, timings: &[analysis::Timing]) -> String {
    use std::fmt::Write;
    let mut o = String::new();
    let s = &a.settings;
    let _ = write!(o, "model {}, solver {}", s.model, s.solver);
    if let Some(k) = s.segments {
        let _ = write!(o, " K={k}");
    }
    if let Some(d) = s.bound {
        let _ = write!(o, " D={d}");
    }
    if let Some(m) = s.max_len {
        let _ = write!(o, ", max-len {m}");
    }
    let _ = writeln!(o, ", {} frames @ {} Hz", a.frames, a.frame_rate);
    let unit = if s.solver == "max-error-linf" { "m (L∞)" } else { "m² (sum)" };
    let _ = writeln!(
        o,
        "{:<28} {:>8} {:>14} {:>9}  method",
        "body",
        "segments",
        format!("error {unit}"),
        "seconds"
    );
    for (b, t) in a.bodies.iter().zip(timings) {
        let err = if s.solver == "max-error-linf" {
            b.segments.iter().map(|g| g.error_linf).fold(0.0, f64::max)
        } else {
            b.total_error
        };
        let _ = writeln!(
            o,
            "{:<28} {:>8} {:>14.6e} {:>9.3}  {}",
            b.name,
            b.segments.len(),
            err,
            t.seconds,
            b.method
        );
        if b.episodes.len() > 1 {
            let ids: Vec<String> = b.episodes.iter().map(|e| e.id.to_string()).collect();
            let _ = writeln!(o, "{:<28} {} episodes, ids {}", "", b.episodes.len(), ids.join(" "));
        }
    }
    if let Some(w) = &a.whole_body {
        let _ = writeln!(o, "whole body: {} intervals, {} episodes", w.intervals.len(), w.episodes.len());
    }
    o.trim_end().to_string()
}

impl AnalysisArgs {
    /// The analysis options, or `None` when nothing was asked and `required` is false (plain convert).
    pub fn options(&self, required: bool) -> anyhow::Result<Option<Options>> {
        let solvers = [
            self.segments.is_some(),
            self.max_error.is_some(),
            self.max_error_linf.is_some(),
            self.penalty.is_some(),
        ];
        let asked =
            solvers.iter().any(|&s| s) || self.model.is_some() || self.episodes || self.bodies.is_some();
        if !asked && !required {
            return Ok(None);
        }
        if solvers.iter().filter(|&&s| s).count() > 1 {
            bail!("give one of --segments, --max-error, --max-error-linf, --penalty");
        }
        let solver = if let Some(k) = self.segments {
            if k == 0 {
                bail!("--segments must be at least 1");
            }
            Solver::K(k)
        } else if let Some(d) = self.max_error {
            Solver::MaxError(check_bound("--max-error", d)?)
        } else if let Some(d) = self.penalty {
            Solver::Penalised(check_bound("--penalty", d)?)
        } else {
            Solver::MaxErrorLinf(check_bound(
                "--max-error-linf",
                self.max_error_linf.unwrap_or(DEFAULT_LINF),
            )?)
        };
        let model = ModelChoice::parse(self.model.as_deref().unwrap_or("newton"), self.degree)?;
        let bodies = match self.bodies.as_deref() {
            None => BodySource::Auto,
            Some("plug-in-gait") => BodySource::Set(MarkerSet::plug_in_gait()),
            Some(path) => {
                let p = Path::new(path);
                let text = std::fs::read_to_string(p).with_context(|| format!("{path}: cannot read"))?;
                BodySource::Set(MarkerSet::from_json(p, &text)?)
            }
        };
        let primitives = if self.episodes || self.quant_step.is_some() || self.codebook.is_some() {
            Some(match (&self.quant_step, self.codebook) {
                (Some(_), Some(_)) => bail!("give one of --quant-step, --codebook"),
                (Some(steps), None) => {
                    if steps.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
                        bail!("--quant-step values must be positive");
                    }
                    Quantizer::Uniform { steps: steps.clone() }
                }
                (None, k) => Quantizer::Codebook { k: k.unwrap_or(DEFAULT_CODEBOOK), seed: 1 },
            })
        } else {
            None
        };
        let episodes = if self.episodes {
            let mut v = VotingExperts::default();
            if let Some(w) = self.window {
                v.window = w;
            }
            if let Some(t) = self.threshold {
                v.threshold = t;
                v.mode = Mode::Bootstrap;
            }
            Some(v)
        } else {
            None
        };
        Ok(Some(Options {
            model,
            solver,
            min_len: self.min_len.unwrap_or(2),
            max_len: self.max_len,
            bodies,
            only: self.body.clone(),
            exclude: self.exclude_body.clone(),
            strict: self.strict,
            solver_is_default: solvers.iter().all(|&s| !s),
            primitives,
            episodes,
            whole_body: match self.whole_body.as_deref() {
                None => WholeBodyEpisodes::default(),
                Some(name) => WholeBodyEpisodes::parse(name)?,
            },
        }))
    }
}

/// The L∞ bound used when no solver is named: 2 cm of root-summed-square error per marker and segment.
pub const DEFAULT_LINF: f64 = 0.02;
/// Codebook size when `--episodes` is asked without a quantizer.
pub const DEFAULT_CODEBOOK: usize = 8;

fn check_bound(flag: &str, d: f64) -> anyhow::Result<f64> {
    if !(d.is_finite() && d >= 0.0) {
        bail!("{flag} must be a non-negative number, got {d}");
    }
    Ok(d)
}
