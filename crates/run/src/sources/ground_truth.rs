//! The ground truth as the controller's obstacle estimate.

use std::collections::BTreeMap;

use nalgebra::Vector3;
use workcell_control::{ControlPointEstimate, ObstacleEstimate, ObstacleKind};
use workcell_model::closest_on_segment;
use workcell_scene::{BodyPart, ObjectId};
use workcell_sim::{PairDistance, Simulation};

use super::SimulationReader;

/// The simulation's geometry as the obstacle estimate: for every obstacle part and person
/// part, the nearest robot point (on its capsule's core segment) and the nearest point of
/// the part; a person part's point carries the part's scripted velocity there. For the
/// supervisor (the estimate's `cell`), the nearest points of every robot body and every
/// person part: a body moving towards a part it is not the nearest to still counts.
#[derive(Default)]
pub(crate) struct GroundTruth {
    /// Every person's parts one step before the estimate's time (kept between ticks).
    earlier: Vec<[BodyPart; 13]>,
}

impl SimulationReader for GroundTruth {
    fn estimate(&mut self, sim: &Simulation, time: f64, estimate: &mut ObstacleEstimate) {
        let scene = sim.scene();
        estimate.frame_time = time;
        estimate.points.clear();
        // Per obstacle and person part the nearest pair; for the supervisor, also every
        // robot body against every person part (the judge's pairs).
        let mut nearest: BTreeMap<(ObjectId, usize), &PairDistance> = BTreeMap::new();
        let mut per_body: BTreeMap<(ObjectId, usize, usize), &PairDistance> = BTreeMap::new();
        for pair in &sim.distances().pairs {
            keep_nearest(
                nearest.entry((pair.object, pair.part)).or_insert(pair),
                pair,
            );
            if let ObjectId::Person { .. } = pair.object {
                keep_nearest(
                    per_body
                        .entry((pair.object, pair.part, pair.body.0))
                        .or_insert(pair),
                    pair,
                );
            }
        }
        self.earlier.clear();
        self.earlier.extend(
            scene
                .people
                .iter()
                .map(|figure| figure.parts_at(time - scene.step)),
        );
        estimate.cell.clear();
        for pair in per_body.values() {
            let point = self.point(sim, pair);
            estimate.cell.push(point);
        }
        for pair in nearest.values() {
            let point = self.point(sim, pair);
            estimate.points.push(point);
        }
    }
}

/// Keeps `pair` in `entry` when it is nearer.
fn keep_nearest<'a>(entry: &mut &'a PairDistance, pair: &'a PairDistance) {
    if pair.distance < entry.distance {
        *entry = pair;
    }
}

impl GroundTruth {
    /// The estimate point of `pair`: the robot point on its capsule's core segment, the
    /// part's nearest point with a person part's scripted velocity there.
    fn point(&self, sim: &Simulation, pair: &PairDistance) -> ControlPointEstimate {
        let capsules = sim.model().capsules();
        let scene = sim.scene();
        let capsule = &capsules[pair.capsule];
        let local = sim.link_pose(pair.body).inverse() * pair.on_robot;
        let (kind, velocity) = match pair.object {
            ObjectId::Person { person, part } => {
                let now = &sim.person_parts()[person][part];
                let before = &self.earlier[person][part];
                let (_, velocity) = now.axis_point_motion(before, &pair.on_object, scene.step);
                (ObstacleKind::Person, velocity)
            }
            _ => (ObstacleKind::Object, Vector3::zeros()),
        };
        ControlPointEstimate {
            body: pair.body,
            offset: closest_on_segment(&local, &capsule.a, &capsule.b),
            obstacle: pair.on_object,
            distance: pair.distance,
            obstacle_velocity: velocity,
            kind,
        }
    }
}
