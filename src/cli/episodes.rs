//! `mocapseg episodes --text FILE`: Voting Experts on text, the way its accuracy is measured (spaces and
//! line breaks are the true word boundaries, removed before cutting).

use std::process::ExitCode;

use anyhow::{Context, bail};
use mocapseg::understand::episodes::{Mode, VotingExperts};
use mocapseg::understand::text::{TextOptions, TextRunOptions, run_text};

use super::EpisodesArgs;

pub fn run(args: &EpisodesArgs) -> anyhow::Result<ExitCode> {
    let bytes = std::fs::read(&args.text).with_context(|| format!("{}: cannot read", args.text.display()))?;
    let text = match std::str::from_utf8(&bytes) {
        Ok(t) => t,
        Err(e) => bail!("{}: byte {}: expected UTF-8 text", args.text.display(), e.valid_up_to()),
    };
    let mut voting = VotingExperts::default();
    if let Some(w) = args.window {
        voting.window = w;
    }
    if let Some(t) = args.threshold {
        voting.threshold = t;
    }
    if let Some(m) = &args.mode {
        voting.mode = Mode::parse(m).ok_or_else(|| {
            super::usage(format!("--mode {m}: expected classic, bidirectional, bootstrap or bootstrap-mdl"))
        })?;
    }
    let options = TextRunOptions {
        text: TextOptions { downcase: args.downcase, letters_only: args.letters_only },
        voting,
        score: args.score,
    };
    let report = run_text(text, &options);
    if args.json {
        super::emit(&serde_json::to_string_pretty(&report)?)?;
    } else {
        if !args.score {
            super::emit(&report.segmented)?;
        }
        eprintln!(
            "mocapseg: episodes: {} symbols, {} cuts, window {}, threshold {}, mode {}",
            report.symbols,
            report.cuts.len(),
            report.window,
            report.threshold,
            report.mode
        );
        if let Some(b) = &report.boundary {
            super::emit(&format!(
                "boundary precision {:.4} recall {:.4} F {:.4}",
                b.precision, b.recall, b.f
            ))?;
        }
    }
    Ok(ExitCode::SUCCESS)
}
