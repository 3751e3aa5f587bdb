//! Searching a family's parameters for the worst case (docs/falsification.md): a point is
//! one coordinate per dimension of the family's [`Space`] (a unit number for a continuous
//! parameter, an item's index for a choice); a [`Search`] proposes batches of points and is
//! told their robustness (lower is worse, negative a failure). The samplers are
//! cross-entropy (batches that refit a sampling distribution to their elite), independent
//! uniform points, and a shifted Halton sequence. Evaluating the points is the caller's
//! business: a search is deterministic for its seed and settings, whatever runs the batch.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution as _, StandardNormal};
use workcell_scene::{Stream, stream_seed};

/// One dimension of a search space.
#[derive(Debug, Clone, PartialEq)]
pub struct Dimension {
    /// Where it comes from: a `[[vary]]` key, or an approach's name and coordinate.
    pub name: String,
    pub kind: DimensionKind,
}

/// How a dimension's coordinate is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DimensionKind {
    /// A number in [0, 1], mapped onto the parameter's range.
    Continuous,
    /// The index of one of `n` items.
    Categorical(usize),
}

/// The space a family's draws come from.
#[derive(Debug, Clone, PartialEq)]
pub struct Space {
    pub dimensions: Vec<Dimension>,
}

/// A point of a [`Space`]: per dimension a unit number, or an item's index (as a whole
/// number).
pub type Point = Vec<f64>;

/// Which sampler proposes the points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sampler {
    /// The cross-entropy method: the first batch uniform, then each batch drawn from a
    /// distribution refitted to the previous batches' elite.
    CrossEntropy,
    /// Independent uniform points.
    Random,
    /// The Halton sequence (the first primes as bases), shifted by a seeded random offset
    /// per dimension (a Cranley–Patterson rotation).
    Halton,
}

impl Sampler {
    pub fn as_str(self) -> &'static str {
        match self {
            Sampler::CrossEntropy => "cross_entropy",
            Sampler::Random => "random",
            Sampler::Halton => "halton",
        }
    }

    /// The sampler called `name` (as `as_str` spells it).
    pub fn named(name: &str) -> Option<Sampler> {
        [Sampler::CrossEntropy, Sampler::Random, Sampler::Halton]
            .into_iter()
            .find(|s| s.as_str() == name)
    }
}

/// A search's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchSettings {
    pub sampler: Sampler,
    /// Points in all.
    pub budget: usize,
    /// Points per batch (a cross-entropy generation).
    pub batch: usize,
    /// The share of a batch that refits the distribution (at least two points).
    pub elite_fraction: f64,
    /// How far a refit moves the distribution: new = smoothing · fit + (1 − smoothing) · old.
    pub smoothing: f64,
    /// The smallest standard deviation of a continuous coordinate (in units of its range).
    pub min_spread: f64,
    /// The smallest probability of a choice's item, times the number of items.
    pub min_share: f64,
    pub seed: u64,
}

impl SearchSettings {
    pub const DEFAULT_BATCH: usize = 16;
    pub const DEFAULT_ELITE_FRACTION: f64 = 0.2;
    pub const DEFAULT_SMOOTHING: f64 = 0.7;
    pub const DEFAULT_MIN_SPREAD: f64 = 0.02;
    pub const DEFAULT_MIN_SHARE: f64 = 0.1;

    /// The defaults for `sampler`, `budget` points and `seed`.
    pub fn new(sampler: Sampler, budget: usize, seed: u64) -> SearchSettings {
        SearchSettings {
            sampler,
            budget,
            batch: SearchSettings::DEFAULT_BATCH,
            elite_fraction: SearchSettings::DEFAULT_ELITE_FRACTION,
            smoothing: SearchSettings::DEFAULT_SMOOTHING,
            min_spread: SearchSettings::DEFAULT_MIN_SPREAD,
            min_share: SearchSettings::DEFAULT_MIN_SHARE,
            seed,
        }
    }
}

/// A search in progress: ask for a batch, evaluate it, tell the robustness, repeat.
#[derive(Debug, Clone)]
pub struct Search {
    space: Space,
    settings: SearchSettings,
    /// Points proposed so far, and batches.
    asked: usize,
    generation: u64,
    /// The cross-entropy distribution: per continuous dimension a mean and a standard
    /// deviation, per categorical one the items' probabilities (unused entries empty).
    means: Vec<f64>,
    spreads: Vec<f64>,
    shares: Vec<Vec<f64>>,
    /// The cross-entropy method refits once it has been told a batch.
    fitted: bool,
    /// The Halton sequence's offsets.
    shifts: Vec<f64>,
}

/// The first primes: the Halton bases of the first dimensions (then more primes on).
fn nth_prime(n: usize) -> u64 {
    let mut found = 0;
    let mut candidate = 1u64;
    loop {
        candidate += 1;
        if (2..candidate)
            .take_while(|d| d * d <= candidate)
            .all(|d| !candidate.is_multiple_of(d))
        {
            if found == n {
                return candidate;
            }
            found += 1;
        }
    }
}

/// The radical inverse of `index` in `base`: its digits mirrored about the point.
fn radical_inverse(mut index: u64, base: u64) -> f64 {
    let (mut value, mut scale) = (0.0, 1.0 / base as f64);
    while index > 0 {
        value += (index % base) as f64 * scale;
        index /= base;
        scale /= base as f64;
    }
    value
}

impl Search {
    pub fn new(space: Space, settings: SearchSettings) -> Search {
        let n = space.dimensions.len();
        let shares = space
            .dimensions
            .iter()
            .map(|d| match d.kind {
                DimensionKind::Categorical(k) => vec![1.0 / k as f64; k],
                DimensionKind::Continuous => Vec::new(),
            })
            .collect();
        let mut rng = ChaCha8Rng::seed_from_u64(stream_seed(settings.seed, Stream::Search(0)));
        let shifts = (0..n).map(|_| rng.random::<f64>()).collect();
        Search {
            space,
            settings,
            asked: 0,
            generation: 0,
            means: vec![0.5; n],
            spreads: vec![0.5; n],
            shares,
            fitted: false,
            shifts,
        }
    }

    pub fn space(&self) -> &Space {
        &self.space
    }

    /// Batches proposed so far.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// The next batch (at most `batch` points; empty once the budget is spent).
    pub fn ask(&mut self) -> Vec<Point> {
        let count = self
            .settings
            .batch
            .max(1)
            .min(self.settings.budget - self.asked);
        let points = (0..count)
            .map(|k| self.point(self.asked + k))
            .collect::<Vec<_>>();
        self.asked += count;
        self.generation += 1;
        points
    }

    /// Point number `index` of the search.
    fn point(&self, index: usize) -> Point {
        let stream = Stream::Search(1 + index as u64);
        let mut rng = ChaCha8Rng::seed_from_u64(stream_seed(self.settings.seed, stream));
        self.space
            .dimensions
            .iter()
            .enumerate()
            .map(|(d, dimension)| {
                let unit = match self.settings.sampler {
                    Sampler::Halton => {
                        let base = nth_prime(d);
                        (radical_inverse(index as u64 + 1, base) + self.shifts[d]).fract()
                    }
                    Sampler::Random => rng.random::<f64>(),
                    Sampler::CrossEntropy if !self.fitted => rng.random::<f64>(),
                    Sampler::CrossEntropy => {
                        return match dimension.kind {
                            DimensionKind::Continuous => {
                                truncated_normal(&mut rng, self.means[d], self.spreads[d])
                            }
                            DimensionKind::Categorical(_) => pick(&mut rng, &self.shares[d]) as f64,
                        };
                    }
                };
                match dimension.kind {
                    DimensionKind::Continuous => unit,
                    DimensionKind::Categorical(k) => ((unit * k as f64) as usize).min(k - 1) as f64,
                }
            })
            .collect()
    }

    /// Takes in a batch's robustness, in the batch's order (a NaN for a point that could not
    /// be evaluated: never elite). The cross-entropy method refits its distribution to the
    /// batch's elite; the other samplers need nothing.
    pub fn tell(&mut self, points: &[Point], robustness: &[f64]) {
        if self.settings.sampler != Sampler::CrossEntropy {
            return;
        }
        let mut order: Vec<usize> = (0..points.len())
            .filter(|&k| !robustness[k].is_nan())
            .collect();
        order.sort_by(|&a, &b| robustness[a].total_cmp(&robustness[b]).then(a.cmp(&b)));
        let elite_count = ((points.len() as f64 * self.settings.elite_fraction).ceil() as usize)
            .max(2)
            .min(order.len());
        if elite_count < 2 {
            return;
        }
        let elite: Vec<&Point> = order[..elite_count].iter().map(|&k| &points[k]).collect();
        let alpha = if self.fitted {
            self.settings.smoothing
        } else {
            1.0
        };
        for (d, dimension) in self.space.dimensions.iter().enumerate() {
            match dimension.kind {
                DimensionKind::Continuous => {
                    let n = elite.len() as f64;
                    let mean = elite.iter().map(|p| p[d]).sum::<f64>() / n;
                    let variance = elite.iter().map(|p| (p[d] - mean).powi(2)).sum::<f64>() / n;
                    self.means[d] = alpha * mean + (1.0 - alpha) * self.means[d];
                    self.spreads[d] = (alpha * variance.sqrt() + (1.0 - alpha) * self.spreads[d])
                        .max(self.settings.min_spread);
                }
                DimensionKind::Categorical(k) => {
                    let floor = self.settings.min_share / k as f64;
                    let mut shares: Vec<f64> = (0..k)
                        .map(|item| {
                            let hits = elite.iter().filter(|p| p[d] as usize == item).count();
                            let share = hits as f64 / elite.len() as f64;
                            (alpha * share + (1.0 - alpha) * self.shares[d][item]).max(floor)
                        })
                        .collect();
                    let total: f64 = shares.iter().sum();
                    shares.iter_mut().for_each(|s| *s /= total);
                    self.shares[d] = shares;
                }
            }
        }
        self.fitted = true;
    }

    /// The cross-entropy distribution's mean and spread of each continuous dimension (for
    /// reports).
    pub fn distribution(&self) -> Vec<(f64, f64)> {
        self.means
            .iter()
            .zip(&self.spreads)
            .map(|(m, s)| (*m, *s))
            .collect()
    }
}

/// A normal number with `mean` and `spread`, drawn again until it falls in [0, 1] (at most
/// 64 times, then the mean).
fn truncated_normal(rng: &mut ChaCha8Rng, mean: f64, spread: f64) -> f64 {
    for _ in 0..64 {
        let z: f64 = StandardNormal.sample(rng);
        let x = mean + spread * z;
        if (0.0..=1.0).contains(&x) {
            return x;
        }
    }
    mean.clamp(0.0, 1.0)
}

/// An index drawn with the given probabilities (which sum to 1).
fn pick(rng: &mut ChaCha8Rng, shares: &[f64]) -> usize {
    let u: f64 = rng.random();
    let mut total = 0.0;
    for (k, share) in shares.iter().enumerate() {
        total += share;
        if u < total {
            return k;
        }
    }
    shares.len() - 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn halton_points_fill_the_unit_interval_evenly() {
        // Base 2: 1/2, 1/4, 3/4, 1/8, …
        let first: Vec<f64> = (1..=4).map(|i| radical_inverse(i, 2)).collect();
        assert_eq!(first, vec![0.5, 0.25, 0.75, 0.125]);
        assert!((radical_inverse(5, 3) - (2.0 / 3.0 + 1.0 / 9.0)).abs() < 1e-15);
        let primes: Vec<u64> = (0..6).map(nth_prime).collect();
        assert_eq!(primes, vec![2, 3, 5, 7, 11, 13]);
    }
}
