//! The table as Parquet: rows written as one record batch with the family as its metadata
//! (each file whole whenever it exists), and read back.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::cast::AsArray;
use arrow_array::types::{Float64Type, Int64Type, UInt64Type};
use arrow_array::{
    Array, ArrayRef, BooleanArray, Float64Array, Int64Array, RecordBatch, StringArray, UInt64Array,
};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use workcell_study::{Family, Value};

use super::columns::{Cell, Figure, figures};
use super::row::{Row, parameters};
use crate::studies::manifest::family_hash;

/// The table's metadata keys: the family file (absolute) and the family's name.
pub const FAMILY_FILE: &str = "workcell.family_file";
pub const FAMILY_NAME: &str = "workcell.family_name";
/// The hash of the family file and its base scene the rows were drawn from
/// ([`crate::studies::manifest::family_hash`]).
pub const FAMILY_HASH: &str = "workcell.family_hash";

/// The parameter columns of `family`'s draws, in order.
pub fn parameter_names(family: &Family) -> Vec<String> {
    parameters(&family.draw(0))
        .into_iter()
        .map(|(name, _)| name)
        .collect()
}

/// The column of one figure over `rows`.
fn figure_column(figure: &Figure, rows: &[Row]) -> ArrayRef {
    let cells = rows.iter().map(|r| (figure.get)(r));
    match figure.kind {
        DataType::Utf8 => Arc::new(StringArray::from_iter(cells.map(|c| match c {
            Cell::Text(t) => t,
            _ => None,
        }))),
        DataType::Boolean => Arc::new(BooleanArray::from_iter(cells.map(|c| match c {
            Cell::Flag(f) => Some(f),
            _ => None,
        }))),
        DataType::UInt64 => Arc::new(UInt64Array::from_iter(cells.map(|c| match c {
            Cell::Count(k) => k,
            _ => None,
        }))),
        _ => Arc::new(Float64Array::from_iter(cells.map(|c| match c {
            Cell::Float(x) => x,
            _ => None,
        }))),
    }
}

/// The column of parameter `k` over `rows`, typed by the first row's value.
fn parameter_column(rows: &[Row], k: usize) -> (DataType, ArrayRef) {
    let values = rows.iter().map(|r| &r.parameters[k].1);
    match rows.first().map(|r| &r.parameters[k].1) {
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
    }
}

/// The table of `rows`, all of one family (so with the same parameters).
pub fn batch(family: &Family, rows: &[Row]) -> Result<RecordBatch, String> {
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
    for (k, name) in parameter_names(family).iter().enumerate() {
        let (kind, column) = parameter_column(rows, k);
        fields.push(Field::new(name, kind, true));
        columns.push(column);
    }
    for figure in &figures() {
        fields.push(Field::new(figure.name, figure.kind.clone(), true));
        columns.push(figure_column(figure, rows));
    }
    let source = std::fs::canonicalize(&family.source).unwrap_or_else(|_| family.source.clone());
    let metadata = [
        (FAMILY_FILE.to_string(), source.display().to_string()),
        (FAMILY_NAME.to_string(), family.name.clone()),
        (FAMILY_HASH.to_string(), family_hash(family)),
    ];
    let schema = Schema::new_with_metadata(fields, metadata.into_iter().collect());
    RecordBatch::try_new(Arc::new(schema), columns)
        .map_err(|e| format!("cannot build the sweep table: {e}"))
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

/// Rows read back from one sweep table, with the family they were drawn from.
#[derive(Debug, Clone, PartialEq)]
pub struct Rows {
    /// The family file the sweep ran (absolute when written), and the family's name.
    pub family_file: PathBuf,
    pub family: String,
    /// The family's hash when the rows were written (none in an older table).
    pub family_hash: Option<String>,
    /// A search's evaluations, not a sweep's rows.
    pub searched: bool,
    pub rows: Vec<Row>,
}

/// The cells of column `name` of `batch`, read as `kind` (a column the table lacks: none).
fn cells(batch: &RecordBatch, name: &str, kind: &DataType) -> Result<Option<Vec<Cell>>, String> {
    let Some(c) = batch.column_by_name(name) else {
        return Ok(None);
    };
    let present = |i: usize| !c.is_null(i);
    let cells = match kind {
        DataType::Utf8 => {
            let v = c
                .as_string_opt::<i32>()
                .ok_or_else(|| format!("`{name}` is not a text column"))?;
            (0..c.len())
                .map(|i| Cell::Text(present(i).then(|| v.value(i).to_string())))
                .collect()
        }
        DataType::Boolean => {
            let v = c
                .as_boolean_opt()
                .ok_or_else(|| format!("`{name}` is not a boolean column"))?;
            (0..c.len())
                .map(|i| Cell::Flag(present(i) && v.value(i)))
                .collect()
        }
        DataType::UInt64 => {
            let v = c
                .as_primitive_opt::<UInt64Type>()
                .ok_or_else(|| format!("`{name}` is not a count column"))?;
            (0..c.len())
                .map(|i| Cell::Count(present(i).then(|| v.value(i))))
                .collect()
        }
        _ => {
            let v = c
                .as_primitive_opt::<Float64Type>()
                .ok_or_else(|| format!("`{name}` is not a float column"))?;
            (0..c.len())
                .map(|i| Cell::Float(present(i).then(|| v.value(i))))
                .collect()
        }
    };
    Ok(Some(cells))
}

/// The parameter values of the columns between `seed` and `error`, per row (nulls left out).
fn parameter_values(batch: &RecordBatch) -> Vec<Vec<(String, Value)>> {
    let schema = batch.schema();
    let names: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
    let first = names.iter().position(|n| *n == "seed").map_or(0, |i| i + 1);
    let end = names.iter().position(|n| *n == "error").unwrap_or(first);
    let mut values = vec![Vec::new(); batch.num_rows()];
    for (k, name) in names.iter().enumerate().take(end).skip(first) {
        let c = batch.column(k);
        for (i, row) in values.iter_mut().enumerate() {
            if c.is_null(i) {
                continue;
            }
            let value = if let Some(v) = c.as_primitive_opt::<Float64Type>() {
                Value::Number(v.value(i))
            } else if let Some(v) = c.as_primitive_opt::<Int64Type>() {
                Value::Integer(v.value(i))
            } else if let Some(v) = c.as_string_opt::<i32>() {
                Value::Toml(v.value(i).to_string())
            } else {
                continue;
            };
            row.push((name.to_string(), value));
        }
    }
    values
}

/// The rows of one batch of a sweep table.
pub fn rows_of(batch: &RecordBatch) -> Result<Rows, String> {
    let schema = batch.schema();
    let meta = |key: &str| {
        schema
            .metadata()
            .get(key)
            .cloned()
            .ok_or_else(|| format!("not a sweep table (no {key})"))
    };
    let (family_file, family) = (PathBuf::from(meta(FAMILY_FILE)?), meta(FAMILY_NAME)?);
    let required = |name: &str, kind: &DataType| {
        cells(batch, name, kind)?.ok_or_else(|| format!("no `{name}` column"))
    };
    let runs = required("run", &DataType::UInt64)?;
    let methods = required("method", &DataType::Utf8)?;
    let seeds = required("seed", &DataType::UInt64)?;
    let mut rows: Vec<Row> = parameter_values(batch)
        .into_iter()
        .zip(runs.into_iter().zip(methods).zip(seeds))
        .map(|(parameters, ((run, method), seed))| {
            let (Cell::Count(run), Cell::Text(method), Cell::Count(seed)) = (run, method, seed)
            else {
                unreachable!("read as their kinds");
            };
            let method = method.unwrap_or_default();
            let mut row = Row::blank(run.unwrap_or(0), &method, seed.unwrap_or(0), parameters);
            // A table from before a count column does not tell it.
            row.robot_contacts = None;
            row.fixture_depth_m = None;
            row.pfl_max_speed_m_s = None;
            row
        })
        .collect();
    for figure in &figures() {
        let Some(cells) = (if figure.newer {
            cells(batch, figure.name, &figure.kind)?
        } else {
            Some(required(figure.name, &figure.kind)?)
        }) else {
            continue;
        };
        for (row, cell) in rows.iter_mut().zip(cells) {
            (figure.set)(row, cell);
        }
    }
    Ok(Rows {
        family_file,
        family,
        family_hash: schema.metadata().get(FAMILY_HASH).cloned(),
        searched: batch.column_by_name("sampler").is_some(),
        rows,
    })
}
