//! `mocapseg segment`: optimal segmentation of every rigid body (or of a CSV/NPY signal), printed as a
//! table or as the annotation document (`--json`). Also builds the analysis for `convert`.

use std::path::Path;
use std::process::ExitCode;

use anyhow::Context;
use mocapseg::analysis::{self, BodySource, ModelChoice, Options, WholeBodyEpisodes};
use mocapseg::annotation::Annotation;
use mocapseg::bodies::MarkerSet;
use mocapseg::segment::Solver;
use mocapseg::understand::episodes::{Mode, VotingExperts};
use mocapseg::understand::primitives::Quantizer;

use mocapseg::take::Format;

use super::{AnalysisArgs, SegmentArgs, print_warnings, usage};

pub fn run(args: &SegmentArgs) -> anyhow::Result<ExitCode> {
    args.read.check()?;
    args.fill.check()?;
    let options = args.analysis.options(true)?.context("no analysis asked")?;
    let mut filled = None;
    let mut gait = None;
    let mut gait_notes = Vec::new();
    let (mut annotation, timings) = if is_signal(&args.input) {
        if args.gait.gait_events {
            return Err(usage(format!(
                "--gait-events applies to captures (markers or a skeleton); {} is a signal",
                args.input.display()
            )));
        }
        if args.fill.fill_gaps {
            return Err(usage(format!(
                "--fill-gaps applies to marker files (C3D, TRC); {} is a signal",
                args.input.display()
            )));
        }
        if let Some(d) = args.key_error {
            return Err(usage(format!(
                "--key-error {d} applies to captures (skeletons and markers); {} is a signal",
                args.input.display()
            )));
        }
        args.analysis.check_signal(&args.input)?;
        let signal = mocapseg::segment::signal_io::read_signal(&args.input)?;
        let rate = args.analysis.rate.unwrap_or(1.0);
        analysis::analyse_signal(&signal, rate, &options)?
    } else {
        let mut take = args.read.load(&args.input)?;
        args.read.check_format(&args.input, take.source.format)?;
        args.analysis.check_format(&args.input, take.source.format)?;
        args.fill.check_format(&args.input, take.source.format)?;
        filled = args.fill.apply(&mut take, &args.input);
        gait = args.gait.apply(&mut take, &args.input, false, &mut gait_notes)?;
        // warnings printed once the analysis is done: a refusal is its one line
        match analysis::analyse_take(&take, &options) {
            Ok((mut annotation, timings)) => {
                if let Some(d) = args.key_error {
                    let keys = mocapseg::segment::keys::key_frames(&take, d)?;
                    analysis::annotate_keys(&take, &mut annotation, &keys);
                }
                print_warnings(&take, &args.input);
                super::print_analysis_warnings(&args.input, &annotation);
                (annotation, timings)
            }
            Err(mocapseg::Error::NothingToSegment(why)) => {
                print_warnings(&take, &args.input);
                eprintln!("mocapseg: warning: {why}");
                (analysis::nothing_to_segment(&take, &options, &why)?, Vec::new())
            }
            Err(e) => return Err(e.into()),
        }
    };
    if let Some((filled, notes)) = filled {
        for n in notes {
            eprintln!("mocapseg: warning: {n}");
        }
        annotation.filled = filled;
    }
    for n in gait_notes {
        eprintln!("mocapseg: warning: {n}");
    }
    if let Some(events) = gait {
        annotation.gait_events = events;
    }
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
    let _ = writeln!(o, ", {} frames @ {} Hz", a.frames, mocapseg::inspect::rate(a.frame_rate));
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
        if let Some(k) = &b.keys {
            let _ = writeln!(
                o,
                "    keys {} at {} of {} frames, worst {:.3} mm (--key-error {} mm)",
                k.keys,
                k.frames.len(),
                a.frames,
                k.error * 1e3,
                k.bound * 1e3
            );
        }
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
    /// Values were range-checked by clap (`super::values`); combinations that make no sense are usage
    /// errors here (exit 2), checked whether or not an analysis is asked.
    pub fn options(&self, required: bool) -> anyhow::Result<Option<Options>> {
        let named = [
            ("--segments", self.segments.is_some()),
            ("--max-error", self.max_error.is_some()),
            ("--max-error-linf", self.max_error_linf.is_some()),
            ("--penalty", self.penalty.is_some()),
        ];
        let given: Vec<&str> = named.iter().filter(|(_, g)| *g).map(|(n, _)| *n).collect();
        if given.len() > 1 {
            return Err(usage(format!(
                "{} name two solvers: give one of --segments, --max-error, --max-error-linf, --penalty",
                given.join(" and ")
            )));
        }
        if self.quant_step.is_some() && self.codebook.is_some() {
            return Err(usage("--quant-step and --codebook are two quantizers: give one of them"));
        }
        if !self.episodes {
            for (flag, g) in [
                ("--window", self.window.is_some()),
                ("--threshold", self.threshold.is_some()),
                ("--whole-body", self.whole_body.is_some()),
            ] {
                if g {
                    return Err(usage(format!(
                        "{flag} applies to --episodes: add --episodes or leave {flag} out"
                    )));
                }
            }
        }
        let model_name = self.model.as_deref().unwrap_or("newton");
        if let Some(d) = self.degree {
            if model_name != "poly" {
                return Err(usage(format!("--degree applies to --model poly, not --model {model_name}")));
            }
            if !(1..=3).contains(&d) {
                return Err(usage(format!("--degree {d}: must be 1, 2 or 3")));
            }
        }
        let model = ModelChoice::parse(model_name, self.degree.unwrap_or(2)).map_err(|_| {
            usage(format!("--model {model_name}: expected newton, linear, l2 or poly (or newton-direct)"))
        })?;
        let whole_body = match self.whole_body.as_deref() {
            None => WholeBodyEpisodes::default(),
            Some(name) => WholeBodyEpisodes::parse(name)
                .map_err(|_| usage(format!("--whole-body {name}: expected cycles, consensus or tuples")))?,
        };
        let asked = !given.is_empty() || self.model.is_some() || self.episodes || self.bodies.is_some();
        if !asked && !required {
            return Ok(None);
        }
        let solver = if let Some(k) = self.segments {
            Solver::K(k)
        } else if let Some(d) = self.max_error {
            Solver::MaxError(d)
        } else if let Some(d) = self.penalty {
            Solver::Penalised(d)
        } else {
            Solver::MaxErrorLinf(self.max_error_linf.unwrap_or(DEFAULT_LINF))
        };
        let bodies = match self.bodies.as_deref() {
            None => BodySource::Auto,
            Some(name) => match PRESETS.iter().find(|(p, _)| *p == name) {
                Some((_, set)) => BodySource::Set(set()),
                None => {
                    let p = Path::new(name);
                    if !p.exists() {
                        let presets: Vec<&str> = PRESETS.iter().map(|(n, _)| *n).collect();
                        return Err(usage(format!(
                            "--bodies {name}: no such file, and not a preset (presets: {})",
                            presets.join(", ")
                        )));
                    }
                    let text = std::fs::read_to_string(p).with_context(|| format!("{name}: cannot read"))?;
                    BodySource::Set(MarkerSet::from_json(p, &text)?)
                }
            },
        };
        let primitives = if self.episodes || self.quant_step.is_some() || self.codebook.is_some() {
            Some(match (&self.quant_step, self.codebook) {
                (Some(steps), _) => Quantizer::Uniform { steps: steps.clone() },
                (None, Some(k)) => Quantizer::Codebook { k, seed: 1 },
                (None, None) => Quantizer::Strokes,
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
            solver_is_default: given.is_empty(),
            primitives,
            episodes,
            whole_body,
        }))
    }

    /// Options that do not apply to a CSV/NPY signal: a usage error (exit 2).
    pub fn check_signal(&self, path: &Path) -> anyhow::Result<()> {
        let p = path.display();
        if let Some(m) = self.model.as_deref().filter(|m| !matches!(*m, "l2" | "poly")) {
            return Err(usage(format!(
                "--model {m} is for captures; {p} is a signal, which takes l2 or poly"
            )));
        }
        if self.model.is_none() {
            return Err(usage(format!("{p} is a signal: give --model l2 or --model poly")));
        }
        if let Some(b) = &self.bodies {
            return Err(usage(format!("--bodies {b} applies to C3D markers; {p} is a signal")));
        }
        Ok(())
    }

    /// Options that do not apply to this file's format: a usage error (exit 2), never silently ignored.
    pub fn check_format(&self, path: &Path, format: Format) -> anyhow::Result<()> {
        if format == Format::Bvh
            && let Some(b) = &self.bodies
        {
            return Err(usage(format!(
                "--bodies {b} applies to C3D markers; {} is a BVH file, whose bodies are its skeleton's joints \
                 (choose them with --body NAME)",
                path.display()
            )));
        }
        if let Some(m @ ("l2" | "poly")) = self.model.as_deref() {
            return Err(usage(format!(
                "--model {m} is for CSV/NPY signals; {} is a capture, whose bodies take newton or linear",
                path.display()
            )));
        }
        if self.rate.is_some() {
            return Err(usage(format!(
                "--rate applies to CSV/NPY signals; {} states its own rate (resample with --fps)",
                path.display()
            )));
        }
        Ok(())
    }
}

/// A named marker set.
pub type Preset = (&'static str, fn() -> MarkerSet);

/// The marker-set presets `--bodies` takes by name.
pub const PRESETS: &[Preset] = &[("plug-in-gait", MarkerSet::plug_in_gait)];

/// The L∞ bound used when no solver is named: 2 cm of root-summed-square error per marker and segment.
pub const DEFAULT_LINF: f64 = 0.02;
