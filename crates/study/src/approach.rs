//! People generators: an approach is many scene keys at once (where a person starts, where
//! the walk turns, how fast, when), drawn from a few quantities a user thinks in.

use std::ops::Range;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use workcell_scene::reader::Table;
use workcell_scene::{Stream, stream_seed};

/// A walk-in: the person starts `start_distance` from the robot's base in the direction
/// `angle_deg` (0° along the world x axis, counter-clockwise), walks straight towards the
/// base, turns back `closest` from it and walks back to where it started, at `speed`,
/// setting off at `start`. Every quantity is an interval `[low, high]` drawn uniformly (a
/// single number fixes it).
#[derive(Debug, Clone, PartialEq)]
pub struct WalkIn {
    /// The `[[person]]` of the base scene that walks.
    pub person: String,
    pub angle_deg: (f64, f64),
    pub start_distance: (f64, f64),
    pub closest: (f64, f64),
    pub speed: (f64, f64),
    pub start: (f64, f64),
}

impl WalkIn {
    /// The full circle, 2.5–3.5 m out, turning 0.6–1.2 m from the base, at 0.8–2.0 m/s,
    /// setting off in the first second.
    pub const DEFAULT_ANGLE_DEG: (f64, f64) = (0.0, 360.0);
    pub const DEFAULT_START_DISTANCE: (f64, f64) = (2.5, 3.5);
    pub const DEFAULT_CLOSEST: (f64, f64) = (0.6, 1.2);
    pub const DEFAULT_SPEED: (f64, f64) = (0.8, 2.0);
    pub const DEFAULT_START: (f64, f64) = (0.0, 1.0);
}

/// One drawn walk-in.
#[derive(Debug, Clone, PartialEq)]
pub struct WalkInDraw {
    pub person: String,
    pub angle_deg: f64,
    pub start_distance: f64,
    pub closest: f64,
    pub speed: f64,
    pub start: f64,
}

impl WalkInDraw {
    /// The drawn quantities by name (`<person>.angle_deg`, …), for a sweep's table.
    pub fn parameters(&self) -> [(String, f64); 5] {
        let name = |q: &str| format!("{}.{q}", self.person);
        [
            (name("angle_deg"), self.angle_deg),
            (name("start_distance"), self.start_distance),
            (name("closest"), self.closest),
            (name("speed"), self.speed),
            (name("start"), self.start),
        ]
    }

    /// The scene settings that make this walk.
    pub fn settings(&self) -> Vec<String> {
        let angle = self.angle_deg.to_radians();
        let (c, s) = (angle.cos(), angle.sin());
        let point = |r: f64| format!("[{:?}, {:?}]", r * c, r * s);
        // Facing the robot while it stands; walking, a person faces the way it walks.
        let heading = (self.angle_deg + 180.0).rem_euclid(360.0);
        let key = |k: &str| format!("person.{}.{k}", self.person);
        vec![
            format!("{}={}", key("position"), point(self.start_distance)),
            format!("{}={heading:?}", key("heading_deg")),
            format!("{}={:?}", key("walk.speed"), self.speed),
            format!("{}={:?}", key("walk.start"), self.start),
            format!(
                "{}=[{}, {}]",
                key("walk.waypoints"),
                point(self.closest),
                point(self.start_distance)
            ),
        ]
    }
}

impl WalkIn {
    /// Draw `run`'s walk-in, from the stream of approach number `index` under `draw_seed`.
    pub fn draw(&self, draw_seed: u64, index: usize) -> WalkInDraw {
        let mut rng = ChaCha8Rng::seed_from_u64(stream_seed(draw_seed, Stream::Approach(index)));
        let mut within = |(low, high): (f64, f64)| {
            // Always one draw, so that a fixed quantity keeps the others' values.
            let u: f64 = rng.random();
            low + u * (high - low)
        };
        WalkInDraw {
            person: self.person.clone(),
            angle_deg: within(self.angle_deg),
            start_distance: within(self.start_distance),
            closest: within(self.closest),
            speed: within(self.speed),
            start: within(self.start),
        }
    }
}

/// Reads an `[[approach]]` table (`kind = "walk_in"`).
pub(crate) fn read(table: &Table<'_, '_>) -> Option<WalkIn> {
    let kind = table.kind_choice("kind", None, &[("walk_in", ())]);
    let person = table.str("person", "the [[person]] of the base scene that walks");
    let interval = |key: &str, default: (f64, f64), ok: &dyn Fn(f64) -> bool, need: &str| {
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
                error(
                    table,
                    &span,
                    format!("`{key}` is a number or [low, high] with low <= high, {need}"),
                );
                None
            }
        }
    };
    let angle_deg = interval(
        "angle_deg",
        WalkIn::DEFAULT_ANGLE_DEG,
        &|_| true,
        "in degrees",
    );
    let positive = |x: f64| x > 0.0;
    let start_distance = interval(
        "start_distance",
        WalkIn::DEFAULT_START_DISTANCE,
        &positive,
        "> 0 (m)",
    );
    let closest = interval("closest", WalkIn::DEFAULT_CLOSEST, &positive, "> 0 (m)");
    let speed = interval("speed", WalkIn::DEFAULT_SPEED, &positive, "> 0 (m/s)");
    let start = interval("start", WalkIn::DEFAULT_START, &|x| x >= 0.0, ">= 0 (s)");
    table.finish();
    let (start_distance, closest) = (start_distance?, closest?);
    if closest.1 >= start_distance.0 {
        error(
            table,
            &table.span(),
            "the walk must turn (`closest`) nearer the base than it starts (`start_distance`)"
                .to_string(),
        );
        return None;
    }
    kind?;
    Some(WalkIn {
        person: person?.to_string(),
        angle_deg: angle_deg?,
        start_distance,
        closest,
        speed: speed?,
        start: start?,
    })
}

fn error(table: &Table<'_, '_>, span: &Range<usize>, message: String) {
    table.error(span, message);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_walk_in_starts_on_its_ray_turns_nearer_and_comes_back() {
        let walk = WalkInDraw {
            person: "w".into(),
            angle_deg: 90.0,
            start_distance: 3.0,
            closest: 1.0,
            speed: 1.5,
            start: 0.25,
        };
        let settings = walk.settings();
        let value = |key: &str| {
            settings
                .iter()
                .find_map(|s| s.strip_prefix(&format!("person.w.{key}=")))
                .unwrap_or_else(|| panic!("no {key} in {settings:?}"))
                .to_string()
        };
        let numbers = |text: String| -> Vec<f64> {
            text.replace(['[', ']'], "")
                .split(',')
                .map(|x| x.trim().parse().expect("a number"))
                .collect()
        };
        let start = numbers(value("position"));
        assert!(start[0].abs() < 1e-12 && (start[1] - 3.0).abs() < 1e-12);
        assert_eq!(value("heading_deg"), "270.0");
        assert_eq!(value("walk.speed"), "1.5");
        assert_eq!(value("walk.start"), "0.25");
        let waypoints = numbers(value("walk.waypoints"));
        assert!(waypoints[0].abs() < 1e-12 && (waypoints[1] - 1.0).abs() < 1e-12);
        assert!(waypoints[2].abs() < 1e-12 && (waypoints[3] - 3.0).abs() < 1e-12);
    }
}
