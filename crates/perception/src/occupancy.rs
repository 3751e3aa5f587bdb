//! The occupancy of the whole cell (docs/perception.md, "Cell occupancy").
//!
//! A voxel grid over a declared monitored volume, fused over every trusted camera each frame:
//! a voxel is *free* when some camera sees through it, *occupied* when a camera's foreground
//! reading lies in it, *static* or *robot* when the nearest reading in it is the declared
//! background or the robot, and *unknown* when no camera knows: outside every image, beyond
//! the sensor's range, behind a reading from every camera that could see it, or along a ray
//! that gave no reading where one was due. The robot's inflated capsules are taken out.
//!
//! Over frames, the grid keeps the *hazard*: where a person may be. It starts as every
//! occupied voxel and the unknown space joined to the volume's sides and top through unknown
//! space; each frame it is what is occupied now, and the unknown voxels a person in the hazard
//! of the frame before (or outside the volume, through its sides and top) could have reached
//! at the largest speed of a person. A person hidden behind the arm is kept,
//! while space seen free stays free until something could have walked into it.

use nalgebra::Point3;
use workcell_model::{PosedCapsule, closest_on_segment};
use workcell_sensor::CameraModel;

use crate::SelfFilter;
use crate::unknown::{PixelState, SampledImage};

/// The box of the cell that is monitored, cut into cubes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonitoredVolume {
    /// The corners (m, world): the lower one and the upper one.
    pub min: Point3<f64>,
    pub max: Point3<f64>,
    /// The edge of a voxel (m).
    pub voxel: f64,
}

impl MonitoredVolume {
    /// Voxels per axis at most.
    pub const MAX_VOXELS_PER_AXIS: usize = 1024;

    /// A volume from `min` to `max` in voxels of `voxel` m; an error naming what is wrong.
    pub fn new(min: Point3<f64>, max: Point3<f64>, voxel: f64) -> Result<Self, String> {
        if !(voxel.is_finite() && voxel > 0.0) {
            return Err(format!("the voxel size must be > 0 m, not {voxel}"));
        }
        for k in 0..3 {
            if !(min[k].is_finite() && max[k].is_finite() && max[k] > min[k]) {
                return Err(format!(
                    "the volume's upper corner must lie above its lower one on every axis \
                     ({:?} to {:?})",
                    min.coords.as_slice(),
                    max.coords.as_slice()
                ));
            }
            if ((max[k] - min[k]) / voxel).ceil() as usize > Self::MAX_VOXELS_PER_AXIS {
                return Err(format!(
                    "{:.2} m in voxels of {voxel} m is over {} voxels along an axis",
                    max[k] - min[k],
                    Self::MAX_VOXELS_PER_AXIS
                ));
            }
        }
        Ok(MonitoredVolume { min, max, voxel })
    }

    /// Voxels along x, y and z.
    pub fn dims(&self) -> [usize; 3] {
        [0, 1, 2].map(|k| ((self.max[k] - self.min[k]) / self.voxel).ceil() as usize)
    }

    /// How many voxels the volume holds.
    pub fn len(&self) -> usize {
        self.dims().iter().product()
    }

    /// Whether the volume holds no voxel (never, for one made by [`MonitoredVolume::new`]).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The flat index of voxel (i, j, k): x fastest.
    pub fn index(&self, [i, j, k]: [usize; 3]) -> usize {
        let [nx, ny, _] = self.dims();
        (k * ny + j) * nx + i
    }

    /// The centre of the voxel of flat index `index`.
    pub fn centre(&self, index: usize) -> Point3<f64> {
        let [nx, ny, _] = self.dims();
        let (i, j, k) = (index % nx, (index / nx) % ny, index / (nx * ny));
        Point3::new(
            self.min.x + (i as f64 + 0.5) * self.voxel,
            self.min.y + (j as f64 + 0.5) * self.voxel,
            self.min.z + (k as f64 + 0.5) * self.voxel,
        )
    }

    /// The flat index of the voxel holding `p`, if `p` is in the volume.
    pub fn index_of(&self, p: &Point3<f64>) -> Option<usize> {
        let dims = self.dims();
        let mut ijk = [0; 3];
        for k in 0..3 {
            let x = (p[k] - self.min[k]) / self.voxel;
            if !(x >= 0.0 && x < dims[k] as f64) {
                return None;
            }
            ijk[k] = x as usize;
        }
        Some(self.index(ijk))
    }
}

/// What a voxel holds, as the cameras see it this frame; later variants win when cameras
/// disagree (a reading in a voxel beats another camera's seeing through it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Default)]
#[repr(u8)]
pub enum Voxel {
    /// No camera knows.
    #[default]
    Unknown,
    /// The robot (its inflated capsules, or its readings).
    Robot,
    /// The declared background: the static cell.
    Static,
    /// Seen through: nothing there.
    Free,
    /// A foreground reading lies in it.
    Occupied,
}

/// How the occupancy is made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OccupancySettings {
    /// A voxel's centre within this distance (m) of a reading along the ray, beyond half the
    /// voxel's diagonal, holds the reading (the sensor's noise).
    pub noise_tolerance: f64,
    /// The largest speed of a person (m/s): how fast the hazard spreads through unknown
    /// space (ISO 13855's 2.0 m/s of a hand).
    pub max_person_speed: f64,
}

impl Default for OccupancySettings {
    fn default() -> Self {
        OccupancySettings {
            noise_tolerance: 0.02,
            max_person_speed: 2.0,
        }
    }
}

/// One trusted camera's part of a frame: its image as its pipeline classified it, and its
/// foreground readings (world).
#[derive(Clone, Copy)]
pub struct OccupancyView<'a> {
    /// Which of the occupancy's cameras (its place in [`CellOccupancy::new`]'s list).
    pub camera: usize,
    pub image: &'a SampledImage,
    pub foreground: &'a [Point3<f64>],
}

/// Per camera, each voxel's sampled pixel (`u32::MAX`: not in view) and the range of its
/// centre along the pixel's ray (m).
#[derive(Debug, Clone)]
struct ViewTable {
    stride: usize,
    columns: usize,
    rows: usize,
    pixels: Vec<u32>,
    ranges: Vec<f32>,
}

const NOT_IN_VIEW: u32 = u32::MAX;

/// The edge of the blocks the nearest-hazard search skips through (voxels).
pub const BLOCK: usize = 8;

impl ViewTable {
    fn new(volume: &MonitoredVolume, camera: &CameraModel, image: &SampledImage) -> Self {
        let (stride, columns, rows) = (image.stride.max(1), image.columns, image.rows);
        let origin = Point3::from(camera.pose.translation.vector);
        let n = volume.len();
        let (mut pixels, mut ranges) = (vec![NOT_IN_VIEW; n], vec![0.0_f32; n]);
        for index in 0..n {
            let p = volume.centre(index);
            let Some((u, v, z)) = camera.project(&p) else {
                continue;
            };
            if z < camera.range.0 || z > camera.range.1 {
                continue;
            }
            let (c, r) = ((u / stride as f64).round(), (v / stride as f64).round());
            if !(c >= 0.0 && r >= 0.0 && (c as usize) < columns && (r as usize) < rows) {
                continue;
            }
            // The projection also lands a point just outside the image on its edge pixels.
            if !(u > -0.5 && v > -0.5)
                || u >= camera.width() as f64 - 0.5
                || v >= camera.height() as f64 - 0.5
            {
                continue;
            }
            pixels[index] = (r as usize * columns + c as usize) as u32;
            ranges[index] = (p - origin).norm() as f32;
        }
        ViewTable {
            stride,
            columns,
            rows,
            pixels,
            ranges,
        }
    }

    fn fits(&self, image: &SampledImage) -> bool {
        (self.stride, self.columns, self.rows) == (image.stride.max(1), image.columns, image.rows)
    }
}

/// What one camera makes of a voxel `range` m along the ray of the sampled pixel of state
/// `state` and reading range `reading`, with readings within `tolerance` held by the voxel.
fn seen_as(state: PixelState, reading: f32, range: f32, tolerance: f32) -> Voxel {
    match state {
        // No reading where one was due: anything may lie along the ray.
        PixelState::Blind => Voxel::Unknown,
        // No reading, as always: nothing within the sensor's range.
        PixelState::Silent => Voxel::Free,
        // The robot's own silhouette without a reading.
        _ if reading <= 0.0 => Voxel::Unknown,
        _ if range < reading - tolerance => Voxel::Free,
        _ if range > reading + tolerance => Voxel::Unknown,
        PixelState::Foreground => Voxel::Occupied,
        PixelState::Background => Voxel::Static,
        PixelState::Robot => Voxel::Robot,
    }
}

/// The occupancy of the monitored volume and the hazard kept over frames (model: the volume,
/// the cameras and settings; state: this frame's voxels, the hazard, the spread not yet
/// applied).
#[derive(Debug, Clone)]
pub struct CellOccupancy {
    volume: MonitoredVolume,
    dims: [usize; 3],
    settings: OccupancySettings,
    cameras: Vec<CameraModel>,
    tables: Vec<Option<ViewTable>>,
    voxels: Vec<Voxel>,
    hazard: Vec<bool>,
    scratch: Vec<bool>,
    /// Per block of [`BLOCK`]³ voxels, whether it holds hazard.
    block_hazard: Vec<bool>,
    /// The hazard's spread (m) owed to the elapsed time, not yet a whole voxel.
    spread: f64,
    /// When the last frame was taken in (s); `None` before the first.
    time: Option<f64>,
}

impl CellOccupancy {
    /// The occupancy of `volume` seen by `cameras` (as perception believes them).
    pub fn new(
        volume: MonitoredVolume,
        cameras: Vec<CameraModel>,
        settings: OccupancySettings,
    ) -> Self {
        let n = volume.len();
        let mut occupancy = CellOccupancy {
            dims: volume.dims(),
            volume,
            settings,
            tables: vec![None; cameras.len()],
            cameras,
            voxels: vec![Voxel::Unknown; n],
            hazard: vec![true; n],
            scratch: vec![false; n],
            block_hazard: Vec::new(),
            spread: 0.0,
            time: None,
        };
        occupancy.index_blocks();
        occupancy
    }

    pub fn volume(&self) -> &MonitoredVolume {
        &self.volume
    }

    /// This frame's voxels (flat, x fastest).
    pub fn voxels(&self) -> &[Voxel] {
        &self.voxels
    }

    /// Where a person may be (flat, x fastest).
    pub fn hazard(&self) -> &[bool] {
        &self.hazard
    }

    /// Takes in the frame at `time` (s): the views of the cameras that can be trusted (the
    /// others are left out, so what only they saw is unknown), and the robot's `capsules`
    /// inflated by `robot_margin` (m) are taken out.
    pub fn update(
        &mut self,
        time: f64,
        views: &[OccupancyView<'_>],
        capsules: &[PosedCapsule],
        robot_margin: f64,
    ) {
        self.voxels.fill(Voxel::Unknown);
        let half_diagonal = 0.5 * 3f64.sqrt() * self.volume.voxel;
        let tolerance = (half_diagonal + self.settings.noise_tolerance) as f32;
        for view in views {
            let camera = &self.cameras[view.camera];
            let table = &mut self.tables[view.camera];
            if !table.as_ref().is_some_and(|t| t.fits(view.image)) {
                *table = Some(ViewTable::new(&self.volume, camera, view.image));
            }
            let table = table.as_ref().expect("made above");
            let image = view.image;
            for ((voxel, &pixel), &range) in (self.voxels.iter_mut())
                .zip(&table.pixels)
                .zip(&table.ranges)
            {
                if pixel == NOT_IN_VIEW {
                    continue;
                }
                let k = pixel as usize;
                let seen = seen_as(image.states[k], image.ranges[k], range, tolerance);
                *voxel = (*voxel).max(seen);
            }
            for p in view.foreground {
                if let Some(index) = self.volume.index_of(p) {
                    self.voxels[index] = Voxel::Occupied;
                }
            }
        }
        self.take_out_robot(capsules, robot_margin);
        self.update_hazard(time);
        self.index_blocks();
    }

    /// Marks the voxels whose centres lie in the inflated capsules as the robot.
    fn take_out_robot(&mut self, capsules: &[PosedCapsule], margin: f64) {
        let volume = self.volume;
        let filter = SelfFilter { margin };
        for c in capsules {
            let r = c.radius + margin;
            let lo = Point3::new(c.a.x.min(c.b.x), c.a.y.min(c.b.y), c.a.z.min(c.b.z));
            let hi = Point3::new(c.a.x.max(c.b.x), c.a.y.max(c.b.y), c.a.z.max(c.b.z));
            let range = |k: usize| {
                let first = ((lo[k] - r - volume.min[k]) / volume.voxel)
                    .floor()
                    .max(0.0) as usize;
                let last = ((hi[k] + r - volume.min[k]) / volume.voxel).ceil().max(0.0) as usize;
                first..last.min(self.dims[k])
            };
            for k in range(2) {
                for j in range(1) {
                    for i in range(0) {
                        let index = volume.index([i, j, k]);
                        if filter.is_robot(std::slice::from_ref(c), &volume.centre(index)) {
                            self.voxels[index] = Voxel::Robot;
                        }
                    }
                }
            }
        }
    }

    /// The hazard after the frame at `time`: what is occupied, and the unknown voxels that a
    /// person could have reached from the hazard before (or from outside the volume through
    /// its sides and top) since the last frame.
    fn update_hazard(&mut self, time: f64) {
        let possible = |v: Voxel| matches!(v, Voxel::Unknown | Voxel::Occupied);
        match self.time {
            None => self.first_hazard(),
            Some(before) => {
                self.spread += self.settings.max_person_speed * (time - before).max(0.0);
                // Where a person may have been, now that some of it is seen.
                for (h, &v) in self.hazard.iter_mut().zip(&self.voxels) {
                    *h &= possible(v);
                }
                while self.spread >= self.volume.voxel {
                    self.spread -= self.volume.voxel;
                    self.dilate();
                    for (h, &v) in self.hazard.iter_mut().zip(&self.voxels) {
                        *h &= possible(v);
                    }
                }
                for (h, &v) in self.hazard.iter_mut().zip(&self.voxels) {
                    *h |= v == Voxel::Occupied;
                }
            }
        }
        self.time = Some(time);
    }

    /// The hazard of the first frame: what is occupied, and the unknown space a person may
    /// have come into from outside the volume (its sides and top) through unknown space. A
    /// pocket of unknown space that seen or occupied voxels and the robot close off (the
    /// robot's own shadow) holds nobody at the start: the cell is taken to be clear of hidden
    /// people when the run begins, and a pocket becomes hazard only as a person could reach it.
    fn first_hazard(&mut self) {
        let [nx, ny, nz] = self.dims;
        let volume = self.volume;
        self.hazard.fill(false);
        let mut queue: Vec<usize> = Vec::new();
        for (index, &v) in self.voxels.iter().enumerate() {
            if v == Voxel::Occupied {
                self.hazard[index] = true;
                continue;
            }
            let (i, j, k) = (index % nx, (index / nx) % ny, index / (nx * ny));
            let on_border = i == 0 || j == 0 || i + 1 == nx || j + 1 == ny || k + 1 == nz;
            if v == Voxel::Unknown && on_border {
                self.hazard[index] = true;
                queue.push(index);
            }
        }
        while let Some(index) = queue.pop() {
            let (i, j, k) = (index % nx, (index / nx) % ny, index / (nx * ny));
            for (di, dj, dk) in [
                (-1, 0, 0),
                (1, 0, 0),
                (0, -1, 0),
                (0, 1, 0),
                (0, 0, -1),
                (0, 0, 1),
            ] {
                let (a, b, c) = (i as i64 + di, j as i64 + dj, k as i64 + dk);
                if a < 0 || b < 0 || c < 0 || a >= nx as i64 || b >= ny as i64 || c >= nz as i64 {
                    continue;
                }
                let n = volume.index([a as usize, b as usize, c as usize]);
                if !self.hazard[n] && self.voxels[n] == Voxel::Unknown {
                    self.hazard[n] = true;
                    queue.push(n);
                }
            }
        }
    }

    /// Grows the hazard by one voxel in every direction (diagonals included: one pass per
    /// axis), the space outside the volume's sides and top counting as hazard (a person may
    /// walk in), the space below its floor not.
    fn dilate(&mut self) {
        let [nx, ny, nz] = self.dims;
        let (h, s) = (&mut self.hazard, &mut self.scratch);
        // Along x, row by row.
        s.copy_from_slice(h);
        for (row, out) in s.chunks_exact(nx).zip(h.chunks_exact_mut(nx)) {
            for i in 0..nx {
                let low = i == 0 || row[i - 1];
                let high = i + 1 == nx || row[i + 1];
                out[i] = row[i] | low | high;
            }
        }
        // Along y and z, a row (plane) against its neighbours: the outside of the sides
        // and top is hazard, the floor's is not.
        for (stride, n, outside_low) in [(nx, ny, true), (nx * ny, nz, false)] {
            s.copy_from_slice(h);
            let block = stride * n;
            for (from, to) in s.chunks_exact(block).zip(h.chunks_exact_mut(block)) {
                for at in 0..n {
                    let here = at * stride..(at + 1) * stride;
                    let out = &mut to[here.clone()];
                    if at == 0 && outside_low || at + 1 == n {
                        out.fill(true);
                        continue;
                    }
                    if at > 0 {
                        let below = &from[(at - 1) * stride..at * stride];
                        out.iter_mut().zip(below).for_each(|(o, b)| *o |= *b);
                    }
                    if at + 1 < n {
                        let above = &from[(at + 1) * stride..(at + 2) * stride];
                        out.iter_mut().zip(above).for_each(|(o, a)| *o |= *a);
                    }
                }
            }
        }
    }

    /// The nearest hazard voxel's centre to the capsule `a`–`b` of `radius` (m), and its
    /// distance from the capsule's surface (m; negative inside), or `None` without hazard.
    /// Blocks of [`BLOCK`]³ voxels are searched nearest first, and a block that cannot hold
    /// a nearer voxel than the best found is passed over.
    pub fn nearest_hazard(
        &self,
        a: &Point3<f64>,
        b: &Point3<f64>,
        radius: f64,
    ) -> Option<(f64, Point3<f64>)> {
        let volume = &self.volume;
        let [nx, ny, nz] = self.dims;
        let blocks = [nx, ny, nz].map(|n| n.div_ceil(BLOCK));
        let edge = BLOCK as f64 * volume.voxel;
        let block_radius = 0.5 * 3f64.sqrt() * edge;
        let mut order: Vec<(f64, [usize; 3])> = Vec::new();
        for (bk, bj, bi) in (0..blocks[2])
            .flat_map(|k| (0..blocks[1]).flat_map(move |j| (0..blocks[0]).map(move |i| (k, j, i))))
        {
            if !self.block_hazard[(bk * blocks[1] + bj) * blocks[0] + bi] {
                continue;
            }
            let centre = Point3::new(
                volume.min.x + (bi as f64 + 0.5) * edge,
                volume.min.y + (bj as f64 + 0.5) * edge,
                volume.min.z + (bk as f64 + 0.5) * edge,
            );
            let d = (centre - closest_on_segment(&centre, a, b)).norm() - block_radius;
            order.push((d.max(0.0), [bi, bj, bk]));
        }
        order.sort_by(|x, y| x.0.total_cmp(&y.0));
        let mut best: Option<(f64, Point3<f64>)> = None;
        for (bound, [bi, bj, bk]) in order {
            if best.is_some_and(|(d2, _)| bound * bound > d2) {
                break;
            }
            for k in bk * BLOCK..((bk + 1) * BLOCK).min(nz) {
                for j in bj * BLOCK..((bj + 1) * BLOCK).min(ny) {
                    for i in bi * BLOCK..((bi + 1) * BLOCK).min(nx) {
                        let index = volume.index([i, j, k]);
                        if !self.hazard[index] {
                            continue;
                        }
                        let p = volume.centre(index);
                        let d2 = (p - closest_on_segment(&p, a, b)).norm_squared();
                        if best.is_none_or(|(d, _)| d2 < d) {
                            best = Some((d2, p));
                        }
                    }
                }
            }
        }
        best.map(|(d2, p)| (d2.sqrt() - radius, p))
    }

    /// Marks the blocks holding hazard.
    fn index_blocks(&mut self) {
        let [nx, ny, nz] = self.dims;
        let blocks = [nx, ny, nz].map(|n| n.div_ceil(BLOCK));
        self.block_hazard.clear();
        self.block_hazard.resize(blocks.iter().product(), false);
        // Row by row: a row's voxels fall into the blocks of its (j, k), BLOCK at a time.
        for (row, voxels) in self.hazard.chunks_exact(nx).enumerate() {
            let (j, k) = (row % ny, row / ny);
            let first = ((k / BLOCK) * blocks[1] + j / BLOCK) * blocks[0];
            for (bi, run) in voxels.chunks(BLOCK).enumerate() {
                if run.contains(&true) {
                    self.block_hazard[first + bi] = true;
                }
            }
        }
    }

    /// How many voxels are in each state: unknown, robot, static, free, occupied.
    pub fn counts(&self) -> [usize; 5] {
        let mut counts = [0; 5];
        for v in &self.voxels {
            counts[*v as usize] += 1;
        }
        counts
    }
}
