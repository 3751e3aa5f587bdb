//! What a search is asked to do, and what it reports.

use std::path::PathBuf;

use workcell_study::Sampler;

/// A search to run.
#[derive(Debug, Clone)]
pub struct FalsifyRequest {
    /// The method to break, by name.
    pub method: String,
    /// Runs each sampler may make.
    pub budget: u64,
    pub sampler: Sampler,
    /// The search compared with, on the same budget and seed (none: no baseline).
    pub baseline: Option<Sampler>,
    /// Points per batch (a cross-entropy generation).
    pub batch: u64,
    /// The search's seed (the points; every run keeps draw 0's scene seed).
    pub seed: u64,
    /// Runs at a time (`None`: the machine's cores).
    pub jobs: Option<u64>,
    /// The output folder (`None`: `out/falsify/<family>_<method>`).
    pub out: Option<PathBuf>,
    /// Counterexamples written as scene files.
    pub best: usize,
}

/// What a search found: per sampler one line, and where the report went.
#[derive(Debug, Clone, PartialEq)]
pub struct FalsifyDone {
    pub summary: Vec<String>,
    pub report: PathBuf,
}
