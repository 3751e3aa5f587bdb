//! A scene's text with `--set` settings written into it: an ordinary scene file that loads
//! to the same scene as the original file with those settings (for exporting a draw of a
//! sweep, so that `workcell run` reproduces it).

use std::path::Path;

use toml::de::{DeTable, DeValue};

use crate::load::parse_scene_with;
use crate::reader::{Reader, SceneErrors};
use crate::settings::{self, Setting};

/// The scene `text` (which `source` names in messages) with `settings` applied, as TOML:
/// the root's keys, then each table as a `[section]` and each array of tables as
/// `[[entries]]`, with everything below them inline. Comments and layout are not kept;
/// values are, exactly (floats in their shortest form that reads back to the same number).
/// The settings are validated first, so their errors are the scene's.
pub fn scene_text_with(
    text: &str,
    source: &Path,
    settings: &[String],
) -> Result<String, SceneErrors> {
    parse_scene_with(text, source, settings)?;
    let prepared = Setting::prepare(settings, text.len());
    let reader = Reader::new(text, source);
    let (mut document, _) = DeTable::parse_recoverable(text);
    settings::apply(document.get_mut(), &prepared, &reader);
    Ok(write_root(document.get_ref()))
}

fn write_root(root: &DeTable<'_>) -> String {
    let mut out = String::new();
    for (key, value) in root {
        if !is_section(value.get_ref()) && !is_entries(value.get_ref()) {
            out += &format!(
                "{} = {}\n",
                key_text(key.get_ref()),
                inline(value.get_ref())
            );
        }
    }
    for (key, value) in root {
        let key = key_text(key.get_ref());
        match value.get_ref() {
            DeValue::Table(table) if is_section(value.get_ref()) => {
                out += &format!("\n[{key}]\n");
                out += &entries(table);
            }
            DeValue::Array(items) if is_entries(value.get_ref()) => {
                for item in items {
                    if let DeValue::Table(table) = item.get_ref() {
                        out += &format!("\n[[{key}]]\n");
                        out += &entries(table);
                    }
                }
            }
            _ => {}
        }
    }
    out
}

fn is_section(value: &DeValue<'_>) -> bool {
    matches!(value, DeValue::Table(_))
}

fn is_entries(value: &DeValue<'_>) -> bool {
    matches!(value, DeValue::Array(items)
        if !items.is_empty() && items.iter().all(|i| matches!(i.get_ref(), DeValue::Table(_))))
}

fn entries(table: &DeTable<'_>) -> String {
    table
        .iter()
        .map(|(key, value)| {
            format!(
                "{} = {}\n",
                key_text(key.get_ref()),
                inline(value.get_ref())
            )
        })
        .collect()
}

fn key_text(key: &str) -> String {
    let bare = !key.is_empty()
        && key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if bare { key.to_string() } else { quoted(key) }
}

fn quoted(text: &str) -> String {
    toml::Value::String(text.to_string()).to_string()
}

fn inline(value: &DeValue<'_>) -> String {
    match value {
        DeValue::String(s) => quoted(s),
        DeValue::Integer(i) => i.to_string(),
        DeValue::Float(f) => f.to_string(),
        DeValue::Boolean(b) => b.to_string(),
        DeValue::Datetime(d) => d.to_string(),
        DeValue::Array(items) => {
            let parts: Vec<String> = items.iter().map(|i| inline(i.get_ref())).collect();
            format!("[{}]", parts.join(", "))
        }
        DeValue::Table(table) => {
            let parts: Vec<String> = table
                .iter()
                .map(|(k, v)| format!("{} = {}", key_text(k.get_ref()), inline(v.get_ref())))
                .collect();
            format!("{{ {} }}", parts.join(", "))
        }
    }
}
