//! The Take: one resolved model of a capture, the contract between readers and everything after them.
//!
//! A reader guarantees, so that no later stage ever handles a format quirk again:
//! - lengths in **metres**, axes **right-handed, +Y up** (the source's unit and up axis are kept in
//!   [`Source`], so a writer can give them back);
//! - an explicit [`Take::frame_rate`] (frames per second) and [`Take::frames`] count; frame `f` of the take
//!   is at time `f / frame_rate` seconds; the source's own number for frame 0 is [`Take::first_frame`]
//!   (C3D's header first frame, 1-based as written; 1 for BVH);
//! - a [`Skeleton`] whose joints are in topological order (a parent before its children), with rest
//!   offsets and, per frame, each joint's local translation and local rotation as a unit quaternion;
//! - [`Markers`] with labels, per-frame positions and a validity mask: a gap is a gap (`valid == false`,
//!   position left as NaN), never a zero;
//! - [`Event`]s with label, context and time in the source's clock (seconds, C3D convention);
//! - [`Analog`] channels decoded to physical units.
//!
//! What it does not do: no segmentation, no file format. Readers fill it (`crate::read`), writers consume it
//! (`crate::write`); nothing here knows of either.

use nalgebra::{Point3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// One capture, resolved. See the module docs for what every field guarantees.
#[derive(Debug, Clone, PartialEq)]
pub struct Take {
    /// Frames per second of the skeleton/marker data.
    pub frame_rate: f64,
    /// Number of frames.
    pub frames: usize,
    /// The source's own number for frame 0 (C3D header `first frame`, usually 1; BVH: 1).
    pub first_frame: i64,
    /// Skeletal animation (BVH, ASF/AMC, glTF, FBX, C3D ROTATION), if any.
    pub skeleton: Option<Skeleton>,
    /// Marker trajectories (C3D, TRC), if any.
    pub markers: Option<Markers>,
    /// Events (C3D `EVENT` group and header event table).
    pub events: Vec<Event>,
    /// Analog channels (C3D), if any.
    pub analog: Option<Analog>,
    /// Where the take came from, and what a writer needs to give it back as it was.
    pub source: Source,
    /// The C3D parameter section as read (groups in file order), kept so a C3D writer can give back what
    /// the Take does not model. Empty for other formats.
    pub parameters: Vec<ParameterGroup>,
    /// Non-fatal problems the reader found (a disagreement between header and parameters, a corrupt
    /// parameter it skipped, ...). The command line prints them on stderr; the library never does.
    pub warnings: Vec<String>,
}

impl Take {
    /// Duration in seconds from frame 0 to the last frame.
    pub fn duration(&self) -> f64 {
        if self.frames == 0 || self.frame_rate <= 0.0 {
            0.0
        } else {
            (self.frames - 1) as f64 / self.frame_rate
        }
    }
}

/// The format a take was read from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    Bvh,
    C3d,
    /// Motion Analysis / OpenSim marker trajectories.
    Trc,
    /// Acclaim ASF skeleton and AMC motion (CMU, HDM05).
    Acclaim,
    /// glTF 2.0 (`.glb`, `.gltf`): one animation of a skinned skeleton.
    Gltf,
    /// Autodesk FBX (binary or ASCII), read through ufbx: one animation stack of a skeleton.
    Fbx,
}

impl Format {
    /// The format's name as messages and `inspect` print it (`BVH`, `ASF/AMC`, `glTF`).
    pub fn name(self) -> &'static str {
        match self {
            Format::Bvh => "BVH",
            Format::C3d => "C3D",
            Format::Trc => "TRC",
            Format::Acclaim => "ASF/AMC",
            Format::Gltf => "glTF",
            Format::Fbx => "FBX",
        }
    }
}

/// The axis that points up in the source.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
pub enum UpAxis {
    #[serde(rename = "y")]
    Y,
    #[serde(rename = "z")]
    Z,
}

impl UpAxis {
    /// Converts a vector from this up-axis convention to the Take's (+Y up, right-handed).
    /// Z-up right-handed (x, y, z) becomes (x, z, -y): a rotation of -90° about X.
    pub fn to_y_up(self, v: [f64; 3]) -> [f64; 3] {
        match self {
            UpAxis::Y => v,
            UpAxis::Z => [v[0], v[2], -v[1]],
        }
    }

    /// The inverse of [`UpAxis::to_y_up`].
    pub fn from_y_up(self, v: [f64; 3]) -> [f64; 3] {
        match self {
            UpAxis::Y => v,
            UpAxis::Z => [v[0], -v[2], v[1]],
        }
    }
}

/// Where a take came from: everything a writer needs to give the source back as it was.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Source {
    pub format: Format,
    /// The source file's name (no directories), for messages and metadata.
    pub file_name: String,
    /// The source's length unit as written ("mm", "m", "cm", "in").
    pub unit: String,
    /// Metres per source unit (mm: 0.001).
    pub metres_per_unit: f64,
    /// How the unit was decided: "file" (stated by the file), "option" (the user said), "guess" (from the
    /// skeleton's size or the data's range), "default".
    pub unit_origin: String,
    pub up_axis: UpAxis,
    /// The source's frame rate (before any resampling).
    pub frame_rate: f64,
    /// The source's first frame number.
    pub first_frame: i64,
    /// C3D processor type ("intel", "dec", "mips"), if C3D.
    pub processor: Option<String>,
    /// Software that wrote the file, if it says (C3D `MANUFACTURER`).
    pub software: Option<String>,
    /// C3D storage: "int" or "float", with the POINT:SCALE as written.
    pub storage: Option<String>,
    pub point_scale: Option<f64>,
}

/// A skeleton and its animation. Joints are in topological order: `joints[i].parent < Some(i)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Skeleton {
    pub joints: Vec<Joint>,
    /// Local translation of every joint at every frame, metres, row-major `[frame * joints.len() + joint]`.
    /// For a joint without position channels this is its rest offset at every frame.
    pub translations: Vec<Vector3<f64>>,
    /// Local rotation of every joint at every frame, unit quaternions, same layout as `translations`.
    pub rotations: Vec<UnitQuaternion<f64>>,
}

/// One joint of a [`Skeleton`].
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    pub name: String,
    pub parent: Option<usize>,
    /// Rest offset from the parent, metres, +Y up.
    pub offset: Vector3<f64>,
    /// The source's channels, in file order (BVH), so a BVH writer can give back the same layout.
    pub channels: Vec<Channel>,
    /// End sites hanging off this joint (offsets in metres, in the joint's frame), with their names:
    /// "End Site" blocks are named `<joint>_end` unless the file names them (`End <name>`).
    pub end_sites: Vec<EndSite>,
}

/// An end site: a leaf point with an offset and no channels.
#[derive(Debug, Clone, PartialEq)]
pub struct EndSite {
    pub name: String,
    pub offset: Vector3<f64>,
    /// True when the file wrote it as `End <name>` rather than `End Site`.
    pub named: bool,
}

/// A BVH channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Channel {
    Xposition,
    Yposition,
    Zposition,
    Xrotation,
    Yrotation,
    Zrotation,
}

impl Skeleton {
    /// Index of `(frame, joint)` in `translations` / `rotations`.
    #[inline]
    pub fn index(&self, frame: usize, joint: usize) -> usize {
        frame * self.joints.len() + joint
    }

    /// World transforms (rotation, position) of every joint at one frame, by forward kinematics.
    pub fn world_at(&self, frame: usize) -> Vec<(UnitQuaternion<f64>, Point3<f64>)> {
        let mut out: Vec<(UnitQuaternion<f64>, Point3<f64>)> = Vec::with_capacity(self.joints.len());
        for (j, joint) in self.joints.iter().enumerate() {
            let i = self.index(frame, j);
            let (lr, lt) = (self.rotations[i], self.translations[i]);
            let w = match joint.parent {
                None => (lr, Point3::from(lt)),
                Some(p) => {
                    let (pr, pp) = out[p];
                    (pr * lr, pp + pr * lt)
                }
            };
            out.push(w);
        }
        out
    }

    /// World positions of every joint at one frame, metres.
    pub fn world_positions(&self, frame: usize) -> Vec<Point3<f64>> {
        self.world_at(frame).into_iter().map(|(_, p)| p).collect()
    }
}

/// Marker trajectories.
#[derive(Debug, Clone, PartialEq)]
pub struct Markers {
    pub labels: Vec<String>,
    /// `POINT:DESCRIPTIONS`, empty strings where absent.
    pub descriptions: Vec<String>,
    /// Every marker at every frame, row-major `[frame * labels.len() + marker]`.
    pub samples: Samples,
}

/// The samples of a [`Markers`]: decoded, or as a C3D's integer storage holds them.
///
/// Both read the same through [`Markers::position`], [`Markers::residual`] and [`Markers::camera_mask`];
/// [`Markers::float_mut`] decodes the compact form once, for a stage that changes samples.
#[derive(Debug, Clone)]
pub struct Samples {
    /// Empty while `int` holds the samples.
    float: FloatSamples,
    int: Option<IntSamples>,
}

impl Samples {
    pub fn float(float: FloatSamples) -> Samples {
        Samples { float, int: None }
    }

    pub fn int(int: IntSamples) -> Samples {
        Samples { float: FloatSamples::default(), int: Some(int) }
    }

    /// Whether the samples are held compact (a C3D's integer storage).
    pub fn is_compact(&self) -> bool {
        self.int.is_some()
    }
}

/// Decoded samples, 17 bytes each.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FloatSamples {
    /// Metres, +Y up; NaN where the marker is missing. f32 keeps a 100 MB file's take within the file's size.
    pub positions: Vec<[f32; 3]>,
    /// Residual as stored in the source (source unit, after scale), negative where invalid.
    pub residuals: Vec<f32>,
    /// Camera mask byte (C3D), 0 where absent.
    pub camera_masks: Vec<u8>,
}

/// A C3D's integer-storage samples as the file holds them, 8 bytes each where [`FloatSamples`] takes 17:
/// three coordinates and the residual word (camera mask in the high byte, residual / scale in the low one,
/// negative for a gap). A sample decodes with exactly the arithmetic of a float-storage one: the
/// coordinate times `|POINT:SCALE|` rounded to f32, then times the unit's metres, turned +Y up, rounded to f32.
#[derive(Debug, Clone)]
pub struct IntSamples {
    words: Vec<[i16; 4]>,
    scale: f64,
    metres_per_unit: f64,
    up_axis: UpAxis,
}

impl IntSamples {
    /// `words` as read; `scale` is `|POINT:SCALE|`, `metres_per_unit` the unit's, `up_axis` the source's.
    /// A sample whose coordinates the scale takes past f32 must already be flagged (its fourth word
    /// negative), as the C3D reader does: it is a gap, as in float storage.
    pub fn new(words: Vec<[i16; 4]>, scale: f64, metres_per_unit: f64, up_axis: UpAxis) -> IntSamples {
        IntSamples { words, scale, metres_per_unit, up_axis }
    }

    /// One coordinate in the source's unit and axes, as a float file would hold it.
    #[inline]
    pub fn source(&self, i: usize) -> [f32; 3] {
        IntSamples::scaled(&self.words[i], self.scale)
    }

    /// A sample's three coordinate words times `scale`, rounded to f32: the one arithmetic that the reader's
    /// counts and unit guess and the decoding here share.
    #[inline]
    pub fn scaled(w: &[i16; 4], scale: f64) -> [f32; 3] {
        [(w[0] as f64 * scale) as f32, (w[1] as f64 * scale) as f32, (w[2] as f64 * scale) as f32]
    }

    #[inline]
    fn position(&self, i: usize) -> [f32; 3] {
        if self.words[i][3] < 0 {
            return [f32::NAN; 3];
        }
        let s = self.source(i);
        let m = self.metres_per_unit;
        let v = self.up_axis.to_y_up([s[0] as f64 * m, s[1] as f64 * m, s[2] as f64 * m]);
        [v[0] as f32, v[1] as f32, v[2] as f32]
    }

    #[inline]
    fn residual(&self, i: usize) -> f32 {
        let w = self.words[i][3];
        if w < 0 { -1.0 } else { ((w & 0xff) as f64 * self.scale) as f32 }
    }

    #[inline]
    fn camera_mask(&self, i: usize) -> u8 {
        let w = self.words[i][3];
        if w < 0 { 0 } else { (w >> 8) as u8 }
    }

    fn decoded(&self) -> FloatSamples {
        let n = self.words.len();
        FloatSamples {
            positions: (0..n).map(|i| self.position(i)).collect(),
            residuals: (0..n).map(|i| self.residual(i)).collect(),
            camera_masks: (0..n).map(|i| self.camera_mask(i)).collect(),
        }
    }
}

impl Markers {
    /// Markers from decoded samples.
    pub fn new(
        labels: Vec<String>,
        descriptions: Vec<String>,
        positions: Vec<[f32; 3]>,
        residuals: Vec<f32>,
        camera_masks: Vec<u8>,
    ) -> Markers {
        Markers {
            labels,
            descriptions,
            samples: Samples::float(FloatSamples { positions, residuals, camera_masks }),
        }
    }

    /// Number of markers.
    pub fn count(&self) -> usize {
        self.labels.len()
    }

    /// Index of `(frame, marker)` in the per-sample arrays.
    #[inline]
    pub fn index(&self, frame: usize, marker: usize) -> usize {
        frame * self.labels.len() + marker
    }

    /// Number of samples held (frames × markers in a well-formed take).
    pub fn sample_count(&self) -> usize {
        match &self.samples.int {
            None => self.samples.float.positions.len(),
            Some(s) => s.words.len(),
        }
    }

    /// Position of sample `i`, metres, +Y up; NaN where missing. Panics past [`Markers::sample_count`].
    #[inline]
    pub fn position(&self, i: usize) -> [f32; 3] {
        match &self.samples.int {
            None => self.samples.float.positions[i],
            Some(s) => s.position(i),
        }
    }

    /// [`Markers::position`], or `None` past the samples held.
    #[inline]
    pub fn get_position(&self, i: usize) -> Option<[f32; 3]> {
        (i < self.sample_count()).then(|| self.position(i))
    }

    /// Residual of sample `i` (source unit), negative where invalid. Panics past [`Markers::sample_count`].
    #[inline]
    pub fn residual(&self, i: usize) -> f32 {
        match &self.samples.int {
            None => self.samples.float.residuals[i],
            Some(s) => s.residual(i),
        }
    }

    /// [`Markers::residual`], or `None` past the samples held.
    #[inline]
    pub fn get_residual(&self, i: usize) -> Option<f32> {
        match &self.samples.int {
            None => self.samples.float.residuals.get(i).copied(),
            Some(s) => (i < s.words.len()).then(|| s.residual(i)),
        }
    }

    /// Camera mask byte of sample `i`, 0 where absent. Panics past [`Markers::sample_count`].
    #[inline]
    pub fn camera_mask(&self, i: usize) -> u8 {
        match &self.samples.int {
            None => self.samples.float.camera_masks[i],
            Some(s) => s.camera_mask(i),
        }
    }

    /// Every sample's position, in order.
    pub fn positions(&self) -> impl Iterator<Item = [f32; 3]> + '_ {
        (0..self.sample_count()).map(|i| self.position(i))
    }

    /// Every sample's residual, in order.
    pub fn residuals(&self) -> impl Iterator<Item = f32> + '_ {
        (0..self.sample_count()).map(|i| self.residual(i))
    }

    /// Whether the arrays agree in length (a reader's or a hand-built take's mistake otherwise), and how
    /// long each is: `(positions, residuals, camera masks)`.
    pub fn lengths(&self) -> (usize, usize, usize) {
        let f = &self.samples.float;
        match &self.samples.int {
            None => (f.positions.len(), f.residuals.len(), f.camera_masks.len()),
            Some(s) => (s.words.len(), s.words.len(), s.words.len()),
        }
    }

    /// The samples decoded (a copy only of compact ones).
    pub fn float(&self) -> std::borrow::Cow<'_, FloatSamples> {
        match &self.samples.int {
            None => std::borrow::Cow::Borrowed(&self.samples.float),
            Some(s) => std::borrow::Cow::Owned(s.decoded()),
        }
    }

    /// The samples decoded, for a stage that changes them: compact samples are decoded here, once.
    pub fn float_mut(&mut self) -> &mut FloatSamples {
        if let Some(s) = self.samples.int.take() {
            self.samples.float = s.decoded();
        }
        &mut self.samples.float
    }

    /// Whether the marker was seen at that frame.
    #[inline]
    pub fn valid(&self, frame: usize, marker: usize) -> bool {
        self.residual(self.index(frame, marker)) >= 0.0
    }
}

/// Samples are equal when they read the same, whichever form holds them.
impl PartialEq for Samples {
    fn eq(&self, other: &Samples) -> bool {
        match (&self.int, &other.int) {
            (None, None) => self.float == other.float,
            (Some(a), Some(b)) => {
                a.words == b.words
                    && a.scale == b.scale
                    && a.metres_per_unit == b.metres_per_unit
                    && a.up_axis == b.up_axis
            }
            (Some(a), None) => a.decoded() == other.float,
            (None, Some(b)) => self.float == b.decoded(),
        }
    }
}

/// A labelled instant: a C3D event.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Event {
    pub label: String,
    /// "Left", "Right", "General", ... (`EVENT:CONTEXTS`), empty where absent.
    pub context: String,
    /// Seconds, in the source's clock: C3D event times count from the capture's start, so frame `f` of
    /// the take is at `(f + first_frame - 1) / rate` on that clock.
    pub time: f64,
    /// `EVENT:DESCRIPTIONS` or empty.
    pub description: String,
    /// Where it came from: "parameters" (EVENT group) or "header" (header event table).
    pub origin: String,
}

/// Analog channels, decoded: `(raw - offset) * gain_scale * scale`, as the C3D spec says.
#[derive(Debug, Clone, PartialEq)]
pub struct Analog {
    pub rate: f64,
    pub labels: Vec<String>,
    pub units: Vec<String>,
    /// Per channel: SCALE (per channel), GEN_SCALE (all), OFFSET, so a writer can re-encode.
    pub scales: Vec<f64>,
    pub gen_scale: f64,
    pub offsets: Vec<f64>,
    /// Samples, row-major `[sample * labels.len() + channel]`, in physical units.
    pub data: Vec<f32>,
}

/// One C3D parameter group, as written.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterGroup {
    pub name: String,
    pub description: String,
    pub parameters: Vec<Parameter>,
}

/// One C3D parameter, as written: its type, dimensions and raw values.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    pub name: String,
    pub description: String,
    /// Dimensions, first varying fastest (as stored); empty for a scalar.
    pub dimensions: Vec<usize>,
    pub value: ParameterValue,
    /// The "locked" flag (negative name length in the file).
    pub locked: bool,
}

/// The values of a C3D parameter, flattened in storage order.
#[derive(Debug, Clone, PartialEq)]
pub enum ParameterValue {
    Char(Vec<u8>),
    Byte(Vec<u8>),
    Int16(Vec<i16>),
    Float(Vec<f32>),
}
