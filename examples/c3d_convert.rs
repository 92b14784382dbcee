//! Reads a C3D file and writes it back with our writer: `c3d_convert IN OUT [--repeat N]`.
//! `--repeat N` concatenates the take's frames N times (markers, residuals, analog; events stay), which
//! `scripts/bench_c3d.sh` uses to build a large file from a real one.

use std::path::PathBuf;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(input), Some(output)) = (args.first(), args.get(1)) else {
        anyhow::bail!("usage: c3d_convert IN OUT [--repeat N]");
    };
    let repeat: usize = match args.iter().position(|a| a == "--repeat") {
        Some(i) => args.get(i + 1).ok_or_else(|| anyhow::anyhow!("--repeat needs N"))?.parse()?,
        None => 1,
    };
    let mut take = mocapseg::read::c3d::open(&PathBuf::from(input))?;
    for w in &take.warnings {
        eprintln!("warning: {input}: {w}");
    }
    if repeat > 1 {
        if let Some(m) = &mut take.markers {
            let f = m.float_mut();
            f.positions = f.positions.repeat(repeat);
            f.residuals = f.residuals.repeat(repeat);
            f.camera_masks = f.camera_masks.repeat(repeat);
        }
        if let Some(a) = &mut take.analog {
            a.data = a.data.repeat(repeat);
        }
        take.frames *= repeat;
    }
    mocapseg::write::c3d::write(&take, &PathBuf::from(output))?;
    Ok(())
}
