//! A family's rows summed up per method, and the report's table of them: rates with their
//! Wilson intervals, distance percentiles, the first contact.

use std::fmt::Write as _;

use crate::studies::stats::{quantile, wilson};
use crate::studies::table::{FamilyRows, Row};

/// One family's and method's rows, summed up.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    pub method: String,
    pub runs: u64,
    pub errors: u64,
    pub failed: u64,
    /// Runs with at least one contact, and those in which the robot moved into a person
    /// (`None` when a row does not tell).
    pub touched: u64,
    pub robot_touched: Option<u64>,
    /// Runs judged for SSM (with people), and those with time inside S_p.
    pub ssm_judged: u64,
    pub ssm_violated: u64,
    /// Runs with a contact over its PFL limit.
    pub pfl_failed: u64,
    /// Sorted distances of the runs that had one ([`FamilyRows::closeness_m`]).
    pub min_distances: Vec<f64>,
    /// Sorted times of the first contact of the runs that touched.
    pub first_contacts: Vec<f64>,
    pub sim_time_s: f64,
    pub wall_time_s: f64,
}

/// The methods of `family`'s rows, in name order.
pub(super) fn methods(family: &FamilyRows) -> Vec<&str> {
    let mut methods: Vec<&str> = family.rows.iter().map(|r| r.method.as_str()).collect();
    methods.sort();
    methods.dedup();
    methods
}

/// A family's rows summed up per method, in name order.
pub fn summarise(family: &FamilyRows) -> Vec<Summary> {
    methods(family)
        .into_iter()
        .map(|method| {
            let rows: Vec<&Row> = family.rows.iter().filter(|r| r.method == method).collect();
            let count = |f: &dyn Fn(&Row) -> bool| rows.iter().filter(|r| f(r)).count() as u64;
            let mut min_distances: Vec<f64> =
                rows.iter().filter_map(|r| family.closeness_m(r)).collect();
            min_distances.sort_by(f64::total_cmp);
            let mut first_contacts: Vec<f64> =
                rows.iter().filter_map(|r| r.first_contact_s).collect();
            first_contacts.sort_by(f64::total_cmp);
            Summary {
                method: method.to_string(),
                runs: rows.len() as u64,
                errors: count(&|r| r.error.is_some()),
                failed: count(&Row::failed),
                touched: count(&|r| r.contacts > 0),
                robot_touched: rows
                    .iter()
                    .map(|r| r.robot_contacts.map(|c| u64::from(c > 0)))
                    .sum(),
                ssm_judged: count(&|r| r.ssm_violation_s.is_some()),
                ssm_violated: count(&|r| r.ssm_violation_s.is_some_and(|v| v > 0.0)),
                pfl_failed: count(&|r| r.pfl_failures > 0),
                min_distances,
                first_contacts,
                sim_time_s: rows.iter().map(|r| r.sim_time_s).sum(),
                wall_time_s: rows.iter().map(|r| r.wall_time_s).sum(),
            }
        })
        .collect()
}

fn percent((low, high): (f64, f64)) -> String {
    format!("{:.1}–{:.1} %", low * 100.0, high * 100.0)
}

/// `k` of `n` as a rate with its Wilson 95 % interval.
fn rate(k: u64, n: u64) -> String {
    if n == 0 {
        return "-".to_string();
    }
    format!(
        "{k}/{n}, {:.1} % ({})",
        k as f64 / n as f64 * 100.0,
        percent(wilson(k, n))
    )
}

/// A family's section of the report: its table of rates and distances.
pub(super) fn write_family(text: &mut String, family: &FamilyRows, summaries: &[Summary]) {
    let _ = write!(
        text,
        "\n## Family `{}`\n\n{}\n\n\
         Rates with their Wilson 95 % intervals; distances over the runs that had one, to \
         the nearest person where the runs have people, else to the nearest object.\n\n\
         | method | runs | errors | failed | touched | robot moved into a person | \
         SSM: time inside S_p | PFL over the limit | \
         minimum distance 5th pct / median (m) | first contact, median (s) |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
        family.family,
        family.family_file.display()
    );
    for s in summaries {
        let distance = match (
            quantile(&s.min_distances, 0.05),
            quantile(&s.min_distances, 0.5),
        ) {
            (Some(p5), Some(median)) => format!("{p5:.3} / {median:.3}"),
            _ => "-".to_string(),
        };
        let contact =
            quantile(&s.first_contacts, 0.5).map_or("-".to_string(), |t| format!("{t:.2}"));
        let _ = writeln!(
            text,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {distance} | {contact} |",
            s.method,
            s.runs,
            s.errors,
            rate(s.failed, s.runs),
            rate(s.touched, s.runs),
            s.robot_touched.map_or("-".to_string(), |k| rate(k, s.runs)),
            rate(s.ssm_violated, s.ssm_judged),
            rate(s.pfl_failed, s.runs),
        );
    }
    let runs: u64 = summaries.iter().map(|s| s.runs).sum();
    let simulated: f64 = summaries.iter().map(|s| s.sim_time_s).sum();
    let wall: f64 = summaries.iter().map(|s| s.wall_time_s).sum();
    let _ = writeln!(
        text,
        "\n{runs} runs, {simulated:.0} simulated s in {wall:.0} s of run time ({:.1}× real \
         time per run; a sweep runs several at once)",
        simulated / wall.max(1e-9)
    );
}
