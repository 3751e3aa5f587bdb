//! Object approaches: an obstacle of the base scene comes at a point of the robot along a
//! straight or bowed path, waits there and goes back the way it came.

use nalgebra::{UnitQuaternion, Vector3};
use workcell_scene::reader::Table;

use super::common::{
    DURATION_NEED, LENGTH_NEED, LENGTH_OR_ZERO_NEED, SPEED_NEED, TIME_OR_ZERO_NEED, interval,
    is_duration, is_length, is_length_or_zero, is_speed, is_time_or_zero, missing, pick_target,
    targets, toml_point, within,
};
use crate::cell::{BaseCell, Target};

/// An object approach: the obstacle starts `start_distance` from a point of the robot at its
/// starting posture (the EE, or a point drawn along a link's axis), in the direction given by
/// `azimuth_deg` (about the vertical, 0° along the world x axis) and `elevation_deg` (above
/// the horizontal). At `start` it sets off towards the point at `speed` and stops `closest`
/// short of it, waits `dwell` seconds, and goes back to where it started. `bend` bows the
/// path sideways: its middle lies `bend` times the path's length off the straight line, to a
/// side drawn all around it (0 keeps it straight). The obstacle keeps the orientation it has
/// at the start of its base scene script.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectApproach {
    /// The `[[obstacle]]` of the base scene that moves.
    pub obstacle: String,
    pub targets: Vec<Target>,
    pub azimuth_deg: (f64, f64),
    pub elevation_deg: (f64, f64),
    pub start_distance: (f64, f64),
    pub closest: (f64, f64),
    pub speed: (f64, f64),
    pub start: (f64, f64),
    pub bend: (f64, f64),
    pub dwell: (f64, f64),
    /// The obstacle's orientation (roll, pitch, yaw; degrees) at the start of its script.
    rpy_deg: [f64; 3],
}

impl ObjectApproach {
    pub const DEFAULT_AZIMUTH_DEG: (f64, f64) = (0.0, 360.0);
    pub const DEFAULT_ELEVATION_DEG: (f64, f64) = (0.0, 60.0);
    pub const DEFAULT_START_DISTANCE: (f64, f64) = (0.6, 1.0);
    pub const DEFAULT_CLOSEST: (f64, f64) = (0.0, 0.15);
    pub const DEFAULT_SPEED: (f64, f64) = (0.2, 0.8);
    pub const DEFAULT_START: (f64, f64) = (0.5, 1.5);
    pub const DEFAULT_BEND: (f64, f64) = (0.0, 0.3);
    pub const DEFAULT_DWELL: (f64, f64) = (0.5, 0.5);
    /// Straight segments a bowed path is made of.
    const SEGMENTS: usize = 8;
    /// The unit numbers a draw takes, by name.
    pub(super) const COORDINATES: [&'static str; 11] = [
        "azimuth_deg",
        "elevation_deg",
        "start_distance",
        "closest",
        "speed",
        "start",
        "bend",
        "bend_side_deg",
        "dwell",
        "target",
        "target_along",
    ];
}

/// One drawn object approach.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectApproachDraw {
    pub obstacle: String,
    pub azimuth_deg: f64,
    pub elevation_deg: f64,
    pub start_distance: f64,
    pub closest: f64,
    pub speed: f64,
    pub start: f64,
    pub bend: f64,
    /// The side the path bows to, about its line (degrees; 0 is up, or along +y for a
    /// vertical path).
    pub bend_side_deg: f64,
    pub dwell: f64,
    /// The target's name and the point the path aims at.
    pub target: String,
    pub point: [f64; 3],
    rpy_deg: [f64; 3],
}

impl ObjectApproachDraw {
    /// The drawn quantities by name (`<obstacle>.azimuth_deg`, …), for a sweep's table.
    pub fn parameters(&self) -> Vec<(String, f64)> {
        let name = |q: &str| format!("{}.{q}", self.obstacle);
        vec![
            (name("azimuth_deg"), self.azimuth_deg),
            (name("elevation_deg"), self.elevation_deg),
            (name("start_distance"), self.start_distance),
            (name("closest"), self.closest),
            (name("speed"), self.speed),
            (name("start"), self.start),
            (name("bend"), self.bend),
            (name("dwell"), self.dwell),
            (name("target_x"), self.point[0]),
            (name("target_y"), self.point[1]),
            (name("target_z"), self.point[2]),
        ]
    }

    /// The points of the way in, from the start to `closest` short of the target.
    pub fn path(&self) -> Vec<Vector3<f64>> {
        let (azimuth, elevation) = (
            self.azimuth_deg.to_radians(),
            self.elevation_deg.to_radians(),
        );
        let out = Vector3::new(
            elevation.cos() * azimuth.cos(),
            elevation.cos() * azimuth.sin(),
            elevation.sin(),
        );
        let target = Vector3::from(self.point);
        let (from, to) = (
            target + out * self.start_distance,
            target + out * self.closest,
        );
        if self.bend == 0.0 {
            return vec![from, to];
        }
        // Two directions across the path: "up" (the vertical less its share along the
        // path) and the one beside it.
        let reference = if out.z.abs() > 0.999 {
            Vector3::y()
        } else {
            Vector3::z()
        };
        let up = (reference - out * reference.dot(&out)).normalize();
        let beside = out.cross(&up);
        let side = self.bend_side_deg.to_radians();
        let across = up * side.cos() + beside * side.sin();
        // A quadratic Bézier curve bows half as far as its control point lies off the line.
        let length = (to - from).norm();
        let control = (from + to) / 2.0 + across * (2.0 * self.bend * length);
        (0..=ObjectApproach::SEGMENTS)
            .map(|k| {
                let s = k as f64 / ObjectApproach::SEGMENTS as f64;
                from * (1.0 - s).powi(2) + control * (2.0 * s * (1.0 - s)) + to * (s * s)
            })
            .collect()
    }

    /// The scene settings that make this approach: the obstacle's waypoints, timed by the
    /// speed along the path, in and back.
    pub fn settings(&self) -> Vec<String> {
        let path = self.path();
        let mut timed = vec![(self.start, path[0])];
        let mut t = self.start;
        for pair in path.windows(2) {
            t += (pair[1] - pair[0]).norm() / self.speed;
            timed.push((t, pair[1]));
        }
        let arrived = t;
        t += self.dwell;
        timed.push((t, path[path.len() - 1]));
        for pair in path.windows(2).rev() {
            t += (pair[1] - pair[0]).norm() / self.speed;
            timed.push((t, pair[0]));
        }
        debug_assert!(arrived > self.start);
        let items: Vec<String> = timed
            .iter()
            .enumerate()
            .map(|(k, (t, p))| {
                let pose = if k == 0 {
                    format!(", rpy_deg = {}", toml_point(&self.rpy_deg))
                } else {
                    String::new()
                };
                format!(
                    "{{ t = {t:?}, position = {}{pose} }}",
                    toml_point(&[p.x, p.y, p.z])
                )
            })
            .collect();
        let key = |k: &str| format!("obstacle.{}.motion.{k}", self.obstacle);
        vec![
            format!("{}=\"linear\"", key("interpolation")),
            format!("{}=\"hold\"", key("after")),
            format!("{}=[{}]", key("waypoints"), items.join(", ")),
        ]
    }
}

impl ObjectApproach {
    /// Draws an approach from unit numbers.
    pub(super) fn draw(&self, unit: &mut dyn FnMut() -> f64) -> ObjectApproachDraw {
        let azimuth_deg = within(unit, self.azimuth_deg);
        let elevation_deg = within(unit, self.elevation_deg);
        let start_distance = within(unit, self.start_distance);
        let closest = within(unit, self.closest);
        let speed = within(unit, self.speed);
        let start = within(unit, self.start);
        let bend = within(unit, self.bend);
        let bend_side_deg = within(unit, (0.0, 360.0));
        let dwell = within(unit, self.dwell);
        let (target, point) = pick_target(unit, &self.targets);
        ObjectApproachDraw {
            obstacle: self.obstacle.clone(),
            azimuth_deg,
            elevation_deg,
            start_distance,
            closest,
            speed,
            start,
            bend,
            bend_side_deg,
            dwell,
            target,
            point,
            rpy_deg: self.rpy_deg,
        }
    }
}

/// Reads an `[[approach]]` table of kind `object`.
pub(super) fn read(table: &Table<'_, '_>, base: Option<&BaseCell>) -> Option<ObjectApproach> {
    let name = table.str("obstacle", "the [[obstacle]] of the base scene that moves");
    let obstacle = match (name, base) {
        (Some(name), Some(base)) => match base.obstacle(name) {
            Some(o) if o.is_static => {
                let span = table.raw("obstacle").map_or(table.span(), |(_, s)| s);
                table.error(
                    &span,
                    format!("obstacle \"{name}\" is `static`, part of the cell: it cannot move"),
                );
                None
            }
            Some(o) => Some(Some(o)),
            None => {
                let names = base.obstacles.iter().map(|o| o.name.as_str());
                missing(table, "obstacle", name, names);
                None
            }
        },
        (Some(_), None) => Some(None),
        (None, _) => None,
    };
    let any = |_: f64| true;
    let azimuth_deg = interval(
        table,
        "azimuth_deg",
        ObjectApproach::DEFAULT_AZIMUTH_DEG,
        &any,
        "in degrees",
    );
    let elevation_deg = interval(
        table,
        "elevation_deg",
        ObjectApproach::DEFAULT_ELEVATION_DEG,
        &|x| (-90.0..=90.0).contains(&x),
        "in -90..90 degrees",
    );
    let start_distance = interval(
        table,
        "start_distance",
        ObjectApproach::DEFAULT_START_DISTANCE,
        &is_length,
        LENGTH_NEED,
    );
    let closest = interval(
        table,
        "closest",
        ObjectApproach::DEFAULT_CLOSEST,
        &is_length_or_zero,
        LENGTH_OR_ZERO_NEED,
    );
    let speed = interval(
        table,
        "speed",
        ObjectApproach::DEFAULT_SPEED,
        &is_speed,
        SPEED_NEED,
    );
    let start = interval(
        table,
        "start",
        ObjectApproach::DEFAULT_START,
        &is_time_or_zero,
        TIME_OR_ZERO_NEED,
    );
    let bend = interval(
        table,
        "bend",
        ObjectApproach::DEFAULT_BEND,
        &|x| (0.0..=1.0).contains(&x),
        "in 0..1 (of the path's length)",
    );
    let dwell = interval(
        table,
        "dwell",
        ObjectApproach::DEFAULT_DWELL,
        &is_duration,
        DURATION_NEED,
    );
    let targets = targets(table, "target", base);
    table.finish();
    let (start_distance, closest) = (start_distance?, closest?);
    if closest.1 >= start_distance.0 {
        table.error(
            &table.span(),
            "the path must end (`closest`) nearer the target than it starts (`start_distance`)",
        );
        return None;
    }
    let obstacle = obstacle?;
    let rpy_deg = obstacle.map_or([0.0; 3], |o| {
        let rotation: UnitQuaternion<f64> = o.motion.waypoints()[0].orientation;
        let (r, p, y) = rotation.euler_angles();
        [r.to_degrees(), p.to_degrees(), y.to_degrees()]
    });
    Some(ObjectApproach {
        obstacle: name?.to_string(),
        targets: if base.is_some() { targets? } else { Vec::new() },
        azimuth_deg: azimuth_deg?,
        elevation_deg: elevation_deg?,
        start_distance,
        closest,
        speed: speed?,
        start: start?,
        bend: bend?,
        dwell: dwell?,
        rpy_deg,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn approach(bend: f64) -> ObjectApproachDraw {
        ObjectApproachDraw {
            obstacle: "box".into(),
            azimuth_deg: 90.0,
            elevation_deg: 30.0,
            start_distance: 1.0,
            closest: 0.1,
            speed: 0.5,
            start: 1.0,
            bend,
            bend_side_deg: 90.0,
            dwell: 0.5,
            target: "ee".into(),
            point: [0.5, 0.0, 0.8],
            rpy_deg: [0.0; 3],
        }
    }

    #[test]
    fn a_straight_path_runs_from_its_direction_to_short_of_the_target() {
        let path = approach(0.0).path();
        assert_eq!(path.len(), 2);
        let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
        let target = Vector3::new(0.5, 0.0, 0.8);
        let out = Vector3::new(0.0, c, s);
        assert!((path[0] - (target + out)).norm() < 1e-12);
        assert!((path[1] - (target + out * 0.1)).norm() < 1e-12);
    }

    #[test]
    fn a_bowed_path_keeps_its_ends_and_bows_by_its_share_of_the_length() {
        let (straight, bowed) = (approach(0.0).path(), approach(0.25).path());
        assert!((bowed[0] - straight[0]).norm() < 1e-12);
        assert!((bowed[bowed.len() - 1] - straight[1]).norm() < 1e-12);
        let (from, to) = (straight[0], straight[1]);
        let middle = bowed[bowed.len() / 2];
        let off = (middle - (from + to) / 2.0).norm();
        assert!((off - 0.25 * 0.9).abs() < 1e-12, "{off}");
        // Sideways: across the line.
        assert!((middle - (from + to) / 2.0).dot(&(to - from)).abs() < 1e-12);
    }

    #[test]
    fn the_waypoints_go_in_at_the_speed_wait_and_come_back() {
        let settings = approach(0.0).settings();
        let waypoints = settings
            .iter()
            .find_map(|s| s.strip_prefix("obstacle.box.motion.waypoints="))
            .expect("waypoints");
        let times: Vec<f64> = waypoints
            .split("t = ")
            .skip(1)
            .map(|s| s.split(',').next().unwrap().trim().parse().unwrap())
            .collect();
        // 0.9 m at 0.5 m/s, 0.5 s there, and back.
        assert_eq!(times.len(), 4);
        assert!((times[0] - 1.0).abs() < 1e-12);
        assert!((times[1] - 2.8).abs() < 1e-12);
        assert!((times[2] - 3.3).abs() < 1e-12);
        assert!((times[3] - 5.1).abs() < 1e-12);
    }
}
