//! What a recording logs as the run goes: the moving geometry, the closest segment and the
//! plots at the recording rate, the depth images and clouds, perception's estimates, the
//! fused cameras' ages, speed and separation monitoring, PFL markers and the stick.

use nalgebra::Point3;
use workcell_control::{AppliedForce, ControlOutput};
use workcell_perception::{Cloud, Occlusion, PerceptionOutput, PointEstimate, Stick};
use workcell_safety::Verdict;
use workcell_sensor::Frame;
use workcell_sim::{Distances, Simulation};

use super::Recorder;
use super::convert::{capsules, colour, error, label_colour, point, rr, transform};
use crate::metrics::PflEvent;

/// Arrow length per newton of repulsive force.
const METRES_PER_NEWTON: f64 = 0.01;

impl Recorder {
    /// Logs the moving geometry, the closest segment and the plots at the current tick.
    pub(super) fn log_state(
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
    /// millimetres, PNG-compressed losslessly (`png`, [`Frame::depth_png`]), and the
    /// decimated label-coloured cloud.
    pub(super) fn log_depth_image(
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
    pub(super) fn log_perception(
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
    pub(super) fn log_fusion_ages<'n>(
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
    pub(super) fn log_ssm<'p>(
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
    pub(super) fn log_pfl(&self, event: &PflEvent) -> Result<(), String> {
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
    pub(super) fn log_stick(&self, time: f64, stick: Option<&Stick>) -> Result<(), String> {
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
}
