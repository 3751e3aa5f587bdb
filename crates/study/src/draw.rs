//! Drawing a family's quantities for one run.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution as _, Normal};
use workcell_scene::{Stream, stream_seed};

use crate::family::{Distribution, Family};
use crate::search::{Dimension, DimensionKind, Space};
use crate::values::{Draw, Drawn, Value};

/// How many normal draws a bounded normal may reject before the draw fails (the family's
/// validation keeps the chance of that far below 10⁻¹⁰⁰).
const NORMAL_TRIES: usize = 10_000;

impl Family {
    /// The values of run `run`. Each quantity draws from its own stream (the family seed,
    /// the run, the quantity's place), so adding a quantity leaves the others' values as
    /// they were, and every method sees the same draw.
    pub fn draw(&self, run: u64) -> Draw {
        let draw_seed = stream_seed(self.seed, Stream::Draw(run));
        let values = self
            .quantities
            .iter()
            .enumerate()
            .map(|(index, quantity)| {
                let mut rng =
                    ChaCha8Rng::seed_from_u64(stream_seed(draw_seed, Stream::Quantity(index)));
                Drawn {
                    key: quantity.key.clone(),
                    value: sample(&quantity.distribution, &mut rng),
                }
            })
            .collect();
        let approaches = self
            .approaches
            .iter()
            .enumerate()
            .map(|(index, approach)| approach.draw(draw_seed, index))
            .collect();
        Draw {
            run,
            // TOML integers are signed 64-bit.
            seed: draw_seed >> 1,
            values,
            approaches,
        }
    }
}

impl Family {
    /// The space a search moves through (docs/falsification.md): a dimension per quantity (a
    /// choice's items categorical, every other distribution a unit number across its range)
    /// and per unit number of each approach, named `<key>` and `<name>.<coordinate>`.
    pub fn space(&self) -> Space {
        let mut dimensions: Vec<Dimension> = self
            .quantities
            .iter()
            .map(|q| Dimension {
                name: q.key.clone(),
                kind: match &q.distribution {
                    Distribution::Choice(items) => DimensionKind::Categorical(items.len()),
                    _ => DimensionKind::Continuous,
                },
            })
            .collect();
        for approach in &self.approaches {
            dimensions.extend(approach.coordinates().into_iter().map(|c| Dimension {
                name: format!("{}.{c}", approach.name()),
                kind: DimensionKind::Continuous,
            }));
        }
        Space { dimensions }
    }

    /// The draw at `point` of [`Family::space`], numbered `run`: each quantity at its
    /// coordinate's place in its range (a bounded normal's range is its bounds, within
    /// 4 std of its mean: a search covers it evenly), each approach from its coordinates.
    /// The scene's seed is draw 0's for every point, so that a run is a function of the
    /// point alone.
    pub fn draw_at(&self, run: u64, point: &[f64]) -> Draw {
        assert_eq!(
            point.len(),
            self.space().dimensions.len(),
            "a point of the space"
        );
        let values = self
            .quantities
            .iter()
            .zip(point)
            .map(|(quantity, &u)| Drawn {
                key: quantity.key.clone(),
                value: value_at(&quantity.distribution, u),
            })
            .collect();
        let mut offset = self.quantities.len();
        let approaches = self
            .approaches
            .iter()
            .map(|approach| {
                let n = approach.coordinates().len();
                let draw = approach.draw_at(&point[offset..offset + n]);
                offset += n;
                draw
            })
            .collect();
        Draw {
            run,
            seed: self.draw(0).seed,
            values,
            approaches,
        }
    }
}

/// The value at unit number `u` of a distribution's range (for a choice, `u` is the
/// item's index).
fn value_at(distribution: &Distribution, u: f64) -> Value {
    let across = |low: f64, high: f64| (low + u * (high - low)).clamp(low, high);
    match distribution {
        Distribution::Uniform { low, high } => Value::Number(across(*low, *high)),
        Distribution::LogUniform { low, high } => {
            Value::Number(across(low.ln(), high.ln()).exp().clamp(*low, *high))
        }
        Distribution::Integer { low, high } => {
            let count = (high - low + 1) as f64;
            Value::Integer(low + ((u * count) as i64).min(high - low))
        }
        Distribution::Normal {
            mean,
            std,
            min,
            max,
        } => Value::Number(across(min.max(mean - 4.0 * std), max.min(mean + 4.0 * std))),
        Distribution::Choice(items) => {
            Value::Toml(items[(u as usize).min(items.len() - 1)].clone())
        }
    }
}

fn sample(distribution: &Distribution, rng: &mut ChaCha8Rng) -> Value {
    match distribution {
        Distribution::Uniform { low, high } => Value::Number(rng.random_range(*low..=*high)),
        Distribution::LogUniform { low, high } => Value::Number(
            rng.random_range(low.ln()..=high.ln())
                .exp()
                .clamp(*low, *high),
        ),
        Distribution::Integer { low, high } => Value::Integer(rng.random_range(*low..=*high)),
        Distribution::Normal {
            mean,
            std,
            min,
            max,
        } => {
            let normal = Normal::new(*mean, *std).expect("validated: finite, std > 0");
            let accepted = (0..NORMAL_TRIES)
                .map(|_| normal.sample(rng))
                .find(|x| (*min..=*max).contains(x));
            // Validation keeps the mean inside the bounds and them at least 0.1 σ apart,
            // so that more than 3 % of draws fall inside: the fallback is never reached.
            Value::Number(accepted.unwrap_or(mean.clamp(*min, *max)))
        }
        Distribution::Choice(items) => Value::Toml(items[rng.random_range(0..items.len())].clone()),
    }
}
