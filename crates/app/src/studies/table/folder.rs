//! A sweep folder read back: every table part in it, its rows gathered by family.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use arrow_array::RecordBatch;

use super::parquet::{Rows, read_batches, rows_of, write_table};
use super::row::Row;
use crate::studies::manifest::Manifest;

/// One family's rows of a sweep folder.
#[derive(Debug, Clone, PartialEq)]
pub struct FamilyRows {
    pub family: String,
    /// The family file the sweep ran.
    pub family_file: PathBuf,
    pub rows: Vec<Row>,
    /// The family's hash when the sweep ran (from the folder's manifest, or its parts),
    /// when known.
    pub family_hash: Option<String>,
    /// The runs are measured by their distance to people: every run with a distance also
    /// has one to a person (else, as in parts from before that column or draws without
    /// people, by the distance to the nearest object).
    pub to_people: bool,
}

impl FamilyRows {
    /// The distance a report measures `row` by: to the nearest person where the family's
    /// runs have people (a fixture beside the robot, such as its pedestal, does not hold it
    /// down), else to the nearest object.
    pub fn closeness_m(&self, row: &Row) -> Option<f64> {
        if self.to_people {
            row.min_person_distance_m
        } else {
            row.min_distance_m
        }
    }
}

/// Every row of the sweep parts (`*.parquet`) in `dir`, by family (in name order). A folder
/// with a manifest holds one sweep, and a part that is not of it (another family, another
/// version of it, another shard count) is refused; a search's folder is refused too.
pub fn read_sweep(dir: &Path) -> Result<Vec<FamilyRows>, String> {
    let entries =
        std::fs::read_dir(dir).map_err(|e| format!("cannot list {}: {e}", dir.display()))?;
    let mut parts: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "parquet"))
        .collect();
    parts.sort();
    let manifest = Manifest::read(dir)?;
    let search = || {
        format!(
            "{} holds a falsify search, not a sweep: its report is falsify.md",
            dir.display()
        )
    };
    if manifest.as_ref().is_some_and(|m| m.kind != "sweep") {
        return Err(search());
    }
    if parts.is_empty() {
        return Err(format!(
            "{} holds no sweep parts (*.parquet)",
            dir.display()
        ));
    }
    let mut families: BTreeMap<String, FamilyRows> = BTreeMap::new();
    for part in parts {
        for batch in read_batches(&part)? {
            let read = rows_of(&batch).map_err(|why| format!("{}: {why}", part.display()))?;
            if read.searched {
                return Err(search());
            }
            if let Some(m) = &manifest
                && let Some(why) = foreign(m, &read, &part)
            {
                return Err(format!(
                    "{} {why}, not of this folder's sweep of \"{}\" ({}): move it out",
                    part.display(),
                    m.family,
                    crate::studies::manifest::FILE
                ));
            }
            let family = families
                .entry(read.family.clone())
                .or_insert_with(|| FamilyRows {
                    family: read.family,
                    family_file: read.family_file,
                    rows: Vec::new(),
                    family_hash: manifest
                        .as_ref()
                        .map(|m| m.family_hash.clone())
                        .or(read.family_hash),
                    to_people: true,
                });
            family.rows.extend(read.rows);
        }
    }
    for family in families.values_mut() {
        family.to_people = family
            .rows
            .iter()
            .all(|r| r.min_distance_m.is_none() || r.min_person_distance_m.is_some());
    }
    Ok(families.into_values().collect())
}

/// Why the part `path`, whose rows are `read`, is not of the sweep `manifest` describes.
fn foreign(manifest: &Manifest, read: &Rows, path: &Path) -> Option<String> {
    if read.family != manifest.family {
        return Some(format!("holds rows of the family \"{}\"", read.family));
    }
    if read.family_hash.as_ref() != Some(&manifest.family_hash) {
        return Some("holds rows of another version of the family".to_string());
    }
    let shards = manifest.settings.get("shards").and_then(|v| v.as_u64());
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    let count = name
        .split(".shard-")
        .nth(1)
        .and_then(|rest| rest.split(".part-").next())
        .and_then(|shard| shard.split_once("-of-"))
        .and_then(|(_, n)| n.parse::<u64>().ok());
    (count != shards).then(|| {
        format!(
            "is of a sweep in {} shards",
            count.map_or("unknown".to_string(), |n| n.to_string())
        )
    })
}

/// The part files of `stem` in `dir`, in their order.
pub fn parts(dir: &Path, stem: &str) -> Result<Vec<PathBuf>, String> {
    Ok(numbered_parts(dir, stem)?
        .into_iter()
        .map(|(_, path)| path)
        .collect())
}

/// The part files of `stem` in `dir` with their numbers, in their order.
fn numbered_parts(dir: &Path, stem: &str) -> Result<Vec<(u64, PathBuf)>, String> {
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
    Ok(found)
}

/// The number the next part of `stem` in `dir` takes: one past the highest there, never a
/// count (a part deleted leaves its number unused rather than another part overwritten).
pub fn next_part(dir: &Path, stem: &str) -> Result<u64, String> {
    Ok(numbered_parts(dir, stem)?
        .last()
        .map_or(0, |(number, _)| number + 1))
}

/// Writes `batch` as part `number` of `stem` in `dir`: beside it first, then renamed, so that
/// a part is whole whenever it exists.
pub fn write_part(
    dir: &Path,
    stem: &str,
    number: u64,
    batch: &RecordBatch,
) -> Result<PathBuf, String> {
    let path = dir.join(format!("{stem}.part-{number:05}.parquet"));
    if path.exists() {
        return Err(format!(
            "{} already exists: another process writes this folder",
            path.display()
        ));
    }
    write_table(&path, batch)?;
    Ok(path)
}
