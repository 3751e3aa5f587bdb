//! Where a search's failures lie, in words: for each parameter whose failing values cover
//! less than 60 % of the range searched, the span they cover (an angle's as an arc).

use workcell_study::Sampler;

use super::evaluate::Evaluation;
use crate::studies::table::number;

/// The evaluation (its index, from 1) at which `sampler` first found a failure.
pub fn first_failure(evaluations: &[Evaluation], sampler: Sampler) -> Option<u64> {
    evaluations
        .iter()
        .filter(|e| e.sampler == sampler)
        .find(|e| e.robustness.is_some_and(|r| r < 0.0))
        .map(|e| e.index + 1)
}

/// The best robustness `sampler` had found after each of its evaluations (1, 2, …).
pub fn running_best(evaluations: &[Evaluation], sampler: Sampler) -> Vec<(u64, f64)> {
    let mut best = f64::INFINITY;
    evaluations
        .iter()
        .filter(|e| e.sampler == sampler)
        .map(|e| {
            if let Some(r) = e.robustness {
                best = best.min(r);
            }
            (e.index + 1, best)
        })
        .collect()
}

/// The span of `values` as (from, to); an angle parameter (`*_deg` over most of the circle)
/// as the shortest arc that holds them, which may wrap through 360°.
fn span(values: &mut [f64], circular: bool) -> (f64, f64) {
    values.sort_by(f64::total_cmp);
    let (first, last) = (values[0], values[values.len() - 1]);
    if !circular || values.len() < 2 {
        return (first, last);
    }
    let wrapped: Vec<f64> = values.iter().map(|v| v.rem_euclid(360.0)).collect();
    let mut sorted = wrapped.clone();
    sorted.sort_by(f64::total_cmp);
    // The arc is the circle less its widest gap between neighbours.
    let mut widest = (
        360.0 - sorted[sorted.len() - 1] + sorted[0],
        sorted.len() - 1,
    );
    for k in 0..sorted.len() - 1 {
        let gap = sorted[k + 1] - sorted[k];
        if gap > widest.0 {
            widest = (gap, k);
        }
    }
    let start = sorted[(widest.1 + 1) % sorted.len()];
    let end = sorted[widest.1];
    (start, end)
}

/// The region the failures (robustness < 0) lie in, in words: for each parameter whose
/// failing values cover less than 60 % of the range searched, where they lie.
pub fn failing_region(evaluations: &[Evaluation]) -> String {
    let failing: Vec<&Evaluation> = evaluations
        .iter()
        .filter(|e| e.robustness.is_some_and(|r| r < 0.0))
        .collect();
    if failing.is_empty() {
        return format!("No failure in {} evaluations.", evaluations.len());
    }
    let names: Vec<String> = failing[0]
        .row
        .parameters
        .iter()
        .map(|(name, _)| name.clone())
        .collect();
    let values_of = |set: &[&Evaluation], k: usize| -> Vec<f64> {
        set.iter()
            .filter_map(|e| e.row.parameters.get(k).and_then(|(_, v)| number(v)))
            .collect()
    };
    let all: Vec<&Evaluation> = evaluations.iter().collect();
    let mut clauses = Vec::new();
    for (k, name) in names.iter().enumerate() {
        let (mut searched, mut failed) = (values_of(&all, k), values_of(&failing, k));
        if searched.is_empty() || failed.is_empty() {
            continue;
        }
        let (low, high) = span(&mut searched, false);
        // A parameter that does not vary (to rounding) says nothing of where failures lie.
        if high - low <= 1e-9 * (1.0 + low.abs().max(high.abs())) {
            continue;
        }
        let circular = name.ends_with("_deg") && high - low > 300.0;
        let (from, to) = span(&mut failed, circular);
        let width = if circular && to < from {
            to + 360.0 - from
        } else {
            to - from
        };
        let range = if circular { 360.0 } else { high - low };
        if width < 0.6 * range {
            clauses.push(format!(
                "`{name}` {} to {} (searched {} to {})",
                short(from),
                short(to),
                short(low),
                short(high)
            ));
        }
    }
    let head = format!(
        "{} of {} evaluations fail",
        failing.len(),
        evaluations.len()
    );
    if clauses.is_empty() {
        format!("{head}, spread over most of every parameter's range.")
    } else {
        format!("{head}, with {}.", clauses.join(", "))
    }
}

/// A number shown with three significant figures or so.
fn short(x: f64) -> String {
    if x.abs() >= 100.0 {
        format!("{x:.0}")
    } else if x.abs() >= 10.0 {
        format!("{x:.1}")
    } else {
        format!("{x:.3}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_arc_of_angles_may_wrap_through_zero() {
        assert_eq!(span(&mut [350.0, 10.0, 5.0, 355.0], true), (350.0, 10.0));
        assert_eq!(span(&mut [150.0, 200.0, 170.0], true), (150.0, 200.0));
        assert_eq!(span(&mut [3.0, 1.0, 2.0], false), (1.0, 3.0));
    }
}
