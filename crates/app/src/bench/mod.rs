//! Speed measurements: what sets the simulator's pace on this machine (`workcell bench`:
//! the camera frame, the physics step, whole runs, several cameras) and one camera frame of
//! a scene against the engine's own ray cast (`workcell bench-sensor`), printed as they are
//! measured (README, "Benchmarks").

mod machine;
mod sensor;
mod timing;

pub use machine::{BenchRequest, bench};
pub use sensor::{SensorBenchRequest, bench_sensor};
