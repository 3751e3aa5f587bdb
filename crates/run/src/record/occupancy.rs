//! The cell's occupancy in a recording (docs/perception.md, "Cell occupancy"): the occupied
//! voxels as boxes, the unseen space where a person may be as small faint dots (on every
//! second voxel of each axis, a few times a second), and the tracks as labelled boxes with
//! their velocity as arrows, under `world/cell/`.

use workcell_perception::{CellOccupancy, Track, TrackClass, Tracker, Voxel};

use super::Recorder;
use super::convert::{error, rr};

/// The unseen hazard is logged at most this often (s).
const UNSEEN_EVERY: f64 = 0.2;

impl Recorder {
    /// Logs the cell's occupancy and tracks after the frames of `time`.
    pub(super) fn log_occupancy(
        &mut self,
        time: f64,
        occupancy: &CellOccupancy,
        tracker: &Tracker,
    ) -> Result<(), String> {
        let tracks: Vec<&Track> = tracker.tracks().collect();
        self.stream.set_duration_secs("sim_time", time);
        let volume = occupancy.volume();
        let half = (volume.voxel / 2.0) as f32;
        let centre = |index: usize| {
            let p = volume.centre(index);
            [p.x as f32, p.y as f32, p.z as f32]
        };
        let occupied: Vec<[f32; 3]> = (occupancy.voxels().iter().enumerate())
            .filter(|(_, v)| **v == Voxel::Occupied)
            .map(|(i, _)| centre(i))
            .collect();
        self.stream
            .log(
                "world/cell/occupied",
                &rr::Boxes3D::from_centers_and_half_sizes(occupied, [[half; 3]])
                    .with_colors([rr::Color::from_unmultiplied_rgba(240, 150, 40, 160)]),
            )
            .map_err(error)?;
        if self.cell_unseen_at.is_none_or(|t| time - t >= UNSEEN_EVERY) {
            self.cell_unseen_at = Some(time);
            let [nx, ny, _] = volume.dims();
            let unseen: Vec<[f32; 3]> = (occupancy.hazard().iter().enumerate())
                .filter(|(i, h)| {
                    let (x, y, z) = (i % nx, (i / nx) % ny, i / (nx * ny));
                    **h && occupancy.voxels()[*i] == Voxel::Unknown && (x | y | z) % 2 == 0
                })
                .map(|(i, _)| centre(i))
                .collect();
            self.stream
                .log(
                    "world/cell/unseen",
                    &rr::Points3D::new(unseen)
                        .with_radii([half / 3.0])
                        .with_colors([rr::Color::from_unmultiplied_rgba(120, 120, 160, 50)]),
                )
                .map_err(error)?;
        }
        let boxes = tracks.iter().map(|t| {
            let c = nalgebra::center(&t.min, &t.max);
            let h = (t.max - t.min) / 2.0;
            (
                [c.x as f32, c.y as f32, c.z as f32],
                [h.x as f32, h.y as f32, h.z as f32],
            )
        });
        let (centres, halves): (Vec<_>, Vec<_>) = boxes.unzip();
        let labels = tracks.iter().map(|t| {
            let class = match t.class {
                TrackClass::Person => "person",
                TrackClass::Unknown => "unknown",
            };
            format!("{class} {} at {:.2} m/s", t.id, t.velocity.norm())
        });
        self.stream
            .log(
                "world/cell/tracks",
                &rr::Boxes3D::from_centers_and_half_sizes(centres.clone(), halves)
                    .with_labels(labels)
                    .with_colors([rr::Color::from_rgb(250, 200, 40)]),
            )
            .map_err(error)?;
        let vectors = tracks.iter().map(|t| {
            [
                t.velocity.x as f32,
                t.velocity.y as f32,
                t.velocity.z as f32,
            ]
        });
        self.stream
            .log(
                "world/cell/velocity",
                &rr::Arrows3D::from_vectors(vectors)
                    .with_origins(centres)
                    .with_colors([rr::Color::from_rgb(250, 200, 40)]),
            )
            .map_err(error)
    }
}
