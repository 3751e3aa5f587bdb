//! People with mass (`[[person]] body = "dynamic"`; docs/safety.md, "People with mass"):
//! each part of the figure a free body of its body region's effective mass, pulled along the
//! script by a force-limited spring-damper, and touching the robot through the region's
//! spring constant instead of the engine's rigid contact, so that a contact's forces come
//! from the two-body model of ISO/TS 15066.

use nalgebra::{Point3, Vector3};
use workcell_safety::{RegionLimits, region_of_part};
use workcell_scene::BodyPart;

/// The pull's natural frequency (rad/s): a part lags a minimum-jerk reach by millimetres.
pub(crate) const PULL_FREQUENCY: f64 = 2.0 * std::f64::consts::PI * 10.0;
/// The largest acceleration (m/s²) the pull gives a part that touches nothing, and takes
/// from the script ahead of the feedback: about three times gravity, so that a script whose
/// velocity jumps (a walk setting off or stopping) is caught up with within a tenth of a
/// second, and a part freed from a contact does not snap back to its script.
pub(crate) const MAX_PULL_ACCELERATION: f64 = 30.0;
/// The pull's largest force as a share of the region's quasi-static limit.
pub(crate) const PULL_FORCE_SHARE: f64 = 0.5;
/// The contact's damping (s/m), after Hunt and Crossley: the force k δ (1 + α δ̇) grows from
/// zero with the depth, and soft tissue gives back less of a faster impact (a restitution
/// of about 1 − ⅔ α v: 0.73 at 1 m/s).
pub(crate) const CONTACT_DAMPING: f64 = 0.4;

/// How one part of a dynamic figure moves and touches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PartDynamics {
    /// The region's effective mass m_H (kg), the part's mass in the engine.
    pub mass: f64,
    /// The part's moment of inertia about an axis across it through its centre (kg·m²).
    pub inertia: f64,
    /// The region's spring constant (N/m).
    pub spring_constant: f64,
    /// The largest force the pull's feedback exerts (N): half the region's quasi-static
    /// limit, so that a figure pressing on a held arm of its own accord stays within it.
    pub force_limit: f64,
    /// Half the part's length (m).
    pub half_length: f64,
}

impl PartDynamics {
    /// The dynamics of `part`: its region's limits (a torso as the chest, a head as the
    /// face), its inertia that of a rod of its length and radius.
    pub fn of(part: &BodyPart) -> PartDynamics {
        let limits = region_of_part(part.name, true, true).map_or_else(
            || workcell_safety::BodyRegion::Chest.limits(),
            |r| r.limits(),
        );
        let RegionLimits {
            quasi_static_force,
            effective_mass,
            spring_constant,
            ..
        } = limits;
        let length = (part.b - part.a).norm();
        PartDynamics {
            mass: effective_mass,
            inertia: effective_mass * (3.0 * part.radius * part.radius + length * length) / 12.0,
            spring_constant,
            force_limit: PULL_FORCE_SHARE * quasi_static_force,
            half_length: length / 2.0,
        }
    }
}

/// A part's state in the engine: centre, unit axis (a → b), velocity, angular velocity.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PartState {
    pub centre: Point3<f64>,
    pub axis: Vector3<f64>,
    pub velocity: Vector3<f64>,
    pub angular_velocity: Vector3<f64>,
}

/// The centre and unit axis of a scripted part.
fn centre_axis(part: &BodyPart) -> (Point3<f64>, Vector3<f64>) {
    let d = part.b - part.a;
    let axis = if d.norm() > 1e-12 {
        d.normalize()
    } else {
        Vector3::z()
    };
    (nalgebra::center(&part.a, &part.b), axis)
}

/// The rotation vector (rad) turning unit `from` onto unit `to` by the smallest angle.
fn rotation_between(from: &Vector3<f64>, to: &Vector3<f64>) -> Vector3<f64> {
    let cross = from.cross(to);
    let sin = cross.norm();
    if sin < 1e-12 {
        return Vector3::zeros();
    }
    cross / sin * sin.atan2(from.dot(to))
}

/// The force and torque that pull a part in `state` along its script: `before`, `now` and
/// `next` are the scripted part one step of `dt` apart. The script's acceleration (at most
/// [`MAX_PULL_ACCELERATION`]) is taken ahead, and a spring-damper on the error, of
/// [`PULL_FREQUENCY`] and critically damped, added: for a part `touching` the robot the
/// spring-damper is limited to the part's force limit (what the figure presses with), for
/// one touching nothing the whole pull to [`MAX_PULL_ACCELERATION`]; the torque is limited
/// to the force limit at half the part's length.
pub(crate) fn pull(
    dynamics: &PartDynamics,
    state: &PartState,
    [before, now, next]: [&BodyPart; 3],
    dt: f64,
    touching: bool,
) -> (Vector3<f64>, Vector3<f64>) {
    let w = PULL_FREQUENCY;
    let (c0, _) = centre_axis(before);
    let (c1, u1) = centre_axis(now);
    let (c2, u2) = centre_axis(next);
    let script_velocity = (c2 - c1) / dt;
    let script_acceleration = ((c2 - c1) - (c1 - c0)) / (dt * dt);
    let feedback = (w * w * (c1 - state.centre) + 2.0 * w * (script_velocity - state.velocity))
        * dynamics.mass;
    let force = if touching {
        script_acceleration.cap_magnitude(MAX_PULL_ACCELERATION) * dynamics.mass
            + feedback.cap_magnitude(dynamics.force_limit)
    } else {
        script_acceleration * dynamics.mass
            + feedback.cap_magnitude(MAX_PULL_ACCELERATION * dynamics.mass)
    };
    // The axis is steered towards the script's; a spin about the axis itself is damped
    // too (a part of a body does not spin freely).
    let script_spin = rotation_between(&u1, &u2) / dt;
    let torque = (w * w * rotation_between(&state.axis, &u1)
        + 2.0 * w * (script_spin - state.angular_velocity))
        * dynamics.inertia;
    let torque = torque.cap_magnitude(dynamics.force_limit * dynamics.half_length);
    (force, torque)
}

/// The normal force (N, >= 0) of a compliant contact `depth` deep (m), closing at
/// `closing_speed` (m/s, > 0 while the depth grows), for a region of spring constant `k`
/// (N/m): ISO/TS 15066's two-body spring with Hunt–Crossley damping
/// ([`CONTACT_DAMPING`]), so that the force starts at zero and never pulls.
pub(crate) fn contact_force(depth: f64, closing_speed: f64, k: f64) -> f64 {
    if depth <= 0.0 {
        return 0.0;
    }
    (k * depth * (1.0 + CONTACT_DAMPING * closing_speed)).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_part_takes_its_regions_mass_and_spring() {
        let hand = BodyPart {
            name: "right_hand",
            a: Point3::origin(),
            b: Point3::new(0.0, 0.0, 0.1),
            radius: 0.04,
        };
        let d = PartDynamics::of(&hand);
        assert_eq!(
            (d.mass, d.spring_constant, d.force_limit),
            (0.6, 75e3, 70.0)
        );
        assert!((d.half_length - 0.05).abs() < 1e-12);
    }

    #[test]
    fn the_pull_follows_a_moving_script_and_is_limited_when_held_back() {
        let part = |z: f64| BodyPart {
            name: "right_hand",
            a: Point3::new(0.0, 0.0, z),
            b: Point3::new(0.0, 0.0, z + 0.1),
            radius: 0.04,
        };
        let d = PartDynamics::of(&part(0.0));
        let dt = 1e-3;
        // On its script, moving at 1 m/s: no force beyond the script's (zero) acceleration.
        let on = PartState {
            centre: Point3::new(0.0, 0.0, 0.05),
            axis: Vector3::z(),
            velocity: Vector3::new(0.0, 0.0, 1.0),
            angular_velocity: Vector3::zeros(),
        };
        let (force, torque) = pull(&d, &on, [&part(-1e-3), &part(0.0), &part(1e-3)], dt, false);
        assert!(
            force.norm() < 1e-9 && torque.norm() < 1e-9,
            "{force} {torque}"
        );
        // Held 0.3 m behind by the robot: the feedback saturates at half the region's
        // quasi-static limit; touching nothing, at three times gravity.
        let held = PartState {
            centre: Point3::new(0.0, 0.0, -0.25),
            velocity: Vector3::zeros(),
            ..on
        };
        let scripts = [&part(-1e-3), &part(0.0), &part(1e-3)];
        let (force, _) = pull(&d, &held, scripts, dt, true);
        assert!(
            (force.norm() - 70.0).abs() < 1e-9 && force.z > 0.0,
            "{force}"
        );
        let (force, _) = pull(&d, &held, scripts, dt, false);
        assert!(
            (force.norm() - 0.6 * 30.0).abs() < 1e-9 && force.z > 0.0,
            "{force}"
        );
    }

    #[test]
    fn a_contact_pushes_only_while_it_is_compressed() {
        assert_eq!(contact_force(-1e-3, 1.0, 75e3), 0.0);
        assert!((contact_force(2e-3, 0.0, 75e3) - 150.0).abs() < 1e-9);
        assert!((contact_force(2e-3, 1.0, 75e3) - 210.0).abs() < 1e-9);
        // Opening fast: the damping cannot pull.
        assert_eq!(contact_force(1e-3, -10.0, 75e3), 0.0);
    }
}
