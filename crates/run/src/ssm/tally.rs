//! What the `ssm` metrics count, judged on the ground truth at every tick whether or not
//! the supervisor acts.

use workcell_model::{Data, Model};
use workcell_safety::{Separation, Verdict};
use workcell_scene::ObjectId;
use workcell_sim::Simulation;

use super::SsmPlan;
use super::supervision::speed_towards;
use crate::metrics::SsmMetrics;
use crate::observer::{PersonSeparation, SsmState};

/// What the `ssm` metrics count, from the ground truth at every tick.
pub(crate) struct SsmTally {
    plan: SsmPlan,
    data: Data,
    /// Per person, this tick's S and S_p (none when not measured).
    pub people: Vec<Option<PersonSeparation>>,
    /// The time until which the robot counts as pushed by its last contact.
    pushed_until: f64,
    /// Ticks left out of the judgement because the robot was pushed.
    pushed_ticks: u64,
    violation_ticks: u64,
    min_margin: Option<(f64, f64)>,
    min_moving_margin: Option<f64>,
    stopped_ticks: u64,
    /// Ticks stopped with the margin set by space no camera sees.
    stopped_unseen_ticks: u64,
    rate_sum: f64,
    ticks: u64,
    task_completed: Option<f64>,
    /// When the protective stop in force began (s), and the T_s its braking may take (at
    /// the fastest person-facing robot point's speed when it began).
    stopped_since: Option<f64>,
    braking_allowance: Option<f64>,
    /// The supervisor's last verdict, for the recording, and the time the last judgement
    /// was made at.
    pub verdict: Option<Verdict>,
    pub judged_at: f64,
}

impl SsmTally {
    /// How long after a contact the robot still counts as pushed (s): the engine's contact
    /// impulse has died out under the brake or the controller by then.
    pub const AFTER_CONTACT: f64 = 0.1;

    pub fn new(model: &Model, people: usize, plan: SsmPlan) -> Self {
        SsmTally {
            plan,
            data: Data::new(model),
            people: vec![None; people],
            pushed_until: f64::NEG_INFINITY,
            pushed_ticks: 0,
            violation_ticks: 0,
            min_margin: None,
            min_moving_margin: None,
            stopped_ticks: 0,
            stopped_unseen_ticks: 0,
            rate_sum: 0.0,
            ticks: 0,
            task_completed: None,
            stopped_since: None,
            braking_allowance: None,
            verdict: None,
            judged_at: 0.0,
        }
    }

    /// Takes in the supervisor's verdict of the tick that started at `time` (`None` when
    /// the supervisor is off), and whether its margin came from space no camera sees; the
    /// task is done once the reference's phase at the end of the tick's step has reached
    /// its end.
    pub fn verdict(&mut self, time: f64, step: f64, verdict: Option<Verdict>, unseen: bool) {
        self.ticks += 1;
        let (phase, rate, stopped) =
            verdict.map_or((time, 1.0, false), |v| (v.phase, v.rate, v.stopped));
        self.rate_sum += rate;
        self.stopped_ticks += u64::from(stopped);
        self.stopped_unseen_ticks += u64::from(stopped && unseen);
        self.stopped_since = match (stopped, self.stopped_since) {
            (true, None) => Some(time),
            (true, since) => since,
            (false, _) => None,
        };
        if self.stopped_since.is_none() {
            self.braking_allowance = None;
        }
        // A tolerance for the sum of many steps against a waypoint's time.
        if let Some(end) = self.plan.task_end
            && self.task_completed.is_none()
            && phase + rate * step >= end - 1e-9
        {
            self.task_completed = Some(time + step);
        }
        self.verdict = verdict;
    }

    /// Judges the state of `sim` at the start of a tick, after the tick's
    /// [`SsmTally::verdict`]: per robot point and person part, the true separation against
    /// S_p for the robot point's speed towards the part. A robot point that still moves
    /// towards a person within T_s of a protective stop's start is braking, as S_p allows
    /// for (its S_s), and is no violation. Every person is left out while the robot
    /// touches anything (a person among them) and for [`SsmTally::AFTER_CONTACT`] after: SSM judges the robot's own motion, a contact with a
    /// person is judged by power and force limiting, and the speeds the engine's impulses
    /// give an arm in or just out of contact say nothing of what S_p stands for. Such ticks
    /// are counted apart (`pushed_s`).
    pub fn judge(&mut self, model: &Model, sim: &Simulation) {
        let now = sim.time();
        self.judged_at = now;
        let stop_begins = self.stopped_since.is_some() && self.braking_allowance.is_none();
        let mut allowance: f64 = 0.0;
        self.people.fill(None);
        // Whatever it touches pushes the arm (a person it touches among them).
        if !sim.contacts().is_empty() {
            self.pushed_until = now + Self::AFTER_CONTACT;
        }
        let pushed = now < self.pushed_until;
        self.pushed_ticks += u64::from(pushed && !self.people.is_empty());
        let mut violated = false;
        let mut posed = false;
        let brake = Some(self.plan.brake_estimate(sim.qd()));
        for pair in &sim.distances().pairs {
            let ObjectId::Person { person, .. } = pair.object else {
                continue;
            };
            if pushed {
                continue;
            }
            if !posed {
                model.forward_kinematics(&mut self.data, sim.q());
                posed = true;
            }
            let v = model.point_velocity(&self.data, pair.body, &pair.on_robot, sim.qd());
            // Overlapping shapes have their closest points the other way round.
            let mut towards = pair.on_object - pair.on_robot;
            if pair.distance < 0.0 {
                towards = -towards;
            }
            let robot_speed = speed_towards(&v, &towards);
            // No measured speed of the person: the standard's.
            let terms = self.plan.settings.terms(&Separation {
                distance: pair.distance,
                robot_speed: v.norm(),
                robot_speed_towards: robot_speed,
                human_speed: None,
                brake,
            });
            if stop_begins {
                allowance = allowance.max(self.plan.settings.stopping_time(v.norm(), brake));
            }
            let margin = pair.distance - terms.total;
            let braking = match (self.stopped_since, self.braking_allowance) {
                (Some(since), Some(allowance)) => now - since <= allowance,
                // The stop begins at this tick: its allowance is being measured.
                (Some(_), None) => true,
                (None, _) => false,
            };
            if robot_speed > self.plan.violation_speed && !braking {
                violated |= margin < 0.0;
                if self.min_moving_margin.is_none_or(|m| margin < m) {
                    self.min_moving_margin = Some(margin);
                }
            }
            if self.min_margin.is_none_or(|(m, _)| margin < m) {
                self.min_margin = Some((margin, now));
            }
            let entry = &mut self.people[person];
            if entry.is_none_or(|e| margin < e.separation - e.protective) {
                *entry = Some(PersonSeparation {
                    separation: pair.distance,
                    protective: terms.total,
                });
            }
        }
        self.violation_ticks += u64::from(violated);
        if stop_begins {
            self.braking_allowance = Some(allowance);
        }
    }

    /// This tick's separations and verdict, as observers see them.
    pub fn state(&self) -> SsmState<'_> {
        SsmState {
            judged_at: self.judged_at,
            people: &self.people,
            verdict: self.verdict.as_ref(),
        }
    }

    /// The `ssm` metrics, with the protective stops the supervisor engaged.
    pub fn metrics(&self, step: f64, stops: u64) -> SsmMetrics {
        let p = &self.plan.settings.parameters;
        SsmMetrics {
            enabled: self.plan.enabled,
            reaction_time_s: p.reaction_time,
            stopping_from: self.plan.stopping_from.as_str().to_string(),
            intrusion_m: p.intrusion,
            sensing_uncertainty_m: p.sensing_uncertainty,
            robot_uncertainty_m: p.robot_uncertainty,
            violation_s: self.violation_ticks as f64 * step,
            pushed_s: self.pushed_ticks as f64 * step,
            min_margin_m: self.min_margin.map(|m| m.0),
            min_margin_time_s: self.min_margin.map(|m| m.1),
            min_moving_margin_m: self.min_moving_margin,
            stops,
            stopped_s: self.stopped_ticks as f64 * step,
            stopped_unseen_s: self.stopped_unseen_ticks as f64 * step,
            mean_speed_scale: if self.ticks > 0 {
                self.rate_sum / self.ticks as f64
            } else {
                1.0
            },
            task_end_s: self.plan.task_end,
            task_completed_s: self.task_completed,
        }
    }
}
