//! The ground truth as the controller's obstacle estimate.

use std::collections::BTreeMap;

use nalgebra::Vector3;
use workcell_control::{ControlPointEstimate, ObstacleEstimate, ObstacleKind};
use workcell_model::closest_on_segment;
use workcell_scene::ObjectId;
use workcell_sim::{PairDistance, Simulation};

use super::assemble::SimulationReader;

/// The simulation's geometry as the obstacle estimate: for every obstacle part and person
/// part, the nearest robot point (on its capsule's core segment) and the nearest point of
/// the part; a person part's point carries the part's scripted velocity there.
pub(crate) struct GroundTruth;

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
        for pair in nearest.values() {
            let capsule = &capsules[pair.capsule];
            let local = sim.link_pose(pair.body).inverse() * pair.on_robot;
            let (kind, velocity) = match pair.object {
                ObjectId::Person { person, part } => (
                    ObstacleKind::Person,
                    part_velocity(sim, time, person, part, pair),
                ),
                _ => (ObstacleKind::Object, Vector3::zeros()),
            };
            estimate.points.push(ControlPointEstimate {
                body: pair.body,
                offset: closest_on_segment(&local, &capsule.a, &capsule.b),
                obstacle: pair.on_object,
                distance: pair.distance,
                obstacle_velocity: velocity,
                kind,
            });
        }
    }
}

/// The velocity of person `person`'s part `part` at the point of its axis nearest to the
/// pair's point on it, from the script's motion over the last step.
fn part_velocity(
    sim: &Simulation,
    now: f64,
    person: usize,
    part: usize,
    pair: &PairDistance,
) -> Vector3<f64> {
    let scene = sim.scene();
    let step = scene.step;
    let figure = &scene.people[person];
    let (capsule, before) = (
        figure.parts_at(now)[part],
        figure.parts_at(now - step)[part],
    );
    let on_axis = closest_on_segment(&pair.on_object, &capsule.a, &capsule.b);
    let length = (capsule.b - capsule.a).norm();
    let along = if length > 1e-12 {
        (on_axis - capsule.a).norm() / length
    } else {
        0.0
    };
    let earlier = before.a + (before.b - before.a) * along;
    (on_axis - earlier) / step
}
