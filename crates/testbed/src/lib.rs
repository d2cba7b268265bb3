#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod acm;
pub mod bed;
pub mod census;
pub mod exec;
pub mod figures;
pub mod geometry;
pub mod job;
pub mod mbm;
pub mod reach;
pub mod record;
pub mod strip_reference;
pub mod trial;
pub mod world;

pub use bed::{Arm, Testbed};
pub use geometry::{StripAdapter, TestbedGeometry};
pub use world::SceneWorld;

use std::path::PathBuf;

/// The workspace root (two levels above this crate's folder), where `assets/` lies.
pub fn repo_root() -> PathBuf {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    manifest
        .parent()
        .and_then(|p| p.parent())
        .map(PathBuf::from)
        .unwrap_or(manifest)
}

/// Progress of a long job (labelling, trials), reported from worker threads: a
/// command line shows it as a progress bar, a program may ignore it ([`NoProgress`]).
pub trait Progress: Sync {
    /// A job of `total` units called `what` starts.
    fn start(&self, what: &str, total: u64);
    /// `n` more units are done.
    fn inc(&self, n: u64);
    /// The job is over.
    fn finish(&self);
}

/// Progress that goes nowhere.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn start(&self, _what: &str, _total: u64) {}
    fn inc(&self, _n: u64) {}
    fn finish(&self) {}
}
