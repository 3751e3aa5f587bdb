//! What a study's folder holds, written once in `manifest.json` (docs/robustness.md, "The
//! sweep folder"): a sweep of one family at one shard count, or one search, by one version
//! of workcell. A sweep that resumes, another shard and `report` read it and refuse a
//! folder of something else; the family's hash says when the family or its base scene has
//! changed since.

use std::path::{Path, PathBuf};

use serde_json::{Value, json};
use sha2::{Digest, Sha256};
use workcell_study::Family;

use super::write_file;
use workcell_run::files::writing_path;

/// The manifest's file name in a study's folder.
pub const FILE: &str = "manifest.json";

/// What made a folder's tables.
#[derive(Debug, Clone, PartialEq)]
pub struct Manifest {
    /// `sweep` or `falsify`.
    pub kind: String,
    pub family: String,
    /// The family file (absolute when it could be resolved).
    pub family_file: PathBuf,
    /// SHA-256 of the family file's text and its base scene's.
    pub family_hash: String,
    /// The workcell version that wrote the folder.
    pub version: String,
    /// What else defines the study: a sweep's shard count, a search's method, samplers,
    /// budget, batch and seed.
    pub settings: serde_json::Map<String, Value>,
}

/// The hash of `family` as it is now: its file's text and its base scene's.
pub fn family_hash(family: &Family) -> String {
    let mut hasher = Sha256::new();
    for path in [&family.source, &family.base] {
        let text = std::fs::read(path).unwrap_or_default();
        hasher.update((text.len() as u64).to_le_bytes());
        hasher.update(&text);
    }
    hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

impl Manifest {
    /// The manifest of a study of `kind` over `family` with `settings`, by this workcell.
    pub fn new(kind: &str, family: &Family, settings: serde_json::Map<String, Value>) -> Self {
        Manifest {
            kind: kind.to_string(),
            family: family.name.clone(),
            family_file: std::fs::canonicalize(&family.source)
                .unwrap_or_else(|_| family.source.clone()),
            family_hash: family_hash(family),
            version: env!("CARGO_PKG_VERSION").to_string(),
            settings,
        }
    }

    fn to_json(&self) -> Value {
        json!({
            "kind": self.kind,
            "family": self.family,
            "family_file": self.family_file.display().to_string(),
            "family_hash": self.family_hash,
            "version": self.version,
            "settings": self.settings,
        })
    }

    /// The manifest of the folder `dir`, if it has one.
    pub fn read(dir: &Path) -> Result<Option<Manifest>, String> {
        let path = dir.join(FILE);
        if !path.exists() {
            return Ok(None);
        }
        let bad = |why: &str| format!("{}: {why}", path.display());
        let text = std::fs::read_to_string(&path).map_err(|e| bad(&e.to_string()))?;
        let json: Value = serde_json::from_str(&text).map_err(|e| bad(&e.to_string()))?;
        let text_of = |key: &str| {
            json[key]
                .as_str()
                .map(str::to_string)
                .ok_or_else(|| bad(&format!("no `{key}`")))
        };
        Ok(Some(Manifest {
            kind: text_of("kind")?,
            family: text_of("family")?,
            family_file: PathBuf::from(text_of("family_file")?),
            family_hash: text_of("family_hash")?,
            version: text_of("version")?,
            settings: json["settings"]
                .as_object()
                .cloned()
                .ok_or_else(|| bad("no `settings`"))?,
        }))
    }

    /// Writes the manifest into `dir` (beside first, then renamed).
    pub fn write(&self, dir: &Path) -> Result<(), String> {
        let path = dir.join(FILE);
        let text = serde_json::to_string_pretty(&self.to_json()).expect("JSON") + "\n";
        let partial = writing_path(&path);
        write_file(&partial, &text)?;
        std::fs::rename(&partial, &path)
            .map_err(|e| format!("cannot write {}: {e}", path.display()))
    }

    /// Why the folder `dir`, whose manifest this is, cannot take the study `wanted`, if it
    /// cannot: another kind of study, another family (or the same one changed), other
    /// settings, another version of workcell.
    pub fn refuses(&self, wanted: &Manifest, dir: &Path) -> Option<String> {
        let shown = dir.display();
        let problem = if self.kind != wanted.kind {
            format!(
                "holds a {} of \"{}\", not a {}",
                self.kind, self.family, wanted.kind
            )
        } else if self.family != wanted.family {
            format!("holds a {} of the family \"{}\"", self.kind, self.family)
        } else if self.family_hash != wanted.family_hash {
            format!(
                "holds a {} of another version of \"{}\": its family file or base scene has \
                 changed since",
                self.kind, self.family
            )
        } else if self.settings != wanted.settings {
            format!(
                "holds a {} with other settings ({}), not {}",
                self.kind,
                Value::Object(self.settings.clone()),
                Value::Object(wanted.settings.clone())
            )
        } else if self.version != wanted.version {
            format!(
                "was written by workcell {}, this is {}: its figures may differ",
                self.version, wanted.version
            )
        } else {
            return None;
        };
        Some(format!("{shown} {problem}; give another --out"))
    }
}
