//! The whole cell for the speed and separation supervisor (docs/perception.md, "Cell
//! occupancy"): each camera's newest reading into the cell's occupancy, its clusters
//! tracked, and per robot capsule the nearest voxel where a person may be. It wraps the
//! estimator the controller's estimate comes from, which it leaves as it is.

use nalgebra::{Point3, Vector3};
use workcell_control::{ControlPointEstimate, ObstacleEstimate, ObstacleKind};
use workcell_model::{Data, PosedCapsule, closest_on_segment};
use workcell_perception::{
    CellOccupancy, MonitoredVolume, OccupancySettings, OccupancyView, Track, TrackClass, Tracker,
    TrackerSettings, Voxel, clusters,
};
use workcell_scene::Scene;
use workcell_sensor::CameraModel;

use super::perception::Perceived;
use super::{EstimateTick, Estimator, Reading};
use crate::observer::Observer;
use crate::stats::Stopwatch;

/// The cell's occupancy and tracks beside the controller's estimator.
pub(crate) struct CellEstimator {
    inner: Box<dyn Estimator>,
    occupancy: CellOccupancy,
    tracker: Tracker,
    /// The self-filter's margin (m) about the robot's capsules.
    margin: f64,
    data: Data,
    capsules: Vec<PosedCapsule>,
}

impl CellEstimator {
    /// The cell estimator of `scene` over `volume`, seen by `cameras` (as perception
    /// believes them, in the order of the source's readings), around `inner`.
    pub fn new(
        scene: &Scene,
        volume: MonitoredVolume,
        cameras: Vec<CameraModel>,
        inner: Box<dyn Estimator>,
    ) -> Self {
        CellEstimator {
            inner,
            occupancy: CellOccupancy::new(volume, cameras, OccupancySettings::default()),
            tracker: Tracker::new(TrackerSettings::default()),
            margin: scene.perception.self_filter_margin,
            data: Data::new(&scene.robot.model),
            capsules: Vec::new(),
        }
    }

    /// Per robot capsule, its nearest hazard voxel as the supervisor's estimate point: on
    /// the capsule's axis, the voxel's centre, the distance from the capsule's surface to
    /// the voxel's nearest corner (less half its diagonal: what the voxel holds may lie
    /// anywhere in it), and, for an occupied voxel in a track's box, the track's velocity.
    fn separations(&self) -> Vec<ControlPointEstimate> {
        let half = self.occupancy.volume().voxel / 2.0;
        let half_diagonal = half * 3f64.sqrt();
        let tracks: Vec<&Track> = self.tracker.tracks().collect();
        self.capsules
            .iter()
            .filter_map(|c| {
                let (distance, voxel) = self.occupancy.nearest_hazard(&c.a, &c.b, c.radius)?;
                let on_axis = closest_on_segment(&voxel, &c.a, &c.b);
                let occupied = self
                    .occupancy
                    .volume()
                    .index_of(&voxel)
                    .is_some_and(|i| self.occupancy.voxels()[i] == Voxel::Occupied);
                let track = occupied
                    .then(|| {
                        tracks.iter().find(|t| {
                            (0..3)
                                .all(|k| voxel[k] >= t.min[k] - half && voxel[k] <= t.max[k] + half)
                        })
                    })
                    .flatten();
                let kind = match (occupied, track.map(|t| t.class)) {
                    (false, _) => ObstacleKind::Unseen,
                    (true, Some(TrackClass::Person)) => ObstacleKind::Person,
                    (true, _) => ObstacleKind::Unknown,
                };
                let body_pose = self.data.body_pose(c.body);
                Some(ControlPointEstimate {
                    body: c.body,
                    offset: body_pose.inverse_transform_point(&on_axis),
                    obstacle: voxel,
                    distance: distance - half_diagonal,
                    obstacle_velocity: track.map_or(Vector3::zeros(), |t| t.velocity),
                    kind,
                })
            })
            .collect()
    }
}

impl Estimator for CellEstimator {
    /// The controller's estimate from the inner estimator; when a camera's newest reading
    /// changed, the occupancy of every trusted camera's newest reading (a camera found
    /// blinded, frozen or miscalibrated drops out, so what only it saw is unknown), with the
    /// robot at the measured joints, its tracks, and the supervisor's points.
    fn estimate(
        &mut self,
        at: &EstimateTick<'_>,
        newest: &mut [Option<Box<dyn Reading>>],
        out: &mut Option<ObstacleEstimate>,
        fusing: &mut Stopwatch,
        observer: &mut dyn Observer,
    ) -> Result<(), String> {
        self.inner.estimate(at, newest, out, fusing, observer)?;
        if !at.changed {
            return Ok(());
        }
        let views: Vec<OccupancyView<'_>> = (newest.iter().enumerate())
            .filter_map(|(camera, reading)| {
                let perceived = reading.as_deref()?.as_any().downcast_ref::<Perceived>()?;
                let (image, foreground) = perceived.cell()?;
                Some(OccupancyView {
                    camera,
                    image,
                    foreground,
                })
            })
            .collect();
        let cell = fusing.time(|| {
            at.model.forward_kinematics(&mut self.data, at.q);
            at.model.posed_capsules(&self.data, &mut self.capsules);
            self.occupancy
                .update(at.time, &views, &self.capsules, self.margin);
            self.tracker.update(
                at.time,
                &clusters(&self.occupancy, self.tracker.settings.min_voxels),
            );
            self.separations()
        });
        if observer.interest().events {
            observer.cell(at.time, &self.occupancy, &self.tracker)?;
        }
        if let Some(estimate) = out {
            estimate.cell = cell;
        }
        Ok(())
    }
}

/// The corners of `scene`'s monitored volume, its own or about the robot's base.
pub(crate) fn monitored_volume(scene: &Scene) -> Result<MonitoredVolume, String> {
    let config = scene.perception.cell.unwrap_or_default();
    let base = scene.robot.model.base_pose.translation.vector;
    let (min, max) = config.around([base.x, base.y]);
    MonitoredVolume::new(Point3::from(min), Point3::from(max), config.voxel)
        .map_err(|e| format!("[perception.cell]: {e}"))
}
