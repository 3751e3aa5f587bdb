//! Tracks of what occupies the cell (docs/perception.md, "Cell occupancy"): the occupied
//! voxels in clusters (touching, diagonals included), each cluster followed from frame to
//! frame by a constant-velocity Kalman filter on its centroid, and called a person where its
//! size, height and speed fit one; anything else is unknown, which safety treats as a
//! person too.

use nalgebra::{Point3, Vector3};

use crate::occupancy::{CellOccupancy, Voxel};
use crate::{ConstantVelocityKalman, KalmanSettings};

/// A set of touching occupied voxels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VoxelCluster {
    pub voxels: usize,
    pub centroid: Point3<f64>,
    /// The box of its voxels (their outer faces).
    pub min: Point3<f64>,
    pub max: Point3<f64>,
}

/// The clusters of the occupied voxels of `occupancy` of at least `min_voxels` voxels,
/// largest first.
pub fn clusters(occupancy: &CellOccupancy, min_voxels: usize) -> Vec<VoxelCluster> {
    let volume = occupancy.volume();
    let [nx, ny, nz] = volume.dims();
    let voxels = occupancy.voxels();
    let half = volume.voxel / 2.0;
    let mut seen = vec![false; voxels.len()];
    let mut stack = Vec::new();
    let mut out = Vec::new();
    for start in 0..voxels.len() {
        if seen[start] || voxels[start] != Voxel::Occupied {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        let mut count = 0usize;
        let mut sum = Vector3::zeros();
        let (mut lo, mut hi) = (
            Point3::from([f64::INFINITY; 3]),
            Point3::from([f64::NEG_INFINITY; 3]),
        );
        while let Some(index) = stack.pop() {
            let c = volume.centre(index);
            count += 1;
            sum += c.coords;
            for k in 0..3 {
                lo[k] = lo[k].min(c[k] - half);
                hi[k] = hi[k].max(c[k] + half);
            }
            let (i, j, k) = (index % nx, (index / nx) % ny, index / (nx * ny));
            for dk in -1i64..=1 {
                for dj in -1i64..=1 {
                    for di in -1i64..=1 {
                        let (a, b, c) = (i as i64 + di, j as i64 + dj, k as i64 + dk);
                        if a < 0
                            || b < 0
                            || c < 0
                            || a >= nx as i64
                            || b >= ny as i64
                            || c >= nz as i64
                        {
                            continue;
                        }
                        let n = volume.index([a as usize, b as usize, c as usize]);
                        if !seen[n] && voxels[n] == Voxel::Occupied {
                            seen[n] = true;
                            stack.push(n);
                        }
                    }
                }
            }
        }
        if count >= min_voxels {
            out.push(VoxelCluster {
                voxels: count,
                centroid: Point3::from(sum / count as f64),
                min: lo,
                max: hi,
            });
        }
    }
    out.sort_by_key(|c| std::cmp::Reverse(c.voxels));
    out
}

/// What a track is taken for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrackClass {
    /// Its size, height and speed fit a person.
    Person,
    /// Anything else (an object, a part of a person, noise): treated as a person.
    Unknown,
}

/// One followed cluster.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Track {
    pub id: u64,
    /// The filtered centroid (m) and its velocity (m/s).
    pub position: Point3<f64>,
    pub velocity: Vector3<f64>,
    /// The box of the cluster last seen.
    pub min: Point3<f64>,
    pub max: Point3<f64>,
    pub class: TrackClass,
    /// When it was last seen (s).
    pub seen_at: f64,
}

/// How clusters are followed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackerSettings {
    /// The fewest voxels a cluster needs to be followed.
    pub min_voxels: usize,
    /// A cluster belongs to a track whose predicted centroid is at most this far (m).
    pub gate: f64,
    /// A track not seen for this long (s) is dropped.
    pub keep_unseen: f64,
    pub kalman: KalmanSettings,
    /// A person: the box's top at least this high (m) and its widest side at most this
    /// wide (m), moving at most at `person_speed` (m/s).
    pub person_height: f64,
    pub person_width: f64,
    pub person_speed: f64,
}

impl Default for TrackerSettings {
    fn default() -> Self {
        TrackerSettings {
            min_voxels: 4,
            gate: 0.5,
            keep_unseen: 0.3,
            kalman: KalmanSettings {
                acceleration_density: 4.0,
                measurement_std: 0.05,
                initial_velocity_std: 1.0,
            },
            person_height: 1.0,
            person_width: 1.2,
            person_speed: 3.0,
        }
    }
}

/// The tracks of the cell (state: each track with its filter; the next id).
#[derive(Debug, Clone)]
pub struct Tracker {
    pub settings: TrackerSettings,
    tracks: Vec<(Track, ConstantVelocityKalman)>,
    next_id: u64,
}

impl Tracker {
    pub fn new(settings: TrackerSettings) -> Self {
        Tracker {
            settings,
            tracks: Vec::new(),
            next_id: 0,
        }
    }

    /// The tracks after the last update.
    pub fn tracks(&self) -> impl Iterator<Item = &Track> {
        self.tracks.iter().map(|(t, _)| t)
    }

    /// Takes in the frame at `time` (s): each cluster, largest first, goes to the nearest
    /// track (by its predicted centroid) within the gate that none has taken yet, or starts
    /// a track; a track unseen for longer than `keep_unseen` is dropped.
    pub fn update(&mut self, time: f64, clusters: &[VoxelCluster]) {
        let s = self.settings;
        let mut taken = vec![false; self.tracks.len()];
        let mut started = Vec::new();
        for cluster in clusters.iter().filter(|c| c.voxels >= s.min_voxels) {
            let nearest = (self.tracks.iter().enumerate())
                .filter(|(i, _)| !taken[*i])
                .map(|(i, (t, _))| {
                    let predicted = t.position + t.velocity * (time - t.seen_at);
                    (i, (predicted - cluster.centroid).norm())
                })
                .filter(|(_, d)| *d <= s.gate)
                .min_by(|a, b| a.1.total_cmp(&b.1));
            match nearest {
                Some((i, _)) => {
                    taken[i] = true;
                    let (track, filter) = &mut self.tracks[i];
                    track.position = filter.update(time, &cluster.centroid);
                    track.velocity = filter.velocity().unwrap_or_default();
                    track.min = cluster.min;
                    track.max = cluster.max;
                    track.seen_at = time;
                    track.class = classify(&s, track);
                }
                None => started.push(*cluster),
            }
        }
        self.tracks
            .retain(|(t, _)| time - t.seen_at <= s.keep_unseen);
        for cluster in started {
            let mut filter = ConstantVelocityKalman::new(s.kalman);
            let position = filter.update(time, &cluster.centroid);
            let mut track = Track {
                id: self.next_id,
                position,
                velocity: Vector3::zeros(),
                min: cluster.min,
                max: cluster.max,
                class: TrackClass::Unknown,
                seen_at: time,
            };
            track.class = classify(&s, &track);
            self.next_id += 1;
            self.tracks.push((track, filter));
        }
    }
}

/// A person where the box is tall and narrow enough and the speed a person's.
fn classify(s: &TrackerSettings, track: &Track) -> TrackClass {
    let width = (track.max.x - track.min.x).max(track.max.y - track.min.y);
    let person = track.max.z >= s.person_height
        && width <= s.person_width
        && track.velocity.norm() <= s.person_speed;
    if person {
        TrackClass::Person
    } else {
        TrackClass::Unknown
    }
}
