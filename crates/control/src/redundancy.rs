//! Velocity-level redundancy resolution with obstacle avoidance: joint velocities q̇ from an
//! end-effector task and an obstacle task (docs/methods.md, "What all strategies share" and
//! the section of each strategy). Pure linear algebra on the Jacobians the caller evaluated;
//! every pseudo-inverse is damped near singularities and the damping of the EE task's
//! pseudo-inverse is reported.
//!
//! Notation: J (m×n) the EE task Jacobian, ẋ the commanded task velocity (ẋ_d + K e),
//! J⁺ its damped pseudo-inverse, N = I − J⁺J; J_o (1×n) = n̂ᵀJ_c the obstacle task (the rate
//! at which the obstacle distance d grows), v_o the escape speed.

use nalgebra::{DMatrix, DVector};
use workcell_model::linalg::{Damping, damped_pseudo_inverse, null_space_projector};

use crate::controller::ControlError;
use crate::fuzzy::falling_cosine;

/// The EE task at one instant.
#[derive(Debug, Clone, Copy)]
pub struct Task<'a> {
    /// m×n task Jacobian.
    pub jacobian: &'a DMatrix<f64>,
    /// m commanded task velocity ẋ_d + K e.
    pub velocity: &'a DVector<f64>,
}

/// The 1-D obstacle task: J_o = ∂d/∂q (1×n) and the distance d (m).
#[derive(Debug, Clone)]
pub struct ObstacleTask {
    pub jacobian: DMatrix<f64>,
    pub distance: f64,
}

/// Joint velocities and the damping factor of the EE task's pseudo-inverse (0 away from
/// its singularities).
#[derive(Debug, Clone)]
pub struct Resolved {
    pub qd: DVector<f64>,
    pub damping: f64,
}

/// Pseudo-inverses with one damping law; remembers the damping of the first one, the EE
/// task's (the secondary tasks' matrices are often rank-deficient by structure).
pub(crate) struct Inverter {
    pub damping: Damping,
    pub task_damping: Option<f64>,
}

impl Inverter {
    pub fn new(damping: Damping) -> Self {
        Inverter {
            damping,
            task_damping: None,
        }
    }

    pub fn pinv(&mut self, a: &DMatrix<f64>) -> Result<DMatrix<f64>, ControlError> {
        let p = damped_pseudo_inverse(a, self.damping)
            .map_err(|e| ControlError::Numerical(e.to_string()))?;
        self.task_damping.get_or_insert(p.damping);
        Ok(p.matrix)
    }

    fn resolved(&self, qd: DVector<f64>) -> Resolved {
        Resolved {
            qd,
            damping: self.task_damping.unwrap_or(0.0),
        }
    }
}

/// The transition laws of Shen et al. (seed 004), functions of the obstacle distance d
/// (docs/methods.md, "task_transition (Shen et al., seed 004)").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition {
    /// d_m (m): beyond it the obstacle is ignored.
    pub threshold: f64,
    /// Distance (m) at which the obstacle task has full priority (α_h = 1).
    pub inner: f64,
    /// v_o (m/s): the escape speed the gain α_n scales.
    pub speed: f64,
    /// Cap on α_n.
    pub max_gain: f64,
}

impl Default for Transition {
    fn default() -> Self {
        Transition {
            threshold: 0.15,
            inner: 0.075,
            speed: 0.1,
            max_gain: 10.0,
        }
    }
}

impl Transition {
    /// α_h ∈ [0, 1]: 0 for d ≥ d_m, 1 for d ≤ `inner`, a raised cosine between (C¹).
    pub fn priority(&self, distance: f64) -> f64 {
        falling_cosine(distance, self.inner, self.threshold)
    }

    /// α_n ≥ 0: 0 for d ≥ d_m, (d_m/d)² − 1 below, capped at `max_gain` (continuous).
    pub fn gain(&self, distance: f64) -> f64 {
        if distance >= self.threshold {
            0.0
        } else if distance <= 0.0 {
            self.max_gain
        } else {
            ((self.threshold / distance).powi(2) - 1.0).min(self.max_gain)
        }
    }
}

/// What every strategy starts from: the damped J⁺, the minimum-norm tracking velocity J⁺ẋ,
/// and the inverter that damped J⁺ (it reports that damping).
struct Tracking {
    inverter: Inverter,
    pinv: DMatrix<f64>,
    qd: DVector<f64>,
}

impl Tracking {
    fn new(task: Task<'_>, damping: Damping) -> Result<Self, ControlError> {
        let mut inverter = Inverter::new(damping);
        let pinv = inverter.pinv(task.jacobian)?;
        let qd = &pinv * task.velocity;
        Ok(Tracking { inverter, pinv, qd })
    }
}

/// q̇ = J⁺ẋ: pure EE tracking (minimum-norm joint velocities).
pub fn tracking(task: Task<'_>, damping: Damping) -> Result<Resolved, ControlError> {
    let Tracking { inverter, qd, .. } = Tracking::new(task, damping)?;
    Ok(inverter.resolved(qd))
}

/// The gradient projection of Meharikebede (seed 003): q̇ = J⁺ẋ + N K₀ ∇_q d, the distance
/// gradient projected into the task's null space (always active, as in the paper).
pub fn gradient_projection(
    task: Task<'_>,
    obstacle: Option<&ObstacleTask>,
    gain: f64,
    damping: Damping,
) -> Result<Resolved, ControlError> {
    let Tracking {
        inverter,
        pinv,
        mut qd,
    } = Tracking::new(task, damping)?;
    if let Some(o) = obstacle {
        let null = null_space_projector(task.jacobian, &pinv);
        qd += null * (o.jacobian.transpose() * gain).column(0);
    }
    Ok(inverter.resolved(qd))
}

/// The homogeneous term (J_o N)⁺(α_n v_o − J_o J⁺ẋ) of Maciejewski & Klein, from the task's
/// J⁺ and J⁺ẋ (`start`).
fn null_space_escape(
    start: &mut Tracking,
    task: Task<'_>,
    obstacle: &ObstacleTask,
    escape: f64,
) -> Result<DVector<f64>, ControlError> {
    let null = null_space_projector(task.jacobian, &start.pinv);
    let jo_n = &obstacle.jacobian * &null;
    let residual = escape - (&obstacle.jacobian * &start.qd)[0];
    let inverter = &mut start.inverter;
    Ok(inverter.pinv(&jo_n)? * DVector::from_element(1, residual))
}

/// The traditional baseline (Maciejewski & Klein 1985):
/// q̇ = J⁺ẋ + α_h (J_o N)⁺(α_n v_o − J_o J⁺ẋ). Avoidance lives only in the null space of the
/// EE task; α_h (the homogeneous gain of the original paper) switches it on smoothly.
pub fn maciejewski_klein(
    task: Task<'_>,
    obstacle: Option<&ObstacleTask>,
    transition: &Transition,
    damping: Damping,
) -> Result<Resolved, ControlError> {
    let mut start = Tracking::new(task, damping)?;
    let mut qd = start.qd.clone();
    if let Some(o) = obstacle {
        let activation = transition.priority(o.distance);
        if activation > 0.0 {
            let escape = transition.gain(o.distance) * transition.speed;
            qd += null_space_escape(&mut start, task, o, escape)? * activation;
        }
    }
    Ok(start.inverter.resolved(qd))
}

/// The task transition of Shen et al. (seed 004):
/// q̇ = (1 − α_h)·q̇_MK + α_h·[J_o⁺ α_n v_o + N_o(J N_o)⁺(ẋ − J J_o⁺ α_n v_o)],
/// N_o = I − J_o⁺J_o. Far from obstacles it is pure tracking; close to one, avoidance takes
/// priority and the EE task gets what freedom remains. q̇_MK is [`maciejewski_klein`], whose
/// homogeneous term carries the same α_h, so q̇ is continuous where the obstacle crosses d_m.
pub fn task_transition(
    task: Task<'_>,
    obstacle: Option<&ObstacleTask>,
    transition: &Transition,
    damping: Damping,
) -> Result<Resolved, ControlError> {
    let Some(o) = obstacle.filter(|o| o.distance < transition.threshold) else {
        return tracking(task, damping);
    };
    let priority = transition.priority(o.distance);
    let escape = transition.gain(o.distance) * transition.speed;
    let mut start = Tracking::new(task, damping)?;
    let homogeneous = null_space_escape(&mut start, task, o, escape)?;
    let mut qd = (&start.qd + homogeneous * priority) * (1.0 - priority);
    let inverter = &mut start.inverter;
    if priority > 0.0 {
        let jo_pinv = inverter.pinv(&o.jacobian)?;
        let avoid = &jo_pinv * escape;
        let null_o = null_space_projector(&o.jacobian, &jo_pinv);
        let remaining = task.velocity - task.jacobian * avoid.column(0);
        let secondary = inverter.pinv(&(task.jacobian * &null_o))? * remaining;
        qd += (avoid.column(0) + &null_o * secondary) * priority;
    }
    Ok(inverter.resolved(qd))
}

/// The avoiding and restoring motions of the parallel system of Wang et al. (seed 000),
/// blended by λ:
/// q̇ = J⁺ẋ + N[λ z_o + (1 − λ) z_r] with z_o = (J_o N)⁺(ẋ_o − J_o J⁺ẋ) for the critical point
/// (3-D) and z_r = (J_r N)⁺(ẋ_r − J_r J⁺ẋ) for the elbow.
pub fn parallel_system(
    task: Task<'_>,
    avoid: Option<(&DMatrix<f64>, &DVector<f64>)>,
    restore: (&DMatrix<f64>, &DVector<f64>),
    blend: f64,
    damping: Damping,
) -> Result<Resolved, ControlError> {
    let Tracking {
        mut inverter,
        pinv,
        qd: tracking,
    } = Tracking::new(task, damping)?;
    let null = null_space_projector(task.jacobian, &pinv);
    let mut secondary = |jacobian: &DMatrix<f64>, velocity: &DVector<f64>| {
        let residual = velocity - jacobian * &tracking;
        inverter.pinv(&(jacobian * &null)).map(|p| p * residual)
    };
    let mut z = secondary(restore.0, restore.1)? * (1.0 - blend);
    if let Some((jacobian, velocity)) = avoid {
        z += secondary(jacobian, velocity)? * blend;
    }
    let qd = &tracking + &null * z;
    Ok(inverter.resolved(qd))
}
