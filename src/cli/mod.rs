//! Argument definitions (clap) and dispatch to one module per subcommand.
//!
//! Exit codes: 0 success, 1 an input (or output) failed, 2 usage: an option value outside its range or a
//! combination of options that makes no sense. A usage error is one line on stderr naming the option and
//! what it allows; option values are checked where clap parses them ([`values`]) or, for combinations,
//! before any file is read ([`Usage`]). Numeric options take negative numbers (`--max-error -1`), so that
//! the range check, not the parser, answers.

mod batch;
pub mod convert;
mod episodes;
mod fill;
mod gait;
mod inspect;
mod library;
mod report;
mod segment;
pub mod values;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand, ValueEnum};

use values::{at_least_1, non_negative, positive, shard, window};

use mocapseg::read::ReadOptions;
use mocapseg::take::UpAxis;

/// mocapseg: motion capture (C3D, BVH, TRC, ASF/AMC, glTF, FBX) in; optimal segmentation, motion primitives and episodes; annotated
/// glTF / GLB, USD, BVH, C3D and TRC out.
#[derive(Debug, Parser)]
#[command(name = "mocapseg", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print what a capture holds: format, rate, frames, joints or markers, gaps, events, units.
    ///
    /// Example: mocapseg inspect samples/c3dorg-s03_gait-pig.c3d --json
    Inspect(InspectArgs),
    /// Convert a capture; the output format follows OUTPUT's extension (.glb, .gltf, .usda, .bvh, .c3d,
    /// .trc).
    ///
    /// Example: mocapseg convert samples/xia_angry_13_000.bvh -o out.glb
    Convert(ConvertArgs),
    /// Segment every rigid body's motion optimally: the key frames that minimise a physical model's error
    /// (shortest paths in the DAG of candidate segments). INPUT is a .c3d, a .bvh, or a .csv/.npy signal
    /// (for --model l2|poly). Errors are metres² (sum) or metres (L∞: per marker and segment, the root of
    /// the summed squared error).
    ///
    /// Example: mocapseg segment samples/xia_angry_13_000.bvh --model newton --segments 6 --json
    Segment(SegmentArgs),
    /// Convert many captures (files, or folders searched recursively for .c3d .bvh .trc .amc .fbx .glb
    /// .gltf in any letter case; an .asf only when named: in a folder it is the skeleton its AMCs are read
    /// with), every core busy; a bad file is reported in one line and the rest go on. Exit 1 if any failed.
    ///
    /// Example: mocapseg batch ../mocap-library -o converted --to glb --shard 3/8
    Batch(BatchArgs),
    /// Cut a symbol sequence into recurring episodes with Voting Experts. With --text, a text file's
    /// characters are the symbols and its spaces and line breaks the true boundaries (removed before
    /// cutting; --score compares the cuts with them).
    ///
    /// Example: mocapseg episodes --text ../shared/data/text/br87.txt --score
    Episodes(EpisodesArgs),
    /// Write one self-contained HTML page (no network needed) that plays the take with its segments,
    /// episodes and activities: a 3-D view, a timeline, error plots and gaps. Episodes are found unless
    /// --no-episodes; the other options are those of `segment`.
    ///
    /// Example: mocapseg report samples/xia_angry_13_000.bvh -o report.html --svg timeline.svg
    Report(ReportArgs),
    /// One vocabulary of motions over a library of takes: `build` analyses every take and names the same
    /// motion alike in every take; `query` finds the clips most like a clip of a file; `merge` builds the
    /// vocabulary from shards' summaries.
    ///
    /// Example: mocapseg library build ../mocap-library -o lib --to glb
    #[command(subcommand)]
    Library(LibraryCommand),
}

#[derive(Debug, Subcommand)]
pub enum LibraryCommand {
    /// Analyse every take (files or folders, every input format), summarise each (DIR/summaries.jsonl)
    /// and write the vocabulary (DIR/library.json, schemas/library.schema.json) and its page
    /// (DIR/index.html). A take that fails joins as `failed`; exit 1 then.
    ///
    /// Example: mocapseg library build ../shared/data/bvh -o lib --names names.tsv
    Build(LibraryBuildArgs),
    /// The library's clips most like a clip of a file (analysed with the same defaults), with scores.
    ///
    /// Example: mocapseg library query lib --like take.bvh:120-480
    Query(LibraryQueryArgs),
    /// Build the vocabulary from the summaries of several library folders (shards of one build).
    ///
    /// Example: mocapseg library merge shard1 shard2 -o lib
    Merge(LibraryMergeArgs),
}

#[derive(Debug, Args)]
pub struct LibraryBuildArgs {
    /// Files or folders (searched recursively for every capture format).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// The library's folder.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Worker threads (at least 1; default: every core).
    #[arg(long, value_parser = at_least_1, allow_negative_numbers = true)]
    pub jobs: Option<usize>,
    /// Also export each take (as `convert --episodes` does) into DIR/takes/, its clips named after their
    /// motions.
    #[arg(long, value_parser = ["glb", "gltf", "usda"])]
    pub to: Option<String>,
    /// With --to: sparse keys within D metres of every world position, as `convert --key-error`.
    #[arg(long, value_name = "D", value_parser = positive, allow_negative_numbers = true)]
    pub key_error: Option<f64>,
    /// Also write each take's report page into DIR/reports/ (the index links each clip to it).
    #[arg(long)]
    pub report: bool,
    /// An existing library whose motions the new takes join (its takes are not analysed again; ids stay).
    #[arg(long, value_name = "DIR")]
    pub base: Option<PathBuf>,
    /// Names for motions, one a line: NAME<TAB>INPUT[:START-END] (an exemplar clip, frames 0-based,
    /// half-open): the motion of that clip takes the name, in this build and any rebuild.
    #[arg(long, value_name = "FILE")]
    pub names: Option<PathBuf>,
    /// Analyse only shard I of N (1-based) of the sorted file list; `auto` as in `batch`.
    #[arg(long, value_name = "I/N|auto", value_parser = shard)]
    pub shard: Option<values::Shard>,
    /// With `--shard auto`: the number of array tasks, where the scheduler does not say it.
    #[arg(long, value_name = "N", value_parser = at_least_1, allow_negative_numbers = true)]
    pub shard_count: Option<usize>,
    /// How far (in the descriptor's scaled units) a clip may lie from a motion's centre and still join it:
    /// smaller makes more, finer motions (a positive number; default 0.8). Kept in library.json for --base.
    #[arg(long, value_name = "D", value_parser = positive, allow_negative_numbers = true)]
    pub motion_distance: Option<f64>,
    #[command(flatten)]
    pub analysis: AnalysisArgs,
    #[command(flatten)]
    pub read: InputArgs,
    /// `--fill-gaps [--max-gap S]`: marker takes' gaps filled before they are analysed and exported, as
    /// `convert --fill-gaps` does (skeleton takes in the library are left as they are).
    #[command(flatten)]
    pub fill: fill::FillArgs,
}

#[derive(Debug, Args)]
pub struct LibraryQueryArgs {
    /// The library's folder.
    pub library: PathBuf,
    /// The example: a capture file, optionally with a frame range FILE:START-END (0-based, half-open).
    #[arg(long, value_name = "FILE[:START-END]")]
    pub like: String,
    /// How many clips to print.
    #[arg(long, default_value_t = 10, value_parser = at_least_1)]
    pub top: usize,
    /// Print JSON: {"like", "clips": [{input, start, end, motion, name, score}]}.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub analysis: AnalysisArgs,
    #[command(flatten)]
    pub read: InputArgs,
}

#[derive(Debug, Args)]
pub struct LibraryMergeArgs {
    /// Library folders (each with its summaries.jsonl).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// The merged library's folder.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Names for motions, as for `library build`.
    #[arg(long, value_name = "FILE")]
    pub names: Option<PathBuf>,
    /// As for `library build`.
    #[arg(long, value_name = "D", value_parser = positive, allow_negative_numbers = true)]
    pub motion_distance: Option<f64>,
}

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// A .c3d or .bvh file.
    pub input: PathBuf,
    /// The HTML page to write.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Also write a static SVG timeline (bodies × segments, episodes, activities, events).
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// Do not find episodes (nor primitives, unless --codebook or --quant-step asks: boxes are then grey).
    #[arg(long)]
    pub no_episodes: bool,
    /// Also draw, on the error plot, the sparse keys `convert OUT.glb --key-error D` keeps on each body's
    /// channels (and give each body its `keys`, as `segment --key-error`).
    #[arg(long, value_name = "D", value_parser = positive, allow_negative_numbers = true)]
    pub key_error: Option<f64>,
    #[command(flatten)]
    pub analysis: AnalysisArgs,
    #[command(flatten)]
    pub read: InputArgs,
}

#[derive(Debug, Args)]
pub struct EpisodesArgs {
    /// A UTF-8 text file.
    #[arg(long, required = true)]
    pub text: PathBuf,
    /// Window length in symbols, 2 to 32 (default: chosen from 4 to 7 by minimum description length).
    #[arg(long, value_parser = window, allow_negative_numbers = true)]
    pub window: Option<usize>,
    /// A cut needs more votes than this (default: chosen by minimum description length in the default
    /// mode).
    #[arg(long, allow_negative_numbers = true)]
    pub threshold: Option<usize>,
    /// classic (Cohen & Adams 2001), bidirectional, bootstrap, or bootstrap-mdl (default).
    #[arg(long)]
    pub mode: Option<String>,
    /// Lower-case the text first.
    #[arg(long)]
    pub downcase: bool,
    /// Keep alphabetic characters only (for prose); a dropped run separates words.
    #[arg(long)]
    pub letters_only: bool,
    /// Score the cuts against the text's own word boundaries (boundary precision, recall, F).
    #[arg(long)]
    pub score: bool,
    /// Print JSON: {"boundary": {precision, recall, f}, "symbols", "cuts", "window", "threshold", "mode"}.
    #[arg(long)]
    pub json: bool,
}

/// How the input is read.
#[derive(Debug, Clone, Args)]
pub struct InputArgs {
    /// BVH carries no unit: the unit of its numbers — m, cm, mm, in, cmu (CMU/ASF: inch/0.45) or a number
    /// of metres per unit. Default: guessed from the skeleton's span (a person spans about 2.4 m hand to
    /// foot), recorded in the output's metadata as unit_origin "guess".
    #[arg(long, value_name = "UNIT")]
    pub bvh_unit: Option<String>,
    /// The ASF skeleton of an AMC motion (default: the .asf beside it with the same subject prefix, e.g.
    /// cmu_01_01.amc -> cmu_01.asf).
    #[arg(long, value_name = "PATH")]
    pub asf: Option<PathBuf>,
    /// The source's up axis, overriding what the file says (C3D: POINT:X_SCREEN/Y_SCREEN, default z;
    /// BVH: y).
    #[arg(long, value_enum)]
    pub up: Option<UpArg>,
    /// Multiply every length by this factor after unit conversion (a positive number).
    #[arg(long, value_parser = positive, allow_negative_numbers = true)]
    pub scale: Option<f64>,
    /// Resample to this many frames per second (linear positions, slerp rotations; a positive number).
    #[arg(long, value_parser = positive, allow_negative_numbers = true)]
    pub fps: Option<f64>,
    /// C3D: read the coordinates of samples flagged invalid (residual word < 0) as valid points, for
    /// writers that flag every sample (the residual is then recorded as 0).
    #[arg(long)]
    pub ignore_residual: bool,
    /// glTF and FBX: the animation (take, FBX animation stack) to read, by name (`inspect` lists them
    /// and says which is read; default: glTF's first, FBX's first that moves the skeleton).
    #[arg(long, value_name = "NAME")]
    pub take: Option<String>,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum UpArg {
    Y,
    Z,
}

impl InputArgs {
    pub fn read_options(&self) -> ReadOptions {
        ReadOptions {
            bvh_unit: self.bvh_unit.clone(),
            c3d_ignore_residual: self.ignore_residual,
            asf: self.asf.clone(),
            take: self.take.clone(),
        }
    }

    /// Usage errors of the reading options alone (before any file is read).
    pub fn check(&self) -> anyhow::Result<()> {
        if let Some(u) = &self.bvh_unit
            && mocapseg::read::bvh::metres_per_unit(u).is_none()
        {
            return Err(usage(format!(
                "--bvh-unit {u}: expected m, cm, mm, in, cmu or a positive number of metres per unit"
            )));
        }
        Ok(())
    }

    /// Options that do not apply to this file's format: a usage error, never silently ignored.
    pub fn check_format(&self, path: &std::path::Path, format: mocapseg::take::Format) -> anyhow::Result<()> {
        use mocapseg::take::Format;
        let p = path.display();
        match format {
            Format::C3d if self.bvh_unit.is_some() => Err(usage(format!(
                "--bvh-unit applies to BVH files; {p} is a C3D file, which states its unit"
            ))),
            f if f != Format::C3d && self.ignore_residual => Err(usage(format!(
                "--ignore-residual applies to C3D files; {p} is not one (it has no residuals)"
            ))),
            Format::Trc | Format::Acclaim if self.bvh_unit.is_some() => Err(usage(format!(
                "--bvh-unit applies to BVH files; {p} is not one (its unit comes from the file)"
            ))),
            Format::Trc | Format::Acclaim if self.ignore_residual => {
                Err(usage(format!("--ignore-residual applies to C3D files; {p} has no residuals")))
            }
            f if !matches!(f, Format::Gltf | Format::Fbx) && self.take.is_some() => {
                Err(usage(format!("--take applies to glTF and FBX files; {p} holds one take")))
            }
            _ => Ok(()),
        }
    }

    /// Reads the file and applies the requested transforms.
    pub fn load(&self, path: &std::path::Path) -> mocapseg::Result<mocapseg::Take> {
        let mut take = mocapseg::read::open(path, &self.read_options())?;
        if let Some(up) = self.up {
            let up = match up {
                UpArg::Y => UpAxis::Y,
                UpArg::Z => UpAxis::Z,
            };
            mocapseg::transform::set_source_up(&mut take, up);
        }
        if let Some(s) = self.scale {
            mocapseg::transform::scale(&mut take, s)?;
        }
        if let Some(fps) = self.fps {
            mocapseg::transform::resample(&mut take, fps)?;
        }
        Ok(take)
    }
}

#[derive(Debug, Args)]
pub struct InspectArgs {
    /// A capture file (.c3d, .bvh, .trc, .amc, .asf, .glb, .gltf, .fbx).
    pub file: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub input: InputArgs,
    #[command(flatten)]
    pub gait: gait::GaitArgs,
}

#[derive(Debug, Args)]
pub struct ConvertArgs {
    /// A capture file (.c3d, .bvh, .trc, .amc, .asf, .glb, .gltf, .fbx).
    pub input: PathBuf,
    /// The output file: .glb, .gltf (with a .bin beside it), .usda, .bvh, .c3d or .trc.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Sparse keys (.glb, .gltf, .usda): every channel keeps only the keys it needs (in .usda, every
    /// joint's rotations share their time samples, likewise translations and markers) so that every
    /// joint's (or marker's) world position, interpolated as a glTF or USD reader does, stays within D
    /// metres of the key-per-frame export at every frame. Example: --key-error 0.001 (1 mm).
    #[arg(long, value_name = "D", value_parser = positive, allow_negative_numbers = true)]
    pub key_error: Option<f64>,
    #[command(flatten)]
    pub read: InputArgs,
    #[command(flatten)]
    pub analysis: AnalysisArgs,
    #[command(flatten)]
    pub fill: fill::FillArgs,
    #[command(flatten)]
    pub gait: gait::GaitArgs,
}

#[derive(Debug, Args)]
pub struct SegmentArgs {
    /// A .c3d, .bvh, .csv or .npy file.
    pub input: PathBuf,
    /// Print the annotation document as JSON.
    #[arg(long)]
    pub json: bool,
    /// Also give each body the sparse keys `convert OUT.glb --key-error D` would write on the channels
    /// that move it (its `keys`: how many, at which frames, the worst error they reach).
    #[arg(long, value_name = "D", value_parser = positive, allow_negative_numbers = true)]
    pub key_error: Option<f64>,
    #[command(flatten)]
    pub analysis: AnalysisArgs,
    #[command(flatten)]
    pub read: InputArgs,
    #[command(flatten)]
    pub fill: fill::FillArgs,
    #[command(flatten)]
    pub gait: gait::GaitArgs,
}

/// What to find in a take (shared by `segment` and `convert`).
#[derive(Debug, Clone, Args)]
pub struct AnalysisArgs {
    /// Cost model: newton (the seed's dynamic model: plane fit, angle about the joint, constant angular
    /// acceleration), linear (interpolation between key frames), l2 or poly (signals). Default newton.
    #[arg(long)]
    pub model: Option<String>,
    /// Polynomial degree for --model poly (1 to 3; default 2).
    #[arg(long, allow_negative_numbers = true)]
    pub degree: Option<usize>,
    /// Exactly K segments per body, minimum total error (K-link shortest path).
    #[arg(long, value_name = "K", value_parser = at_least_1, allow_negative_numbers = true)]
    pub segments: Option<usize>,
    /// Fewest segments with total error <= D (metres²): Lagrangian search, made exact where the answer
    /// falls off the convex hull.
    #[arg(long, value_name = "D", value_parser = non_negative, allow_negative_numbers = true)]
    pub max_error: Option<f64>,
    /// Fewest segments with every marker's error on every segment <= D (metres). The default solver,
    /// with D = 0.02.
    #[arg(long, value_name = "D", value_parser = non_negative, allow_negative_numbers = true)]
    pub max_error_linf: Option<f64>,
    /// Least total error + P per segment (exact; PELT-pruned where the model allows).
    #[arg(long, value_name = "P", value_parser = non_negative, allow_negative_numbers = true)]
    pub penalty: Option<f64>,
    /// C3D rigid bodies: a marker-set JSON file (schemas/bodies.schema.json) or the preset
    /// `plug-in-gait`. Default: markers grouped automatically by near-constant pairwise distances.
    #[arg(long, value_name = "FILE")]
    pub bodies: Option<String>,
    /// Segment only this body (repeatable).
    #[arg(long, value_name = "NAME")]
    pub body: Vec<String>,
    /// Leave this body out (repeatable): the counterpart of --body.
    #[arg(long, value_name = "NAME")]
    pub exclude_body: Vec<String>,
    /// Make soft problems errors (exit 1): a body that an explicit bound cannot fit, and (batch) warnings,
    /// partial and empty results.
    #[arg(long)]
    pub strict: bool,
    /// Shortest segment, frames (at least 1; default 2).
    #[arg(long, value_parser = at_least_1, allow_negative_numbers = true)]
    pub min_len: Option<usize>,
    /// Longest segment, frames (at least 1): bounds the search (faster on long takes); reported in the
    /// output.
    #[arg(long, value_parser = at_least_1, allow_negative_numbers = true)]
    pub max_len: Option<usize>,
    /// Also make motion primitives and cut each body's sequence (and the whole-body one) into episodes
    /// with Voting Experts.
    #[arg(long)]
    pub episodes: bool,
    /// Uniform quantization step per primitive dimension (newton: omega, tau, axis x, y, z, duration);
    /// one value serves all (positive numbers).
    #[arg(long, value_delimiter = ',', value_parser = positive, allow_negative_numbers = true)]
    pub quant_step: Option<Vec<f64>>,
    /// A k-means codebook of K primitives per body (at least 1) instead of the default strokes (each
    /// body's turns along its main axis; see the README's vocabulary).
    #[arg(long, value_name = "K", value_parser = at_least_1, allow_negative_numbers = true)]
    pub codebook: Option<usize>,
    /// Voting Experts window, 2 to 32 (default: chosen from 4 to 7 by minimum description length).
    #[arg(long, value_parser = window, allow_negative_numbers = true)]
    pub window: Option<usize>,
    /// Voting Experts vote threshold (default: chosen by minimum description length).
    #[arg(long, allow_negative_numbers = true)]
    pub threshold: Option<usize>,
    /// Whole-body episodes: `cycles` (the default: one cycle of each activity's leading body per episode,
    /// repeats sharing an id), `consensus` (cuts at least a quarter of the bodies' own episodes agree on,
    /// within 0.1 s) or `tuples` (Voting Experts over the whole-body symbol sequence).
    #[arg(long, value_name = "HOW")]
    pub whole_body: Option<String>,
    /// Frames per second of a CSV/NPY signal (a positive number; default 1: times are sample indices).
    #[arg(long, value_parser = positive, allow_negative_numbers = true)]
    pub rate: Option<f64>,
}

#[derive(Debug, Args)]
pub struct BatchArgs {
    /// Files or folders. A folder is searched recursively for .c3d, .bvh, .trc, .amc, .fbx, .glb and .gltf
    /// (any letter case); an .asf is converted only when named, since in a folder it is the skeleton its
    /// AMCs are read with (alone it is a rest pose). Each file is read by its content.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output folder; each input's path below its folder argument is kept.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Output format.
    #[arg(long, default_value = "glb", value_parser = ["glb", "gltf", "usda", "bvh", "c3d", "trc"])]
    pub to: String,
    /// Sparse keys within D metres of every world position (--to glb, gltf or usda), as `convert --key-error`.
    #[arg(long, value_name = "D", value_parser = positive, allow_negative_numbers = true)]
    pub key_error: Option<f64>,
    /// Convert only shard I of N (1-based) of the sorted file list, e.g. for a cluster job array; `auto`
    /// reads the array index and size of Slurm, Kubernetes Indexed Jobs, AWS Batch or SGE from the
    /// environment (see the README).
    #[arg(long, value_name = "I/N|auto", value_parser = shard)]
    pub shard: Option<values::Shard>,
    /// With `--shard auto`: the number of array tasks, for schedulers that do not say it (Kubernetes
    /// Indexed Jobs: the Job's `completions`; AWS Batch: the array size).
    #[arg(long, value_name = "N", value_parser = at_least_1, allow_negative_numbers = true)]
    pub shard_count: Option<usize>,
    /// Worker threads (at least 1; default: every core).
    #[arg(long, value_parser = at_least_1, allow_negative_numbers = true)]
    pub jobs: Option<usize>,
    /// Redo every file, even those the output folder's manifest says are done with the same options.
    #[arg(long)]
    pub force: bool,
    /// Print a JSON report of every file (status, warnings, message, seconds) on stdout.
    #[arg(long)]
    pub json: bool,
    /// Also write an HTML report page beside each output (`.html`, with episodes as `mocapseg report`
    /// makes them) and an `index.html` in the output folder listing and linking them.
    #[arg(long)]
    pub report: bool,
    #[command(flatten)]
    pub analysis: AnalysisArgs,
    #[command(flatten)]
    pub read: InputArgs,
    #[command(flatten)]
    pub fill: fill::FillArgs,
    #[command(flatten)]
    pub gait: gait::GaitArgs,
}

/// Parses the arguments and runs the subcommand.
pub fn run() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return parse_error(e),
    };
    let result = match cli.command {
        Command::Inspect(a) => inspect::run(&a),
        Command::Convert(a) => convert::run(&a),
        Command::Segment(a) => segment::run(&a),
        Command::Batch(a) => batch::run(&a),
        Command::Episodes(a) => episodes::run(&a),
        Command::Report(a) => report::run(&a),
        Command::Library(LibraryCommand::Build(a)) => library::build(&a),
        Command::Library(LibraryCommand::Query(a)) => library::query(&a),
        Command::Library(LibraryCommand::Merge(a)) => library::merge(&a),
    };
    match result {
        Ok(code) => code,
        Err(e) if e.downcast_ref::<Usage>().is_some() => {
            eprintln!("mocapseg: {e}");
            ExitCode::from(2)
        }
        Err(e) => {
            eprintln!("mocapseg: {e}");
            ExitCode::from(1)
        }
    }
}

/// A usage error: an option value or a combination of options that makes no sense. Exit 2.
#[derive(Debug)]
pub struct Usage(pub String);

impl std::fmt::Display for Usage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Usage {}

/// A usage error as an `anyhow::Error` (exit 2).
pub fn usage(message: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(Usage(message.into()))
}

/// Help and version as clap prints them; any other parse error as one line (its first paragraph,
/// joined), exit 2.
fn parse_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        e.exit();
    }
    let text = e.render().to_string();
    let first: Vec<&str> =
        text.lines().map(str::trim).skip_while(|l| l.is_empty()).take_while(|l| !l.is_empty()).collect();
    let line = first.join(" ");
    eprintln!("mocapseg: {}", line.strip_prefix("error: ").unwrap_or(&line));
    ExitCode::from(2)
}

/// Prints a take's warnings, one line each, on stderr, naming the file by the path the user gave.
pub fn print_warnings(take: &mocapseg::Take, path: &std::path::Path) {
    for w in path_warnings(take, path) {
        eprintln!("mocapseg: warning: {w}");
    }
}

/// A take's warnings as printed and recorded: each prefixed with the path the user gave, as errors are.
pub fn path_warnings(take: &mocapseg::Take, path: &std::path::Path) -> Vec<String> {
    take.warnings.iter().map(|w| format!("{}: {w}", path.display())).collect()
}

/// Prints the analysis's warnings (bodies it could not build, model, or fit under the bound asked), one
/// line each, on stderr, naming the file by the path the user gave.
pub fn print_analysis_warnings(path: &std::path::Path, annotation: &mocapseg::annotation::Annotation) {
    for w in &annotation.warnings {
        eprintln!("mocapseg: warning: {}: {}", path.display(), w.message);
    }
}

/// Prints `text` and a newline on stdout. A closed pipe (`mocapseg … | head`) ends the output quietly
/// instead of panicking as `println!` does.
pub fn emit(text: &str) -> anyhow::Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.write_all(b"\n")).and_then(|_| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => std::process::exit(0),
        r => Ok(r?),
    }
}
