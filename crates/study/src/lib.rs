//! workcell-study: scenario families for randomized safety benchmarks.
//!
//! A family (a TOML file, documented in `docs/benchmarks.md`) names a base scene, the
//! quantities that vary from run to run and the methods compared on every draw. Everything
//! here is pure: [`load_family`] reads and validates a family, [`Family::draw`] turns a run
//! index into the drawn values (the same for the same family seed and index, whatever else
//! the family varies), and [`Family::scene`] builds the scene of one draw under one method.
//! Running the scenes is the app's business.

mod approach;
mod cell;
mod draw;
mod family;
mod search;
mod values;

pub use approach::{
    Approach, ApproachDraw, ArrivalReach, ArrivalReachDraw, HandReach, HandReachDraw,
    ObjectApproach, ObjectApproachDraw, WalkIn, WalkInDraw,
};
pub use cell::Target;
pub use family::{Distribution, Family, Method, Quantity, Robustness, load_family, parse_family};
pub use search::{Dimension, DimensionKind, Point, Sampler, Search, SearchSettings, Space};
pub use values::{Draw, Drawn, Value};
