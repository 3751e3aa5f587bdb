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
    /// Continue the search the folder holds (else a folder that holds one is refused).
    pub resume: bool,
}

impl FalsifyRequest {
    /// What defines the search, for its folder's manifest: what a resumed search must share.
    pub fn settings(&self) -> serde_json::Map<String, serde_json::Value> {
        let mut settings = serde_json::Map::new();
        settings.insert("method".into(), self.method.clone().into());
        settings.insert("sampler".into(), self.sampler.as_str().into());
        let baseline = self.baseline.map_or("none", |b| b.as_str());
        settings.insert("baseline".into(), baseline.into());
        settings.insert("budget".into(), self.budget.into());
        settings.insert("batch".into(), self.batch.into());
        settings.insert("seed".into(), self.seed.into());
        settings
    }
}

/// What a search found: per sampler one line, and where the report went.
#[derive(Debug, Clone, PartialEq)]
pub struct FalsifyDone {
    pub summary: Vec<String>,
    pub report: PathBuf,
    /// A signal stopped the search before its budget was spent (`--resume` continues it).
    pub stopped: bool,
}
