//! The paper's Table III from closed-loop drives (`cargo xtask closed-loop`): per course and in total, each
//! method's interventions and episode time, as mean ± standard deviation over the seeds every method drove.

use serde_json::{Value, json};

use farsight_courses::{EpisodeReport, Outcome, Reason};

use crate::table::{Better, Table, TableError};
use crate::tally::Summary;

/// One drive of one method on one course with one seed.
#[derive(Debug, Clone)]
pub struct Drive {
    pub method: String,
    pub seed: u64,
    pub report: EpisodeReport,
}

/// Table III and `results.json`.
#[derive(Debug, Clone)]
pub struct ClosedLoopTable {
    pub table: Table,
    pub results: Value,
}

/// The courses in the order they first appear in `drives`.
pub fn courses(drives: &[Drive]) -> Vec<String> {
    let mut courses: Vec<String> = Vec::new();
    for d in drives {
        if !courses.contains(&d.report.course) {
            courses.push(d.report.course.clone());
        }
    }
    courses
}

/// Mean and sample standard deviation (`None` below two values).
fn mean_sd(values: &[f64]) -> (Option<f64>, Option<f64>) {
    let summary = Summary::of(values);
    (
        summary.map(|s| s.mean),
        summary.and_then(|s| s.standard_deviation),
    )
}

fn count(report: &EpisodeReport, reason: Reason) -> usize {
    report
        .interventions
        .iter()
        .filter(|i| i.reason == reason)
        .count()
}

fn drive_json(d: &Drive) -> Value {
    let r = &d.report;
    json!({
        "seed": d.seed,
        "outcome": r.outcome,
        "interventions": r.interventions.len(),
        "lethal": count(r, Reason::Lethal) + count(r, Reason::OffMap),
        "dead_end": count(r, Reason::DeadEnd),
        "time_s": r.time_s,
        "lost_to_resets_s": r.interventions.iter().map(|i| i.lost_s).sum::<f64>(),
        "distance_m": r.distance_m,
        "optimal_length_m": r.optimal_length_m,
    })
}

/// Table III over `methods` (the columns, in order) from `drives`. Each course's rows are over the seeds its
/// methods drove; the total sums each seed's courses and is over the seeds on which every method drove every
/// course, so that every column adds up the same drives.
pub fn table_iii(methods: &[&str], drives: &[Drive]) -> Result<ClosedLoopTable, TableError> {
    let courses = courses(drives);
    let mut table = Table::new("Course", methods);
    let of = |course: &str, method: &str| -> Vec<&Drive> {
        let mut these: Vec<&Drive> = drives
            .iter()
            .filter(|d| d.report.course == course && d.method == method)
            .collect();
        these.sort_by_key(|d| d.seed);
        these
    };
    let mut per_course = serde_json::Map::new();
    for course in &courses {
        let stats = |f: fn(&EpisodeReport) -> f64| -> (Vec<Option<f64>>, Vec<Option<f64>>) {
            methods
                .iter()
                .map(|m| {
                    mean_sd(
                        &of(course, m)
                            .iter()
                            .map(|d| f(&d.report))
                            .collect::<Vec<_>>(),
                    )
                })
                .unzip()
        };
        let (interventions, spread) = stats(|r| r.interventions.len() as f64);
        let (time, time_spread) = stats(|r| r.time_s);
        let (reached, _) = stats(|r| f64::from(u8::from(r.outcome == Outcome::Goal)));
        table
            .push_with_spread(
                course,
                "Interventions",
                Better::Lower,
                &interventions,
                &spread,
            )?
            .push_with_spread(course, "Time [s]", Better::Lower, &time, &time_spread)?
            .push(course, "Reached the goal", Better::Higher, &reached)?;
        let mut entry = serde_json::Map::new();
        for m in methods {
            let these: Vec<Value> = of(course, m).into_iter().map(drive_json).collect();
            entry.insert((*m).to_owned(), Value::Array(these));
        }
        per_course.insert(course.clone(), Value::Object(entry));
    }

    // The seeds on which every method drove every course.
    let mut seeds: Vec<u64> = drives.iter().map(|d| d.seed).collect();
    seeds.sort_unstable();
    seeds.dedup();
    seeds.retain(|&s| {
        courses.iter().all(|c| {
            methods.iter().all(|m| {
                drives
                    .iter()
                    .any(|d| d.seed == s && d.method == *m && d.report.course == *c)
            })
        })
    });
    let total = |f: fn(&EpisodeReport) -> f64| -> (Vec<Option<f64>>, Vec<Option<f64>>) {
        methods
            .iter()
            .map(|m| {
                let sums: Vec<f64> = seeds
                    .iter()
                    .map(|&s| {
                        drives
                            .iter()
                            .filter(|d| d.seed == s && d.method == *m)
                            .map(|d| f(&d.report))
                            .sum()
                    })
                    .collect();
                mean_sd(&sums)
            })
            .unzip()
    };
    let group = format!("Total ({} courses × {} seeds)", courses.len(), seeds.len());
    if !seeds.is_empty() {
        let (interventions, spread) = total(|r| r.interventions.len() as f64);
        let (lethal, lethal_spread) =
            total(|r| (count(r, Reason::Lethal) + count(r, Reason::OffMap)) as f64);
        let (dead_end, dead_end_spread) = total(|r| count(r, Reason::DeadEnd) as f64);
        let (time, time_spread) = total(|r| r.time_s);
        let (reached, _) = total(|r| f64::from(u8::from(r.outcome == Outcome::Goal)));
        table
            .push_with_spread(
                &group,
                "Interventions",
                Better::Lower,
                &interventions,
                &spread,
            )?
            .push_with_spread(
                &group,
                "of them lethal",
                Better::Lower,
                &lethal,
                &lethal_spread,
            )?
            .push_with_spread(
                &group,
                "of them dead end",
                Better::Lower,
                &dead_end,
                &dead_end_spread,
            )?
            .push_with_spread(&group, "Time [s]", Better::Lower, &time, &time_spread)?
            .push(&group, "Courses reached", Better::Higher, &reached)?;
    }
    let results = json!({
        "methods": methods,
        "courses": per_course,
        "total_seeds": seeds,
    });
    Ok(ClosedLoopTable { table, results })
}

#[cfg(test)]
mod tests {
    use super::*;
    use farsight_courses::{Intervention, Pose2};

    fn report(course: &str, interventions: &[Reason], time_s: f64, reached: bool) -> EpisodeReport {
        let intervention = |reason: Reason| Intervention {
            t_s: 0.0,
            episode_s: 0.0,
            position: [0.0, 0.0],
            reason,
            decision_point: [0.0, 0.0],
            reset_to: Pose2 {
                x: 0.0,
                y: 0.0,
                yaw: 0.0,
            },
            lost_s: 20.0,
        };
        EpisodeReport {
            course: course.to_owned(),
            driver: "graph".to_owned(),
            outcome: if reached {
                Outcome::Goal
            } else {
                Outcome::TimeLimit
            },
            time_s,
            interventions: interventions.iter().map(|&r| intervention(r)).collect(),
            distance_m: 100.0,
            legs: Vec::new(),
            optimal_length_m: 90.0,
            optimal_mean_cost: 0.1,
            optimal_path: Vec::new(),
            start: Pose2 {
                x: 0.0,
                y: 0.0,
                yaw: 0.0,
            },
            goal: [0.0, 0.0],
            costmap_agreement: Vec::new(),
            answer_latency: None,
        }
    }

    fn drive(method: &str, seed: u64, report: EpisodeReport) -> Drive {
        Drive {
            method: method.to_owned(),
            seed,
            report,
        }
    }

    #[test]
    fn courses_and_totals_are_means_and_standard_deviations_over_seeds() {
        use Reason::{DeadEnd, Lethal};
        let drives = vec![
            // Course a: ours 0 and 2 interventions, NFE 3 and 3.
            drive("Ours", 1, report("a", &[], 60.0, true)),
            drive("Ours", 2, report("a", &[Lethal, DeadEnd], 100.0, true)),
            drive(
                "NFE",
                1,
                report("a", &[DeadEnd, DeadEnd, Lethal], 150.0, false),
            ),
            drive(
                "NFE",
                2,
                report("a", &[DeadEnd, DeadEnd, DeadEnd], 150.0, false),
            ),
            // Course b: seed 2 only for ours, so the total is over seed 1 alone.
            drive("Ours", 1, report("b", &[DeadEnd], 80.0, true)),
            drive("Ours", 2, report("b", &[], 40.0, true)),
            drive("NFE", 1, report("b", &[Lethal], 90.0, true)),
        ];
        let out = table_iii(&["Ours", "NFE"], &drives).unwrap();
        let markdown = out.table.to_markdown();
        for line in [
            "| a | Interventions ↓ | **1.00** ± 1.41 | 3.00 ± 0.00 |",
            "|  | Time [s] ↓ | **80.00** ± 28.28 | 150.00 ± 0.00 |",
            "|  | Reached the goal ↑ | **1.00** | 0.00 |",
            "| b | Interventions ↓ | **0.50** ± 0.71 | 1.00 |",
            "| Total (2 courses × 1 seeds) | Interventions ↓ | **1.00** | 4.00 |",
            "|  | of them lethal ↓ | **0.00** | 2.00 |",
            "|  | of them dead end ↓ | **1.00** | 2.00 |",
            "|  | Time [s] ↓ | **140.00** | 240.00 |",
            "|  | Courses reached ↑ | **2.00** | 1.00 |",
        ] {
            assert!(markdown.contains(line), "no {line:?} in\n{markdown}");
        }
        assert_eq!(out.results["total_seeds"], json!([1]));
        let ours_a = &out.results["courses"]["a"]["Ours"];
        assert_eq!(ours_a[1]["seed"], 2);
        assert_eq!(ours_a[1]["lethal"], 1);
        assert_eq!(ours_a[1]["dead_end"], 1);
        assert_eq!(ours_a[1]["lost_to_resets_s"], 40.0);
        assert_eq!(ours_a[1]["outcome"], "goal");
    }
}
