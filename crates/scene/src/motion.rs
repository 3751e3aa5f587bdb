//! Motion scripts: timed waypoints with a time law, repeated or held after the last one, and
//! an optional sinusoidal oscillation added on top.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use workcell_model::Pose;

/// How a segment between two waypoints is timed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// Constant speed along each segment.
    Linear,
    /// `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵`: zero velocity and acceleration at every waypoint.
    MinimumJerk,
}

/// What happens after the last waypoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AfterEnd {
    /// Stay at the last waypoint.
    Hold,
    /// Start again from the first waypoint (add the first point at the end for a closed loop).
    Loop,
    /// Run the waypoints backwards to the first, then forwards again, and so on.
    BackAndForth,
}

/// One timed waypoint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoint {
    /// Time in seconds from the start of the run.
    pub time: f64,
    pub position: Vector3<f64>,
    pub orientation: UnitQuaternion<f64>,
}

/// A sinusoidal offset `amplitude · sin(ω t + φ)` added to a script's position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Oscillation {
    /// Peak offset per world axis (m).
    pub amplitude: Vector3<f64>,
    /// ω (rad/s).
    pub angular_frequency: f64,
    /// φ (rad).
    pub phase: f64,
}

impl Oscillation {
    /// φ when a script gives none (degrees).
    pub const DEFAULT_PHASE_DEG: f64 = 0.0;

    fn offset(&self, t: f64) -> Vector3<f64> {
        self.amplitude * (self.angular_frequency * t + self.phase).sin()
    }

    fn velocity(&self, t: f64) -> Vector3<f64> {
        self.amplitude * (self.angular_frequency * (self.angular_frequency * t + self.phase).cos())
    }
}

/// A scripted rigid motion. Before the first waypoint the object waits there.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionScript {
    waypoints: Vec<Waypoint>,
    pub interpolation: Interpolation,
    pub after: AfterEnd,
    /// Added to the position at every time (from t = 0), if any.
    pub oscillation: Option<Oscillation>,
}

/// A walk on the floor timed by its speed: from a start point at a start time, each leg
/// takes its length over the speed.
#[derive(Debug, Clone)]
pub struct Walk {
    waypoints: Vec<Waypoint>,
    speed: f64,
}

/// Why a walk cannot go on to a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WalkError {
    /// The point is the one the walk is at.
    Repeats,
    /// The arrival time (s) is not after the last one's (a speed too low or too high for
    /// the distance to give a later time).
    NotLater { arrival: f64, last: f64 },
}

impl Walk {
    /// A walk that starts at `start` at time `begin` (s) and goes at `speed` (m/s).
    pub fn new(start: Vector3<f64>, begin: f64, speed: f64) -> Self {
        Walk {
            waypoints: vec![Waypoint {
                time: begin,
                position: start,
                orientation: UnitQuaternion::identity(),
            }],
            speed,
        }
    }

    /// Walks on to `point`; a point the walk cannot reach later leaves it as it was.
    pub fn to(&mut self, point: Vector3<f64>) -> Result<(), WalkError> {
        let last = self.waypoints.last().expect("starts with the start point");
        let distance = (point - last.position).norm();
        if distance < 1e-9 {
            return Err(WalkError::Repeats);
        }
        let arrival = last.time + distance / self.speed;
        if !arrival.is_finite() || arrival <= last.time {
            return Err(WalkError::NotLater {
                arrival,
                last: last.time,
            });
        }
        self.waypoints.push(Waypoint {
            time: arrival,
            position: point,
            orientation: UnitQuaternion::identity(),
        });
        Ok(())
    }

    /// Stands where the walk is for `seconds` (> 0) before it goes on.
    pub fn wait(&mut self, seconds: f64) {
        let last = *self.waypoints.last().expect("starts with the start point");
        self.waypoints.push(Waypoint {
            time: last.time + seconds,
            ..last
        });
    }

    /// The walk as a script at constant speed on every leg.
    pub fn into_script(self, after: AfterEnd) -> MotionScript {
        MotionScript::new(self.waypoints, Interpolation::Linear, after)
    }
}

/// Linear and angular velocity, world coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Velocity {
    pub linear: Vector3<f64>,
    pub angular: Vector3<f64>,
}

impl MotionScript {
    /// The time law when a script does not name one.
    pub const DEFAULT_INTERPOLATION: Interpolation = Interpolation::Linear;
    /// What happens after the last waypoint when a script does not say.
    pub const DEFAULT_AFTER: AfterEnd = AfterEnd::Hold;

    /// A script that holds one pose forever.
    pub fn fixed(position: Vector3<f64>, orientation: UnitQuaternion<f64>) -> Self {
        MotionScript {
            waypoints: vec![Waypoint {
                time: 0.0,
                position,
                orientation,
            }],
            interpolation: Interpolation::Linear,
            after: AfterEnd::Hold,
            oscillation: None,
        }
    }

    /// A script through `waypoints`, whose times must increase strictly (the scene loader
    /// checks this and reports the offending waypoint).
    pub fn new(waypoints: Vec<Waypoint>, interpolation: Interpolation, after: AfterEnd) -> Self {
        assert!(!waypoints.is_empty(), "a motion script needs a waypoint");
        assert!(
            waypoints.windows(2).all(|w| w[1].time > w[0].time),
            "waypoint times must increase"
        );
        MotionScript {
            waypoints,
            interpolation,
            after,
            oscillation: None,
        }
    }

    /// The same script with `oscillation` added to its position.
    pub fn with_oscillation(mut self, oscillation: Oscillation) -> Self {
        self.oscillation = Some(oscillation);
        self
    }

    pub fn waypoints(&self) -> &[Waypoint] {
        &self.waypoints
    }

    /// True if the script never moves.
    pub fn is_static(&self) -> bool {
        let oscillates = self
            .oscillation
            .is_some_and(|o| o.amplitude != Vector3::zeros() && o.angular_frequency != 0.0);
        !oscillates
            && self
                .waypoints
                .windows(2)
                .all(|w| w[0].position == w[1].position && w[0].orientation == w[1].orientation)
    }

    /// The script time that `t` maps to and d(script time)/dt (−1 while running backwards).
    fn script_time(&self, t: f64) -> (f64, f64) {
        let first = self.waypoints[0].time;
        let last = self.waypoints[self.waypoints.len() - 1].time;
        let period = last - first;
        if t <= first || period <= 0.0 {
            return (first, 0.0);
        }
        match self.after {
            AfterEnd::Hold if t >= last => (last, 0.0),
            AfterEnd::Hold => (t, 1.0),
            AfterEnd::Loop => (first + (t - first).rem_euclid(period), 1.0),
            AfterEnd::BackAndForth => {
                let phase = (t - first).rem_euclid(2.0 * period);
                if phase <= period {
                    (first + phase, 1.0)
                } else {
                    (first + 2.0 * period - phase, -1.0)
                }
            }
        }
    }

    /// Segment index, time-law value s and ds/d(script time) at script time `ts`.
    fn segment(&self, ts: f64) -> (usize, f64, f64) {
        let n = self.waypoints.len();
        if n == 1 || ts >= self.waypoints[n - 1].time {
            return (n.saturating_sub(2), 1.0, 0.0);
        }
        let k = self
            .waypoints
            .partition_point(|w| w.time <= ts)
            .saturating_sub(1)
            .min(n - 2);
        let (t0, t1) = (self.waypoints[k].time, self.waypoints[k + 1].time);
        let duration = t1 - t0;
        let tau = ((ts - t0) / duration).clamp(0.0, 1.0);
        let (s, ds) = match self.interpolation {
            Interpolation::Linear => (tau, 1.0),
            Interpolation::MinimumJerk => {
                let t2 = tau * tau;
                let t3 = t2 * tau;
                (
                    t3 * (10.0 - 15.0 * tau + 6.0 * t2),
                    30.0 * t2 * (1.0 - 2.0 * tau + t2),
                )
            }
        };
        (k, s, ds / duration)
    }

    /// The pose at time `t` (seconds).
    pub fn pose_at(&self, t: f64) -> Pose {
        let (position, orientation) = self.position_orientation(t);
        Pose::from_parts(
            Translation3::from(position),
            orientation.to_rotation_matrix(),
        )
    }

    /// The pose at `t` as an isometry with a unit quaternion.
    pub fn isometry_at(&self, t: f64) -> Isometry3<f64> {
        let (position, orientation) = self.position_orientation(t);
        Isometry3::from_parts(Translation3::from(position), orientation)
    }

    fn position_orientation(&self, t: f64) -> (Vector3<f64>, UnitQuaternion<f64>) {
        let (position, orientation) = self.scripted_position_orientation(t);
        match &self.oscillation {
            Some(o) => (position + o.offset(t), orientation),
            None => (position, orientation),
        }
    }

    fn scripted_position_orientation(&self, t: f64) -> (Vector3<f64>, UnitQuaternion<f64>) {
        if self.waypoints.len() == 1 {
            let w = &self.waypoints[0];
            return (w.position, w.orientation);
        }
        let (ts, _) = self.script_time(t);
        let (k, s, _) = self.segment(ts);
        let (a, b) = (&self.waypoints[k], &self.waypoints[k + 1]);
        let position = a.position + (b.position - a.position) * s;
        let orientation = a
            .orientation
            .try_slerp(&b.orientation, s, 1e-12)
            .unwrap_or(a.orientation);
        (position, orientation)
    }

    /// Linear and angular velocity at time `t`.
    pub fn velocity_at(&self, t: f64) -> Velocity {
        let mut velocity = self.scripted_velocity_at(t);
        if let Some(o) = &self.oscillation {
            velocity.linear += o.velocity(t);
        }
        velocity
    }

    fn scripted_velocity_at(&self, t: f64) -> Velocity {
        let zero = Velocity {
            linear: Vector3::zeros(),
            angular: Vector3::zeros(),
        };
        if self.waypoints.len() == 1 {
            return zero;
        }
        let (ts, rate) = self.script_time(t);
        if rate == 0.0 {
            return zero;
        }
        let (k, _, ds) = self.segment(ts);
        let (a, b) = (&self.waypoints[k], &self.waypoints[k + 1]);
        let relative = a.orientation.inverse() * b.orientation;
        let angular = match relative.axis_angle() {
            Some((axis, angle)) => a.orientation * (axis.into_inner() * angle),
            None => Vector3::zeros(),
        };
        Velocity {
            linear: (b.position - a.position) * (ds * rate),
            angular: angular * (ds * rate),
        }
    }
}
