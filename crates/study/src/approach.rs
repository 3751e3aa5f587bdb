//! People generators: an approach is many scene keys at once (where a person starts, where
//! the walk turns, how fast, when), drawn from a few quantities a user thinks in.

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

/// Reads an `[[approach]]` table of kind `walk_in`.
pub(crate) fn read_walk_in(table: &Table<'_, '_>) -> Option<WalkIn> {
    let person = table.str("person", "the [[person]] of the base scene that walks");
    let angle_deg = interval(
        table,
        "angle_deg",
        WalkIn::DEFAULT_ANGLE_DEG,
        &|_| true,
        "in degrees",
    );
    let positive = |x: f64| x > 0.0;
    let start_distance = interval(
        table,
        "start_distance",
        WalkIn::DEFAULT_START_DISTANCE,
        &positive,
        "> 0 (m)",
    );
    let closest = interval(
        table,
        "closest",
        WalkIn::DEFAULT_CLOSEST,
        &positive,
        "> 0 (m)",
    );
    let speed = interval(
        table,
        "speed",
        WalkIn::DEFAULT_SPEED,
        &positive,
        "> 0 (m/s)",
    );
    let start = interval(
        table,
        "start",
        WalkIn::DEFAULT_START,
        &|x| x >= 0.0,
        ">= 0 (s)",
    );
    table.finish();
    let (start_distance, closest) = (start_distance?, closest?);
    if closest.1 >= start_distance.0 {
        table.error(
            &table.span(),
            "the walk must turn (`closest`) nearer the base than it starts (`start_distance`)",
        );
        return None;
    }
    Some(WalkIn {
        person: person?.to_string(),
        angle_deg: angle_deg?,
        start_distance,
        closest,
        speed: speed?,
        start: start?,
    })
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

/// A hand reach: the person stands `distance` from the robot's base in the direction
/// `angle_deg`, facing it, and the right palm arrives at `arrival` (after a reach of
/// `duration`) at a point of the robot at its starting posture: the EE, or a point drawn
/// along a link's axis. The base scene's person needs a `[[person.reach]]`, whose first
/// entry this sets.
#[derive(Debug, Clone, PartialEq)]
pub struct HandReach {
    pub person: String,
    pub angle_deg: (f64, f64),
    pub distance: (f64, f64),
    pub arrival: (f64, f64),
    pub duration: (f64, f64),
    /// What the hand may reach for: the EE and the links' axes (world, at the robot's
    /// starting posture; the EE's ends coincide), each as (name, a, b).
    pub targets: Vec<(String, [f64; 3], [f64; 3])>,
}

impl HandReach {
    pub const DEFAULT_ANGLE_DEG: (f64, f64) = (0.0, 360.0);
    pub const DEFAULT_DISTANCE: (f64, f64) = (0.9, 1.3);
    pub const DEFAULT_ARRIVAL: (f64, f64) = (1.0, 2.0);
    pub const DEFAULT_DURATION: (f64, f64) = (0.25, 0.6);
}

/// One drawn hand reach.
#[derive(Debug, Clone, PartialEq)]
pub struct HandReachDraw {
    pub person: String,
    pub angle_deg: f64,
    pub distance: f64,
    pub arrival: f64,
    pub duration: f64,
    /// The target's name (`ee` or a link) and the point the palm reaches for.
    pub target: String,
    pub point: [f64; 3],
}

impl HandReachDraw {
    /// The drawn quantities by name, for a sweep's table (the target's index among the
    /// family's targets is not a quantity: its point is).
    pub fn parameters(&self) -> [(String, f64); 7] {
        let name = |q: &str| format!("{}.{q}", self.person);
        [
            (name("angle_deg"), self.angle_deg),
            (name("distance"), self.distance),
            (name("arrival"), self.arrival),
            (name("duration"), self.duration),
            (name("target_x"), self.point[0]),
            (name("target_y"), self.point[1]),
            (name("target_z"), self.point[2]),
        ]
    }

    /// The scene settings that make this reach.
    pub fn settings(&self) -> Vec<String> {
        let angle = self.angle_deg.to_radians();
        let key = |k: &str| format!("person.{}.{k}", self.person);
        let heading = (self.angle_deg + 180.0).rem_euclid(360.0);
        vec![
            format!(
                "{}=[{:?}, {:?}]",
                key("position"),
                self.distance * angle.cos(),
                self.distance * angle.sin()
            ),
            format!("{}={heading:?}", key("heading_deg")),
            format!("{}={:?}", key("reach.0.t"), self.arrival),
            format!("{}={:?}", key("reach.0.duration"), self.duration),
            format!(
                "{}=[{:?}, {:?}, {:?}]",
                key("reach.0.point"),
                self.point[0],
                self.point[1],
                self.point[2]
            ),
        ]
    }
}

impl HandReach {
    /// Draw `run`'s reach, from the stream of approach number `index` under `draw_seed`.
    pub fn draw(&self, draw_seed: u64, index: usize) -> HandReachDraw {
        let mut rng = ChaCha8Rng::seed_from_u64(stream_seed(draw_seed, Stream::Approach(index)));
        let mut unit = || -> f64 { rng.random() };
        let mut within = |(low, high): (f64, f64)| low + unit() * (high - low);
        let (angle_deg, distance) = (within(self.angle_deg), within(self.distance));
        let (arrival, duration) = (within(self.arrival), within(self.duration));
        let pick = within((0.0, self.targets.len() as f64)) as usize;
        let (name, a, b) = &self.targets[pick.min(self.targets.len() - 1)];
        let s = within((0.0, 1.0));
        HandReachDraw {
            person: self.person.clone(),
            angle_deg,
            distance,
            arrival,
            duration,
            target: name.clone(),
            point: [0, 1, 2].map(|k| a[k] + s * (b[k] - a[k])),
        }
    }
}

/// Reads an `[[approach]]` table of kind `reach`; `robot` gives the targets (the EE and the
/// links' capsule axes at the starting posture, by name).
pub(crate) fn read_reach(
    table: &Table<'_, '_>,
    robot: &[(String, [f64; 3], [f64; 3])],
) -> Option<HandReach> {
    let person = table.str("person", "the [[person]] of the base scene that reaches");
    let angle_deg = interval(
        table,
        "angle_deg",
        HandReach::DEFAULT_ANGLE_DEG,
        &|_| true,
        "in degrees",
    );
    let positive = |x: f64| x > 0.0;
    let distance = interval(
        table,
        "distance",
        HandReach::DEFAULT_DISTANCE,
        &positive,
        "> 0 (m)",
    );
    let arrival = interval(
        table,
        "arrival",
        HandReach::DEFAULT_ARRIVAL,
        &positive,
        "> 0 (s)",
    );
    let duration = interval(
        table,
        "duration",
        HandReach::DEFAULT_DURATION,
        &positive,
        "> 0 (s)",
    );
    let targets = match table.opt_str("target") {
        None | Some(("any", _)) => robot.to_vec(),
        Some((name, span)) => match robot.iter().find(|t| t.0 == name) {
            Some(target) => vec![target.clone()],
            None => {
                let names: Vec<&str> = robot.iter().map(|t| t.0.as_str()).collect();
                table.error(
                    &span,
                    format!(
                        "`target` = \"{name}\" is not one of: any, {}",
                        names.join(", ")
                    ),
                );
                return None;
            }
        },
    };
    table.finish();
    let (arrival, duration) = (arrival?, duration?);
    if duration.1 > arrival.0 {
        table.error(
            &table.span(),
            "a reach must start at t >= 0: keep `duration` at most `arrival`",
        );
        return None;
    }
    Some(HandReach {
        person: person?.to_string(),
        angle_deg: angle_deg?,
        distance: distance?,
        arrival,
        duration,
        targets,
    })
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

/// A people generator of a family (`[[approach]]`).
#[derive(Debug, Clone, PartialEq)]
pub enum Approach {
    WalkIn(WalkIn),
    Reach(HandReach),
}

/// One drawn approach.
#[derive(Debug, Clone, PartialEq)]
pub enum ApproachDraw {
    WalkIn(WalkInDraw),
    Reach(HandReachDraw),
}

impl Approach {
    /// The person it moves.
    pub fn person(&self) -> &str {
        match self {
            Approach::WalkIn(w) => &w.person,
            Approach::Reach(r) => &r.person,
        }
    }

    /// Draw `run`'s approach, from the stream of approach number `index` under `draw_seed`.
    pub fn draw(&self, draw_seed: u64, index: usize) -> ApproachDraw {
        match self {
            Approach::WalkIn(w) => ApproachDraw::WalkIn(w.draw(draw_seed, index)),
            Approach::Reach(r) => ApproachDraw::Reach(r.draw(draw_seed, index)),
        }
    }

    /// The approach with every quantity at the low (`high` false) or high end of its range
    /// (a reach at its first target's first end), for validation.
    pub(crate) fn extreme(&self, high: bool) -> ApproachDraw {
        let at = |(low, top): (f64, f64)| if high { top } else { low };
        match self {
            Approach::WalkIn(w) => ApproachDraw::WalkIn(WalkInDraw {
                person: w.person.clone(),
                angle_deg: at(w.angle_deg),
                start_distance: at(w.start_distance),
                closest: at(w.closest),
                speed: at(w.speed),
                start: at(w.start),
            }),
            Approach::Reach(r) => ApproachDraw::Reach(HandReachDraw {
                person: r.person.clone(),
                angle_deg: at(r.angle_deg),
                distance: at(r.distance),
                arrival: at(r.arrival),
                duration: at(r.duration),
                target: r.targets[0].0.clone(),
                point: if high { r.targets[0].2 } else { r.targets[0].1 },
            }),
        }
    }
}

impl ApproachDraw {
    /// The drawn quantities by name, for a sweep's table.
    pub fn parameters(&self) -> Vec<(String, f64)> {
        match self {
            ApproachDraw::WalkIn(w) => w.parameters().to_vec(),
            ApproachDraw::Reach(r) => r.parameters().to_vec(),
        }
    }

    /// The scene settings that make it.
    pub fn settings(&self) -> Vec<String> {
        match self {
            ApproachDraw::WalkIn(w) => w.settings(),
            ApproachDraw::Reach(r) => r.settings(),
        }
    }
}

/// Reads an `[[approach]]` table of either kind.
pub(crate) fn read(
    table: &Table<'_, '_>,
    robot: &[(String, [f64; 3], [f64; 3])],
) -> Option<Approach> {
    #[derive(Clone, Copy)]
    enum Kind {
        WalkIn,
        Reach,
    }
    let kind = table.kind_choice(
        "kind",
        None,
        &[("walk_in", Kind::WalkIn), ("reach", Kind::Reach)],
    )?;
    match kind {
        Kind::WalkIn => read_walk_in(table).map(Approach::WalkIn),
        Kind::Reach => read_reach(table, robot).map(Approach::Reach),
    }
}
