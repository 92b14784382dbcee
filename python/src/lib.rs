//! `mocapseg._native`: the Python package's native module (PyO3, abi3). It reads a capture into a [`Take`]
//! whose arrays are numpy arrays, runs the analysis to the annotation document (`segment --json`'s JSON
//! text, parsed by the Python side) and converts files. Keyword options arrive as the command line's flags
//! (`mocapseg/__init__.py` turns `max_error=0.1` into `--max-error 0.1`) and are parsed by the CLI's own
//! clap definitions, compiled in from `src/cli`, so that an option means, defaults to and is checked as the
//! flag does, with the same one-line message. Errors become the exceptions of `mocapseg._errors`; warnings
//! are returned as lines for the Python side to issue. No analysis, format or option logic of its own.

#[allow(dead_code, clippy::all)]
#[path = "../../src/cli/mod.rs"]
mod cli;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use clap::{ArgAction, CommandFactory, Parser};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyByteArray, PyDict, PyList, PyTuple};

use cli::{Cli, Command, InputArgs};

/// A capture read into mocapseg's model: lengths in metres, +Y up, frame `f` at `f / rate` seconds.
/// The arrays are made on first use and kept.
#[pyclass(frozen, module = "mocapseg._native", name = "Take")]
struct Take {
    take: mocapseg::Take,
    path: PathBuf,
    /// The reading flags it was read with: a pickled Take is read again from `path` with them.
    flags: Vec<String>,
    positions: OnceLock<Py<PyAny>>,
    valid: OnceLock<Py<PyAny>>,
    residuals: OnceLock<Py<PyAny>>,
    translations: OnceLock<Py<PyAny>>,
    rotations: OnceLock<Py<PyAny>>,
    offsets: OnceLock<Py<PyAny>>,
    parents: OnceLock<Py<PyAny>>,
    joint_positions: OnceLock<Py<PyAny>>,
    analog: OnceLock<Py<PyAny>>,
}

impl Take {
    fn new(take: mocapseg::Take, path: PathBuf, flags: Vec<String>) -> Self {
        Take {
            take,
            path,
            flags,
            positions: OnceLock::new(),
            valid: OnceLock::new(),
            residuals: OnceLock::new(),
            translations: OnceLock::new(),
            rotations: OnceLock::new(),
            offsets: OnceLock::new(),
            parents: OnceLock::new(),
            joint_positions: OnceLock::new(),
            analog: OnceLock::new(),
        }
    }
}

/// What `Take.__reduce__` gives pickle: the function and its arguments (path, reading flags).
type Reduced = (Py<PyAny>, (PathBuf, Vec<String>));

/// A numpy array of `shape` over a new bytearray that `fill` writes (`dtype` a numpy type string, little
/// endian): one copy from the Take, none on the numpy side.
fn ndarray(
    py: Python<'_>,
    dtype: &str,
    item: usize,
    shape: &[usize],
    fill: impl FnOnce(&mut [u8]),
) -> PyResult<Py<PyAny>> {
    let len = shape.iter().product::<usize>() * item;
    let buffer = PyByteArray::new_with(py, len, |b| {
        fill(b);
        Ok(())
    })?;
    let np = py.import("numpy")?;
    let flat = np.call_method1("frombuffer", (buffer, dtype))?;
    Ok(flat.call_method1("reshape", (PyTuple::new(py, shape)?,))?.unbind())
}

fn f32_array(py: Python<'_>, shape: &[usize], values: impl Iterator<Item = f32>) -> PyResult<Py<PyAny>> {
    ndarray(py, "<f4", 4, shape, |b| {
        for (chunk, v) in b.chunks_exact_mut(4).zip(values) {
            chunk.copy_from_slice(&v.to_le_bytes());
        }
    })
}

fn f64_array(py: Python<'_>, shape: &[usize], values: impl Iterator<Item = f64>) -> PyResult<Py<PyAny>> {
    ndarray(py, "<f8", 8, shape, |b| {
        for (chunk, v) in b.chunks_exact_mut(8).zip(values) {
            chunk.copy_from_slice(&v.to_le_bytes());
        }
    })
}

/// The cached array, made by `make` on first use (`None` when the take lacks that part).
fn cached(
    py: Python<'_>,
    cell: &OnceLock<Py<PyAny>>,
    make: impl FnOnce() -> PyResult<Py<PyAny>>,
) -> PyResult<Py<PyAny>> {
    if let Some(a) = cell.get() {
        return Ok(a.clone_ref(py));
    }
    let a = make()?;
    Ok(cell.get_or_init(|| a).clone_ref(py))
}

#[pymethods]
impl Take {
    /// The file it was read from, as given.
    #[getter]
    fn path(&self) -> PathBuf {
        self.path.clone()
    }
    /// "bvh", "c3d", "trc" or "acclaim".
    #[getter]
    fn format(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        json_value(py, &self.take.source.format)
    }
    /// Frames per second.
    #[getter]
    fn rate(&self) -> f64 {
        self.take.frame_rate
    }
    #[getter]
    fn frames(&self) -> usize {
        self.take.frames
    }
    /// The source's own number for frame 0 (C3D header first frame; 1 for BVH).
    #[getter]
    fn first_frame(&self) -> i64 {
        self.take.first_frame
    }
    /// Seconds from frame 0 to the last frame.
    #[getter]
    fn duration(&self) -> f64 {
        self.take.duration()
    }
    /// Where the take came from: format, file name, unit and how it was decided, up axis, source rate...
    #[getter]
    fn source(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        json_value(py, &self.take.source)
    }
    /// The reader's non-fatal problems, one line each (as the CLI prints them, without the path).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.take.warnings.clone()
    }
    /// Events: [{"label", "context", "time" (seconds, the source's clock), "description", "origin"}].
    #[getter]
    fn events(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        json_value(py, &self.take.events)
    }
    /// Marker labels (empty without markers).
    #[getter]
    fn marker_labels(&self) -> Vec<String> {
        self.take.markers.as_ref().map(|m| m.labels.clone()).unwrap_or_default()
    }
    /// Marker positions, float32 (frames, markers, 3), metres, NaN where a marker is missing; None without
    /// markers.
    #[getter]
    fn positions(&self, py: Python<'_>) -> PyResult<Option<Py<PyAny>>> {
        let Some(m) = &self.take.markers else { return Ok(None) };
        cached(py, &self.positions, || {
            f32_array(py, &[self.take.frames, m.count(), 3], m.positions().flatten())
        })
        .map(Some)
    }
    /// Whether each marker was seen at each frame, bool (frames, markers); None without markers.
    #[getter]
    fn valid(&self, py: Python<'_>) -> PyResult<Option<Py<PyAny>>> {
        let Some(m) = &self.take.markers else { return Ok(None) };
        cached(py, &self.valid, || {
            ndarray(py, "?", 1, &[self.take.frames, m.count()], |b| {
                for (x, r) in b.iter_mut().zip(m.residuals()) {
                    *x = u8::from(r >= 0.0);
                }
            })
        })
        .map(Some)
    }
    /// Residuals as stored (source unit), float32 (frames, markers), negative where invalid.
    #[getter]
    fn residuals(&self, py: Python<'_>) -> PyResult<Option<Py<PyAny>>> {
        let Some(m) = &self.take.markers else { return Ok(None) };
        cached(py, &self.residuals, || f32_array(py, &[self.take.frames, m.count()], m.residuals())).map(Some)
    }
    /// Joint names in topological order (a parent before its children); empty without a skeleton.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.take
            .skeleton
            .as_ref()
            .map(|s| s.joints.iter().map(|j| j.name.clone()).collect())
            .unwrap_or_default()
    }
    /// Each joint's parent index, int64 (joints,), -1 for a root; None without a skeleton.
    #[getter]
    fn parents(&self, py: Python<'_>) -> PyResult<Option<Py<PyAny>>> {
        let Some(s) = &self.take.skeleton else { return Ok(None) };
        cached(py, &self.parents, || {
            ndarray(py, "<i8", 8, &[s.joints.len()], |b| {
                for (chunk, j) in b.chunks_exact_mut(8).zip(&s.joints) {
                    let p = j.parent.map_or(-1, |p| p as i64);
                    chunk.copy_from_slice(&p.to_le_bytes());
                }
            })
        })
        .map(Some)
    }
    /// Rest offsets from the parent, float64 (joints, 3), metres; None without a skeleton.
    #[getter]
    fn offsets(&self, py: Python<'_>) -> PyResult<Option<Py<PyAny>>> {
        let Some(s) = &self.take.skeleton else { return Ok(None) };
        cached(py, &self.offsets, || {
            f64_array(py, &[s.joints.len(), 3], s.joints.iter().flat_map(|j| j.offset.iter().copied()))
        })
        .map(Some)
    }
    /// Local translations, float64 (frames, joints, 3), metres; None without a skeleton.
    #[getter]
    fn translations(&self, py: Python<'_>) -> PyResult<Option<Py<PyAny>>> {
        let Some(s) = &self.take.skeleton else { return Ok(None) };
        cached(py, &self.translations, || {
            f64_array(
                py,
                &[self.take.frames, s.joints.len(), 3],
                s.translations.iter().flat_map(|t| t.iter().copied()),
            )
        })
        .map(Some)
    }
    /// Local rotations as unit quaternions (x, y, z, w), float64 (frames, joints, 4); None without a
    /// skeleton.
    #[getter]
    fn rotations(&self, py: Python<'_>) -> PyResult<Option<Py<PyAny>>> {
        let Some(s) = &self.take.skeleton else { return Ok(None) };
        cached(py, &self.rotations, || {
            f64_array(
                py,
                &[self.take.frames, s.joints.len(), 4],
                s.rotations.iter().flat_map(|q| q.coords.iter().copied()),
            )
        })
        .map(Some)
    }
    /// World joint positions by forward kinematics, float64 (frames, joints, 3), metres; None without a
    /// skeleton.
    fn joint_positions(&self, py: Python<'_>) -> PyResult<Option<Py<PyAny>>> {
        let Some(s) = &self.take.skeleton else { return Ok(None) };
        cached(py, &self.joint_positions, || {
            let frames = self.take.frames;
            let world: Vec<f64> = py.detach(|| {
                (0..frames).flat_map(|f| s.world_positions(f)).flat_map(|p| [p.x, p.y, p.z]).collect()
            });
            f64_array(py, &[frames, s.joints.len(), 3], world.into_iter())
        })
        .map(Some)
    }
    /// Analog channels: {"rate", "labels", "units", "data": float32 (samples, channels), physical units};
    /// None without analog data.
    #[getter]
    fn analog(&self, py: Python<'_>) -> PyResult<Option<Py<PyAny>>> {
        let Some(a) = &self.take.analog else { return Ok(None) };
        cached(py, &self.analog, || {
            let d = PyDict::new(py);
            d.set_item("rate", a.rate)?;
            d.set_item("labels", PyList::new(py, &a.labels)?)?;
            d.set_item("units", PyList::new(py, &a.units)?)?;
            let n = a.labels.len();
            let samples = a.data.len().checked_div(n).unwrap_or(0);
            d.set_item("data", f32_array(py, &[samples, n], a.data.iter().copied())?)?;
            Ok(d.into_any().unbind())
        })
        .map(Some)
    }

    /// Pickling (multiprocessing, Dask, Ray): the path and reading flags, read again where it is unpickled
    /// (the file must be there too).
    fn __reduce__(&self, py: Python<'_>) -> PyResult<Reduced> {
        let read = py.import("mocapseg._native")?.getattr("read")?.unbind();
        Ok((read, (self.path.clone(), self.flags.clone())))
    }

    fn __repr__(&self) -> String {
        let t = &self.take;
        let what = match (&t.skeleton, &t.markers) {
            (Some(s), _) => format!("{} joints", s.joints.len()),
            (None, Some(m)) => format!("{} markers", m.count()),
            (None, None) => "empty".to_string(),
        };
        format!(
            "<mocapseg.Take {} ({}): {} frames @ {} Hz, {}>",
            self.path.display(),
            serde_json::to_value(t.source.format)
                .ok()
                .and_then(|v| v.as_str().map(String::from))
                .unwrap_or_default(),
            t.frames,
            mocapseg::inspect::rate(t.frame_rate),
            what
        )
    }
}

/// A serde value as Python objects (through JSON: dicts, lists, str, float, int, None).
fn json_value<T: serde::Serialize>(py: Python<'_>, value: &T) -> PyResult<Py<PyAny>> {
    let text = serde_json::to_string(value).map_err(|e| PyTypeError::new_err(e.to_string()))?;
    Ok(py.import("json")?.call_method1("loads", (text,))?.unbind())
}

/// The exception for an error, with the CLI's one line (what it prints after "mocapseg: "): a usage error
/// (the CLI's exit 2) is a `UsageError`; an I/O error a `MocapsegOSError` (an `OSError`, with its errno);
/// anything else (a damaged file, a request that does not fit the data) a `MocapsegError` (a `ValueError`).
fn to_pyerr(py: Python<'_>, e: &anyhow::Error) -> PyErr {
    let raise = || -> PyResult<PyErr> {
        let errors = py.import("mocapseg._errors")?;
        let mut errno = None;
        let class = if e.downcast_ref::<cli::Usage>().is_some() {
            "UsageError"
        } else if let Some(io) = e.chain().find_map(|c| match c.downcast_ref::<mocapseg::Error>() {
            Some(mocapseg::Error::Io { source, .. }) => Some(source),
            _ => c.downcast_ref::<std::io::Error>(),
        }) {
            errno = io.raw_os_error();
            "MocapsegOSError"
        } else {
            "MocapsegError"
        };
        let value = errors.getattr(class)?.call1((e.to_string(),))?;
        if let Some(n) = errno {
            value.setattr("errno", n)?;
        }
        Ok(PyErr::from_value(value))
    };
    raise().unwrap_or_else(|err| err)
}

/// Parses the command line `mocapseg ARGS...` with the CLI's own definitions; a clap error is a usage error
/// with the line the CLI prints.
fn parse(args: Vec<String>) -> anyhow::Result<Command> {
    let argv = std::iter::once("mocapseg".to_string()).chain(args);
    match Cli::try_parse_from(argv) {
        Ok(c) => Ok(c.command),
        Err(e) => {
            let text = e.render().to_string();
            let first: Vec<&str> = text
                .lines()
                .map(str::trim)
                .skip_while(|l| l.is_empty())
                .take_while(|l| !l.is_empty())
                .collect();
            let line = first.join(" ");
            Err(cli::usage(line.strip_prefix("error: ").unwrap_or(&line).to_string()))
        }
    }
}

fn path_arg(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}

/// The options each command takes, for the Python side to turn keywords into flags: (long name, kind),
/// kind "flag" (takes no value), "append" (repeatable), "list" (comma-separated values) or "value".
#[pyfunction]
fn _options(command: &str) -> PyResult<Vec<(String, String)>> {
    let cmd = Cli::command();
    let sub =
        cmd.find_subcommand(command).ok_or_else(|| PyTypeError::new_err(format!("no command {command}")))?;
    Ok(sub
        .get_arguments()
        .filter_map(|a| {
            let long = a.get_long()?.to_string();
            let kind = match a.get_action() {
                ArgAction::SetTrue => "flag",
                ArgAction::Append if a.get_value_delimiter().is_some() => "list",
                ArgAction::Append => "append",
                ArgAction::Help | ArgAction::Version | ArgAction::HelpShort | ArgAction::HelpLong => {
                    return None;
                }
                _ => "value",
            };
            Some((long, kind.to_string()))
        })
        .collect())
}

/// Reads a capture; `flags` are the CLI's reading flags (`--fps 60`, `--bvh-unit cm`, ...).
#[pyfunction]
fn read(py: Python<'_>, path: PathBuf, flags: Vec<String>) -> PyResult<Take> {
    let run = || -> anyhow::Result<mocapseg::Take> {
        let mut args = vec!["inspect".to_string(), path_arg(&path)];
        args.extend(flags.iter().cloned());
        let Command::Inspect(a) = parse(args)? else { unreachable!("parsed as inspect") };
        let mut take = load(&a.input, &path)?;
        // gait_events=True: the detected events join the Take's, and what the detection warns of its warnings
        let mut notes = Vec::new();
        a.gait.apply(&mut take, &path, false, &mut notes)?;
        take.warnings.extend(notes);
        Ok(take)
    };
    match py.detach(run) {
        Ok(take) => Ok(Take::new(take, path, flags)),
        Err(e) => Err(to_pyerr(py, &e)),
    }
}

/// As the CLI reads an input: reading options checked, then the file, then the options against its format.
fn load(input: &InputArgs, path: &Path) -> anyhow::Result<mocapseg::Take> {
    input.check()?;
    let take = input.load(path)?;
    input.check_format(path, take.source.format)?;
    Ok(take)
}

/// The input of `segment` and `convert`: a Take already read, or a path (with the reading flags).
enum Source<'a> {
    Read(&'a Take),
    Path(PathBuf),
}

impl Source<'_> {
    fn path(&self) -> PathBuf {
        match self {
            Source::Read(t) => t.path.clone(),
            Source::Path(p) => p.clone(),
        }
    }
}

fn source<'a>(src: &'a Bound<'_, PyAny>) -> PyResult<Source<'a>> {
    if let Ok(t) = src.cast::<Take>() {
        return Ok(Source::Read(t.get()));
    }
    match src.extract::<PathBuf>() {
        Ok(p) => Ok(Source::Path(p)),
        Err(_) => Err(PyTypeError::new_err(format!(
            "expected a mocapseg.Take or a path (str or os.PathLike), got {}",
            src.get_type().name()?
        ))),
    }
}

/// A read Take, or the file read with `input`'s flags; a Take with reading flags is a usage error.
fn take_of<'a>(
    src: &'a Source<'_>,
    input: &InputArgs,
    given: &[String],
) -> anyhow::Result<std::borrow::Cow<'a, mocapseg::Take>> {
    match src {
        Source::Read(t) => {
            if let Some(flag) = given.iter().find(|f| READ_FLAGS.contains(&f.as_str())) {
                return Err(cli::usage(format!(
                    "{flag} applies when reading: pass it to mocapseg.read(), or give segment/convert the path"
                )));
            }
            Ok(std::borrow::Cow::Borrowed(&t.take))
        }
        Source::Path(p) => Ok(std::borrow::Cow::Owned(load(input, p)?)),
    }
}

/// Warnings as the CLI prints them (after "mocapseg: warning: "), each naming the file by the path given.
fn analysis_warnings(path: &Path, a: &mocapseg::annotation::Annotation) -> Vec<String> {
    a.warnings.iter().map(|w| format!("{}: {}", path.display(), w.message)).collect()
}

/// Segments every body: returns the annotation document as JSON text (`segment --json`'s) and the
/// warnings, one line each. `flags` are the CLI's `segment` flags.
#[pyfunction]
fn segment(py: Python<'_>, src: &Bound<'_, PyAny>, flags: Vec<String>) -> PyResult<(String, Vec<String>)> {
    let src = source(src)?;
    let path = src.path();
    let run = || -> anyhow::Result<(String, Vec<String>)> {
        let mut args = vec!["segment".to_string(), path_arg(&path)];
        args.extend(flags.iter().cloned());
        let Command::Segment(a) = parse(args)? else { unreachable!("parsed as segment") };
        if matches!(src, Source::Path(_)) {
            a.read.check()?;
        }
        let options = a.analysis.options(true)?.ok_or_else(|| anyhow::anyhow!("no analysis asked"))?;
        let mut warnings = Vec::new();
        let annotation = if matches!(src, Source::Path(_)) && is_signal(&path) {
            if let Some(d) = a.key_error {
                return Err(cli::usage(format!(
                    "--key-error {d} applies to captures (skeletons and markers); {} is a signal",
                    path.display()
                )));
            }
            a.analysis.check_signal(&path)?;
            let signal = mocapseg::segment::signal_io::read_signal(&path)?;
            mocapseg::analysis::analyse_signal(&signal, a.analysis.rate.unwrap_or(1.0), &options)?.0
        } else {
            let mut take = take_of(&src, &a.read, &flags)?;
            a.analysis.check_format(&path, take.source.format)?;
            let gait = if a.gait.gait_events {
                a.gait.apply(take.to_mut(), &path, false, &mut warnings)?
            } else {
                None
            };
            warnings.extend(cli::path_warnings(&take, &path));
            let mut annotation = match mocapseg::analysis::analyse_take(&take, &options) {
                Ok((mut annotation, _)) => {
                    if let Some(d) = a.key_error {
                        // each body's keys as `segment --key-error` gives them
                        let keys = mocapseg::segment::keys::key_frames(&take, d)?;
                        mocapseg::analysis::annotate_keys(&take, &mut annotation, &keys);
                    }
                    warnings.extend(analysis_warnings(&path, &annotation));
                    annotation
                }
                Err(mocapseg::Error::NothingToSegment(why)) => {
                    let annotation = mocapseg::analysis::nothing_to_segment(&take, &options, &why)?;
                    warnings.push(why);
                    annotation
                }
                Err(e) => return Err(e.into()),
            };
            annotation.gait_events = gait.unwrap_or_default();
            annotation
        };
        Ok((serde_json::to_string(&annotation)?, warnings))
    };
    py.detach(run).map_err(|e| to_pyerr(py, &e))
}

/// Converts a capture to the format `dst`'s extension names (atomic write; the input is never
/// overwritten), annotated when an analysis is asked; returns the warnings. `flags` are `convert`'s.
#[pyfunction]
fn convert(
    py: Python<'_>,
    src: &Bound<'_, PyAny>,
    dst: PathBuf,
    flags: Vec<String>,
) -> PyResult<Vec<String>> {
    let src = source(src)?;
    let path = src.path();
    let run = || -> anyhow::Result<Vec<String>> {
        let mut args = vec!["convert".to_string(), path_arg(&path), "--output".to_string(), path_arg(&dst)];
        args.extend(flags.iter().cloned());
        let Command::Convert(a) = parse(args)? else { unreachable!("parsed as convert") };
        if matches!(src, Source::Path(_)) {
            a.read.check()?;
        }
        let analysis = a.analysis.options(false)?;
        cli::convert::check_key_error(a.key_error, &dst)?;
        mocapseg::write::check_not_input(&path, &dst)?;
        let mut take = take_of(&src, &a.read, &flags)?;
        a.analysis.check_format(&path, take.source.format)?;
        let mut write = mocapseg::write::WriteOptions::default();
        let mut notes = Vec::new();
        let gait =
            if a.gait.gait_events { a.gait.apply(take.to_mut(), &path, false, &mut notes)? } else { None };
        if let Some(analysis) = &analysis {
            match mocapseg::analysis::analyse_take(&take, analysis) {
                Ok((annotation, _)) => {
                    notes.extend(analysis_warnings(&path, &annotation));
                    write.annotation = Some(annotation);
                }
                Err(mocapseg::Error::NothingToSegment(why)) => {
                    notes.push(format!("{why}: written without annotation"))
                }
                Err(e) => return Err(e.into()),
            }
        }
        if let Some(events) = gait.filter(|e| !e.is_empty()) {
            write
                .annotation
                .get_or_insert_with(|| {
                    mocapseg::annotation::Annotation::without_analysis(take.frame_rate, take.frames)
                })
                .gait_events = events;
        }
        if let Some(d) = a.key_error {
            // sparse keys as `convert --key-error` chooses them for the output's format
            let format = mocapseg::write::OutputFormat::from_path(&dst)?;
            write.keys = Some(mocapseg::write::sparse_keys(&take, format, d)?);
        }
        mocapseg::write::write_any(&take, &dst, &write)?;
        let mut warnings = cli::path_warnings(&take, &path);
        warnings.extend(notes);
        Ok(warnings)
    };
    py.detach(run).map_err(|e| to_pyerr(py, &e))
}

fn is_signal(p: &Path) -> bool {
    matches!(
        p.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()).as_deref(),
        Some("csv" | "npy")
    )
}

/// The CLI's reading flags (`InputArgs`): they apply when a file is read.
const READ_FLAGS: &[&str] = &["--bvh-unit", "--asf", "--up", "--scale", "--fps", "--ignore-residual"];

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Take>()?;
    m.add_function(wrap_pyfunction!(read, m)?)?;
    m.add_function(wrap_pyfunction!(segment, m)?)?;
    m.add_function(wrap_pyfunction!(convert, m)?)?;
    m.add_function(wrap_pyfunction!(_options, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
