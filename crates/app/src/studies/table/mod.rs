//! The table every study writes and reads (docs/benchmarks.md, "Sweeps"): one [`Row`] per
//! (draw, method) run, its figure columns listed once (`columns.rs`), written to Parquet
//! and read back (`parquet.rs`), and a sweep folder's parts gathered by family
//! (`folder.rs`).
//!
//! Columns: `run`, `method`, `seed`, the draw's parameters (quantities by key, approaches'
//! quantities by `<person>.<quantity>`), then the figures. The family file and name are the
//! table's metadata, so that a report can rebuild any row's scene.

mod columns;
mod folder;
mod parquet;
mod row;

pub use folder::{FamilyRows, next_part, parts, read_sweep, write_part};
pub use parquet::{
    FAMILY_FILE, FAMILY_HASH, FAMILY_NAME, Rows, batch, parameter_names, read_batches, rows_of,
    write_table,
};
pub use row::{Row, distance_to_people, number, parameters};
