//! Rerun recordings of a run: the cell's geometry, the camera with its depth images, the
//! closest robot–object segment and plots, on the `sim_time` timeline. The [`Recorder`] is
//! an [`Observer`] of the run, laid out from the [`Layout`] its assembly computed.
//!
//! Entities: `world/floor`, `world/robot/<link>` (capsules in the link frame, posed by a
//! transform), `world/obstacles/<name>`, `world/people/<name>`, `world/cameras/<name>`
//! (pinhole) with `…/depth`, `world/cloud/<camera>` (decimated points coloured by
//! ground-truth label), `world/closest`, and scalars under `plots/`: `distance/overall`,
//! `distance/<link>`, `torque/<joint>`, `ee_error_m`; with avoidance also `world/repulsion`
//! (the repulsive forces as arrows) and `plots/repulsive_force_n`; with the cell's occupancy
//! `world/cell/` (occupied voxels, unseen space, tracks). A blueprint lays out the 3-D cell
//! (the robot and the people first: the cameras' unseen region, `world/coverage/unseen`, and
//! the cell's unseen hazard, `world/cell/unseen`, are left out of it and have a view of
//! their own), each camera's depth image and one plot view
//! per group.

mod blueprint;
mod cell;
mod convert;
mod logs;
mod occupancy;

use std::path::{Path, PathBuf};

use re_sdk::{RecordingStream, RecordingStreamBuilder};
use workcell_model::Model;
use workcell_perception::{CellOccupancy, Tracker};
use workcell_scene::Scene;
use workcell_sensor::{CameraModel, Frame};
use workcell_sim::Simulation;

use crate::metrics::PflEvent;
use crate::observer::{Interest, Layout, Observer, Seen, TickState};
use blueprint::blueprint;
use convert::{error, rr, transform};

/// Where a recording goes.
#[derive(Debug, Clone)]
pub enum Sink<'a> {
    /// An `.rrd` file.
    File(&'a Path),
    /// A Rerun viewer (spawned if none is running).
    Viewer,
}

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
    /// The scene's `[record]` rates as the run's events.
    interest: Interest,
    /// A file recording: where it is written, and the name it takes when finished.
    file: Option<(PathBuf, PathBuf)>,
    /// When the cell's unseen space was last logged (s).
    cell_unseen_at: Option<f64>,
}

/// The events a recording of `scene` takes: the state every `record_every` ticks, depth
/// images no more often than every `depth_every`, and every reading and contact score.
fn interest(scene: &Scene) -> Interest {
    let every =
        |rate: f64| (rate > 0.0).then(|| ((1.0 / (rate * scene.step)).round() as u64).max(1));
    Interest {
        state_every: every(scene.record.rate_hz),
        depth_every: every(scene.record.depth_rate_hz),
        events: true,
    }
}

impl Recorder {
    /// Starts a recording of `scene`, laid out for what its run shows (its assembly's
    /// `layout`), and logs the scene's fixed geometry; the cell as the world builds it
    /// follows when the run starts.
    pub fn start(scene: &Scene, layout: &Layout, sink: Sink<'_>) -> Result<Recorder, String> {
        let builder =
            RecordingStreamBuilder::new("workcell").with_blueprint(blueprint(scene, layout));
        // A file is written beside its name and renamed when finished: it is whole whenever
        // it exists, and two runs writing one name leave one of their recordings, not a mix.
        let (stream, file) = match sink {
            Sink::File(path) => {
                crate::files::make_parent_dirs(path)?;
                let writing = crate::files::writing_path(path);
                let stream = builder
                    .save(&writing)
                    .map_err(|e| format!("{}: {e}", path.display()))?;
                (stream, Some((writing, path.to_path_buf())))
            }
            Sink::Viewer => (builder.spawn().map_err(error)?, None),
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
                convert::log_shape(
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
            avoidance: layout.forces,
            interest: interest(scene),
            file,
            cell_unseen_at: None,
        })
    }

    /// Writes out everything logged so far; a file recording takes its name.
    pub fn finish(self) -> Result<(), String> {
        self.stream.flush_blocking().map_err(error)?;
        drop(self.stream);
        if let Some((writing, path)) = &self.file {
            std::fs::rename(writing, path)
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        }
        Ok(())
    }
}

impl Observer for Recorder {
    fn interest(&self) -> Interest {
        self.interest
    }

    fn started(&mut self, sim: &Simulation) -> Result<(), String> {
        self.log_cell(sim)
    }

    fn state(&mut self, state: &TickState<'_>) -> Result<(), String> {
        self.log_state(state.sim, state.ee_error, state.output)?;
        let Some(ssm) = &state.ssm else {
            return Ok(());
        };
        let people = state.sim.scene().people.iter().zip(ssm.people);
        let separations = people.filter_map(|(person, s)| {
            s.map(|s| (person.name.as_str(), s.separation, s.protective))
        });
        self.log_ssm(ssm.judged_at, separations, ssm.verdict)
    }

    fn depth_image(
        &mut self,
        camera: usize,
        time: f64,
        frame: &Frame,
        png: Vec<u8>,
    ) -> Result<(), String> {
        self.log_depth_image(camera, time, frame, png)
    }

    fn reading(&mut self, time: f64, seen: Seen<'_>) -> Result<(), String> {
        match seen {
            Seen::Perception { output, camera } => self.log_perception(time, output, camera),
            Seen::Stick(stick) => self.log_stick(time, stick),
        }
    }

    fn fusion(&mut self, time: f64, fused_age: f64, ages: &[(&str, f64)]) -> Result<(), String> {
        self.log_fusion_ages(time, fused_age, ages.iter().copied())
    }

    fn cell(
        &mut self,
        time: f64,
        occupancy: &CellOccupancy,
        tracks: &Tracker,
    ) -> Result<(), String> {
        self.log_occupancy(time, occupancy, tracks)
    }

    fn pfl(&mut self, event: &PflEvent) -> Result<(), String> {
        self.log_pfl(event)
    }
}
