//! The worst draws of a sweep written out as scene files, rebuilt from the family as it is
//! now: refused when it no longer loads, marked when it changed since the sweep.

use std::path::{Path, PathBuf};

use workcell_study::{Family, load_family};

use crate::studies::manifest::family_hash;
use crate::studies::table::{FamilyRows, Row};
use crate::studies::write_file;

/// The family as the report finds it now, to write the worst draws out with.
enum Now {
    /// The family the sweep ran, unchanged.
    Same(Family),
    /// The family file or its base scene changed since the sweep: its draws may not be the
    /// sweep's.
    Changed(Family),
    /// It no longer loads (moved, deleted, broken): why.
    Gone(String),
}

/// `rows`' family as it is now.
fn family_now(rows: &FamilyRows) -> Now {
    match load_family(&rows.family_file) {
        Err(e) => Now::Gone(e.to_string()),
        Ok(family) => match &rows.family_hash {
            Some(hash) if *hash != family_hash(&family) => Now::Changed(family),
            _ => Now::Same(family),
        },
    }
}

/// The worst draws written out, and what the report says of them when they are not the
/// sweep's own.
pub(super) struct Worst<'r> {
    pub exported: Vec<(&'r Row, PathBuf)>,
    pub note: Option<String>,
}

/// Writes the `n` worst runs of each method of `family` as scene files in `dir`: those that
/// errored are left out, the rest ordered by their distance. A family that no longer loads
/// writes none; one that changed since the sweep writes them marked as such.
pub(super) fn export_worst<'r>(
    family: &'r FamilyRows,
    n: usize,
    dir: &Path,
) -> Result<Worst<'r>, String> {
    let file = &family.family_file;
    let (loaded, note) = match family_now(family) {
        _ if n == 0 => {
            return Ok(Worst {
                exported: Vec::new(),
                note: None,
            });
        }
        Now::Gone(why) => {
            let note = format!(
                "The worst draws cannot be written out as scenes: the family file {} no \
                 longer loads ({}).",
                file.display(),
                why.lines().next().unwrap_or("")
            );
            return Ok(Worst {
                exported: Vec::new(),
                note: Some(note),
            });
        }
        Now::Changed(loaded) => (
            loaded,
            Some(format!(
                "The family file {} or its base scene has changed since this sweep: the scenes \
                 below are the draws as the family makes them now, and may not repeat the \
                 sweep's runs.",
                file.display()
            )),
        ),
        Now::Same(loaded) => (loaded, None),
    };
    let repeats = if note.is_some() {
        "# STALE: the family has changed since the sweep, so this scene may not repeat its run."
    } else {
        "# it loads to the scene the sweep ran, so `workcell run` on this file repeats it."
    };
    let name = &family.family;
    let mut exported = Vec::new();
    for method_name in super::summary::methods(family) {
        let Some(method) = loaded.method(method_name) else {
            return Err(format!(
                "{}: the family has no method \"{method_name}\" any more",
                file.display()
            ));
        };
        let mut candidates: Vec<(&Row, f64)> = (family.rows.iter())
            .filter(|r| r.method == method_name && r.error.is_none())
            .filter_map(|r| Some((r, family.closeness_m(r)?)))
            .collect();
        candidates.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.run.cmp(&b.0.run)));
        for (k, (row, distance)) in candidates.into_iter().take(n).enumerate() {
            let scene = loaded
                .scene_text(row.run, method)
                .map_err(|e| e.to_string())?;
            let path = dir.join(format!("{name}_{method_name}_{}.toml", k + 1));
            let header = format!(
                "# Draw {} of the scenario family \"{name}\" ({}), method \"{method_name}\":\n\
                 # minimum distance {distance} m, {} contacts in its sweep. Written by `workcell report`;\n\
                 {repeats}\n\n",
                row.run,
                file.display(),
                row.contacts,
            );
            write_file(&path, &(header + &scene))?;
            exported.push((row, path));
        }
    }
    Ok(Worst { exported, note })
}
