//! The protective stop's brake (IEC 60204-1 category 2: a controlled stop, then the
//! position held with power on; docs/safety.md, "Protective stop").

use nalgebra::DVector;
use workcell_model::{Data, Model};

/// Brakes every joint as hard as the effort limits allow, then holds the posture where the
/// arm came to stand. Braking asks, through the inverse dynamics, for q̈ = −q̇ / T_b (so the
/// joints do not pull on each other), clamped to the effort limits, which at speed decide
/// how hard it brakes. Once every joint moves slower than
/// [`ProtectiveBrake::STANDING`] the posture is latched and held by a critically damped
/// computed-torque spring of natural frequency [`ProtectiveBrake::HOLD_FREQUENCY`]; pushed
/// into motion again (faster than [`ProtectiveBrake::PUSHED`]), it brakes and latches anew
/// where it stands.
pub struct ProtectiveBrake {
    model: Model,
    data: Data,
    /// T_b (s).
    brake_time: f64,
    held: Option<DVector<f64>>,
    acceleration: DVector<f64>,
}

impl ProtectiveBrake {
    /// A joint counts as standing below this speed (rad/s or m/s).
    pub const STANDING: f64 = 0.01;
    /// A held joint moving faster than this (rad/s or m/s) has been pushed: the brake acts
    /// again.
    pub const PUSHED: f64 = 0.1;
    /// The holding spring's natural frequency (rad/s).
    pub const HOLD_FREQUENCY: f64 = 30.0;
    /// T_b in control steps: every joint is asked to stand within two steps.
    pub const BRAKE_STEPS: f64 = 2.0;

    /// A brake for `model` controlled every `step` seconds.
    pub fn new(model: &Model, step: f64) -> Self {
        ProtectiveBrake {
            model: model.clone(),
            data: Data::new(model),
            brake_time: Self::BRAKE_STEPS * step,
            held: None,
            acceleration: DVector::zeros(model.dof()),
        }
    }

    /// The torques, within the effort limits, that brake the arm at `q`, `qd`, or hold it
    /// once it stands, written into `tau`.
    pub fn torques(&mut self, q: &DVector<f64>, qd: &DVector<f64>, tau: &mut DVector<f64>) {
        // A held arm that something pushes into motion brakes again and is held where it
        // comes to stand, rather than pulled back towards what pushed it; the hold's own
        // settling (slower than `PUSHED`) does not count as a push.
        match self.held {
            None if qd.iter().all(|v| v.abs() < Self::STANDING) => self.held = Some(q.clone()),
            Some(_) if qd.iter().any(|v| v.abs() > Self::PUSHED) => self.held = None,
            _ => {}
        }
        match &self.held {
            None => {
                self.acceleration.copy_from(qd);
                self.acceleration /= -self.brake_time;
            }
            Some(held) => {
                let w = Self::HOLD_FREQUENCY;
                for i in 0..q.len() {
                    self.acceleration[i] = w * w * (held[i] - q[i]) - 2.0 * w * qd[i];
                }
            }
        }
        self.model
            .inverse_dynamics(&mut self.data, q, qd, &self.acceleration, tau);
        crate::controller::saturate(&self.model, tau);
    }

    /// The posture held, once the arm stands.
    pub fn held(&self) -> Option<&DVector<f64>> {
        self.held.as_ref()
    }

    /// Forgets the held posture: the next stop brakes again from wherever the arm is.
    pub fn release(&mut self) {
        self.held = None;
    }
}
