//! `mocapseg inspect`: read one file, print its summary.

use std::process::ExitCode;

use super::{InspectArgs, print_warnings};

pub fn run(args: &InspectArgs) -> anyhow::Result<ExitCode> {
    args.input.check()?;
    let mut take = args.input.load(&args.file)?;
    args.input.check_format(&args.file, take.source.format)?;
    let mut notes = Vec::new();
    args.gait.apply(&mut take, &args.file, false, &mut notes)?;
    print_warnings(&take, &args.file);
    for n in notes {
        eprintln!("mocapseg: warning: {n}");
    }
    let mut summary = mocapseg::inspect::summarise(&take);
    summary.takes = mocapseg::read::takes(&args.file)?;
    summary.take_read = mocapseg::read::take_read(&args.file, args.input.take.as_deref())?
        .map(|(name, why)| mocapseg::inspect::TakeRead { name, why });
    if args.json {
        super::emit(&serde_json::to_string_pretty(&summary)?)?;
    } else {
        super::emit(mocapseg::inspect::render_text(&summary).trim_end())?;
    }
    Ok(ExitCode::SUCCESS)
}
