//! People as capsule figures: proportions from stature, a walking root, and a right hand
//! that reaches for scripted targets through two-link arm inverse kinematics.
//!
//! Proportions (fractions of stature H, Drillis & Contini via Winter): upper arm 0.186,
//! forearm 0.146, hand 0.108, shoulder width 0.259, hip width 0.191, head 0.130; landmark
//! heights shoulder 0.818, hip 0.530, knee 0.285. Radii are those of a 1.75 m adult scaled by
//! H / 1.75: upper arm 0.054, forearm 0.045, hand 0.04, thigh 0.088, shank 0.060, neck 0.062,
//! head 0.095, torso 0.16 m.

use nalgebra::{Point3, Rotation3, Vector3};

use crate::motion::MotionScript;

/// Names of a figure's parts, in the order [`Person::parts_at`] returns them.
pub const PART_NAMES: [&str; 13] = [
    "left_shank",
    "right_shank",
    "left_thigh",
    "right_thigh",
    "torso",
    "neck",
    "head",
    "left_upper_arm",
    "left_forearm",
    "left_hand",
    "right_upper_arm",
    "right_forearm",
    "right_hand",
];

/// One capsule of a figure in world coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyPart {
    pub name: &'static str,
    pub a: Point3<f64>,
    pub b: Point3<f64>,
    pub radius: f64,
}

impl BodyPart {
    /// The point of the part's axis nearest `point`, and the velocity of that point of the
    /// axis from where it was on `before` (the same part `dt` seconds earlier).
    pub fn axis_point_motion(
        &self,
        before: &BodyPart,
        point: &Point3<f64>,
        dt: f64,
    ) -> (Point3<f64>, Vector3<f64>) {
        let on_axis = workcell_model::closest_on_segment(point, &self.a, &self.b);
        let length = (self.b - self.a).norm();
        let along = if length > 1e-12 {
            (on_axis - self.a).norm() / length
        } else {
            0.0
        };
        let earlier = before.a + (before.b - before.a) * along;
        (on_axis, (on_axis - earlier) / dt)
    }
}

/// Where the right hand goes next.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HandGoal {
    /// A point in world coordinates (the palm centre).
    Point(Vector3<f64>),
    /// Back to the arm hanging at the side.
    Rest,
}

/// One reach: the palm moves with a minimum-jerk time law during `[start, arrive]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reach {
    pub start: f64,
    pub arrive: f64,
    pub goal: HandGoal,
}

/// A scripted person.
#[derive(Debug, Clone, PartialEq)]
pub struct Person {
    pub name: String,
    /// Stature H in metres.
    pub stature: f64,
    pub colour: [f64; 3],
    pub reflectivity: f64,
    /// Ground point under the pelvis over time (z is the floor height).
    pub walk: MotionScript,
    /// Facing direction (rad about z, 0 = +x) when not walking.
    pub heading: f64,
    /// Right-hand reaches in time order, not overlapping.
    pub reaches: Vec<Reach>,
    /// How the figure moves in the physics engine.
    pub body: PersonBody,
    /// What the person does when they touch the robot (`[person.reflex]`; `None`: nothing,
    /// the script goes on).
    pub reflex: Option<Reflex>,
}

/// `[person.reflex]`: a touch of the robot stops the walk and withdraws the hand, after a
/// reaction time (docs/scenes.md, "People").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reflex {
    /// From the touch until the person reacts (s).
    pub reaction_time: f64,
    /// How long the hand takes back to rest (s).
    pub withdraw_time: f64,
}

impl Reflex {
    /// A human reaction to an unexpected touch: 0.1–0.2 s.
    pub const DEFAULT_REACTION_TIME: f64 = 0.15;
    pub const DEFAULT_WITHDRAW_TIME: f64 = 0.3;
}

/// `[[person]] body`: how a figure moves in the physics engine (docs/scenes.md, "People").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PersonBody {
    /// Each part goes where the script puts it, whatever it meets (infinite mass).
    Kinematic,
    /// Each part a body of its body region's effective mass (ISO/TS 15066), pulled along
    /// the script by a force-limited spring-damper and touching the robot through the
    /// region's spring constant: a held arm stops it.
    #[default]
    Dynamic,
}

impl PersonBody {
    /// The scene file's spelling.
    pub fn name(self) -> &'static str {
        match self {
            PersonBody::Kinematic => "kinematic",
            PersonBody::Dynamic => "dynamic",
        }
    }
}

impl Person {
    /// An adult of median stature.
    pub const DEFAULT_STATURE: f64 = 1.75;
    /// Skin.
    pub const DEFAULT_COLOUR: [f64; 3] = [0.85, 0.65, 0.5];
    pub const DEFAULT_REFLECTIVITY: f64 = 0.6;
    /// Walking speed (m/s): ISO 13855's 1.6 m/s.
    pub const DEFAULT_WALK_SPEED: f64 = 1.6;
    /// When a walk starts (s from the start of the run).
    pub const DEFAULT_WALK_START: f64 = 0.0;
    /// Facing +x.
    pub const DEFAULT_HEADING_DEG: f64 = 0.0;
    /// How long turning to a new walking direction takes (s).
    pub const TURN_TIME: f64 = 1.0;
}

impl Reach {
    /// How long a reach takes when the scene does not say (s).
    pub const DEFAULT_DURATION: f64 = 1.0;
}

/// Lengths and radii of a figure of stature H.
#[derive(Debug, Clone, Copy)]
struct Dimensions {
    h: f64,
    scale: f64,
}

impl Dimensions {
    fn shoulder_z(&self) -> f64 {
        0.818 * self.h
    }
    fn shoulder_half_width(&self) -> f64 {
        0.259 * self.h / 2.0
    }
    fn hip_half_width(&self) -> f64 {
        0.191 * self.h / 2.0
    }
    fn upper_arm(&self) -> f64 {
        0.186 * self.h
    }
    fn forearm(&self) -> f64 {
        0.146 * self.h
    }
    fn hand(&self) -> f64 {
        0.108 * self.h
    }
    /// Elbow to palm centre: the forearm and half the hand.
    fn lower_arm(&self) -> f64 {
        self.forearm() + 0.5 * self.hand()
    }
}

/// Elbow position of a two-link arm from `shoulder` to `target` (links `l1`, `l2`), bending
/// towards `bend`. Unreachable targets are approached as closely as the arm allows.
/// Returns (elbow, palm).
fn two_link_ik(
    shoulder: &Point3<f64>,
    target: &Point3<f64>,
    l1: f64,
    l2: f64,
    bend: &Vector3<f64>,
) -> (Point3<f64>, Point3<f64>) {
    let to_target = target - shoulder;
    let distance = to_target.norm();
    let direction = if distance > 1e-9 {
        to_target / distance
    } else {
        -Vector3::z()
    };
    // Clamp to the reachable shell [|l1 − l2|, l1 + l2].
    let d = distance.clamp((l1 - l2).abs() + 1e-9, l1 + l2);
    let along = (l1 * l1 - l2 * l2 + d * d) / (2.0 * d);
    let across = (l1 * l1 - along * along).max(0.0).sqrt();
    let mut side = bend - direction * bend.dot(&direction);
    if side.norm() < 1e-9 {
        side = direction.cross(&Vector3::x());
        if side.norm() < 1e-9 {
            side = direction.cross(&Vector3::y());
        }
    }
    let side = side.normalize();
    let elbow = shoulder + direction * along + side * across;
    let palm = elbow + (shoulder + direction * d - elbow).normalize() * l2;
    (elbow, palm)
}

/// `angle` (rad) in (−π, π]; half a turn is +π.
fn wrap_angle(angle: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let r = angle.rem_euclid(TAU);
    if r > PI { r - TAU } else { r }
}

fn min_jerk(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
}

impl Person {
    fn dimensions(&self) -> Dimensions {
        Dimensions {
            h: self.stature,
            scale: self.stature / 1.75,
        }
    }

    /// The person after a reflex at `t`: standing from then on where the script has them,
    /// facing the way they face then, the right hand going back to rest over
    /// `withdraw_time` from where it is (the reaches still to come dropped).
    pub fn reacting_at(&self, t: f64, withdraw_time: f64) -> Person {
        let mut person = self.clone();
        person.heading = self.heading_at(t);
        person.walk =
            MotionScript::fixed(self.walk.pose_at(t).translation.vector, Default::default());
        let held = self.hand_target_at(t);
        person.reaches.retain(|r| r.arrive <= t);
        // The hand where it is at `t` (a reach that ends there), then back to rest.
        person.reaches.push(Reach {
            start: t - 1e-9,
            arrive: t,
            goal: HandGoal::Point(held),
        });
        person.reaches.push(Reach {
            start: t,
            arrive: t + withdraw_time.max(1e-3),
            goal: HandGoal::Rest,
        });
        person
    }

    /// Facing direction at `t` (docs/scenes.md, "People"): the direction of the stretch
    /// being walked, or of the last one walked, else the scripted heading. Turning between
    /// directions takes [`Person::TURN_TIME`] along the smallest angle, so that no part of
    /// the figure jumps: centred on the moment the new stretch begins, or, when the figure
    /// stands at least half that long before it, ending then and beginning no earlier than
    /// the stand (it turns on the spot, then sets off). A walk that sets off within
    /// `TURN_TIME` of the run's start faces its way from the start.
    pub fn heading_at(&self, t: f64) -> f64 {
        let points = self.walk.waypoints();
        let (mut facing, mut heading) = (self.heading, self.heading);
        // When the last stretch walked ended (none yet: standing since the start).
        let mut walked_until: Option<f64> = None;
        for pair in points.windows(2) {
            let d = pair[1].position - pair[0].position;
            if d.x.hypot(d.y) <= 1e-9 {
                continue;
            }
            let next = d.y.atan2(d.x);
            let at = pair[0].time;
            let standing = walked_until.is_none_or(|end| at > end + 1e-9);
            // Standing since (the run's start, or the end of the last stretch).
            let stood_since = walked_until.unwrap_or(f64::NEG_INFINITY);
            let (begin, length) = if walked_until.is_none() && at < Self::TURN_TIME {
                (f64::NEG_INFINITY, Self::TURN_TIME)
            } else if standing && at - stood_since >= Self::TURN_TIME / 2.0 {
                // On the spot, within the time stood.
                let begin = (at - Self::TURN_TIME).max(stood_since);
                (begin, at - begin)
            } else {
                (at - Self::TURN_TIME / 2.0, Self::TURN_TIME)
            };
            if t < begin {
                break;
            }
            let turn = wrap_angle(next - facing);
            let share = if begin.is_finite() {
                min_jerk((t - begin) / length)
            } else {
                1.0
            };
            heading = wrap_angle(facing + share * turn);
            facing = next;
            walked_until = Some(pair[1].time);
        }
        heading
    }

    /// Rotation and ground point of the body frame (x forward, y left, z up) at `t`.
    fn body_frame(&self, t: f64) -> (Rotation3<f64>, Vector3<f64>) {
        let rotation = Rotation3::from_axis_angle(&Vector3::z_axis(), self.heading_at(t));
        (rotation, self.walk.pose_at(t).translation.vector)
    }

    fn right_shoulder(&self, t: f64) -> Point3<f64> {
        let d = self.dimensions();
        let (rotation, ground) = self.body_frame(t);
        Point3::from(
            ground + rotation * Vector3::new(0.0, -d.shoulder_half_width(), d.shoulder_z()),
        )
    }

    /// Palm centre of the right arm hanging at rest, at `t`.
    fn rest_palm(&self, t: f64) -> Vector3<f64> {
        let d = self.dimensions();
        self.right_shoulder(t).coords - Vector3::z() * (d.upper_arm() + d.lower_arm())
    }

    fn goal_point(&self, goal: &HandGoal, t: f64) -> Vector3<f64> {
        match goal {
            HandGoal::Point(p) => *p,
            HandGoal::Rest => self.rest_palm(t),
        }
    }

    /// Where the right palm is commanded to be at `t` (world coordinates).
    pub fn hand_target_at(&self, t: f64) -> Vector3<f64> {
        // The goal in force before the active reach began.
        let mut previous = HandGoal::Rest;
        for reach in &self.reaches {
            if t < reach.start {
                return self.goal_point(&previous, t);
            }
            if t < reach.arrive {
                let from = self.goal_point(&previous, reach.start);
                let to = self.goal_point(&reach.goal, t);
                let s = min_jerk((t - reach.start) / (reach.arrive - reach.start));
                return from + (to - from) * s;
            }
            previous = reach.goal;
        }
        self.goal_point(&previous, t)
    }

    /// The right palm centre the arm actually reaches at `t`.
    pub fn right_palm_at(&self, t: f64) -> Point3<f64> {
        self.right_arm(t).1
    }

    /// (elbow, palm, wrist) of the right arm at `t`.
    fn right_arm(&self, t: f64) -> (Point3<f64>, Point3<f64>, Point3<f64>) {
        let d = self.dimensions();
        let (rotation, _) = self.body_frame(t);
        let shoulder = self.right_shoulder(t);
        let target = Point3::from(self.hand_target_at(t));
        // Elbows bend down, out to the right and slightly back.
        let bend = rotation * Vector3::new(-0.3, -0.5, -1.0);
        let (elbow, palm) = two_link_ik(&shoulder, &target, d.upper_arm(), d.lower_arm(), &bend);
        let wrist = elbow + (palm - elbow).normalize() * d.forearm();
        (elbow, palm, wrist)
    }

    /// All capsules of the figure at `t`, in the order of [`PART_NAMES`].
    pub fn parts_at(&self, t: f64) -> [BodyPart; 13] {
        let d = self.dimensions();
        let s = d.scale;
        let h = d.h;
        let (rotation, ground) = self.body_frame(t);
        let world =
            |x: f64, y: f64, z: f64| Point3::from(ground + rotation * Vector3::new(x, y, z));
        let (hip, knee, shoulder) = (0.530 * h, 0.285 * h, d.shoulder_z());
        let (hw, sw) = (d.hip_half_width(), d.shoulder_half_width());
        let (r_shank, r_thigh, r_torso) = (0.060 * s, 0.088 * s, 0.16 * s);
        let (r_neck, r_head) = (0.062 * s, 0.095 * s);
        let (r_upper, r_fore, r_hand) = (0.054 * s, 0.045 * s, 0.04 * s);
        let part = |name, a, b, radius| BodyPart { name, a, b, radius };
        let (elbow, _, wrist) = self.right_arm(t);
        let hand_tip = wrist + (wrist - elbow).normalize() * (d.hand() - r_hand).max(0.0);
        let left_elbow_z = shoulder - d.upper_arm();
        let left_wrist_z = left_elbow_z - d.forearm();
        [
            part(
                "left_shank",
                world(0.0, hw, r_shank),
                world(0.0, hw, knee),
                r_shank,
            ),
            part(
                "right_shank",
                world(0.0, -hw, r_shank),
                world(0.0, -hw, knee),
                r_shank,
            ),
            part(
                "left_thigh",
                world(0.0, hw, knee),
                world(0.0, hw, hip),
                r_thigh,
            ),
            part(
                "right_thigh",
                world(0.0, -hw, knee),
                world(0.0, -hw, hip),
                r_thigh,
            ),
            part(
                "torso",
                world(0.0, 0.0, hip + 0.04 * h),
                world(0.0, 0.0, shoulder - r_torso),
                r_torso,
            ),
            part(
                "neck",
                world(0.0, 0.0, shoulder - 0.02 * h),
                world(0.0, 0.0, h - 2.0 * r_head),
                r_neck,
            ),
            part(
                "head",
                world(0.0, 0.0, h - r_head),
                world(0.0, 0.0, h - r_head),
                r_head,
            ),
            part(
                "left_upper_arm",
                world(0.0, sw, shoulder),
                world(0.0, sw, left_elbow_z),
                r_upper,
            ),
            part(
                "left_forearm",
                world(0.0, sw, left_elbow_z),
                world(0.0, sw, left_wrist_z),
                r_fore,
            ),
            part(
                "left_hand",
                world(0.0, sw, left_wrist_z),
                world(0.0, sw, left_wrist_z - (d.hand() - r_hand).max(0.0)),
                r_hand,
            ),
            part("right_upper_arm", self.right_shoulder(t), elbow, r_upper),
            part("right_forearm", elbow, wrist, r_fore),
            part("right_hand", wrist, hand_tip, r_hand),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_link_ik_reaches_reachable_points_and_stretches_towards_others() {
        let shoulder = Point3::new(0.0, 0.0, 1.4);
        let bend = Vector3::new(0.0, 0.0, -1.0);
        for target in [
            Point3::new(0.3, -0.1, 1.2),
            Point3::new(0.0, 0.4, 1.5),
            Point3::new(0.1, 0.1, 1.1),
        ] {
            let (elbow, palm) = two_link_ik(&shoulder, &target, 0.33, 0.31, &bend);
            assert!((palm - target).norm() < 1e-9);
            assert!(((elbow - shoulder).norm() - 0.33).abs() < 1e-9);
            assert!(((palm - elbow).norm() - 0.31).abs() < 1e-9);
        }
        let far = Point3::new(2.0, 0.0, 1.4);
        let (_, palm) = two_link_ik(&shoulder, &far, 0.33, 0.31, &bend);
        assert!((palm - Point3::new(0.64, 0.0, 1.4)).norm() < 1e-6);
    }
}
