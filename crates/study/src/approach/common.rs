//! What the approaches share: draws within a range or among targets, ranges and targets
//! read from a family, the person an approach moves, and points as TOML.

use workcell_scene::reader::Table;

use crate::cell::{BaseCell, Target};

/// A value drawn uniformly in `[low, high]` from one unit number.
pub(super) fn within(unit: &mut dyn FnMut() -> f64, (low, high): (f64, f64)) -> f64 {
    low + unit() * (high - low)
}

/// A target and a point on it, from two unit numbers: each target equally likely, the point
/// uniform along its axis.
pub(super) fn pick_target(unit: &mut dyn FnMut() -> f64, targets: &[Target]) -> (String, [f64; 3]) {
    let pick = (unit() * targets.len() as f64) as usize;
    let target = &targets[pick.min(targets.len() - 1)];
    (target.name.clone(), target.at(unit()))
}

/// The bounds of an approach's quantities (docs/benchmarks.md, "Approaches"): lengths to
/// 100 m, speeds from 1 cm/s to 100 m/s and times to 10⁵ s keep every time a draw makes
/// within the bounds of a scene's numbers.
pub(super) const MAX_LENGTH: f64 = 100.0;
pub(super) const MIN_SPEED: f64 = 0.01;
pub(super) const MAX_SPEED: f64 = 100.0;
pub(super) const MAX_TIME: f64 = 1e5;

/// A length of an approach: in (0, 100] m.
pub(super) fn is_length(x: f64) -> bool {
    x > 0.0 && x <= MAX_LENGTH
}

/// A length that may be zero: in [0, 100] m.
pub(super) fn is_length_or_zero(x: f64) -> bool {
    (0.0..=MAX_LENGTH).contains(&x)
}

/// A speed of an approach: in [0.01, 100] m/s.
pub(super) fn is_speed(x: f64) -> bool {
    (MIN_SPEED..=MAX_SPEED).contains(&x)
}

/// A duration of an approach: in (0, 10⁵] s.
pub(super) fn is_duration(x: f64) -> bool {
    x > 0.0 && x <= MAX_TIME
}

/// A time that may be zero: in [0, 10⁵] s.
pub(super) fn is_time_or_zero(x: f64) -> bool {
    (0.0..=MAX_TIME).contains(&x)
}

/// What [`is_length`] and the others ask for, in an error.
pub(super) const LENGTH_NEED: &str = "in (0, 100] (m)";
pub(super) const LENGTH_OR_ZERO_NEED: &str = "in [0, 100] (m)";
pub(super) const SPEED_NEED: &str = "in [0.01, 100] (m/s)";
pub(super) const DURATION_NEED: &str = "in (0, 1e5] (s)";
pub(super) const TIME_OR_ZERO_NEED: &str = "in [0, 1e5] (s)";

/// An interval key: a number, or [low, high] with low <= high, both meeting `ok`.
pub(super) fn interval(
    table: &Table<'_, '_>,
    key: &str,
    default: (f64, f64),
    ok: &dyn Fn(f64) -> bool,
    need: &str,
) -> Option<(f64, f64)> {
    let Some((value, span)) = table.raw(key) else {
        return Some(default);
    };
    let numbers: Option<Vec<f64>> = match value {
        toml::de::DeValue::Array(items) => items
            .iter()
            .map(|i| workcell_scene::reader::raw_number(i.get_ref()))
            .collect(),
        single => workcell_scene::reader::raw_number(single).map(|x| vec![x]),
    };
    let pair = match numbers.as_deref() {
        Some([x]) => Some((*x, *x)),
        Some([low, high]) if low <= high => Some((*low, *high)),
        _ => None,
    };
    match pair {
        Some((low, high)) if low.is_finite() && high.is_finite() && ok(low) && ok(high) => {
            Some((low, high))
        }
        _ => {
            table.error(
                &span,
                format!("`{key}` is a number or [low, high] with low <= high, {need}"),
            );
            None
        }
    }
}

/// A target key (`target`, `reach_target`): what an approach aims at among the base robot's
/// targets: `any` (or the key missing) for every one, a name, or a list of names.
pub(super) fn targets(
    table: &Table<'_, '_>,
    key: &str,
    base: Option<&BaseCell>,
) -> Option<Vec<Target>> {
    let names: Vec<(String, std::ops::Range<usize>)> = match table.raw(key) {
        None => Vec::new(),
        Some((toml::de::DeValue::String(name), span)) => vec![(name.to_string(), span)],
        Some((toml::de::DeValue::Array(items), span)) if !items.is_empty() => {
            let mut names = Vec::new();
            for item in items {
                let toml::de::DeValue::String(name) = item.get_ref() else {
                    table.error(&span, format!("`{key}` lists target names (strings)"));
                    return None;
                };
                names.push((name.to_string(), span.clone()));
            }
            names
        }
        Some((_, span)) => {
            table.error(
                &span,
                format!("`{key}` is \"any\", a target's name or a list of names"),
            );
            return None;
        }
    };
    let base = base?;
    if names.is_empty() || (names.len() == 1 && names[0].0 == "any") {
        return Some(base.targets.clone());
    }
    let mut chosen = Vec::new();
    for (name, span) in names {
        match base.targets.iter().find(|t| t.name == name) {
            Some(target) => chosen.push(target.clone()),
            None => {
                table.error(
                    &span,
                    format!(
                        "`{key}` = \"{name}\" is not one of: {}",
                        base.target_names()
                    ),
                );
                return None;
            }
        }
    }
    Some(chosen)
}

/// The `person` key: a person of the base scene.
pub(super) fn person<'b>(
    table: &Table<'_, '_>,
    base: Option<&'b BaseCell>,
    what: &str,
) -> Option<(String, Option<&'b workcell_scene::Person>)> {
    let name = table.str("person", what)?;
    let Some(base) = base else {
        return Some((name.to_string(), None));
    };
    match base.person(name) {
        Some(person) => Some((name.to_string(), Some(person))),
        None => {
            let names = base.people.iter().map(|p| p.name.as_str());
            missing(table, "person", name, names);
            None
        }
    }
}

/// Reports that the base scene has no `[[<key>]]` called `name`, at the key, with the names
/// it has.
pub(super) fn missing<'n>(
    table: &Table<'_, '_>,
    key: &str,
    name: &str,
    names: impl Iterator<Item = &'n str>,
) {
    let span = table.raw(key).map_or(table.span(), |(_, s)| s);
    let names: Vec<&str> = names.collect();
    let has = if names.is_empty() {
        "none".to_string()
    } else {
        names.join(", ")
    };
    table.error(
        &span,
        format!("the base scene has no [[{key}]] \"{name}\" (it has: {has})"),
    );
}

/// A point written as a TOML array.
pub(super) fn toml_point(p: &[f64]) -> String {
    let items: Vec<String> = p.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", items.join(", "))
}
