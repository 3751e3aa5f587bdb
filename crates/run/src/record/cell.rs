//! The cell as a recording shows it once, at the start: the robot's links and visual
//! meshes, the floor where the cell is, and the region no camera sees.

use nalgebra::{Vector2, Vector3};
use workcell_model::Pose;
use workcell_scene::{ObjectId, Scene, Shape, Snapshot};
use workcell_sim::Simulation;

use super::Recorder;
use super::convert::{error, log_shape, rr, visual_mesh};

/// Grid spacing (m) of the unseen region a recording shows.
const COVERAGE_SPACING: f64 = 0.1;

/// How far the recorded floor reaches beyond the cell's robot, objects, paths and cameras (m).
const CELL_MARGIN: f64 = 0.5;

/// The rectangle of floor (x, y) that holds the robot, every shape of `snapshot`, every
/// waypoint of the obstacles' and people's scripts and every camera, `margin` around.
fn cell_extent(scene: &Scene, snapshot: &Snapshot, margin: f64) -> (Vector2<f64>, Vector2<f64>) {
    // Points with the radius of what stands there.
    let mut points: Vec<(Vector2<f64>, f64)> =
        vec![(scene.robot.model.base_pose.translation.vector.xy(), 0.0)];
    for shape in snapshot
        .shapes
        .iter()
        .filter(|s| s.object != ObjectId::Floor)
    {
        let centre = shape.pose.translation.vector.xy();
        match shape.shape {
            Shape::Box { half_extents } => points.push((centre, half_extents.norm())),
            Shape::Sphere { radius } => points.push((centre, radius)),
            Shape::Capsule { a, b, radius } => points.extend([
                ((shape.pose * a).coords.xy(), radius),
                ((shape.pose * b).coords.xy(), radius),
            ]),
            Shape::Cylinder {
                radius,
                half_length,
            } => points.push((centre, radius.hypot(half_length))),
        }
    }
    let scripts =
        (scene.obstacles.iter().map(|o| &o.motion)).chain(scene.people.iter().map(|p| &p.walk));
    for script in scripts {
        points.extend(script.waypoints().iter().map(|w| (w.position.xy(), 0.0)));
    }
    points.extend((scene.cameras.iter()).map(|c| (c.pose.translation.vector.xy(), 0.0)));
    let lo = (points.iter()).fold(Vector2::repeat(f64::INFINITY), |m, (p, r)| {
        m.inf(&p.add_scalar(-r))
    });
    let hi = (points.iter()).fold(Vector2::repeat(f64::NEG_INFINITY), |m, (p, r)| {
        m.sup(&p.add_scalar(*r))
    });
    (lo.add_scalar(-margin), hi.add_scalar(margin))
}

impl Recorder {
    /// Logs the robot's links and the floor as the world's snapshot at the start of the
    /// run shows them (shapes and colours), so the recording shows the cell that was
    /// simulated. The floor is shown where the cell is, not as far as the world's slab
    /// reaches (which would make the viewer frame a robot too small to see).
    pub(super) fn log_cell(&self, sim: &Simulation) -> Result<(), String> {
        let snapshot = sim.snapshot();
        let mut capsules = 0;
        for shape in &snapshot.shapes {
            match shape.object {
                ObjectId::Robot(body) => {
                    // The link's shapes in its own frame, posed by its transform later.
                    let entity = format!("{}/capsule_{capsules}", self.link_entities[body.0]);
                    let offset = sim.link_pose(body).inverse() * shape.pose;
                    log_shape(&self.stream, &entity, &shape.shape, &offset, shape.colour)?;
                    capsules += 1;
                }
                ObjectId::Floor => {
                    let Shape::Box { half_extents } = shape.shape else {
                        return Err(error("the world's floor is not a slab"));
                    };
                    let (lo, hi) = cell_extent(sim.scene(), &snapshot, CELL_MARGIN);
                    let centre = (lo + hi) / 2.0;
                    let half = ((hi - lo) / 2.0).inf(&half_extents.xy());
                    let shown = Shape::Box {
                        half_extents: Vector3::new(half.x, half.y, half_extents.z),
                    };
                    let pose = Pose::translation(centre.x, centre.y, 0.0) * shape.pose;
                    log_shape(&self.stream, "world/floor", &shown, &pose, shape.colour)?;
                }
                ObjectId::Obstacle(_) | ObjectId::Person { .. } => {}
            }
        }
        self.log_visual_meshes(sim.scene())?;
        self.log_coverage(sim.scene())
    }

    /// Logs, once, the points about the robot that no camera sees (docs/perception.md,
    /// "Placing cameras"), as translucent dots on a 10 cm grid.
    fn log_coverage(&self, scene: &Scene) -> Result<(), String> {
        if scene.cameras.is_empty() {
            return Ok(());
        }
        let settings = crate::coverage::CoverageSettings {
            spacing: COVERAGE_SPACING,
            ..Default::default()
        };
        let found = crate::coverage::coverage(scene, &settings)?;
        let points: Vec<[f32; 3]> = found
            .unseen_points()
            .map(|p| [p.x as f32, p.y as f32, p.z as f32])
            .collect();
        self.stream
            .log_static(
                "world/coverage/unseen",
                &rr::Points3D::new(points)
                    .with_radii([(COVERAGE_SPACING / 6.0) as f32])
                    .with_colors([rr::Color::from_unmultiplied_rgba(150, 20, 20, 70)]),
            )
            .map_err(error)
    }

    /// Logs each visual mesh of the robot once, in its link's frame (posed with the link).
    fn log_visual_meshes(&self, scene: &Scene) -> Result<(), String> {
        for visual in &scene.robot.visual_meshes {
            let entity = format!(
                "{}/visual_{}",
                self.link_entities[visual.body.0], visual.visual
            );
            self.stream
                .log_static(entity.as_str(), &visual_mesh(visual))
                .map_err(error)?;
        }
        Ok(())
    }
}
