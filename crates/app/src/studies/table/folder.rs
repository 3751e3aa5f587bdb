//! A sweep folder read back: every table part in it, its rows gathered by family.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::parquet::{read_batches, rows_of};
use super::row::Row;

/// One family's rows of a sweep folder.
#[derive(Debug, Clone, PartialEq)]
pub struct FamilyRows {
    pub family: String,
    /// The family file the sweep ran.
    pub family_file: PathBuf,
    pub rows: Vec<Row>,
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

/// Every row of the sweep parts (`*.parquet`) in `dir`, by family (in name order).
pub fn read_sweep(dir: &Path) -> Result<Vec<FamilyRows>, String> {
    let entries =
        std::fs::read_dir(dir).map_err(|e| format!("cannot list {}: {e}", dir.display()))?;
    let mut parts: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "parquet"))
        .collect();
    parts.sort();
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
            let family = families
                .entry(read.family.clone())
                .or_insert_with(|| FamilyRows {
                    family: read.family,
                    family_file: read.family_file,
                    rows: Vec::new(),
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
