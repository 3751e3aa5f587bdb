//! workcell: a simulator for collaborative-robot safety.
//!
//! This umbrella crate re-exports the workspace crates so that scenario tests in `tests/`
//! and downstream users can depend on one package.

pub use workcell_control as control;
pub use workcell_model as model;
pub use workcell_perception as perception;
pub use workcell_run as run;
pub use workcell_safety as safety;
pub use workcell_scene as scene;
pub use workcell_sensor as sensor;
pub use workcell_sim as sim;
pub use workcell_study as study;
