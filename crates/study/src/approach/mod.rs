//! Approach generators: an approach is many scene keys at once (where a person or an object
//! starts, where it goes, how fast, when), drawn from a few quantities a user thinks in.
//! People walk in ([`WalkIn`], optionally reaching at arrival) or stand and reach
//! ([`HandReach`]); obstacles come at the robot along straight or bowed paths
//! ([`ObjectApproach`]).

mod common;
mod object;
mod reach;
mod walk_in;

pub use object::{ObjectApproach, ObjectApproachDraw};
pub use reach::{HandReach, HandReachDraw};
pub use walk_in::{ArrivalReach, ArrivalReachDraw, WalkIn, WalkInDraw};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use workcell_scene::reader::Table;
use workcell_scene::{Stream, stream_seed};

use crate::cell::BaseCell;

/// A generator of a family (`[[approach]]`).
#[derive(Debug, Clone, PartialEq)]
pub enum Approach {
    WalkIn(WalkIn),
    Reach(HandReach),
    Object(ObjectApproach),
}

/// One drawn approach.
#[derive(Debug, Clone, PartialEq)]
pub enum ApproachDraw {
    WalkIn(WalkInDraw),
    Reach(HandReachDraw),
    Object(ObjectApproachDraw),
}

impl Approach {
    /// The person or obstacle of the base scene it moves.
    pub fn name(&self) -> &str {
        match self {
            Approach::WalkIn(w) => &w.person,
            Approach::Reach(r) => &r.person,
            Approach::Object(o) => &o.obstacle,
        }
    }

    /// The start of the scene keys it sets (`person.<name>.` or `obstacle.<name>.`).
    pub fn key_prefix(&self) -> String {
        match self {
            Approach::WalkIn(_) | Approach::Reach(_) => format!("person.{}.", self.name()),
            Approach::Object(_) => format!("obstacle.{}.", self.name()),
        }
    }

    /// Draw `run`'s approach, from the stream of approach number `index` under `draw_seed`.
    pub fn draw(&self, draw_seed: u64, index: usize) -> ApproachDraw {
        let mut rng = ChaCha8Rng::seed_from_u64(stream_seed(draw_seed, Stream::Approach(index)));
        // Always one number per quantity, so that a fixed quantity keeps the others' values.
        let mut unit = || -> f64 { rng.random() };
        match self {
            Approach::WalkIn(w) => ApproachDraw::WalkIn(w.draw(&mut unit)),
            Approach::Reach(r) => ApproachDraw::Reach(r.draw(&mut unit)),
            Approach::Object(o) => ApproachDraw::Object(o.draw(&mut unit)),
        }
    }

    /// The names of the unit numbers a draw takes, in order: the coordinates a search moves
    /// it by.
    pub fn coordinates(&self) -> Vec<&'static str> {
        match self {
            Approach::WalkIn(w) => w.coordinates(),
            Approach::Reach(_) => HandReach::COORDINATES.to_vec(),
            Approach::Object(_) => ObjectApproach::COORDINATES.to_vec(),
        }
    }

    /// The approach drawn from the unit numbers `units` (one per coordinate).
    pub fn draw_at(&self, units: &[f64]) -> ApproachDraw {
        let mut next = units.iter().copied();
        let mut unit = || next.next().expect("one unit number per coordinate");
        match self {
            Approach::WalkIn(w) => ApproachDraw::WalkIn(w.draw(&mut unit)),
            Approach::Reach(r) => ApproachDraw::Reach(r.draw_at(units)),
            Approach::Object(o) => ApproachDraw::Object(o.draw(&mut unit)),
        }
    }

    /// The approach with every quantity at the low (`high` false) or high end of its range
    /// (a target at the first target's first end, or the last target's second end), for
    /// validation.
    pub(crate) fn extreme(&self, high: bool) -> ApproachDraw {
        let mut end = || if high { 1.0 } else { 0.0 };
        match self {
            Approach::WalkIn(w) => ApproachDraw::WalkIn(w.draw(&mut end)),
            Approach::Reach(r) => ApproachDraw::Reach(r.extreme(high)),
            Approach::Object(o) => ApproachDraw::Object(o.draw(&mut end)),
        }
    }
}

impl ApproachDraw {
    /// The drawn quantities by name, for a sweep's table.
    pub fn parameters(&self) -> Vec<(String, f64)> {
        match self {
            ApproachDraw::WalkIn(w) => w.parameters(),
            ApproachDraw::Reach(r) => r.parameters().to_vec(),
            ApproachDraw::Object(o) => o.parameters(),
        }
    }

    /// The scene settings that make it.
    pub fn settings(&self) -> Vec<String> {
        match self {
            ApproachDraw::WalkIn(w) => w.settings(),
            ApproachDraw::Reach(r) => r.settings(),
            ApproachDraw::Object(o) => o.settings(),
        }
    }
}

/// Reads an `[[approach]]` table of any kind; `base` is the base scene (`None` when it does
/// not load, whose errors are reported elsewhere).
pub(crate) fn read(table: &Table<'_, '_>, base: Option<&BaseCell>) -> Option<Approach> {
    #[derive(Clone, Copy)]
    enum Kind {
        WalkIn,
        Reach,
        Object,
    }
    let kind = table.kind_choice(
        "kind",
        None,
        &[
            ("walk_in", Kind::WalkIn),
            ("reach", Kind::Reach),
            ("object", Kind::Object),
        ],
    )?;
    match kind {
        Kind::WalkIn => walk_in::read(table, base).map(Approach::WalkIn),
        Kind::Reach => reach::read(table, base).map(Approach::Reach),
        Kind::Object => object::read(table, base).map(Approach::Object),
    }
}
