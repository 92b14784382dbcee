//! `mocapseg convert`: read one file, write it in the format OUTPUT's extension names.

use std::process::ExitCode;

use super::{ConvertArgs, print_warnings};

pub fn run(args: &ConvertArgs) -> anyhow::Result<ExitCode> {
    mocapseg::write::check_not_input(&args.input, &args.output)?;
    let take = args.read.load(&args.input)?;
    print_warnings(&take);
    write_take(&take, &args.output, args.analysis.options(false)?.as_ref())?;
    Ok(ExitCode::SUCCESS)
}

/// Writes a take, with the analysis's annotation when one is asked (shared by `convert` and `batch`).
pub fn write_take(
    take: &mocapseg::Take,
    output: &std::path::Path,
    analysis: Option<&mocapseg::analysis::Options>,
) -> anyhow::Result<()> {
    let mut options = mocapseg::write::WriteOptions::default();
    if let Some(analysis) = analysis {
        match mocapseg::analysis::analyse_take(take, analysis) {
            Ok((annotation, _)) => {
                super::print_analysis_warnings(take, &annotation);
                options.annotation = Some(annotation);
            }
            Err(mocapseg::Error::NothingToSegment(why)) => {
                eprintln!("mocapseg: warning: {why}: written without annotation")
            }
            Err(e) => return Err(e.into()),
        }
    }
    mocapseg::write::write_any(take, output, &options)?;
    Ok(())
}
