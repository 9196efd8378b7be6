//! `farsight closed-loop-table`: the paper's Table III from the episode reports of closed-loop drives, laid
//! out as `cargo xtask closed-loop` writes them (`DRIVES/<method>/seed_<n>/<course>.json`), with one overlay
//! picture per course of every method's drive on the first seed.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use clap::Args;
use farsight_courses::render::{TRACKS, episode_figure};
use farsight_courses::{Course, EpisodeReport, Outcome, ProtocolParams, Referee};
use farsight_eval::closed_loop::{Drive, table_iii};
use farsight_world::truth::true_cost;

/// Table III (interventions and time per course and in total, mean ± SD over seeds) from closed-loop drives
#[derive(Debug, Args)]
pub struct ClosedLoopTableCommand {
    /// Folder of the drives: <method>/seed_<n>/<course>.json (viking_sim's episode reports)
    #[arg(long)]
    drives: PathBuf,
    /// The methods, in the table's column order (folder names under --drives)
    #[arg(long = "method", required = true)]
    methods: Vec<String>,
    /// The course files of the table (drives on other courses are left out), also for the overlays
    #[arg(long = "course", required = true)]
    courses: Vec<PathBuf>,
    /// tables.md, results.json and overlay_<course>.png go here
    #[arg(short, long)]
    out: PathBuf,
}

/// Every finished episode under `drives/<method>/seed_<n>/` on one of `courses`, in the order of `courses`
/// (the table's rows), then of seeds. An unfinished one (a drive cut short, which `cargo xtask closed-loop`
/// drives again) is left out and named.
fn read_drives(
    drives: &Path,
    methods: &[String],
    courses: &[String],
) -> anyhow::Result<Vec<Drive>> {
    let mut out = Vec::new();
    for method in methods {
        let dir = drives.join(method);
        let seeds =
            std::fs::read_dir(&dir).with_context(|| format!("{}: no drives", dir.display()))?;
        for seed_dir in seeds {
            let seed_dir = seed_dir?.path();
            let Some(seed) = seed_dir
                .file_name()
                .and_then(|n| n.to_str())
                .and_then(|n| n.strip_prefix("seed_"))
                .and_then(|n| n.parse::<u64>().ok())
            else {
                continue;
            };
            for file in std::fs::read_dir(&seed_dir)? {
                let file = file?.path();
                if file.extension().is_none_or(|e| e != "json") {
                    continue;
                }
                let text = std::fs::read_to_string(&file)?;
                let report = EpisodeReport::from_json(&text)
                    .with_context(|| format!("{}: not an episode report", file.display()))?;
                if !courses.contains(&report.course) {
                    continue;
                }
                if report.outcome == Outcome::Unfinished {
                    eprintln!("{}: unfinished, left out", file.display());
                    continue;
                }
                out.push(Drive {
                    method: method.clone(),
                    seed,
                    report,
                });
            }
        }
    }
    if out.is_empty() {
        bail!("no episode reports under {}", drives.display());
    }
    // Directory listings come in no particular order.
    out.sort_by_key(|d| (courses.iter().position(|c| *c == d.report.course), d.seed));
    Ok(out)
}

impl ClosedLoopTableCommand {
    pub fn run(self) -> anyhow::Result<()> {
        let courses = self
            .courses
            .iter()
            .map(|file| Course::load(file))
            .collect::<Result<Vec<_>, _>>()?;
        let names: Vec<String> = courses.iter().map(|c| c.name.clone()).collect();
        let drives = read_drives(&self.drives, &self.methods, &names)?;
        let methods: Vec<&str> = self.methods.iter().map(String::as_str).collect();
        let table = table_iii(&methods, &drives)?;
        std::fs::create_dir_all(&self.out)?;
        let legend: Vec<String> = methods
            .iter()
            .zip(TRACKS.iter().cycle())
            .map(|(m, [r, g, b])| format!("{m} rgb({r}, {g}, {b})"))
            .collect();
        let markdown = format!(
            "## Table III: closed loop\n\n{}\nInterventions and episode time (operator time included) per course, \
             mean ± standard deviation over seeds; the total sums each seed's courses, over the seeds every \
             method drove every course. Overlays (first seed): {}; cyan the optimal path, red crosses \
             interventions.\n",
            table.table.to_markdown(),
            legend.join(", ")
        );
        std::fs::write(self.out.join("tables.md"), &markdown)?;
        std::fs::write(
            self.out.join("results.json"),
            serde_json::to_string_pretty(&table.results)?,
        )?;
        for course in &courses {
            let first_seed = drives
                .iter()
                .filter(|d| d.report.course == course.name)
                .map(|d| d.seed)
                .min();
            let reports: Vec<&EpisodeReport> = methods
                .iter()
                .filter_map(|m| {
                    drives
                        .iter()
                        .find(|d| {
                            d.method == *m
                                && d.report.course == course.name
                                && Some(d.seed) == first_seed
                        })
                        .map(|d| &d.report)
                })
                .collect();
            if reports.len() != methods.len() {
                eprintln!(
                    "{}: not every method has a drive on its first seed; no overlay",
                    course.name
                );
                continue;
            }
            let world = course.world()?;
            let cost = true_cost(&world, course.lethal_slope_rad());
            let referee = Referee::new(course, &cost, ProtocolParams::default())?;
            let path = self.out.join(format!("overlay_{}.png", course.name));
            episode_figure(&world, &cost, &referee, &reports, 0.5).save(&path)?;
        }
        print!("{markdown}");
        eprintln!("tables, results.json and overlays → {}", self.out.display());
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use farsight_courses::Pose2;

    fn write(dir: &Path, course: &str, outcome: Outcome) {
        let start = Pose2 {
            x: 0.0,
            y: 0.0,
            yaw: 0.0,
        };
        let report = EpisodeReport {
            course: course.into(),
            driver: "viking_sim".into(),
            outcome,
            time_s: 10.0,
            interventions: Vec::new(),
            distance_m: 1.0,
            legs: Vec::new(),
            optimal_length_m: 1.0,
            optimal_mean_cost: 0.1,
            optimal_path: Vec::new(),
            start,
            goal: [0.0, 0.0],
            costmap_agreement: Vec::new(),
            answer_latency: None,
        };
        let seed = dir.join("Ours").join("seed_1");
        std::fs::create_dir_all(&seed).unwrap();
        std::fs::write(seed.join(format!("{course}.json")), report.to_json()).unwrap();
    }

    #[test]
    fn unfinished_drives_and_courses_not_asked_for_are_left_out() {
        let dir = tempfile::tempdir().unwrap();
        write(dir.path(), "course_1", Outcome::Goal);
        write(dir.path(), "course_2", Outcome::Unfinished);
        write(dir.path(), "course_3", Outcome::TimeLimit);
        let drives = read_drives(
            dir.path(),
            &["Ours".into()],
            &["course_1".into(), "course_2".into()],
        )
        .unwrap();
        let courses: Vec<&str> = drives.iter().map(|d| d.report.course.as_str()).collect();
        assert_eq!(courses, ["course_1"]);
    }

    #[test]
    fn drives_come_in_the_order_of_the_courses_asked_for() {
        let dir = tempfile::tempdir().unwrap();
        let asked: Vec<String> = (1..=9).rev().map(|i| format!("course_{i}")).collect();
        for course in &asked {
            write(dir.path(), course, Outcome::Goal);
        }
        let drives = read_drives(dir.path(), &["Ours".into()], &asked).unwrap();
        let courses: Vec<&str> = drives.iter().map(|d| d.report.course.as_str()).collect();
        assert_eq!(courses, asked);
    }
}
