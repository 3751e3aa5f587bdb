//! Walk-ins: a person walks straight at the robot from a drawn direction and turns back,
//! perhaps after standing there to reach for the robot.

use workcell_scene::reader::Table;

use super::common::{
    DURATION_NEED, LENGTH_NEED, SPEED_NEED, TIME_OR_ZERO_NEED, interval, is_duration, is_length,
    is_speed, is_time_or_zero, person, pick_target, targets, toml_point, within,
};
use crate::cell::{BaseCell, StandingFigure, Target};

/// A walk-in: the person starts `start_distance` from the robot's base in the direction
/// `angle_deg` (0° along the world x axis, counter-clockwise), walks straight towards the
/// base at `speed`, setting off at `start`, as far as `closest` from it, turns there and
/// walks back to where it started. With a reach ([`ArrivalReach`]) it stands at the turn
/// while the right hand reaches for the robot and comes back, then walks back. Every quantity is an interval `[low, high]` drawn uniformly (a single
/// number fixes it).
#[derive(Debug, Clone, PartialEq)]
pub struct WalkIn {
    /// The `[[person]]` of the base scene that walks.
    pub person: String,
    pub angle_deg: (f64, f64),
    pub start_distance: (f64, f64),
    pub closest: (f64, f64),
    pub speed: (f64, f64),
    pub start: (f64, f64),
    pub reach: Option<ArrivalReach>,
}

/// A reach at the end of a walk-in: the right palm goes from its rest to a point of the
/// robot at its starting posture (a drawn target), at a mean speed `speed` (the straight
/// distance over the reach's duration), stays there `hold` seconds and goes back to rest.
#[derive(Debug, Clone, PartialEq)]
pub struct ArrivalReach {
    pub targets: Vec<Target>,
    pub speed: (f64, f64),
    pub hold: (f64, f64),
    /// The walker, to find where its palm rests when the walk ends.
    figure: Option<StandingFigure>,
}

impl WalkIn {
    /// The full circle, 2.5–3.5 m out, as close as 0.6–1.2 m to the base, at 0.8–2.0 m/s,
    /// setting off in the first second.
    pub const DEFAULT_ANGLE_DEG: (f64, f64) = (0.0, 360.0);
    pub const DEFAULT_START_DISTANCE: (f64, f64) = (2.5, 3.5);
    pub const DEFAULT_CLOSEST: (f64, f64) = (0.6, 1.2);
    pub const DEFAULT_SPEED: (f64, f64) = (0.8, 2.0);
    pub const DEFAULT_START: (f64, f64) = (0.0, 1.0);
    /// A reach at 1–2 m/s, held for 0.5 s.
    pub const DEFAULT_REACH_SPEED: (f64, f64) = (1.0, 2.0);
    pub const DEFAULT_REACH_HOLD: (f64, f64) = (0.5, 0.5);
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
    pub reach: Option<ArrivalReachDraw>,
}

/// One drawn reach at the end of a walk-in.
#[derive(Debug, Clone, PartialEq)]
pub struct ArrivalReachDraw {
    /// The target's name (`ee` or a link) and the point the palm reaches for.
    pub target: String,
    pub point: [f64; 3],
    pub speed: f64,
    pub hold: f64,
    /// When the walk ends and the reach begins (s), and how long the palm takes each way.
    pub begins: f64,
    pub duration: f64,
}

impl WalkInDraw {
    /// The drawn quantities by name (`<person>.angle_deg`, …), for a sweep's table.
    pub fn parameters(&self) -> Vec<(String, f64)> {
        let name = |q: &str| format!("{}.{q}", self.person);
        let mut out = vec![
            (name("angle_deg"), self.angle_deg),
            (name("start_distance"), self.start_distance),
            (name("closest"), self.closest),
            (name("speed"), self.speed),
            (name("start"), self.start),
        ];
        if let Some(reach) = &self.reach {
            out.extend([
                (name("reach_speed"), reach.speed),
                (name("reach_hold"), reach.hold),
                (name("target_x"), reach.point[0]),
                (name("target_y"), reach.point[1]),
                (name("target_z"), reach.point[2]),
            ]);
        }
        out
    }

    /// The ground point `r` from the base along the walk's direction.
    fn point(&self, r: f64) -> [f64; 2] {
        let angle = self.angle_deg.to_radians();
        [r * angle.cos(), r * angle.sin()]
    }

    /// Facing the robot from the walk's direction (degrees).
    fn facing_robot(&self) -> f64 {
        (self.angle_deg + 180.0).rem_euclid(360.0)
    }

    /// The scene settings that make this walk.
    pub fn settings(&self) -> Vec<String> {
        // Facing the robot while it stands; walking, a person faces the way it walks.
        let key = |k: &str| format!("person.{}.{k}", self.person);
        let mut settings = vec![
            format!(
                "{}={}",
                key("position"),
                toml_point(&self.point(self.start_distance))
            ),
            format!("{}={:?}", key("heading_deg"), self.facing_robot()),
            format!("{}={:?}", key("walk.speed"), self.speed),
            format!("{}={:?}", key("walk.start"), self.start),
        ];
        let turn = toml_point(&self.point(self.closest));
        match &self.reach {
            None => settings.push(format!(
                "{}=[{turn}, {}]",
                key("walk.waypoints"),
                toml_point(&self.point(self.start_distance))
            )),
            Some(reach) => {
                let arrive = reach.begins + reach.duration;
                let back = arrive + reach.hold + reach.duration;
                // Standing at the turn while the hand goes out, holds and comes back.
                let wait = 2.0 * reach.duration + reach.hold;
                settings.extend([
                    format!(
                        "{}=[{{ point = {turn}, wait = {wait:?} }}, {}]",
                        key("walk.waypoints"),
                        toml_point(&self.point(self.start_distance))
                    ),
                    format!(
                        "{}=[{{ t = {arrive:?}, point = {}, duration = {:?} }}, \
                         {{ t = {back:?}, point = \"rest\", duration = {:?} }}]",
                        key("reach"),
                        toml_point(&reach.point),
                        reach.duration,
                        reach.duration
                    ),
                ]);
            }
        }
        settings
    }
}

impl WalkIn {
    /// The unit numbers a draw takes, by name.
    pub(super) fn coordinates(&self) -> Vec<&'static str> {
        let mut names = vec!["angle_deg", "start_distance", "closest", "speed", "start"];
        if self.reach.is_some() {
            names.extend(["target", "target_along", "reach_speed", "reach_hold"]);
        }
        names
    }

    /// Draws a walk-in from unit numbers.
    pub(super) fn draw(&self, unit: &mut dyn FnMut() -> f64) -> WalkInDraw {
        let mut walk = WalkInDraw {
            person: self.person.clone(),
            angle_deg: within(unit, self.angle_deg),
            start_distance: within(unit, self.start_distance),
            closest: within(unit, self.closest),
            speed: within(unit, self.speed),
            start: within(unit, self.start),
            reach: None,
        };
        if let Some(reach) = &self.reach {
            let (target, point) = pick_target(unit, &reach.targets);
            let (speed, hold) = (within(unit, reach.speed), within(unit, reach.hold));
            let begins = walk.start + (walk.start_distance - walk.closest) / walk.speed;
            // The palm hangs at the side where the walk ends, the person facing the robot.
            let [x, y] = walk.point(walk.closest);
            let rest = reach.figure.as_ref().map_or([x, y, 0.75], |figure| {
                let palm = figure
                    .at(x, y, walk.facing_robot().to_radians())
                    .right_palm_at(0.0);
                [palm.x, palm.y, palm.z]
            });
            let distance = (0..3).map(|k| (point[k] - rest[k]).powi(2)).sum::<f64>();
            walk.reach = Some(ArrivalReachDraw {
                target,
                point,
                speed,
                hold,
                begins,
                // A reach of no length still takes a moment.
                duration: (distance.sqrt() / speed).max(0.05),
            });
        }
        walk
    }
}

/// Reads an `[[approach]]` table of kind `walk_in`.
pub(super) fn read(table: &Table<'_, '_>, base: Option<&BaseCell>) -> Option<WalkIn> {
    let person = person(table, base, "the [[person]] of the base scene that walks");
    let angle_deg = interval(
        table,
        "angle_deg",
        WalkIn::DEFAULT_ANGLE_DEG,
        &|_| true,
        "in degrees",
    );
    let start_distance = interval(
        table,
        "start_distance",
        WalkIn::DEFAULT_START_DISTANCE,
        &is_length,
        LENGTH_NEED,
    );
    let closest = interval(
        table,
        "closest",
        WalkIn::DEFAULT_CLOSEST,
        &is_length,
        LENGTH_NEED,
    );
    let speed = interval(table, "speed", WalkIn::DEFAULT_SPEED, &is_speed, SPEED_NEED);
    let start = interval(
        table,
        "start",
        WalkIn::DEFAULT_START,
        &is_time_or_zero,
        TIME_OR_ZERO_NEED,
    );
    // A reach at arrival when `reach_target` is given.
    let reach = if table.contains("reach_target") {
        let targets = targets(table, "reach_target", base);
        let speed = interval(
            table,
            "reach_speed",
            WalkIn::DEFAULT_REACH_SPEED,
            &is_speed,
            SPEED_NEED,
        );
        let hold = interval(
            table,
            "reach_hold",
            WalkIn::DEFAULT_REACH_HOLD,
            &is_duration,
            DURATION_NEED,
        );
        let figure = person.as_ref().and_then(|(_, p)| p.map(StandingFigure::of));
        Some(match (base, targets, speed, hold) {
            (None, _, Some(speed), Some(hold)) => Some(ArrivalReach {
                targets: Vec::new(),
                speed,
                hold,
                figure: None,
            }),
            (Some(_), Some(targets), Some(speed), Some(hold)) => Some(ArrivalReach {
                targets,
                speed,
                hold,
                figure,
            }),
            _ => None,
        })
    } else {
        for key in ["reach_speed", "reach_hold"] {
            if let Some((_, span)) = table.raw(key) {
                table.error(&span, format!("`{key}` needs `reach_target`"));
            }
        }
        None
    };
    table.finish();
    let (start_distance, closest) = (start_distance?, closest?);
    if closest.1 >= start_distance.0 {
        table.error(
            &table.span(),
            "the walk must turn (`closest`) nearer the base than it starts (`start_distance`)",
        );
        return None;
    }
    let reach = match reach {
        Some(reach) => Some(reach?),
        None => None,
    };
    Some(WalkIn {
        person: person?.0,
        angle_deg: angle_deg?,
        start_distance,
        closest,
        speed: speed?,
        start: start?,
        reach,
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
            reach: None,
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
