//! A search's evaluations as parts, one per batch, written as each batch finishes and read
//! back to resume the search.

use std::path::Path;
use std::sync::Arc;

use arrow_array::cast::AsArray;
use arrow_array::types::{Float64Type, UInt64Type};
use arrow_array::{Array, ArrayRef, Float64Array, RecordBatch, StringArray, UInt64Array};
use arrow_schema::{DataType, Field, Schema};
use workcell_study::{Family, Sampler, Space};

use super::evaluate::Evaluation;
use crate::studies::table::{Row, batch, next_part, parts, read_batches, rows_of, write_part};

/// The parts' file-name stem in a search's folder.
const STEM: &str = "evaluations";

/// Writes `evaluations` (one batch) as the next part in `dir`.
pub(super) fn write(
    dir: &Path,
    family: &Family,
    space: &Space,
    evaluations: &[Evaluation],
) -> Result<(), String> {
    let table = table(family, space, evaluations)?;
    write_part(dir, STEM, next_part(dir, STEM)?, &table)?;
    Ok(())
}

/// Every evaluation the parts in `dir` hold (of `family`'s space).
pub(super) fn read(dir: &Path, family: &Family) -> Result<Vec<Evaluation>, String> {
    let mut evaluations = Vec::new();
    for path in parts(dir, STEM)? {
        for batch in read_batches(&path)? {
            let mut read = evaluations_of(&batch, family)
                .map_err(|why| format!("{}: {why}", path.display()))?;
            evaluations.append(&mut read);
        }
    }
    Ok(evaluations)
}

/// The evaluations of one batch of an evaluations table.
fn evaluations_of(batch: &RecordBatch, family: &Family) -> Result<Vec<Evaluation>, String> {
    let column = |name: &str| {
        batch
            .column_by_name(name)
            .ok_or_else(|| format!("no `{name}` column"))
    };
    let counts = |name: &str| -> Result<Vec<u64>, String> {
        let c = column(name)?;
        let v = (c.as_primitive_opt::<UInt64Type>())
            .ok_or_else(|| format!("`{name}` is not a count column"))?;
        Ok((0..c.len()).map(|i| v.value(i)).collect())
    };
    let floats = |name: &str| -> Result<Vec<Option<f64>>, String> {
        let c = column(name)?;
        let v = (c.as_primitive_opt::<Float64Type>())
            .ok_or_else(|| format!("`{name}` is not a float column"))?;
        Ok((0..c.len())
            .map(|i| (!c.is_null(i)).then(|| v.value(i)))
            .collect())
    };
    let samplers = column("sampler")?
        .as_string_opt::<i32>()
        .ok_or("`sampler` is not a text column")?;
    let (indices, generations) = (counts("evaluation")?, counts("generation")?);
    let robustness = floats("robustness")?;
    let space = family.space();
    let mut points = vec![Vec::new(); batch.num_rows()];
    for dimension in &space.dimensions {
        for (point, x) in points
            .iter_mut()
            .zip(floats(&format!("point.{}", dimension.name))?)
        {
            point.push(x.ok_or("a point has no value")?);
        }
    }
    let rows = rows_of(batch)?.rows;
    (0..batch.num_rows())
        .zip(rows.into_iter().zip(points))
        .map(|(i, (row, point))| {
            let name = samplers.value(i);
            let sampler = Sampler::named(name).ok_or_else(|| format!("no sampler `{name}`"))?;
            Ok(Evaluation {
                sampler,
                index: indices[i],
                generation: generations[i],
                draw: family.draw_at(indices[i], &point),
                point,
                row,
                robustness: robustness[i],
            })
        })
        .collect()
}

/// The table of `evaluations`: the search's columns (`sampler`, `evaluation`,
/// `generation`, `robustness`), a sweep row's (docs/benchmarks.md, "Sweeps"), and the point
/// (`point.<dimension>`).
pub(super) fn table(
    family: &Family,
    space: &Space,
    evaluations: &[Evaluation],
) -> Result<RecordBatch, String> {
    let rows: Vec<Row> = evaluations.iter().map(|e| e.row.clone()).collect();
    let rows_batch = batch(family, &rows)?;
    let schema = rows_batch.schema();
    let mut fields = vec![
        Field::new("sampler", DataType::Utf8, false),
        Field::new("evaluation", DataType::UInt64, false),
        Field::new("generation", DataType::UInt64, false),
        Field::new("robustness", DataType::Float64, true),
    ];
    let mut columns: Vec<ArrayRef> = vec![
        Arc::new(StringArray::from_iter_values(
            evaluations.iter().map(|e| e.sampler.as_str()),
        )),
        Arc::new(UInt64Array::from_iter_values(
            evaluations.iter().map(|e| e.index),
        )),
        Arc::new(UInt64Array::from_iter_values(
            evaluations.iter().map(|e| e.generation),
        )),
        Arc::new(Float64Array::from_iter(
            evaluations.iter().map(|e| e.robustness),
        )),
    ];
    for (field, column) in schema.fields().iter().zip(rows_batch.columns()) {
        fields.push(field.as_ref().clone());
        columns.push(column.clone());
    }
    for (d, dimension) in space.dimensions.iter().enumerate() {
        fields.push(Field::new(
            format!("point.{}", dimension.name),
            DataType::Float64,
            false,
        ));
        columns.push(Arc::new(Float64Array::from_iter_values(
            evaluations.iter().map(|e| e.point[d]),
        )));
    }
    let schema = Schema::new_with_metadata(fields, schema.metadata().clone());
    RecordBatch::try_new(Arc::new(schema), columns)
        .map_err(|e| format!("cannot build the evaluations table: {e}"))
}
