//! Speed and separation monitoring: the protective separation distance, speed scaling and
//! the protective stop (docs/safety.md, "Speed and separation monitoring").

/// The person's speed towards the robot that S_h assumes. The standard's figures are a
/// scene's defaults (`[ssm]`, workcell-scene's `SsmSettings`), their one home.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HumanSpeed {
    /// Walking speed (m/s; ISO 13855: 1.6).
    pub walking: f64,
    /// Speed of a reaching hand or arm (m/s; 2.0), assumed within `reach_range` (m; 0.5).
    pub reaching: f64,
    pub reach_range: f64,
    /// Also take the measured speed towards the robot, when it is larger (directed speed).
    pub measured: bool,
}

impl HumanSpeed {
    /// The speed assumed at `separation` (m) over `horizon` (s, T_r + T_s), given the speed
    /// measured towards the robot: the hand's speed as soon as a person walking at the
    /// walking speed could come within the reach range in that time (the rule applied
    /// ahead, not only once the person is within reach), else the walking speed.
    pub fn at(&self, separation: f64, measured: Option<f64>, horizon: f64) -> f64 {
        let closest = separation - self.walking * horizon.max(0.0);
        let standard = if closest <= self.reach_range {
            self.reaching
        } else {
            self.walking
        };
        match measured {
            Some(v) if self.measured => standard.max(v),
            _ => standard,
        }
    }
}

/// What S_p is made of, apart from the speeds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SsmParameters {
    pub human_speed: HumanSpeed,
    /// T_r: from the sensing to the robot's reaction (s): frame interval, latency,
    /// processing and the controller period.
    pub reaction_time: f64,
    /// T_s: the robot's stopping time (s).
    pub stopping_time: f64,
    /// S_s: the robot's stopping distance (m); `None` for a linear deceleration, v_r T_s / 2.
    pub stopping_distance: Option<f64>,
    /// C: how far a body part may intrude before it is detected (m).
    pub intrusion: f64,
    /// Z_d and Z_r: the position uncertainty of the person (sensing) and of the robot (m).
    pub sensing_uncertainty: f64,
    pub robot_uncertainty: f64,
}

/// The protective separation distance term by term (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeparationTerms {
    /// S_h = v_h (T_r + T_s).
    pub human: f64,
    /// S_r = v_r T_r.
    pub robot_reaction: f64,
    /// S_s.
    pub robot_stopping: f64,
    pub intrusion: f64,
    pub sensing_uncertainty: f64,
    pub robot_uncertainty: f64,
    /// S_p, the sum.
    pub total: f64,
    /// The speeds used: the person's towards the robot and the robot's towards the person.
    pub human_speed: f64,
    pub robot_speed: f64,
}

/// S_p = S_h + S_r + S_s + C + Z_d + Z_r (ISO/TS 15066, 5.5.4) for a person at `separation`
/// (m) moving towards the robot at `human_measured` (m/s, if measured) while the robot moves
/// towards the person at `robot_speed` (m/s; moving away counts as 0).
pub fn protective_distance(
    p: &SsmParameters,
    separation: f64,
    human_measured: Option<f64>,
    robot_speed: f64,
) -> SeparationTerms {
    let horizon = p.reaction_time + p.stopping_time;
    let v_h = p
        .human_speed
        .at(separation, human_measured, horizon)
        .max(0.0);
    let v_r = robot_speed.max(0.0);
    let human = v_h * (p.reaction_time + p.stopping_time);
    let robot_reaction = v_r * p.reaction_time;
    let robot_stopping = p.stopping_distance.unwrap_or(v_r * p.stopping_time / 2.0);
    let total = human
        + robot_reaction
        + robot_stopping
        + p.intrusion
        + p.sensing_uncertainty
        + p.robot_uncertainty;
    SeparationTerms {
        human,
        robot_reaction,
        robot_stopping,
        intrusion: p.intrusion,
        sensing_uncertainty: p.sensing_uncertainty,
        robot_uncertainty: p.robot_uncertainty,
        total,
        human_speed: v_h,
        robot_speed: v_r,
    }
}

/// The rate s ∈ [0, 1] at which the reference may advance for a separation margin S − S_p
/// (m): 1 beyond `slow_band`, 0 at or below 0, and a smooth step between (no jump in s as
/// the margin changes).
pub fn speed_scale(margin: f64, slow_band: f64) -> f64 {
    if margin.is_nan() {
        return 0.0;
    }
    if slow_band <= 0.0 {
        return if margin > 0.0 { 1.0 } else { 0.0 };
    }
    let x = (margin / slow_band).clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// The phase of a time-scaled reference: it advances at rate s per second of simulated
/// time, never backwards, and s changes by at most `max_rate_change` per second.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeScaling {
    pub phase: f64,
    pub rate: f64,
    pub max_rate_change: f64,
}

impl TimeScaling {
    /// A phase at 0, advancing at full rate, whose rate changes by at most
    /// `max_rate_change` per second (the time from full speed to standstill is its inverse).
    pub fn new(max_rate_change: f64) -> Self {
        TimeScaling {
            phase: 0.0,
            rate: 1.0,
            max_rate_change,
        }
    }

    /// Advances by `dt` (s) towards the rate `target` (clamped to [0, 1]); returns the phase.
    pub fn advance(&mut self, dt: f64, target: f64) -> f64 {
        let target = if target.is_nan() {
            0.0
        } else {
            target.clamp(0.0, 1.0)
        };
        let step = self.max_rate_change * dt.max(0.0);
        self.rate = if self.max_rate_change.is_finite() {
            target.clamp(self.rate - step, self.rate + step)
        } else {
            target
        };
        self.phase += self.rate * dt.max(0.0);
        self.phase
    }

    /// Stops the phase at once (a protective stop): the rate drops to 0, and a later
    /// [`TimeScaling::advance`] ramps it up again from there.
    pub fn halt(&mut self) {
        self.rate = 0.0;
    }
}

/// Whether the protective stop holds the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StopState {
    Running,
    /// Stopped since `since` (s); the margin has been above the hysteresis since
    /// `clear_since`, if it has.
    Stopped {
        since: f64,
        clear_since: Option<f64>,
    },
}

/// The protective stop (IEC 60204-1 category 2: controlled, position held, power on): it
/// engages when the margin S − S_p reaches 0, and releases once the margin has stayed above
/// `hysteresis` for `hold` seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProtectiveStop {
    pub hysteresis: f64,
    pub hold: f64,
    pub state: StopState,
    /// Stops engaged so far.
    pub stops: u64,
}

impl ProtectiveStop {
    pub fn new(hysteresis: f64, hold: f64) -> Self {
        ProtectiveStop {
            hysteresis,
            hold,
            state: StopState::Running,
            stops: 0,
        }
    }

    /// The state after seeing `margin` (m) at `time` (s); true while stopped. A margin that
    /// is not a number stops the robot.
    pub fn update(&mut self, time: f64, margin: f64) -> bool {
        let margin = if margin.is_nan() {
            f64::NEG_INFINITY
        } else {
            margin
        };
        self.state = match self.state {
            StopState::Running if margin <= 0.0 => {
                self.stops += 1;
                StopState::Stopped {
                    since: time,
                    clear_since: None,
                }
            }
            StopState::Running => StopState::Running,
            StopState::Stopped { since, clear_since } => {
                if margin <= self.hysteresis {
                    StopState::Stopped {
                        since,
                        clear_since: None,
                    }
                } else {
                    let clear = clear_since.unwrap_or(time);
                    if time - clear >= self.hold {
                        StopState::Running
                    } else {
                        StopState::Stopped {
                            since,
                            clear_since: Some(clear),
                        }
                    }
                }
            }
        };
        self.stopped()
    }

    pub fn stopped(&self) -> bool {
        matches!(self.state, StopState::Stopped { .. })
    }
}
