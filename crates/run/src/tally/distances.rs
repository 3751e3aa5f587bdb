//! What distances and contacts are counted per: a robot body against a [`Counterpart`],
//! the smallest distance of each such pair over the run, and the contact episodes.

use std::collections::BTreeMap;

use workcell_model::BodyId;
use workcell_scene::{ObjectId, Scene};
use workcell_sim::{Contact, PairDistance, Simulation};

use crate::metrics::{ContactEvent, PairName};

/// What a robot body is measured against: an obstacle, a person, the floor or another
/// robot body (the unit distances and contacts are reported for).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Counterpart {
    Obstacle(usize),
    Person(usize),
    Floor,
    Robot(BodyId),
}

impl Counterpart {
    pub fn of(object: ObjectId) -> Counterpart {
        match object {
            ObjectId::Obstacle(i) => Counterpart::Obstacle(i),
            ObjectId::Person { person, .. } => Counterpart::Person(person),
            ObjectId::Floor => Counterpart::Floor,
            ObjectId::Robot(b) => Counterpart::Robot(b),
        }
    }

    /// The obstacle or person called `name` (names are unique across both).
    pub fn named(scene: &Scene, name: &str) -> Option<Counterpart> {
        let obstacle = scene.obstacles.iter().position(|o| o.name == name);
        let person = || scene.people.iter().position(|p| p.name == name);
        obstacle
            .map(Counterpart::Obstacle)
            .or_else(|| person().map(Counterpart::Person))
    }

    pub fn name(self, scene: &Scene) -> String {
        match self {
            Counterpart::Obstacle(i) => scene.obstacles[i].name.clone(),
            Counterpart::Person(i) => scene.people[i].name.clone(),
            Counterpart::Floor => "floor".to_string(),
            Counterpart::Robot(b) => scene.robot.model.bodies()[b.0].name.clone(),
        }
    }
}

/// A robot body and what it is measured against.
pub(crate) type BodyPair = (BodyId, Counterpart);

/// The names of a pair, as the metrics key it.
pub(crate) fn pair_name(scene: &Scene, (body, counterpart): BodyPair) -> PairName {
    PairName {
        link: scene.robot.model.bodies()[body.0].name.clone(),
        object: counterpart.name(scene),
    }
}

/// The smallest distance seen per robot body and object, kept per entry of the tick's
/// distance list (whose order does not change from tick to tick) and merged at the end;
/// and the smallest of all, with when it was seen.
pub(crate) struct PairMinima {
    /// Per entry: its (body, object) and the smallest distance so far.
    entries: Vec<(BodyPair, f64)>,
    /// Entries whose place in the list was taken by another pair.
    displaced: Vec<(BodyPair, f64)>,
    /// The smallest distance (+∞ before any) and its time (s).
    overall: (f64, f64),
}

impl PairMinima {
    pub fn new() -> Self {
        PairMinima {
            entries: Vec::new(),
            displaced: Vec::new(),
            overall: (f64::INFINITY, 0.0),
        }
    }

    /// Takes in the distances of the tick at `time`.
    pub fn observe(&mut self, pairs: &[PairDistance], time: f64) {
        for (i, pair) in pairs.iter().enumerate() {
            if pair.distance < self.overall.0 {
                self.overall = (pair.distance, time);
            }
            let key = (pair.body, Counterpart::of(pair.object));
            match self.entries.get_mut(i) {
                Some((k, d)) if *k == key => *d = d.min(pair.distance),
                Some(entry) => {
                    self.displaced.push(*entry);
                    *entry = (key, pair.distance);
                }
                None => self.entries.push((key, pair.distance)),
            }
        }
    }

    /// The smallest distance of all (+∞ before any) and when it was seen (s).
    pub fn overall(&self) -> (f64, f64) {
        self.overall
    }

    /// The smallest distance per (body, object) over everything observed.
    pub fn by_pair(&self) -> BTreeMap<BodyPair, f64> {
        let mut minima = BTreeMap::new();
        for (key, d) in self.entries.iter().chain(&self.displaced) {
            let entry = minima.entry(*key).or_insert(f64::INFINITY);
            *entry = f64::min(*entry, *d);
        }
        minima
    }
}

/// Contact episodes: a robot body touching a counterpart from one tick until it lets go.
#[derive(Default)]
pub(crate) struct Contacts {
    pub events: Vec<ContactEvent>,
    /// The pair of each event.
    pub keys: Vec<BodyPair>,
    /// The pairs touching at the last tick, with their event.
    touching: BTreeMap<BodyPair, usize>,
}

impl Contacts {
    /// Takes in the step's contacts; `onsets` gets those that began at this step.
    pub fn observe(
        &mut self,
        sim: &Simulation,
        scene: &Scene,
        now: f64,
        onsets: &mut Vec<Contact>,
    ) {
        let model = &scene.robot.model;
        let mut still: BTreeMap<BodyPair, usize> = BTreeMap::new();
        for contact in sim.contacts() {
            let key = (contact.body, Counterpart::of(contact.other));
            if let Some(&event) = self.touching.get(&key).or(still.get(&key)) {
                self.events[event].depth_m = self.events[event].depth_m.max(contact.depth);
                still.insert(key, event);
            } else {
                onsets.push(*contact);
                self.events.push(ContactEvent {
                    time_s: now,
                    robot_link: model.bodies()[contact.body.0].name.clone(),
                    object: key.1.name(scene),
                    depth_m: contact.depth,
                });
                self.keys.push(key);
                still.insert(key, self.events.len() - 1);
            }
        }
        self.touching = still;
    }
}
