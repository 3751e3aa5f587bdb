//! Rerun recordings of a run: the cell's geometry, the camera with its depth images, the
//! closest robot–object segment and plots, on the `sim_time` timeline.
//!
//! Entities: `world/floor`, `world/robot/<link>` (capsules in the link frame, posed by a
//! transform), `world/obstacles/<name>`, `world/people/<name>`, `world/cameras/<name>`
//! (pinhole) with `…/depth`, `world/cloud/<camera>` (decimated points coloured by
//! ground-truth label), `world/closest`, and scalars under `plots/`: `distance/overall`,
//! `distance/<link>`, `torque/<joint>`, `ee_error_m`; with avoidance also `world/repulsion`
//! (the repulsive forces as arrows) and `plots/repulsive_force_n`. A blueprint lays out the 3-D cell,
//! each camera's depth image and one plot view per group.

use std::path::Path;

use nalgebra::{Point3, UnitQuaternion, Vector2, Vector3};
use re_sdk::blueprint::{
    Blueprint, ContainerLike, Horizontal, Spatial2DView, Spatial3DView, TimeSeriesView, Vertical,
};
use re_sdk::{RecordingStream, RecordingStreamBuilder};
use workcell_control::{AppliedForce, ControlOutput};
use workcell_model::{Model, Pose};
use workcell_perception::{Cloud, Occlusion, PerceptionOutput, PointEstimate, Stick};
use workcell_safety::Verdict;
use workcell_scene::{ObjectId, Scene, Shape, Snapshot, VisualMesh};
use workcell_sensor::{CameraModel, Frame};
use workcell_sim::{Distances, Simulation};

use crate::metrics::PflEvent;
use crate::run::{Assembly, ObstacleSource};

/// The rerun types a recording is made of.
mod rr {
    pub use re_sdk_types::archetypes::*;
    pub use re_sdk_types::components::{Color, FillMode, MediaType};
    pub use re_sdk_types::datatypes::{Quaternion, Rgba32, UVec3D};
}

/// Where a recording goes.
#[derive(Debug, Clone)]
pub enum Sink<'a> {
    /// An `.rrd` file.
    File(&'a Path),
    /// A Rerun viewer (spawned if none is running).
    Viewer,
}

/// Grid spacing (m) of the unseen region a recording shows.
const COVERAGE_SPACING: f64 = 0.1;

/// A recording in progress.
pub struct Recorder {
    stream: RecordingStream,
    link_entities: Vec<String>,
    joint_plots: Vec<String>,
    /// `plots/distance/<link>` per body.
    distance_plots: Vec<String>,
    cameras: Vec<(String, CameraModel)>,
    cloud_stride: usize,
    /// The controller avoids obstacles: its repulsive forces are recorded.
    avoidance: bool,
}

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

/// Arrow length per newton of repulsive force.
const METRES_PER_NEWTON: f64 = 0.01;

/// Point colours by ground-truth label.
fn label_colour(label: ObjectId) -> [u8; 3] {
    match label {
        ObjectId::Robot(_) => [240, 140, 30],
        ObjectId::Person { .. } => [60, 130, 240],
        ObjectId::Obstacle(_) => [70, 200, 90],
        ObjectId::Floor => [150, 150, 150],
    }
}

/// The viewer layout: the cell in 3-D, the depth images, and the plots by group.
fn blueprint(scene: &Scene, assembly: &Assembly) -> Blueprint {
    let mut side: Vec<ContainerLike> = scene
        .cameras
        .iter()
        .map(|c| {
            Spatial2DView::new(format!("depth: {}", c.name))
                .with_origin(format!("world/cameras/{}", c.name))
                .into()
        })
        .collect();
    side.push(
        TimeSeriesView::new("distance to obstacles and people (m)")
            .with_origin("plots/distance")
            .into(),
    );
    side.push(
        TimeSeriesView::new("joint torques (N·m)")
            .with_origin("plots/torque")
            .into(),
    );
    side.push(
        TimeSeriesView::new("end-effector position error (m)")
            .with_contents(["plots/ee_error_m"])
            .into(),
    );
    if assembly.reports_signals {
        side.push(
            TimeSeriesView::new("controller: obstacle distance, priority, elbow error")
                .with_origin("plots/controller")
                .into(),
        );
    }
    if assembly.applies_forces {
        side.push(
            TimeSeriesView::new("largest repulsive force (N)")
                .with_contents(["plots/repulsive_force_n"])
                .into(),
        );
    }
    if matches!(assembly.ssm, Ok(Some(_))) {
        side.push(
            TimeSeriesView::new("SSM: S and S_p per person, speed scale, protective stop")
                .with_origin("plots/ssm")
                .into(),
        );
    }
    if matches!(assembly.obstacles, ObstacleSource::Perception { .. }) {
        side.push(
            TimeSeriesView::new("sensor health: readings, mismatch, unknown, stop")
                .with_origin("plots/sensor")
                .into(),
        );
    }
    Blueprint::new(
        Horizontal::new([
            Spatial3DView::new("cell").with_origin("world").into(),
            Vertical::new(side).into(),
        ])
        .with_column_shares([0.6, 0.4]),
    )
    .with_auto_views(false)
}

/// A recording error's message.
pub(crate) fn error(e: impl std::fmt::Display) -> String {
    format!("recording: {e}")
}

fn point(p: &Point3<f64>) -> [f32; 3] {
    [p.x as f32, p.y as f32, p.z as f32]
}

fn transform(pose: &Pose) -> rr::Transform3D {
    let t = pose.translation.vector;
    let q = UnitQuaternion::from_rotation_matrix(&pose.rotation);
    rr::Transform3D::from_translation_rotation(
        [t.x as f32, t.y as f32, t.z as f32],
        rr::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32]),
    )
}

/// Capsules between pairs of points: rerun's capsules run along +z from their origin.
fn capsules(segments: impl IntoIterator<Item = (Point3<f64>, Point3<f64>, f64)>) -> rr::Capsules3D {
    let (mut lengths, mut radii, mut starts, mut rotations) = (vec![], vec![], vec![], vec![]);
    for (a, b, radius) in segments {
        let axis = b - a;
        let rotation = UnitQuaternion::rotation_between(&nalgebra::Vector3::z(), &axis)
            .unwrap_or_else(|| {
                // Parallel (or zero length): identity, or a half turn for −z.
                if axis.z < 0.0 {
                    UnitQuaternion::from_axis_angle(
                        &nalgebra::Vector3::x_axis(),
                        std::f64::consts::PI,
                    )
                } else {
                    UnitQuaternion::identity()
                }
            });
        lengths.push(axis.norm() as f32);
        radii.push(radius as f32);
        starts.push(point(&a));
        rotations.push(rr::Quaternion::from_xyzw([
            rotation.i as f32,
            rotation.j as f32,
            rotation.k as f32,
            rotation.w as f32,
        ]));
    }
    rr::Capsules3D::from_lengths_and_radii(lengths, radii)
        .with_translations(starts)
        .with_quaternions(rotations)
}

fn colour(rgb: [f64; 3]) -> rr::Color {
    let c = rgb.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8);
    rr::Color::from_rgb(c[0], c[1], c[2])
}

/// A visual mesh as the viewer's mesh, its vertices in the link's frame, with smooth normals
/// (each vertex's the area-weighted sum of its triangles') and the URDF's colour.
fn visual_mesh(visual: &VisualMesh) -> rr::Mesh3D {
    let (points, mesh) = (&visual.mesh.vertices, &visual.mesh);
    let mut normals = vec![Vector3::<f64>::zeros(); points.len()];
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| i as usize);
        let n = (points[b] - points[a]).cross(&(points[c] - points[a]));
        for i in [a, b, c] {
            normals[i] += n;
        }
    }
    let rgba = visual.rgba.unwrap_or([0.85, 0.85, 0.85, 1.0]);
    let c = rgba.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8);
    rr::Mesh3D::new(points.iter().map(|p| [p.x as f32, p.y as f32, p.z as f32]))
        .with_triangle_indices(mesh.triangles.iter().map(|t| rr::UVec3D::from(*t)))
        .with_vertex_normals(normals.iter().map(|n| {
            let n = n.try_normalize(1e-18).unwrap_or(Vector3::z());
            [n.x as f32, n.y as f32, n.z as f32]
        }))
        .with_albedo_factor(rr::Rgba32::from_unmultiplied_rgba(c[0], c[1], c[2], c[3]))
}

/// Logs `shape` at `offset` (in the entity's frame) under `entity`.
fn log_shape(
    stream: &RecordingStream,
    entity: &str,
    shape: &Shape,
    offset: &Pose,
    rgb: [f64; 3],
) -> Result<(), String> {
    let t = offset.translation.vector;
    let centre = [t.x as f32, t.y as f32, t.z as f32];
    let q = UnitQuaternion::from_rotation_matrix(&offset.rotation);
    let rotation = rr::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32]);
    let c = colour(rgb);
    let result = match *shape {
        Shape::Box { half_extents } => stream.log_static(
            entity,
            &rr::Boxes3D::from_centers_and_half_sizes(
                [centre],
                [[
                    half_extents.x as f32,
                    half_extents.y as f32,
                    half_extents.z as f32,
                ]],
            )
            .with_quaternions([rotation])
            .with_colors([c])
            .with_fill_mode(rr::FillMode::Solid),
        ),
        Shape::Sphere { radius } => stream.log_static(
            entity,
            &rr::Ellipsoids3D::from_centers_and_radii([centre], [radius as f32])
                .with_colors([c])
                .with_fill_mode(rr::FillMode::Solid),
        ),
        Shape::Capsule { a, b, radius } => stream.log_static(
            entity,
            &capsules([(offset * a, offset * b, radius)]).with_colors([c]),
        ),
        Shape::Cylinder {
            radius,
            half_length,
        } => stream.log_static(
            entity,
            &rr::Cylinders3D::from_lengths_and_radii([2.0 * half_length as f32], [radius as f32])
                .with_centers([centre])
                .with_quaternions([rotation])
                .with_colors([c]),
        ),
    };
    result.map_err(error)
}

impl Recorder {
    /// Starts a recording of `scene` as `assembly` runs it, and logs the scene's fixed
    /// geometry; the cell as the world builds it follows with [`Recorder::log_cell`].
    pub fn start(scene: &Scene, assembly: &Assembly, sink: Sink<'_>) -> Result<Recorder, String> {
        let builder =
            RecordingStreamBuilder::new("workcell").with_blueprint(blueprint(scene, assembly));
        let stream = match sink {
            Sink::File(path) => {
                crate::output::make_parent_dirs(path)?;
                builder
                    .save(path)
                    .map_err(|e| format!("{}: {e}", path.display()))?
            }
            Sink::Viewer => builder.spawn().map_err(error)?,
        };
        stream
            .log_static("world", &rr::ViewCoordinates::RIGHT_HAND_Z_UP())
            .map_err(error)?;
        let model: &Model = &scene.robot.model;
        let link_entities: Vec<String> = model
            .bodies()
            .iter()
            .map(|b| format!("world/robot/{}", b.name))
            .collect();
        for obstacle in &scene.obstacles {
            let entity = format!("world/obstacles/{}", obstacle.name);
            for (k, part) in obstacle.parts.iter().enumerate() {
                log_shape(
                    &stream,
                    &format!("{entity}/part_{k}"),
                    &part.shape,
                    &part.offset,
                    obstacle.colour,
                )?;
            }
            if obstacle.motion.is_static() {
                stream
                    .log_static(entity.as_str(), &transform(&obstacle.motion.pose_at(0.0)))
                    .map_err(error)?;
            }
        }
        for camera in &scene.cameras {
            let entity = format!("world/cameras/{}", camera.name);
            let k = &camera.intrinsics;
            stream
                .log_static(entity.as_str(), &transform(&camera.pose))
                .map_err(error)?;
            stream
                .log_static(
                    entity.as_str(),
                    &rr::Pinhole::from_focal_length_and_resolution(
                        [k.fx as f32, k.fy as f32],
                        [k.width as f32, k.height as f32],
                    )
                    .with_principal_point([k.cx as f32, k.cy as f32]),
                )
                .map_err(error)?;
        }
        let joint_plots = model
            .joints()
            .map(|j| format!("plots/torque/{}", j.name))
            .collect();
        let distance_plots = model
            .bodies()
            .iter()
            .map(|b| format!("plots/distance/{}", b.name))
            .collect();
        Ok(Recorder {
            stream,
            link_entities,
            joint_plots,
            distance_plots,
            cameras: scene
                .cameras
                .iter()
                .map(|c| (c.name.clone(), CameraModel::from_scene(c)))
                .collect(),
            cloud_stride: scene.record.cloud_stride as usize,
            avoidance: assembly.applies_forces,
        })
    }

    /// Logs the robot's links and the floor as the world's snapshot at the start of the
    /// run shows them (shapes and colours), so the recording shows the cell that was
    /// simulated. The floor is shown where the cell is, not as far as the world's slab
    /// reaches (which would make the viewer frame a robot too small to see).
    pub fn log_cell(&self, sim: &Simulation) -> Result<(), String> {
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

    /// Logs the moving geometry, the closest segment and the plots at the current tick.
    pub fn log_state(
        &self,
        sim: &Simulation,
        ee_error: f64,
        output: &ControlOutput,
    ) -> Result<(), String> {
        let stream = &self.stream;
        stream.set_duration_secs("sim_time", sim.time());
        for (b, entity) in self.link_entities.iter().enumerate() {
            stream
                .log(
                    entity.as_str(),
                    &transform(&sim.link_pose(workcell_model::BodyId(b))),
                )
                .map_err(error)?;
        }
        let scene = sim.scene();
        for (i, obstacle) in scene.obstacles.iter().enumerate() {
            if !obstacle.motion.is_static() {
                stream
                    .log(
                        format!("world/obstacles/{}", obstacle.name),
                        &transform(&sim.obstacle_pose(i)),
                    )
                    .map_err(error)?;
            }
        }
        for (person, parts) in scene.people.iter().zip(sim.person_parts()) {
            stream
                .log(
                    format!("world/people/{}", person.name),
                    &capsules(parts.iter().map(|p| (p.a, p.b, p.radius)))
                        .with_colors([colour(person.colour)]),
                )
                .map_err(error)?;
        }
        self.log_closest(sim.distances())?;
        if self.avoidance {
            self.log_forces(&output.applied_forces)?;
        }
        for signal in &output.signals {
            stream
                .log(
                    format!("plots/controller/{}", signal.name),
                    &rr::Scalars::single(signal.value),
                )
                .map_err(error)?;
        }
        for (entity, t) in self.joint_plots.iter().zip(output.torques.iter()) {
            stream
                .log(entity.as_str(), &rr::Scalars::single(*t))
                .map_err(error)?;
        }
        stream
            .log("plots/ee_error_m", &rr::Scalars::single(ee_error))
            .map_err(error)
    }

    /// The repulsive forces as arrows from their control points (1 cm per newton) and the
    /// largest one's magnitude as a plot; an empty set clears the arrows.
    fn log_forces(&self, forces: &[AppliedForce]) -> Result<(), String> {
        self.stream
            .log(
                "world/repulsion",
                &rr::Arrows3D::from_vectors(
                    forces
                        .iter()
                        .map(|f| point(&Point3::from(f.force * METRES_PER_NEWTON))),
                )
                .with_origins(forces.iter().map(|f| point(&f.point)))
                .with_colors([rr::Color::from_rgb(200, 60, 220)])
                .with_radii([0.006]),
            )
            .map_err(error)?;
        let largest = forces.iter().map(|f| f.force.norm()).fold(0.0, f64::max);
        self.stream
            .log("plots/repulsive_force_n", &rr::Scalars::single(largest))
            .map_err(error)
    }

    fn log_closest(&self, distances: &Distances) -> Result<(), String> {
        let Some(min) = distances.minimum() else {
            return Ok(());
        };
        let mut per_body = vec![f64::INFINITY; self.distance_plots.len()];
        for pair in &distances.pairs {
            per_body[pair.body.0] = per_body[pair.body.0].min(pair.distance);
        }
        for (entity, d) in self.distance_plots.iter().zip(per_body) {
            if d.is_finite() {
                self.stream
                    .log(entity.as_str(), &rr::Scalars::single(d))
                    .map_err(error)?;
            }
        }
        self.stream
            .log(
                "world/closest",
                &rr::LineStrips3D::new([[point(&min.on_robot), point(&min.on_object)]])
                    .with_colors([rr::Color::from_rgb(230, 40, 40)])
                    .with_radii([0.004]),
            )
            .map_err(error)?;
        self.stream
            .log("plots/distance/overall", &rr::Scalars::single(min.distance))
            .map_err(error)
    }

    /// Logs a frame of camera `camera` (its index in the scene): the depth image in
    /// millimetres, PNG-compressed losslessly, and the decimated label-coloured cloud.
    pub fn log_frame(&self, camera: usize, time: f64, frame: &Frame) -> Result<(), String> {
        let png = frame.depth_png().map_err(error)?;
        self.log_encoded_frame(camera, time, frame, png)
    }

    /// [`Recorder::log_frame`] with the depth image already encoded
    /// ([`Frame::depth_png`]).
    pub fn log_encoded_frame(
        &self,
        camera: usize,
        time: f64,
        frame: &Frame,
        png: Vec<u8>,
    ) -> Result<(), String> {
        let (name, model) = &self.cameras[camera];
        self.stream.set_duration_secs("sim_time", time);
        self.stream
            .log(
                format!("world/cameras/{name}/depth"),
                &rr::EncodedDepthImage::from_file_contents(png)
                    .with_media_type(rr::MediaType::PNG)
                    .with_meter(1000.0),
            )
            .map_err(error)?;
        if self.cloud_stride == 0 {
            return Ok(());
        }
        let cloud = Cloud::from_frame(frame, model, self.cloud_stride);
        let (mut points, mut colours) = (Vec::new(), Vec::new());
        for (p, &pixel) in cloud.points.iter().zip(&cloud.pixels) {
            if let Some(label) = frame.label(pixel) {
                points.push(point(p));
                colours.push(label_colour(label));
            }
        }
        self.stream
            .log(
                format!("world/cloud/{name}"),
                &rr::Points3D::new(points)
                    .with_colors(
                        colours
                            .into_iter()
                            .map(|[r, g, b]| rr::Color::from_rgb(r, g, b)),
                    )
                    .with_radii([0.006]),
            )
            .map_err(error)
    }

    /// Logs what perception made of a frame exposed at `time`: per control point the
    /// filtered nearest obstacle point, the segment to it, and the safety contour where the
    /// obstacle is in front of the point; the smallest estimated distance as a plot. With
    /// several cameras fused, each camera's under its name (`perception/<camera>/…`,
    /// `plots/distance/estimated_<camera>`, `plots/sensor/<camera>/…`).
    pub fn log_perception(
        &self,
        time: f64,
        output: &PerceptionOutput,
        camera: Option<&str>,
    ) -> Result<(), String> {
        let stream = &self.stream;
        let (scope, suffix) = match camera {
            Some(name) => (format!("/{name}"), format!("_{name}")),
            None => (String::new(), String::new()),
        };
        stream.set_duration_secs("sim_time", time);
        let obstacles: Vec<[f32; 3]> = output.points.iter().map(|p| point(&p.obstacle)).collect();
        let segments: Vec<[[f32; 3]; 2]> = output
            .points
            .iter()
            .map(|p| [point(&p.position), point(&p.obstacle)])
            .collect();
        let contours: Vec<&PointEstimate> = output
            .points
            .iter()
            .filter(|p| p.distance.case == Occlusion::InFront && p.distance.contour > 0.0)
            .collect();
        stream
            .log(
                format!("perception{scope}/nearest"),
                &rr::Points3D::new(obstacles)
                    .with_colors([rr::Color::from_rgb(255, 220, 0)])
                    .with_radii([0.012]),
            )
            .map_err(error)?;
        stream
            .log(
                format!("perception{scope}/segments"),
                &rr::LineStrips3D::new(segments)
                    .with_colors([rr::Color::from_rgb(255, 220, 0)])
                    .with_radii([0.002]),
            )
            .map_err(error)?;
        stream
            .log(
                format!("perception{scope}/contour"),
                &rr::Ellipsoids3D::from_centers_and_radii(
                    contours.iter().map(|p| point(&p.obstacle)),
                    contours.iter().map(|p| p.distance.contour as f32),
                )
                .with_colors([rr::Color::from_unmultiplied_rgba(255, 220, 0, 60)]),
            )
            .map_err(error)?;
        if let Some(nearest) = output.nearest() {
            stream
                .log(
                    format!("plots/distance/estimated{suffix}"),
                    &rr::Scalars::single(nearest.distance.distance),
                )
                .map_err(error)?;
        }
        // Sensor health: what fraction of the image reads, how much of the background is
        // missing, how much of the zones is unknown, and the calibration residual.
        let health = &output.health;
        let mut figures = vec![
            ("valid_fraction", health.valid_fraction),
            ("background_mismatch", health.background_mismatch),
            ("unknown_fraction", output.max_unknown()),
        ];
        if let Some(c) = &output.calibration {
            figures.push(("calibration_residual_m", c.residual));
        }
        // 1 while perception asks for a stop (the metrics name the reasons).
        figures.push((
            "stop_requested",
            if output.stop.is_some() { 1.0 } else { 0.0 },
        ));
        for (name, value) in figures {
            stream
                .log(
                    format!("plots/sensor{scope}/{name}"),
                    &rr::Scalars::single(value),
                )
                .map_err(error)?;
        }
        Ok(())
    }

    /// Logs, at a fusion of several cameras at `time`, the fused estimate's age (that of its
    /// oldest frame, `plots/sensor/age_s/fused`) and each camera's newest frame's
    /// (`plots/sensor/age_s/<camera>`), in seconds.
    pub fn log_fusion_ages<'n>(
        &self,
        time: f64,
        fused: f64,
        cameras: impl Iterator<Item = (&'n str, f64)>,
    ) -> Result<(), String> {
        let stream = &self.stream;
        stream.set_duration_secs("sim_time", time);
        stream
            .log("plots/sensor/age_s/fused", &rr::Scalars::single(fused))
            .map_err(error)?;
        for (name, age) in cameras {
            stream
                .log(
                    format!("plots/sensor/age_s/{name}"),
                    &rr::Scalars::single(age),
                )
                .map_err(error)?;
        }
        Ok(())
    }

    /// Logs speed and separation monitoring at `time`: per person the true separation S
    /// and S_p (`plots/ssm/<person>/separation_m`, `…/protective_m`), and, with the
    /// supervisor on, the margin it saw, the reference's rate and the protective stop.
    pub fn log_ssm<'p>(
        &self,
        time: f64,
        people: impl Iterator<Item = (&'p str, f64, f64)>,
        verdict: Option<&Verdict>,
    ) -> Result<(), String> {
        let stream = &self.stream;
        stream.set_duration_secs("sim_time", time);
        for (name, separation, protective) in people {
            stream
                .log(
                    format!("plots/ssm/{name}/separation_m"),
                    &rr::Scalars::single(separation),
                )
                .map_err(error)?;
            stream
                .log(
                    format!("plots/ssm/{name}/protective_m"),
                    &rr::Scalars::single(protective),
                )
                .map_err(error)?;
        }
        let Some(v) = verdict else {
            return Ok(());
        };
        if v.margin.is_finite() {
            stream
                .log("plots/ssm/seen_margin_m", &rr::Scalars::single(v.margin))
                .map_err(error)?;
        }
        stream
            .log("plots/ssm/speed_scale", &rr::Scalars::single(v.rate))
            .map_err(error)?;
        stream
            .log(
                "plots/ssm/protective_stop",
                &rr::Scalars::single(if v.stopped { 1.0 } else { 0.0 }),
            )
            .map_err(error)
    }

    /// Logs a contact with a person as a marker where it began: green when its PFL score
    /// passed, red when not, labelled with the body region and the force against its limit.
    pub fn log_pfl(&self, event: &PflEvent) -> Result<(), String> {
        self.stream.set_duration_secs("sim_time", event.time_s);
        let colour = if event.passed {
            rr::Color::from_rgb(40, 200, 80)
        } else {
            rr::Color::from_rgb(230, 30, 30)
        };
        let [x, y, z] = event.point_m;
        self.stream
            .log(
                "world/pfl",
                &rr::Points3D::new([[x as f32, y as f32, z as f32]])
                    .with_colors([colour])
                    .with_radii([0.02])
                    .with_labels([format!(
                        "{}: {:.0} N of {:.0} N at {:.2} m/s",
                        event.region, event.force_n, event.limit_n, event.relative_speed_m_s
                    )]),
            )
            .map_err(error)
    }

    /// Logs the stick detected in a frame exposed at `time` (red, as Wang et al., seed 000,
    /// draw it); no stick clears it.
    pub fn log_stick(&self, time: f64, stick: Option<&Stick>) -> Result<(), String> {
        self.stream.set_duration_secs("sim_time", time);
        let strips: Vec<[[f32; 3]; 2]> = stick
            .map(|s| [point(&s.a), point(&s.b)])
            .into_iter()
            .collect();
        self.stream
            .log(
                "perception/stick",
                &rr::LineStrips3D::new(strips)
                    .with_colors([rr::Color::from_rgb(230, 30, 30)])
                    .with_radii([0.01]),
            )
            .map_err(error)
    }

    /// Writes out everything logged so far.
    pub fn finish(self) -> Result<(), String> {
        self.stream.flush_blocking().map_err(error)
    }
}
