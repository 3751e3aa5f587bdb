//! What the generators need of a family's base scene: its robot at the starting posture
//! (what an approach aims at and keeps clear of), its people and its obstacles.

use nalgebra::{Point3, Vector3};
use workcell_model::{Data, closest_between_segments};
use workcell_scene::{MotionScript, Obstacle, Person, Scene};

/// A point an approach may aim at: the EE (`ee`, both ends the same point) or a link's
/// capsule axis (by link name), in the world frame at the robot's starting posture.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    pub name: String,
    pub a: [f64; 3],
    pub b: [f64; 3],
}

impl Target {
    /// The point a fraction `s` (0..1) of the way from `a` to `b`.
    pub fn at(&self, s: f64) -> [f64; 3] {
        [0, 1, 2].map(|k| self.a[k] + s * (self.b[k] - self.a[k]))
    }
}

/// One of the robot's collision capsules at its starting posture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RobotCapsule {
    pub a: Point3<f64>,
    pub b: Point3<f64>,
    pub radius: f64,
}

/// The base scene as the generators see it.
#[derive(Debug, Clone)]
pub(crate) struct BaseCell {
    pub targets: Vec<Target>,
    pub capsules: Vec<RobotCapsule>,
    pub people: Vec<Person>,
    pub obstacles: Vec<Obstacle>,
}

impl BaseCell {
    pub fn of(scene: &Scene) -> BaseCell {
        let model = &scene.robot.model;
        let mut data = Data::new(model);
        model.forward_kinematics(&mut data, &scene.robot.initial_q);
        let ee = model.ee_pose(&data).translation.vector;
        let ee = [ee.x, ee.y, ee.z];
        let mut posed = Vec::new();
        model.posed_capsules(&data, &mut posed);
        let targets = std::iter::once(Target {
            name: "ee".to_string(),
            a: ee,
            b: ee,
        })
        .chain(posed.iter().map(|c| Target {
            name: model.bodies()[c.body.0].name.clone(),
            a: [c.a.x, c.a.y, c.a.z],
            b: [c.b.x, c.b.y, c.b.z],
        }))
        .collect();
        BaseCell {
            targets,
            capsules: posed
                .iter()
                .map(|c| RobotCapsule {
                    a: c.a,
                    b: c.b,
                    radius: c.radius,
                })
                .collect(),
            people: scene.people.clone(),
            obstacles: scene.obstacles.clone(),
        }
    }

    pub fn person(&self, name: &str) -> Option<&Person> {
        self.people.iter().find(|p| p.name == name)
    }

    pub fn obstacle(&self, name: &str) -> Option<&Obstacle> {
        self.obstacles.iter().find(|o| o.name == name)
    }

    /// The target names a `target` key takes, for messages.
    pub fn target_names(&self) -> String {
        let names: Vec<&str> = self.targets.iter().map(|t| t.name.as_str()).collect();
        format!("any, {}", names.join(", "))
    }
}

/// A person of the base scene standing still at a ground point, facing `heading` (rad),
/// arms hanging: the figure a generator checks a stance with.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct StandingFigure {
    person: Person,
}

impl StandingFigure {
    pub fn of(person: &Person) -> StandingFigure {
        let mut person = person.clone();
        person.reaches.clear();
        StandingFigure { person }
    }

    /// The figure standing at (x, y) on the floor, facing `heading`.
    pub fn at(&self, x: f64, y: f64, heading: f64) -> Person {
        let mut person = self.person.clone();
        person.walk = MotionScript::fixed(Vector3::new(x, y, 0.0), Default::default());
        person.heading = heading;
        person
    }

    /// The smallest surface distance between the figure standing at (x, y), facing
    /// `heading`, and the robot's capsules (negative when they overlap). The figure is its
    /// capsules and the column its body fills, from the floor to the shoulders with the
    /// torso's radius: without it, a robot's base could stand between the figure's legs.
    pub fn clearance(&self, x: f64, y: f64, heading: f64, robot: &[RobotCapsule]) -> f64 {
        let person = self.at(x, y, heading);
        let parts = person.parts_at(0.0);
        let torso = parts[4];
        let column = (
            Point3::new(x, y, 0.0),
            Point3::new(x, y, torso.b.z),
            torso.radius,
        );
        let mut smallest = f64::INFINITY;
        for (a, b, radius) in parts
            .iter()
            .map(|p| (p.a, p.b, p.radius))
            .chain(std::iter::once(column))
        {
            for capsule in robot {
                let (p, q) = closest_between_segments(&a, &b, &capsule.a, &capsule.b);
                smallest = smallest.min((p - q).norm() - radius - capsule.radius);
            }
        }
        smallest
    }
}
