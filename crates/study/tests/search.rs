//! Searches of a parameter space (docs/falsification.md): on a function whose worst region
//! is known, cross-entropy gets there within a budget in which random and Halton points do
//! not; every search repeats for its seed.

use std::path::{Path, PathBuf};

use workcell_study::{
    Dimension, DimensionKind, Sampler, Search, SearchSettings, Space, Value, load_family,
};

/// Four unit coordinates and a choice of four: the failure region is the cube of half-width
/// 0.03 about `CENTRE` with the third item chosen, about one part in 300 000 of the space.
const CENTRE: [f64; 4] = [0.83, 0.17, 0.61, 0.35];

fn space() -> Space {
    let mut dimensions: Vec<Dimension> = (0..4)
        .map(|k| Dimension {
            name: format!("x{k}"),
            kind: DimensionKind::Continuous,
        })
        .collect();
    dimensions.push(Dimension {
        name: "item".into(),
        kind: DimensionKind::Categorical(4),
    });
    Space { dimensions }
}

/// Negative inside the region, growing with the distance from it.
fn robustness(point: &[f64]) -> f64 {
    let off = (0..4)
        .map(|k| (point[k] - CENTRE[k]).abs())
        .fold(0.0, f64::max);
    let wrong_item = if point[4] == 2.0 { 0.0 } else { 0.1 };
    off - 0.03 + wrong_item
}

/// Runs a whole search; returns every point and the run (from 1) of its first failure.
fn search(sampler: Sampler, budget: usize, seed: u64) -> (Vec<Vec<f64>>, Option<usize>) {
    let mut search = Search::new(space(), SearchSettings::new(sampler, budget, seed));
    let mut all = Vec::new();
    loop {
        let points = search.ask();
        if points.is_empty() {
            break;
        }
        let values: Vec<f64> = points.iter().map(|p| robustness(p)).collect();
        search.tell(&points, &values);
        all.extend(points);
    }
    let first = all.iter().position(|p| robustness(p) < 0.0).map(|k| k + 1);
    (all, first)
}

#[test]
fn cross_entropy_finds_the_failure_region_where_random_and_halton_points_do_not() {
    let budget = 640;
    for seed in 0..3 {
        let (points, first) = search(Sampler::CrossEntropy, budget, seed);
        assert_eq!(points.len(), budget);
        let first = first.unwrap_or_else(|| panic!("seed {seed}: no failure in {budget}"));
        assert!(first < budget, "seed {seed}: first failure at {first}");
        for sampler in [Sampler::Random, Sampler::Halton] {
            let (points, first) = search(sampler, budget, seed);
            assert_eq!(points.len(), budget);
            assert_eq!(first, None, "{sampler:?} seed {seed} found it at {first:?}");
        }
    }
}

#[test]
fn points_stay_in_the_space_and_a_search_repeats_for_its_seed() {
    for sampler in [Sampler::CrossEntropy, Sampler::Random, Sampler::Halton] {
        let (a, _) = search(sampler, 100, 7);
        let (b, _) = search(sampler, 100, 7);
        let (c, _) = search(sampler, 100, 8);
        assert_eq!(a, b, "{sampler:?}");
        assert_ne!(a, c, "{sampler:?}");
        for p in &a {
            assert!(p[..4].iter().all(|u| (0.0..=1.0).contains(u)), "{p:?}");
            assert!([0.0, 1.0, 2.0, 3.0].contains(&p[4]), "{p:?}");
        }
    }
    // Halton points cover the unit interval evenly: 64 of them leave no gap over 1/32.
    let (points, _) = search(Sampler::Halton, 64, 3);
    let mut first: Vec<f64> = points.iter().map(|p| p[0]).collect();
    first.sort_by(f64::total_cmp);
    let widest = first
        .windows(2)
        .map(|w| w[1] - w[0])
        .chain([first[0] + 1.0 - first[63]])
        .fold(0.0, f64::max);
    assert!(widest <= 1.0 / 32.0 + 1e-12, "widest gap {widest}");
}

fn benchmarks() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../benchmarks")
}

#[test]
fn a_familys_space_maps_each_coordinate_onto_its_range() {
    let family = load_family(benchmarks().join("walk_past.toml")).expect("the family loads");
    let space = family.space();
    let names: Vec<&str> = space.dimensions.iter().map(|d| d.name.as_str()).collect();
    assert_eq!(names.len(), family.quantities.len());
    assert_eq!(names[0], family.quantities[0].key);
    let low = vec![0.0; names.len()];
    let high: Vec<f64> = space
        .dimensions
        .iter()
        .map(|d| match d.kind {
            DimensionKind::Continuous => 1.0,
            DimensionKind::Categorical(n) => (n - 1) as f64,
        })
        .collect();
    let (a, b) = (family.draw_at(0, &low), family.draw_at(1, &high));
    // The speed quantity is uniform on [0.8, 2.0]: its ends.
    assert_eq!(a.values[0].value, Value::Number(0.8));
    assert_eq!(b.values[0].value, Value::Number(2.0));
    // Every point keeps draw 0's scene seed.
    assert_eq!(a.seed, family.draw(0).seed);
    assert_eq!(b.seed, family.draw(0).seed);
    // An approach's coordinates: a walk-in's angle from 0 to 360 degrees, halfway at 180.
    let walk = load_family(benchmarks().join("walk_in.toml")).expect("the family loads");
    let names: Vec<String> = walk
        .space()
        .dimensions
        .iter()
        .map(|d| d.name.clone())
        .collect();
    assert_eq!(
        names,
        [
            "worker.angle_deg",
            "worker.start_distance",
            "worker.closest",
            "worker.speed",
            "worker.start"
        ]
    );
    let middle = walk.draw_at(0, &[0.5; 5]);
    let parameters = middle.approaches[0].parameters();
    assert_eq!(parameters[0].0, "worker.angle_deg");
    assert!((parameters[0].1 - 180.0).abs() < 1e-12);
    assert_eq!(parameters[3].0, "worker.speed");
    assert!((parameters[3].1 - 1.4).abs() < 1e-12);
    walk.scene_of(&middle, &walk.methods[0])
        .expect("the point's scene loads");
}
