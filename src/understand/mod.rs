//! Understanding (seed: "Understanding Motion Capture Data"): motion primitives and episodes.
//!
//! - [`primitives`]: a segment's parameter vector → a symbol (uniform quantization with a step per
//!   dimension, or a k-means codebook), a readable label per symbol, and the whole-body sequence.
//! - [`episodes`](mod@episodes): Voting Experts (Cohen & Adams, IDA 2001) and its bidirectional / bootstrapped variants,
//!   cutting a symbol sequence into recurring episodes.
//! - [`strokes`]: the default quantization: a body's segments as strokes along its main axis, so that a
//!   repeated movement gets the same primitive string.
//! - [`cycles`]: whole-body episodes as cycles of each activity's leading body, ids shared by repeats.
//! - [`activities`]: the level above episodes: stretches of the take where the same movements recur,
//!   cut where behaviour changes (an exact penalised partition of per-window segment statistics), with
//!   recurring activities sharing an id.
//! - [`body_primitives`]: a body's segments as primitive vectors and symbols (strokes, words, classes).
//! - [`whole_body`]: the levels above a body: activities, each body's and the whole body's episodes, and
//!   their labels.
//! - [`contacts`]: where a body rests on the floor (a foot's stance), from its points' speed and height.
//! - [`vocabulary`]: the words of every label (primitives, episodes, whole-body intervals), at most 64
//!   characters each.
//! - [`text`]: the same code on text, where the spaces are the truth: how its accuracy is measured
//!   (boundary precision, recall, F).
//!
//! What it leaves to others: the segmentation that produces the parameter vectors (`segment`), file
//! formats (`read`, `write`), and the command line.

pub mod activities;
pub mod body_primitives;
pub mod contacts;
pub mod cycles;
pub mod episodes;
pub mod primitives;
pub mod strokes;
pub mod text;
pub mod vocabulary;
pub mod whole_body;

pub use episodes::{Episode, Mode, VotingExperts, episodes};
pub use primitives::Primitive;
