//! Why a run did not happen or ended early.

/// Why a run did not happen or stopped before its end.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The scene cannot be run as it is (the message names the section).
    #[error("{0}")]
    Invalid(String),
    #[error("tick {tick}: {message}")]
    Failed { tick: u64, message: String },
}
