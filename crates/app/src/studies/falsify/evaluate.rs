//! One point of a search, run and judged.

use workcell_study::{Draw, Family, Method, Point, Sampler};

use super::robustness::robustness;
use crate::studies::run_draw;
use crate::studies::table::Row;

/// One evaluated point of a search.
#[derive(Debug, Clone)]
pub struct Evaluation {
    pub sampler: Sampler,
    /// Its place in its search (from 0) and its batch (from 1).
    pub index: u64,
    pub generation: u64,
    pub point: Point,
    pub draw: Draw,
    pub row: Row,
    /// `None` when the run could not be made or judged (the row's error says why).
    pub robustness: Option<f64>,
}

/// Runs the point `point` of the family's space under `method`: evaluation `index` of
/// `sampler`'s search, in its batch `generation`.
pub(super) fn evaluate(
    family: &Family,
    method: &Method,
    sampler: Sampler,
    (index, generation): (u64, u64),
    point: &Point,
) -> Evaluation {
    let draw = family.draw_at(index, point);
    let (row, robustness) = match run_draw(family, &draw, method) {
        Err(error) => (Row::of_error(&draw, &method.name, error), None),
        Ok((scene, metrics)) => match robustness(family.robustness, &scene, &metrics) {
            Ok(r) => (Row::of_run(&draw, &method.name, &scene, &metrics), Some(r)),
            Err(why) => (Row::of_error(&draw, &method.name, why), None),
        },
    };
    Evaluation {
        sampler,
        index,
        generation,
        point: point.clone(),
        draw,
        row,
        robustness,
    }
}
