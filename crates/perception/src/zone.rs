//! The supervised zone around the end effector and the nearest obstacle point in it.

use nalgebra::Point3;

use crate::Cloud;

/// A sphere around the end effector in which obstacle points are looked for. The nearest
/// point must be backed by a small cluster (`cluster_min` points, itself included, within
/// `cluster_radius`), so that an isolated noise pixel (a flying pixel, a stray reading) is not
/// taken for an obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupervisedZone {
    /// Sphere diameter in metres (Nascimento et al., seed 002: 1.1 m).
    pub diameter: f64,
    pub cluster_radius: f64,
    pub cluster_min: usize,
}

impl Default for SupervisedZone {
    fn default() -> Self {
        SupervisedZone {
            diameter: 1.1,
            cluster_radius: 0.03,
            cluster_min: 5,
        }
    }
}

/// The nearest supported obstacle point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nearest {
    pub point: Point3<f64>,
    /// Its distance from the zone's centre.
    pub distance: f64,
    /// Points in the zone, all told.
    pub zone_points: usize,
}

impl SupervisedZone {
    /// The nearest point of `cloud` to `centre` inside the zone that a cluster supports, or
    /// `None` when the zone holds no such point.
    pub fn nearest(&self, centre: &Point3<f64>, cloud: &Cloud) -> Option<Nearest> {
        self.nearest_among(centre, cloud.points.iter())
    }

    /// [`SupervisedZone::nearest`] among any `points`.
    pub fn nearest_among<'a>(
        &self,
        centre: &Point3<f64>,
        points: impl Iterator<Item = &'a Point3<f64>>,
    ) -> Option<Nearest> {
        let radius = self.diameter / 2.0;
        let mut inside: Vec<(f64, Point3<f64>)> = points
            .filter_map(|p| {
                let d = (p - centre).norm();
                (d <= radius).then_some((d, *p))
            })
            .collect();
        inside.sort_by(|a, b| a.0.total_cmp(&b.0));
        let r2 = self.cluster_radius * self.cluster_radius;
        for &(d, p) in &inside {
            // Only points whose distance from the centre is within cluster_radius of d can
            // lie within cluster_radius of p (triangle inequality): a window of the list.
            let lower = inside.partition_point(|q| q.0 < d - self.cluster_radius);
            let upper = inside.partition_point(|q| q.0 <= d + self.cluster_radius);
            let support = inside[lower..upper]
                .iter()
                .filter(|(_, q)| (q - p).norm_squared() <= r2)
                .count();
            if support >= self.cluster_min {
                return Some(Nearest {
                    point: p,
                    distance: d,
                    zone_points: inside.len(),
                });
            }
        }
        None
    }
}
