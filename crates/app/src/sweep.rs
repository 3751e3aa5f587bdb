//! Sweeps of a scenario family (docs/benchmarks.md, "Sweeps"): which (draw, method) rows a
//! shard owns, one row's figures from its run, and the rows as Parquet parts that a killed
//! sweep resumes from.
//!
//! A shard's rows are written as numbered part files, each complete when it appears (it is
//! written beside and renamed into place), so a sweep stopped at any moment leaves whole
//! rows only, and `--resume` skips the rows its parts hold.

use std::collections::BTreeSet;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::{
    ArrayRef, BooleanArray, Float64Array, Int64Array, RecordBatch, StringArray, UInt64Array,
};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use workcell_scene::Scene;
use workcell_study::{Draw, Family, Value};

use crate::metrics::Metrics;

/// Shard `index` of `count`: the runs whose index leaves `index` when divided by `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

impl Shard {
    /// The whole sweep.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// `i/n` with 0 <= i < n.
    pub fn parse(text: &str) -> Result<Shard, String> {
        let (index, count) = text
            .split_once('/')
            .ok_or_else(|| format!("--shard {text}: expected i/n, e.g. 0/4"))?;
        let number = |part: &str, what: &str| {
            part.trim()
                .parse::<u64>()
                .map_err(|_| format!("--shard {text}: {what} `{part}` is not a whole number"))
        };
        Shard::new(number(index, "the shard")?, number(count, "the count")?)
            .map_err(|why| format!("--shard {text}: {why}"))
    }

    fn new(index: u64, count: u64) -> Result<Shard, String> {
        if count == 0 || index >= count {
            return Err(format!(
                "a shard is i/n with 0 <= i < n (got {index}/{count})"
            ));
        }
        Ok(Shard { index, count })
    }

    /// The shard a cluster scheduler gives this process, if any: a Slurm job array
    /// (`SLURM_ARRAY_TASK_ID`, counted from `SLURM_ARRAY_TASK_MIN`, of
    /// `SLURM_ARRAY_TASK_COUNT`) or a Kubernetes Indexed Job (`JOB_COMPLETION_INDEX`, of
    /// `count`, or of `WORKCELL_SHARDS` when `count` is not given).
    pub fn from_environment(
        variable: impl Fn(&str) -> Option<String>,
        count: Option<u64>,
    ) -> Result<Option<Shard>, String> {
        let number = |name: &str| -> Result<Option<u64>, String> {
            variable(name)
                .map(|v| {
                    v.trim()
                        .parse::<u64>()
                        .map_err(|_| format!("{name}={v} is not a whole number"))
                })
                .transpose()
        };
        if let Some(task) = number("SLURM_ARRAY_TASK_ID")? {
            let first = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let tasks = match count {
                Some(count) => count,
                None => number("SLURM_ARRAY_TASK_COUNT")?
                    .ok_or("SLURM_ARRAY_TASK_ID is set but not SLURM_ARRAY_TASK_COUNT")?,
            };
            let index = task
                .checked_sub(first)
                .ok_or("SLURM_ARRAY_TASK_ID is below SLURM_ARRAY_TASK_MIN")?;
            return Shard::new(index, tasks).map(Some);
        }
        if let Some(index) = number("JOB_COMPLETION_INDEX")? {
            let tasks = match count {
                Some(count) => count,
                None => number("WORKCELL_SHARDS")?.ok_or(
                    "JOB_COMPLETION_INDEX is set: give the job's completions with --shard-count \
                     or WORKCELL_SHARDS",
                )?,
            };
            return Shard::new(index, tasks).map(Some);
        }
        Ok(None)
    }

    /// Whether run `run` belongs to this shard.
    pub fn owns(&self, run: u64) -> bool {
        run % self.count == self.index
    }

    /// The file-name stem of this shard's parts.
    pub fn stem(&self, family: &str) -> String {
        format!("{family}.shard-{}-of-{}", self.index, self.count)
    }
}

/// The figures of one (draw, method) run: what a sweep's table holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub run: u64,
    pub method: String,
    pub seed: u64,
    /// The draw's values by name (quantities by key, approaches' quantities by
    /// `<person>.<quantity>`).
    pub parameters: Vec<(String, Value)>,
    /// Why the run did not happen (a scene the draw makes that does not load, a run that
    /// failed), else `None`.
    pub error: Option<String>,
    pub completed: bool,
    /// Every `[[expect]]` of the scene passed.
    pub passed: bool,
    pub sim_time_s: f64,
    pub wall_time_s: f64,
    pub real_time_factor: f64,
    pub min_distance_m: Option<f64>,
    pub min_distance_time_s: Option<f64>,
    /// The smallest robot–person distance (m; `None` without people): unlike
    /// `min_distance_m`, not held down by a fixture next to the robot (its pedestal).
    pub min_person_distance_m: Option<f64>,
    pub contacts: u64,
    pub first_contact_s: Option<f64>,
    /// Contacts with people over their body region's PFL limits.
    pub pfl_failures: u64,
    /// Contacts with people the robot moved into (PFL's `person_initiated` false).
    pub robot_contacts: u64,
    pub ssm_violation_s: Option<f64>,
    pub ssm_min_margin_m: Option<f64>,
    pub ssm_stops: Option<u64>,
    pub safe_stop_s: f64,
    pub max_torque_ratio: f64,
}

/// The draw's parameters as table columns.
pub fn parameters(draw: &Draw) -> Vec<(String, Value)> {
    let mut out: Vec<(String, Value)> = draw
        .values
        .iter()
        .map(|d| (d.key.clone(), d.value.clone()))
        .collect();
    for approach in &draw.approaches {
        out.extend(
            approach
                .parameters()
                .into_iter()
                .map(|(name, x)| (name, Value::Number(x))),
        );
    }
    out
}

impl Row {
    /// The row of a run of `scene` that ended with `metrics`.
    pub fn of_run(draw: &Draw, method: &str, scene: &Scene, metrics: &Metrics) -> Row {
        let ssm = metrics.ssm.as_ref();
        Row {
            run: draw.run,
            method: method.to_string(),
            seed: draw.seed,
            parameters: parameters(draw),
            error: None,
            completed: metrics.completed,
            passed: metrics.passed(),
            sim_time_s: metrics.sim_time_s,
            wall_time_s: metrics.wall_time_s,
            real_time_factor: metrics.real_time_factor,
            min_distance_m: metrics.min_distance_overall_m,
            min_distance_time_s: metrics.min_distance_time_s,
            min_person_distance_m: crate::falsify::distance_to_people(scene, metrics),
            contacts: metrics.contacts.len() as u64,
            first_contact_s: metrics.contacts.iter().map(|c| c.time_s).reduce(f64::min),
            pfl_failures: metrics.pfl.iter().filter(|e| !e.passed).count() as u64,
            robot_contacts: metrics.pfl.iter().filter(|e| !e.person_initiated).count() as u64,
            ssm_violation_s: ssm.map(|s| s.violation_s),
            ssm_min_margin_m: ssm.and_then(|s| s.min_margin_m),
            ssm_stops: ssm.map(|s| s.stops),
            safe_stop_s: metrics.safe_stop_s,
            max_torque_ratio: metrics.max_torque_ratio,
        }
    }

    /// The row of a run that could not be made or failed, with why.
    pub fn of_error(draw: &Draw, method: &str, error: String) -> Row {
        Row {
            run: draw.run,
            method: method.to_string(),
            seed: draw.seed,
            parameters: parameters(draw),
            error: Some(error),
            completed: false,
            passed: false,
            sim_time_s: 0.0,
            wall_time_s: 0.0,
            real_time_factor: 0.0,
            min_distance_m: None,
            min_distance_time_s: None,
            min_person_distance_m: None,
            contacts: 0,
            first_contact_s: None,
            pfl_failures: 0,
            robot_contacts: 0,
            ssm_violation_s: None,
            ssm_min_margin_m: None,
            ssm_stops: None,
            safe_stop_s: 0.0,
            max_torque_ratio: 0.0,
        }
    }

    /// Whether the run broke the cell's safety: it errored, touched something or failed
    /// an `[[expect]]`.
    pub fn failed(&self) -> bool {
        self.error.is_some() || self.contacts > 0 || !self.passed
    }
}

/// The table's metadata keys: the family file (absolute) and the family's name.
pub const FAMILY_FILE: &str = "workcell.family_file";
pub const FAMILY_NAME: &str = "workcell.family_name";

/// The figure columns after `run`, `method`, `seed` and the parameters.
const FIGURES: [&str; 19] = [
    "error",
    "completed",
    "passed",
    "sim_time_s",
    "wall_time_s",
    "real_time_factor",
    "min_distance_m",
    "min_distance_time_s",
    "min_person_distance_m",
    "contacts",
    "first_contact_s",
    "pfl_failures",
    "robot_contacts",
    "ssm_violation_s",
    "ssm_min_margin_m",
    "ssm_stops",
    "safe_stop_s",
    "max_torque_ratio",
    "failed",
];

/// The table of `rows`, all of one family (so with the same parameters).
pub fn batch(family: &Family, rows: &[Row]) -> Result<RecordBatch, String> {
    let names = parameter_names(family);
    let mut fields = vec![
        Field::new("run", DataType::UInt64, false),
        Field::new("method", DataType::Utf8, false),
        Field::new("seed", DataType::UInt64, false),
    ];
    let mut columns: Vec<ArrayRef> = vec![
        Arc::new(UInt64Array::from_iter_values(rows.iter().map(|r| r.run))),
        Arc::new(StringArray::from_iter_values(
            rows.iter().map(|r| r.method.as_str()),
        )),
        Arc::new(UInt64Array::from_iter_values(rows.iter().map(|r| r.seed))),
    ];
    for (k, name) in names.iter().enumerate() {
        let values = rows.iter().map(|r| &r.parameters[k].1);
        let (kind, column): (DataType, ArrayRef) = match rows.first().map(|r| &r.parameters[k].1) {
            Some(Value::Integer(_)) => (
                DataType::Int64,
                Arc::new(Int64Array::from_iter(values.map(|v| match v {
                    Value::Integer(i) => Some(*i),
                    _ => None,
                }))),
            ),
            Some(Value::Toml(_)) => (
                DataType::Utf8,
                Arc::new(StringArray::from_iter(values.map(|v| match v {
                    Value::Toml(t) => Some(t.clone()),
                    _ => None,
                }))),
            ),
            _ => (
                DataType::Float64,
                Arc::new(Float64Array::from_iter(values.map(|v| match v {
                    Value::Number(x) => Some(*x),
                    _ => None,
                }))),
            ),
        };
        fields.push(Field::new(name, kind, true));
        columns.push(column);
    }
    let floats = |f: &dyn Fn(&Row) -> Option<f64>| -> ArrayRef {
        Arc::new(Float64Array::from_iter(rows.iter().map(f)))
    };
    let counts = |f: &dyn Fn(&Row) -> Option<u64>| -> ArrayRef {
        Arc::new(UInt64Array::from_iter(rows.iter().map(f)))
    };
    let flags = |f: &dyn Fn(&Row) -> bool| -> ArrayRef {
        Arc::new(BooleanArray::from_iter(rows.iter().map(|r| Some(f(r)))))
    };
    let figures: [(DataType, ArrayRef); 19] = [
        (
            DataType::Utf8,
            Arc::new(StringArray::from_iter(rows.iter().map(|r| r.error.clone()))),
        ),
        (DataType::Boolean, flags(&|r| r.completed)),
        (DataType::Boolean, flags(&|r| r.passed)),
        (DataType::Float64, floats(&|r| Some(r.sim_time_s))),
        (DataType::Float64, floats(&|r| Some(r.wall_time_s))),
        (DataType::Float64, floats(&|r| Some(r.real_time_factor))),
        (DataType::Float64, floats(&|r| r.min_distance_m)),
        (DataType::Float64, floats(&|r| r.min_distance_time_s)),
        (DataType::Float64, floats(&|r| r.min_person_distance_m)),
        (DataType::UInt64, counts(&|r| Some(r.contacts))),
        (DataType::Float64, floats(&|r| r.first_contact_s)),
        (DataType::UInt64, counts(&|r| Some(r.pfl_failures))),
        (DataType::UInt64, counts(&|r| Some(r.robot_contacts))),
        (DataType::Float64, floats(&|r| r.ssm_violation_s)),
        (DataType::Float64, floats(&|r| r.ssm_min_margin_m)),
        (DataType::UInt64, counts(&|r| r.ssm_stops)),
        (DataType::Float64, floats(&|r| Some(r.safe_stop_s))),
        (DataType::Float64, floats(&|r| Some(r.max_torque_ratio))),
        (DataType::Boolean, flags(&Row::failed)),
    ];
    for (name, (kind, column)) in FIGURES.iter().zip(figures) {
        fields.push(Field::new(*name, kind, true));
        columns.push(column);
    }
    // The family, so that a report can rebuild any row's scene.
    let source = std::fs::canonicalize(&family.source).unwrap_or_else(|_| family.source.clone());
    let metadata = [
        (FAMILY_FILE.to_string(), source.display().to_string()),
        (FAMILY_NAME.to_string(), family.name.clone()),
    ];
    let schema = Schema::new_with_metadata(fields, metadata.into_iter().collect());
    RecordBatch::try_new(Arc::new(schema), columns)
        .map_err(|e| format!("cannot build the sweep table: {e}"))
}

/// The parameter columns of `family`'s draws, in order.
pub fn parameter_names(family: &Family) -> Vec<String> {
    parameters(&family.draw(0))
        .into_iter()
        .map(|(name, _)| name)
        .collect()
}

/// The part files of `stem` in `dir`, in their order.
pub fn parts(dir: &Path, stem: &str) -> Result<Vec<PathBuf>, String> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(Vec::new());
    };
    let prefix = format!("{stem}.part-");
    let mut found = Vec::new();
    for entry in entries {
        let path = entry
            .map_err(|e| format!("cannot list {}: {e}", dir.display()))?
            .path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if let Some(number) = name
            .strip_prefix(&prefix)
            .and_then(|rest| rest.strip_suffix(".parquet"))
            .and_then(|n| n.parse::<u64>().ok())
        {
            found.push((number, path));
        }
    }
    found.sort();
    Ok(found.into_iter().map(|(_, path)| path).collect())
}

/// Writes `batch` as part `number` of `stem` in `dir`: beside it first, then renamed, so that
/// a part is whole whenever it exists.
pub fn write_part(
    dir: &Path,
    stem: &str,
    number: usize,
    batch: &RecordBatch,
) -> Result<PathBuf, String> {
    let path = dir.join(format!("{stem}.part-{number:05}.parquet"));
    write_table(&path, batch)?;
    Ok(path)
}

/// Writes `batch` as the Parquet file `path`: beside it first (a hidden `.writing` file),
/// then renamed, so that the file is whole whenever it exists.
pub fn write_table(path: &Path, batch: &RecordBatch) -> Result<(), String> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("table");
    let partial = path.with_file_name(format!(".{name}.writing"));
    let fail = |e: &dyn std::fmt::Display| format!("cannot write {}: {e}", path.display());
    let file = File::create(&partial).map_err(|e| fail(&e))?;
    let mut writer = ArrowWriter::try_new(file, batch.schema(), None).map_err(|e| fail(&e))?;
    writer.write(batch).map_err(|e| fail(&e))?;
    writer.close().map_err(|e| fail(&e))?;
    std::fs::rename(&partial, path).map_err(|e| fail(&e))
}

/// Every record batch of the Parquet file at `path`.
pub fn read_batches(path: &Path) -> Result<Vec<RecordBatch>, String> {
    let fail = |e: &dyn std::fmt::Display| format!("cannot read {}: {e}", path.display());
    let file = File::open(path).map_err(|e| fail(&e))?;
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| fail(&e))?;
    // The file's schema, with the table's metadata, which the batches read do not carry.
    let schema = builder.schema().clone();
    let reader = builder.build().map_err(|e| fail(&e))?;
    reader
        .map(|batch| {
            batch
                .and_then(|b| b.with_schema(schema.clone()))
                .map_err(|e| fail(&e))
        })
        .collect()
}

/// The (run, method) rows the parts of `stem` in `dir` already hold.
pub fn rows_done(dir: &Path, stem: &str) -> Result<BTreeSet<(u64, String)>, String> {
    let mut done = BTreeSet::new();
    for path in parts(dir, stem)? {
        for batch in read_batches(&path)? {
            let rows = crate::report::rows_of(&batch)
                .map_err(|why| format!("{}: {why}", path.display()))?;
            done.extend(rows.into_iter().map(|row| (row.run, row.method)));
        }
    }
    Ok(done)
}
