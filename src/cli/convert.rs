//! `mocapseg convert`: read one file, write it in the format OUTPUT's extension names.

use std::path::Path;
use std::process::ExitCode;

use super::{ConvertArgs, print_warnings};

pub fn run(args: &ConvertArgs) -> anyhow::Result<ExitCode> {
    args.read.check()?;
    args.fill.check()?;
    let analysis = args.analysis.options(false)?;
    check_key_error(args.key_error, &args.output)?;
    mocapseg::write::check_not_input(&args.input, &args.output)?;
    let mut take = args.read.load(&args.input)?;
    args.read.check_format(&args.input, take.source.format)?;
    args.analysis.check_format(&args.input, take.source.format)?;
    args.fill.check_format(&args.input, take.source.format)?;
    // filled before the analysis, which then sees the filled samples as data
    let filled = args.fill.apply(&mut take, &args.input);
    let mut gait_notes = Vec::new();
    let gait = args.gait.apply(&mut take, &args.input, false, &mut gait_notes)?;
    let (mut options, mut notes) = annotate(&take, &args.input, analysis.as_ref())?;
    notes.extend(gait_notes);
    if let Some(events) = gait {
        super::gait::annotate(&mut options, &take, events);
    }
    if let Some((filled, fill_notes)) = filled {
        super::fill::annotate(&mut options, &take, filled);
        notes.extend(fill_notes);
    }
    if let Some(d) = args.key_error {
        let format = mocapseg::write::OutputFormat::from_path(&args.output)?;
        let keys = mocapseg::write::sparse_keys(&take, format, d)?;
        if let Some(annotation) = options.annotation.as_mut() {
            mocapseg::analysis::annotate_keys(&take, annotation, &keys);
        }
        options.keys = Some(keys);
    }
    mocapseg::write::write_any(&take, &args.output, &options)?;
    // printed once the output is written: a refusal is its one line, without the warnings that led to it
    print_warnings(&take, &args.input);
    for n in &notes {
        eprintln!("mocapseg: warning: {n}");
    }
    Ok(ExitCode::SUCCESS)
}

/// `--key-error D` is a usage error (exit 2) for an output that keeps a key at every frame (BVH, C3D,
/// TRC); `convert` and the Python `convert` ask it before reading anything.
pub fn check_key_error(key_error: Option<f64>, output: &Path) -> anyhow::Result<()> {
    if let Some(d) = key_error {
        let format = mocapseg::write::OutputFormat::from_path(output)?;
        if format.key_times().is_none() {
            return Err(super::usage(format!(
                "--key-error {d} applies to .glb, .gltf and .usda outputs; {} keeps a key at every frame",
                output.display()
            )));
        }
    }
    Ok(())
}

/// The write options for a take, with the analysis's annotation when one is asked (shared by `convert`
/// and `batch`), and the warnings of the analysis, each naming `input`.
pub fn annotate(
    take: &mocapseg::Take,
    input: &Path,
    analysis: Option<&mocapseg::analysis::Options>,
) -> anyhow::Result<(mocapseg::write::WriteOptions, Vec<String>)> {
    let mut options = mocapseg::write::WriteOptions::default();
    let mut notes = Vec::new();
    if let Some(analysis) = analysis {
        match mocapseg::analysis::analyse_take(take, analysis) {
            Ok((annotation, _)) => {
                notes.extend(
                    annotation.warnings.iter().map(|w| format!("{}: {}", input.display(), w.message)),
                );
                options.annotation = Some(annotation);
            }
            Err(mocapseg::Error::NothingToSegment(why)) => {
                notes.push(format!("{why}: written without annotation"))
            }
            Err(e) => return Err(e.into()),
        }
    }
    Ok((options, notes))
}
