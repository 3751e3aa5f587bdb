//! Approach generators: an approach is many scene keys at once (where a person or an object
//! starts, where it goes, how fast, when), drawn from a few quantities a user thinks in.
//! People walk in ([`WalkIn`], optionally reaching at arrival) or stand and reach
//! ([`HandReach`]); obstacles come at the robot along straight or bowed paths
//! ([`ObjectApproach`]).

mod object;
mod reach;
mod walk_in;

pub use object::{ObjectApproach, ObjectApproachDraw};
pub use reach::{HandReach, HandReachDraw};
pub use walk_in::{ArrivalReach, ArrivalReachDraw, WalkIn, WalkInDraw};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use workcell_scene::reader::Table;
use workcell_scene::{Stream, stream_seed};

use crate::cell::{BaseCell, Target};

/// A generator of a family (`[[approach]]`).
#[derive(Debug, Clone, PartialEq)]
pub enum Approach {
    WalkIn(WalkIn),
    Reach(HandReach),
    Object(ObjectApproach),
}

/// One drawn approach.
#[derive(Debug, Clone, PartialEq)]
pub enum ApproachDraw {
    WalkIn(WalkInDraw),
    Reach(HandReachDraw),
    Object(ObjectApproachDraw),
}

impl Approach {
    /// The person or obstacle of the base scene it moves.
    pub fn name(&self) -> &str {
        match self {
            Approach::WalkIn(w) => &w.person,
            Approach::Reach(r) => &r.person,
            Approach::Object(o) => &o.obstacle,
        }
    }

    /// The start of the scene keys it sets (`person.<name>.` or `obstacle.<name>.`).
    pub fn key_prefix(&self) -> String {
        match self {
            Approach::WalkIn(_) | Approach::Reach(_) => format!("person.{}.", self.name()),
            Approach::Object(_) => format!("obstacle.{}.", self.name()),
        }
    }

    /// Draw `run`'s approach, from the stream of approach number `index` under `draw_seed`.
    pub fn draw(&self, draw_seed: u64, index: usize) -> ApproachDraw {
        let mut rng = ChaCha8Rng::seed_from_u64(stream_seed(draw_seed, Stream::Approach(index)));
        // Always one number per quantity, so that a fixed quantity keeps the others' values.
        let mut unit = || -> f64 { rng.random() };
        match self {
            Approach::WalkIn(w) => ApproachDraw::WalkIn(w.draw(&mut unit)),
            Approach::Reach(r) => ApproachDraw::Reach(r.draw(&mut unit)),
            Approach::Object(o) => ApproachDraw::Object(o.draw(&mut unit)),
        }
    }

    /// The names of the unit numbers a draw takes, in order: the coordinates a search moves
    /// it by.
    pub fn coordinates(&self) -> Vec<&'static str> {
        match self {
            Approach::WalkIn(w) => w.coordinates(),
            Approach::Reach(_) => HandReach::COORDINATES.to_vec(),
            Approach::Object(_) => ObjectApproach::COORDINATES.to_vec(),
        }
    }

    /// The approach drawn from the unit numbers `units` (one per coordinate).
    pub fn draw_at(&self, units: &[f64]) -> ApproachDraw {
        let mut next = units.iter().copied();
        let mut unit = || next.next().expect("one unit number per coordinate");
        match self {
            Approach::WalkIn(w) => ApproachDraw::WalkIn(w.draw(&mut unit)),
            Approach::Reach(r) => ApproachDraw::Reach(r.draw_at(units)),
            Approach::Object(o) => ApproachDraw::Object(o.draw(&mut unit)),
        }
    }

    /// The approach with every quantity at the low (`high` false) or high end of its range
    /// (a target at the first target's first end, or the last target's second end), for
    /// validation.
    pub(crate) fn extreme(&self, high: bool) -> ApproachDraw {
        let mut end = || if high { 1.0 } else { 0.0 };
        match self {
            Approach::WalkIn(w) => ApproachDraw::WalkIn(w.draw(&mut end)),
            Approach::Reach(r) => ApproachDraw::Reach(r.extreme(high)),
            Approach::Object(o) => ApproachDraw::Object(o.draw(&mut end)),
        }
    }
}

impl ApproachDraw {
    /// The drawn quantities by name, for a sweep's table.
    pub fn parameters(&self) -> Vec<(String, f64)> {
        match self {
            ApproachDraw::WalkIn(w) => w.parameters(),
            ApproachDraw::Reach(r) => r.parameters().to_vec(),
            ApproachDraw::Object(o) => o.parameters(),
        }
    }

    /// The scene settings that make it.
    pub fn settings(&self) -> Vec<String> {
        match self {
            ApproachDraw::WalkIn(w) => w.settings(),
            ApproachDraw::Reach(r) => r.settings(),
            ApproachDraw::Object(o) => o.settings(),
        }
    }
}

/// Reads an `[[approach]]` table of any kind; `base` is the base scene (`None` when it does
/// not load, whose errors are reported elsewhere).
pub(crate) fn read(table: &Table<'_, '_>, base: Option<&BaseCell>) -> Option<Approach> {
    #[derive(Clone, Copy)]
    enum Kind {
        WalkIn,
        Reach,
        Object,
    }
    let kind = table.kind_choice(
        "kind",
        None,
        &[
            ("walk_in", Kind::WalkIn),
            ("reach", Kind::Reach),
            ("object", Kind::Object),
        ],
    )?;
    match kind {
        Kind::WalkIn => walk_in::read(table, base).map(Approach::WalkIn),
        Kind::Reach => reach::read(table, base).map(Approach::Reach),
        Kind::Object => object::read(table, base).map(Approach::Object),
    }
}

/// A value drawn uniformly in `[low, high]` from one unit number.
fn within(unit: &mut dyn FnMut() -> f64, (low, high): (f64, f64)) -> f64 {
    low + unit() * (high - low)
}

/// A target and a point on it, from two unit numbers: each target equally likely, the point
/// uniform along its axis.
fn pick_target(unit: &mut dyn FnMut() -> f64, targets: &[Target]) -> (String, [f64; 3]) {
    let pick = (unit() * targets.len() as f64) as usize;
    let target = &targets[pick.min(targets.len() - 1)];
    (target.name.clone(), target.at(unit()))
}

/// An interval key: a number, or [low, high] with low <= high, both meeting `ok`.
fn interval(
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
fn targets(table: &Table<'_, '_>, key: &str, base: Option<&BaseCell>) -> Option<Vec<Target>> {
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
fn person<'b>(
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
fn missing<'n>(table: &Table<'_, '_>, key: &str, name: &str, names: impl Iterator<Item = &'n str>) {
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
fn toml_point(p: &[f64]) -> String {
    let items: Vec<String> = p.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", items.join(", "))
}
