//! mocapseg: motion capture in (C3D, BVH), optimal segmentation by physical models, motion primitives and
//! episodes, annotated animation out (glTF 2.0 / GLB, USD, BVH, C3D).
//!
//! The pipeline's arrows run one way, a module each (see `DESIGN.md`):
//! `read` (files → [`Take`]) → `bodies` (Take → rigid bodies) → `fill` (gaps filled from the bodies, with
//! `--fill-gaps`) → `segment` (costs and solvers) →
//! `understand` (primitives, episodes, activities) → `annotation` → `write` (Take + annotation → files);
//! across takes, `library` (per-take summaries → one vocabulary of motions), with `humanoid` naming every
//! take's bodies as the parts of one canonical humanoid.
//! Readers know nothing of segmentation; solvers nothing of formats; writers nothing of how a segment was
//! found.
//!
//! No `unsafe` anywhere but the audited calls of the AVX2 and AVX-512F builds of two inner loops (the
//! newton cost's column in `segment::newton`, the K-link min-plus scan in `segment::solve`), each made
//! after the CPU was found to have that feature.
#![deny(unsafe_code)]

pub mod analysis;
pub mod annotation;
pub mod bodies;
pub mod error;
pub mod fill;
pub mod gait;
pub mod humanoid;
pub mod inspect;
pub mod library;
pub mod read;
pub mod segment;
pub mod take;
pub mod transform;
pub mod understand;
pub mod write;

pub use error::{Error, Place, Result};
pub use take::Take;
