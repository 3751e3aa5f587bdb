//! The validated, typed scene, one file per section of the format (as the loader reads
//! them, `load/`): a key lives in one reader file and one type file. Every type holds the
//! format's defaults.

mod camera;
mod controller;
mod expect;
mod objects;
mod perception;
mod record;
mod robot;
mod scene;
mod ssm;

pub use camera::*;
pub use controller::*;
pub use expect::*;
pub use objects::*;
pub use perception::*;
pub use record::*;
pub use robot::*;
pub use scene::*;
pub use ssm::*;
