//! `--fill-gaps` and `--max-gap` (convert, segment): which inputs they apply to, and the fill itself
//! (`mocapseg::fill`) with its annotation and warnings.

use std::path::Path;

use clap::Args;
use mocapseg::take::Format;

use super::usage;
use super::values::positive;

/// Gap filling (marker inputs: C3D, TRC).
#[derive(Debug, Clone, Args)]
pub struct FillArgs {
    /// Fill marker gaps (C3D, TRC) up to --max-gap: from the marker's rigid body seen through its other
    /// markers (rigid), else a cubic curve between the samples on either side (curve). Filled samples get
    /// residual 0 in C3D and are listed, with their method, in the output's annotation; longer gaps stay
    /// gaps, with a warning. Segmentation sees the filled samples as data. In `batch`, skeleton files are
    /// converted as they are.
    ///
    /// Example: mocapseg convert samples/c3dorg-s03_gait-pig.c3d -o filled.c3d --fill-gaps
    #[arg(long)]
    pub fill_gaps: bool,
    /// With --fill-gaps: the longest gap filled, seconds (a positive number; default 0.5).
    #[arg(long, value_name = "S", value_parser = positive, allow_negative_numbers = true)]
    pub max_gap: Option<f64>,
}

impl FillArgs {
    /// Usage errors of the options alone (before any file is read).
    pub fn check(&self) -> anyhow::Result<()> {
        if self.max_gap.is_some() && !self.fill_gaps {
            return Err(usage("--max-gap applies to --fill-gaps: add --fill-gaps or leave --max-gap out"));
        }
        Ok(())
    }

    /// `--fill-gaps` on a skeleton input is a usage error: it has no markers to fill.
    pub fn check_format(&self, path: &Path, format: Format) -> anyhow::Result<()> {
        if self.fill_gaps && !matches!(format, Format::C3d | Format::Trc) {
            return Err(usage(format!(
                "--fill-gaps applies to marker files (C3D, TRC); {} is a {} skeleton, which has no gaps",
                path.display(),
                format.name()
            )));
        }
        Ok(())
    }

    /// Fills the take's gaps when asked: the annotation's list of filled stretches and the warning
    /// (naming `input`) about those left unfilled. `None` when not asked.
    pub fn apply(
        &self,
        take: &mut mocapseg::Take,
        input: &Path,
    ) -> Option<(Vec<mocapseg::annotation::FilledMarker>, Vec<String>)> {
        if !self.fill_gaps {
            return None;
        }
        let max_gap = self.max_gap.unwrap_or(mocapseg::fill::DEFAULT_MAX_GAP);
        let report = mocapseg::fill::fill_gaps(take, max_gap);
        let notes = report
            .unfilled_summary(take, max_gap)
            .map(|s| format!("{}: {s}", input.display()))
            .into_iter()
            .collect();
        Some((report.annotation(take), notes))
    }
}

/// Puts the filled stretches into the write options' annotation, making a document with no analysis
/// when none was asked, so that every output says which samples were filled.
pub fn annotate(
    options: &mut mocapseg::write::WriteOptions,
    take: &mocapseg::Take,
    filled: Vec<mocapseg::annotation::FilledMarker>,
) {
    if filled.is_empty() {
        return;
    }
    let annotation = options.annotation.get_or_insert_with(|| {
        mocapseg::annotation::Annotation::without_analysis(take.frame_rate, take.frames)
    });
    annotation.filled = filled;
}
