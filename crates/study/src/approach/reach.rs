//! Hand reaches: a person stands near the robot and reaches for a point of it.

use workcell_scene::reader::Table;

use super::common::{
    DURATION_NEED, LENGTH_NEED, interval, is_duration, is_length, person, pick_target, targets,
    toml_point, within,
};
use crate::cell::{BaseCell, RobotCapsule, StandingFigure, Target};

/// A hand reach: the person stands `distance` from the robot's base in the direction
/// `angle_deg`, facing it, and the right palm arrives at `arrival` (after a reach of
/// `duration`) at a point of the robot at its starting posture: the EE, or a point drawn
/// along a link's axis. A stance whose figure (arms hanging) comes within `clearance` of the
/// robot at its starting posture is drawn again, so that no run starts in contact. The base
/// scene's person needs a `[[person.reach]]`, whose first entry this sets.
#[derive(Debug, Clone, PartialEq)]
pub struct HandReach {
    pub person: String,
    pub angle_deg: (f64, f64),
    pub distance: (f64, f64),
    pub arrival: (f64, f64),
    pub duration: (f64, f64),
    /// What the hand may reach for.
    pub targets: Vec<Target>,
    /// The smallest gap between the standing figure and the robot (m).
    pub clearance: f64,
    stance: Option<Stance>,
}

/// What a stance is checked against: the figure and the robot at its starting posture.
#[derive(Debug, Clone, PartialEq)]
struct Stance {
    figure: StandingFigure,
    robot: Vec<RobotCapsule>,
}

impl HandReach {
    pub const DEFAULT_ANGLE_DEG: (f64, f64) = (0.0, 360.0);
    pub const DEFAULT_DISTANCE: (f64, f64) = (0.9, 1.3);
    pub const DEFAULT_ARRIVAL: (f64, f64) = (1.0, 2.0);
    pub const DEFAULT_DURATION: (f64, f64) = (0.25, 0.6);
    pub const DEFAULT_CLEARANCE: f64 = 0.05;
    /// The unit numbers a search's draw takes, by name.
    pub(super) const COORDINATES: [&'static str; 6] = [
        "angle_deg",
        "distance",
        "arrival",
        "duration",
        "target",
        "target_along",
    ];
    /// How far a search's stance is moved out at a time, when it is not clear (m).
    const STANCE_STEP: f64 = 0.01;
    /// Stances drawn before the last one is kept (the family's validation makes sure the
    /// ranges hold clear stances, so this is not reached in practice).
    const STANCE_TRIES: usize = 1000;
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
            format!("{}={}", key("reach.0.point"), toml_point(&self.point)),
        ]
    }
}

impl HandReach {
    /// The gap between the figure standing at (`angle_deg`, `distance`), facing the base,
    /// and the robot (infinite without a base scene to check against).
    fn gap(&self, angle_deg: f64, distance: f64) -> f64 {
        let Some(stance) = &self.stance else {
            return f64::INFINITY;
        };
        let angle = angle_deg.to_radians();
        stance.figure.clearance(
            distance * angle.cos(),
            distance * angle.sin(),
            angle + std::f64::consts::PI,
            &stance.robot,
        )
    }

    /// Draws a reach from unit numbers: stances until one clears the robot, then the
    /// timing and the target.
    pub(super) fn draw(&self, unit: &mut dyn FnMut() -> f64) -> HandReachDraw {
        let mut stance = (within(unit, self.angle_deg), within(unit, self.distance));
        for _ in 1..Self::STANCE_TRIES {
            if self.gap(stance.0, stance.1) >= self.clearance {
                break;
            }
            stance = (within(unit, self.angle_deg), within(unit, self.distance));
        }
        let (arrival, duration) = (within(unit, self.arrival), within(unit, self.duration));
        let (target, point) = pick_target(unit, &self.targets);
        HandReachDraw {
            person: self.person.clone(),
            angle_deg: stance.0,
            distance: stance.1,
            arrival,
            duration,
            target,
            point,
        }
    }

    /// A reach from one unit number per coordinate, for a search: a stance that is not
    /// clear of the robot is moved out along its direction, 1 cm at a time, as far as the
    /// range allows (redrawing it would make the draw a function of more numbers).
    pub(super) fn draw_at(&self, units: &[f64]) -> HandReachDraw {
        let angle_deg = within(&mut || units[0], self.angle_deg);
        let mut distance = within(&mut || units[1], self.distance);
        while self.gap(angle_deg, distance) < self.clearance && distance < self.distance.1 {
            distance = (distance + Self::STANCE_STEP).min(self.distance.1);
        }
        let mut rest = units[2..].iter().copied();
        let mut unit = || rest.next().expect("one unit number per coordinate");
        let (arrival, duration) = (
            within(&mut unit, self.arrival),
            within(&mut unit, self.duration),
        );
        let (target, point) = pick_target(&mut unit, &self.targets);
        HandReachDraw {
            person: self.person.clone(),
            angle_deg,
            distance,
            arrival,
            duration,
            target,
            point,
        }
    }

    /// Every quantity at the low or high end of its range, for validation.
    pub(super) fn extreme(&self, high: bool) -> HandReachDraw {
        let at = |(low, top): (f64, f64)| if high { top } else { low };
        let target = if high {
            self.targets.last()
        } else {
            self.targets.first()
        };
        HandReachDraw {
            person: self.person.clone(),
            angle_deg: at(self.angle_deg),
            distance: at(self.distance),
            arrival: at(self.arrival),
            duration: at(self.duration),
            target: target.map_or(String::new(), |t| t.name.clone()),
            point: target.map_or([0.0; 3], |t| if high { t.b } else { t.a }),
        }
    }
}

/// Reads an `[[approach]]` table of kind `reach`.
pub(super) fn read(table: &Table<'_, '_>, base: Option<&BaseCell>) -> Option<HandReach> {
    let person = person(table, base, "the [[person]] of the base scene that reaches");
    let angle_deg = interval(
        table,
        "angle_deg",
        HandReach::DEFAULT_ANGLE_DEG,
        &|_| true,
        "in degrees",
    );
    let distance = interval(
        table,
        "distance",
        HandReach::DEFAULT_DISTANCE,
        &is_length,
        LENGTH_NEED,
    );
    let arrival = interval(
        table,
        "arrival",
        HandReach::DEFAULT_ARRIVAL,
        &is_duration,
        DURATION_NEED,
    );
    let duration = interval(
        table,
        "duration",
        HandReach::DEFAULT_DURATION,
        &is_duration,
        DURATION_NEED,
    );
    let clearance = table.checked_f64(
        "clearance",
        Some(HandReach::DEFAULT_CLEARANCE),
        |c| c.is_finite() && c >= 0.0,
        ">= 0 (m)",
    );
    let targets = targets(table, "target", base);
    table.finish();
    let (arrival, duration) = (arrival?, duration?);
    if duration.1 > arrival.0 {
        table.error(
            &table.span(),
            "a reach must start at t >= 0: keep `duration` at most `arrival`",
        );
        return None;
    }
    let (person, figure) = person?;
    let reach = HandReach {
        person,
        angle_deg: angle_deg?,
        distance: distance?,
        arrival,
        duration,
        targets: if base.is_some() { targets? } else { Vec::new() },
        clearance: clearance?,
        stance: base.zip(figure).map(|(base, figure)| Stance {
            figure: StandingFigure::of(figure),
            robot: base.capsules.clone(),
        }),
    };
    // The ranges must hold stances that clear the robot: a grid over them, one clear
    // point at least.
    let grid = 24;
    let clear = (0..grid).any(|i| {
        (0..=4).any(|j| {
            let a = reach.angle_deg.0
                + (reach.angle_deg.1 - reach.angle_deg.0) * (i as f64 + 0.5) / grid as f64;
            let d = reach.distance.0 + (reach.distance.1 - reach.distance.0) * j as f64 / 4.0;
            reach.gap(a, d) >= reach.clearance
        })
    });
    if !clear {
        table.error(
            &table.span(),
            format!(
                "no stance in `angle_deg` x `distance` keeps the person {} m clear of the \
                 robot at its starting posture: stand further out",
                reach.clearance
            ),
        );
        return None;
    }
    Some(reach)
}
