//! The speed and separation supervisor: the separations of one tick in, the rate of the
//! reference trajectory and the protective stop out (docs/safety.md, "The supervisor").

use crate::ssm::{
    ProtectiveStop, SeparationTerms, SsmParameters, TimeScaling, protective_distance, speed_scale,
};
use crate::stopping::StoppingTable;

/// Where T_s and S_s come from.
#[derive(Debug, Clone, PartialEq)]
pub enum Stopping {
    /// A stop test's figures, interpolated in the robot's speed.
    Measured(StoppingTable),
    /// Given figures: T_s (s) and S_s (m; `None` for a linear deceleration, v_r T_s / 2).
    Given { time: f64, distance: Option<f64> },
}

impl Stopping {
    /// (T_s, S_s) for a robot moving at `speed` (m/s).
    pub fn at(&self, speed: f64) -> (f64, Option<f64>) {
        match self {
            Stopping::Measured(table) => {
                let (time, distance) = table.at(speed);
                (time, Some(distance))
            }
            Stopping::Given { time, distance } => (*time, *distance),
        }
    }
}

/// What the arm's controlled stop takes from its present joint speeds: the reaction, then
/// the ramp that brings every joint to a standstill together (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrakeEstimate {
    pub reaction_time: f64,
    pub ramp_time: f64,
}

impl BrakeEstimate {
    /// The stop's time (s).
    pub fn time(&self) -> f64 {
        self.reaction_time + self.ramp_time
    }

    /// How far a point moving at `speed` (m/s) goes in the stop (m): at its speed through
    /// the reaction, then slowing evenly along its path.
    pub fn distance(&self, speed: f64) -> f64 {
        speed * (self.reaction_time + self.ramp_time / 2.0)
    }
}

/// One robot point and one obstacle point of a tick: their separation S (m), the robot
/// point's speed (m/s) and its part towards the obstacle (negative when moving away), when
/// measured, the obstacle's speed towards the robot (m/s), and, when known, what the arm's
/// stop from its present joint speeds takes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Separation {
    pub distance: f64,
    pub robot_speed: f64,
    pub robot_speed_towards: f64,
    pub human_speed: Option<f64>,
    pub brake: Option<BrakeEstimate>,
}

impl Separation {
    /// A separation that stops the robot: nothing is known (no estimate, or a stale one).
    pub const BLIND: Separation = Separation {
        distance: f64::NEG_INFINITY,
        robot_speed: 0.0,
        robot_speed_towards: 0.0,
        human_speed: None,
        brake: None,
    };
}

/// What the supervisor is made of.
#[derive(Debug, Clone, PartialEq)]
pub struct SupervisorSettings {
    /// The terms of S_p; its `stopping_time` and `stopping_distance` are replaced, per
    /// separation, by `stopping` at the robot's speed.
    pub parameters: SsmParameters,
    pub stopping: Stopping,
    /// The margin S − S_p (m) below which the reference slows down (a smooth step to 0).
    pub slow_band: f64,
    /// The largest change of the reference's rate per second (1/s).
    pub rate_change: f64,
    /// The protective stop releases once the margin has stayed above `hysteresis` (m) for
    /// `hold` (s).
    pub hysteresis: f64,
    pub hold: f64,
}

impl SupervisorSettings {
    /// S_p for one separation: T_s at the robot point's speed, whatever its direction (the
    /// person comes on while the robot stops), and S_s its stopping distance's part towards
    /// the obstacle.
    pub fn terms(&self, s: &Separation) -> SeparationTerms {
        let speed = s.robot_speed.max(0.0);
        let towards = s.robot_speed_towards.max(0.0);
        let (time, distance) = self.stopping_at(speed, s.brake);
        let share = if speed > 0.0 {
            (towards / speed).min(1.0)
        } else {
            0.0
        };
        let parameters = SsmParameters {
            stopping_time: time,
            stopping_distance: distance.map(|d| d * share),
            ..self.parameters
        };
        protective_distance(&parameters, s.distance, s.human_speed, towards)
    }

    /// T_s (s) and S_s (m; `None` for v_r T_s / 2) for a robot point moving at `speed`
    /// (m/s): measured figures at that speed, but no less than what `brake` says the stop
    /// from the arm's present joint speeds takes (a point's speed alone does not tell how
    /// fast the joints behind it turn); given figures as given.
    pub fn stopping_at(&self, speed: f64, brake: Option<BrakeEstimate>) -> (f64, Option<f64>) {
        let speed = speed.max(0.0);
        let (time, distance) = self.stopping.at(speed);
        match (&self.stopping, brake) {
            (Stopping::Measured(_), Some(b)) => (
                time.max(b.time()),
                distance.map(|d| d.max(b.distance(speed))),
            ),
            _ => (time, distance),
        }
    }

    /// T_s (s) for a robot point moving at `speed` (m/s), as [`Self::stopping_at`].
    pub fn stopping_time(&self, speed: f64, brake: Option<BrakeEstimate>) -> f64 {
        self.stopping_at(speed, brake).0
    }
}

/// The supervisor's answer for one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verdict {
    /// The smallest margin S − S_p (m; infinite with nothing in sight).
    pub margin: f64,
    /// The reference's time and rate.
    pub phase: f64,
    pub rate: f64,
    /// The protective stop holds the robot.
    pub stopped: bool,
    /// Which of the tick's separations set the margin (none without one).
    pub limiting: Option<usize>,
}

/// Speed and separation monitoring over any controller: slows the reference as the margin
/// shrinks, and stops the robot when it is gone.
#[derive(Debug, Clone, PartialEq)]
pub struct Supervisor {
    pub settings: SupervisorSettings,
    scaling: TimeScaling,
    stop: ProtectiveStop,
    last_time: Option<f64>,
}

impl Supervisor {
    pub fn new(settings: SupervisorSettings) -> Self {
        let scaling = TimeScaling::new(settings.rate_change);
        let stop = ProtectiveStop::new(settings.hysteresis, settings.hold);
        Supervisor {
            settings,
            scaling,
            stop,
            last_time: None,
        }
    }

    /// The verdict at `time` (s) for the tick's `separations`: the reference advances by
    /// the time since the last update at the rate the margin allows (none while stopped).
    pub fn update(&mut self, time: f64, separations: &[Separation]) -> Verdict {
        let (mut margin, mut limiting) = (f64::INFINITY, None);
        for (i, s) in separations.iter().enumerate() {
            let m = s.distance - self.settings.terms(s).total;
            // A margin that is not a number is the worst of all.
            let m = if m.is_nan() { f64::NEG_INFINITY } else { m };
            if m < margin || limiting.is_none() {
                (margin, limiting) = (m.min(margin), Some(i));
            }
        }
        let dt = self.last_time.map_or(0.0, |last| (time - last).max(0.0));
        self.last_time = Some(time);
        let stopped = self.stop.update(time, margin);
        if stopped {
            self.scaling.halt();
        } else {
            self.scaling
                .advance(dt, speed_scale(margin, self.settings.slow_band));
        }
        Verdict {
            margin,
            phase: self.scaling.phase,
            rate: self.scaling.rate,
            stopped,
            limiting,
        }
    }

    /// Protective stops engaged so far.
    pub fn stops(&self) -> u64 {
        self.stop.stops
    }
}
