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

    /// [`SupervisedZone::nearest`] among any `points`: the points are taken by distance
    /// from the centre (the order they come in breaking ties), and the first one with
    /// enough support is the answer.
    pub fn nearest_among<'a>(
        &self,
        centre: &Point3<f64>,
        points: impl Iterator<Item = &'a Point3<f64>>,
    ) -> Option<Nearest> {
        let radius = self.diameter / 2.0;
        // A bound on the squared distance a hair above radius², so that the square root is
        // taken only near the sphere and inside it, and the test on it decides.
        let bound = radius * radius * (1.0 + 1e-9);
        let mut inside: Vec<(f64, usize, Point3<f64>)> = points
            .enumerate()
            .filter_map(|(n, p)| {
                let squared = (p - centre).norm_squared();
                if squared > bound {
                    return None;
                }
                let d = squared.sqrt();
                (d <= radius).then_some((d, n, *p))
            })
            .collect();
        let order = |a: &(f64, usize, Point3<f64>), b: &(f64, usize, Point3<f64>)| {
            a.0.total_cmp(&b.0).then(a.1.cmp(&b.1))
        };
        let (reach, r2) = (
            self.cluster_radius,
            self.cluster_radius * self.cluster_radius,
        );
        // Only the nearest few are usually looked at: the list is put in order a prefix at
        // a time, the prefix growing when a point's support could lie beyond it.
        let mut sorted = 0;
        let mut i = 0;
        while i < inside.len() {
            let whole = sorted == inside.len();
            if i >= sorted || (!whole && inside[i].0 + reach >= inside[sorted - 1].0) {
                let want = (sorted.max(16) * 4).min(inside.len());
                if want < inside.len() {
                    inside[sorted..].select_nth_unstable_by(want - sorted - 1, order);
                }
                inside[sorted..want].sort_unstable_by(order);
                sorted = want;
                continue;
            }
            let (d, _, p) = inside[i];
            // Only points whose distance from the centre is within cluster_radius of d can
            // lie within cluster_radius of p (triangle inequality): a window of the prefix,
            // which holds every point that near.
            let prefix = &inside[..sorted];
            let lower = prefix.partition_point(|q| q.0 < d - reach);
            let upper = prefix.partition_point(|q| q.0 <= d + reach);
            let support = prefix[lower..upper]
                .iter()
                .filter(|(_, _, q)| (q - p).norm_squared() <= r2)
                .count();
            if support >= self.cluster_min {
                return Some(Nearest {
                    point: p,
                    distance: d,
                    zone_points: inside.len(),
                });
            }
            i += 1;
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The nearest supported point as the definition reads: every point of the zone in
    /// order of distance (ties in the order given), each with its support counted over all.
    fn by_definition(
        zone: &SupervisedZone,
        centre: &Point3<f64>,
        points: &[Point3<f64>],
    ) -> Option<Nearest> {
        let radius = zone.diameter / 2.0;
        let mut inside: Vec<(f64, Point3<f64>)> = points
            .iter()
            .map(|p| ((p - centre).norm(), *p))
            .filter(|(d, _)| *d <= radius)
            .collect();
        inside.sort_by(|a, b| a.0.total_cmp(&b.0));
        let r2 = zone.cluster_radius * zone.cluster_radius;
        inside.iter().find_map(|&(d, p)| {
            let support = inside
                .iter()
                .filter(|(_, q)| (q - p).norm_squared() <= r2)
                .count();
            (support >= zone.cluster_min).then_some(Nearest {
                point: p,
                distance: d,
                zone_points: inside.len(),
            })
        })
    }

    #[test]
    fn the_nearest_supported_point_is_the_one_the_definition_gives() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let centre = Point3::new(0.2, -0.1, 0.9);
        let zone = SupervisedZone::default();
        for case in 0..60 {
            // Scattered points (most unsupported), a few tight clusters at random distances,
            // and duplicated points (ties).
            let mut points: Vec<Point3<f64>> = (0..rng.random_range(0..3000))
                .map(|_| centre + nalgebra::Vector3::from_fn(|_, _| rng.random_range(-0.7..0.7)))
                .collect();
            for _ in 0..rng.random_range(0..4) {
                let at = centre + nalgebra::Vector3::from_fn(|_, _| rng.random_range(-0.5..0.5));
                let size = rng.random_range(1..12);
                points.extend((0..size).map(|_| {
                    at + nalgebra::Vector3::from_fn(|_, _| rng.random_range(-0.01..0.01))
                }));
            }
            if case % 3 == 0 && !points.is_empty() {
                let twin = points[points.len() / 2];
                points.push(twin);
            }
            assert_eq!(
                zone.nearest_among(&centre, points.iter()),
                by_definition(&zone, &centre, &points),
                "case {case}: {} points",
                points.len()
            );
        }
    }
}
