//! The ground truth as the controller's obstacle estimate.

use std::collections::BTreeMap;

use nalgebra::{Point3, Vector3};
use workcell_control::{ControlPointEstimate, ObstacleEstimate};
use workcell_model::closest_on_segment;
use workcell_scene::ObjectId;
use workcell_sim::{PairDistance, Simulation};

use super::assemble::SimulationReader;

/// The simulation's geometry as the obstacle estimate: for every obstacle part and person
/// part, the nearest robot point (on its capsule's core segment) and the nearest point of
/// the part, with that point's velocity from its motion since the last tick.
#[derive(Default)]
pub(crate) struct GroundTruth {
    /// The nearest point of every part at the last tick, and that tick's time.
    previous: BTreeMap<(ObjectId, usize), Point3<f64>>,
    previous_time: Option<f64>,
}

impl SimulationReader for GroundTruth {
    fn estimate(&mut self, sim: &Simulation, time: f64, estimate: &mut ObstacleEstimate) {
        let capsules = sim.model().capsules();
        estimate.frame_time = time;
        estimate.points.clear();
        let mut nearest: BTreeMap<(ObjectId, usize), &PairDistance> = BTreeMap::new();
        for pair in &sim.distances().pairs {
            let entry = nearest.entry((pair.object, pair.part)).or_insert(pair);
            if pair.distance < entry.distance {
                *entry = pair;
            }
        }
        let dt = self.previous_time.map(|t| time - t).filter(|dt| *dt > 0.0);
        for (key, pair) in &nearest {
            let capsule = &capsules[pair.capsule];
            let local = sim.link_pose(pair.body).inverse() * pair.on_robot;
            let velocity = match (dt, self.previous.get(key)) {
                (Some(dt), Some(before)) => (pair.on_object - before) / dt,
                _ => Vector3::zeros(),
            };
            estimate.points.push(ControlPointEstimate {
                body: pair.body,
                offset: closest_on_segment(&local, &capsule.a, &capsule.b),
                obstacle: pair.on_object,
                distance: pair.distance,
                obstacle_velocity: velocity,
            });
        }
        self.previous = nearest
            .into_iter()
            .map(|(key, pair)| (key, pair.on_object))
            .collect();
        self.previous_time = Some(time);
    }
}
