//! The whole graph drives: `launch_specs/sim.launch.yaml` (viking_sim and the five nodes over real DDS, the
//! simulator in lockstep) on a short course, 60 m along a trail. viking_sim ends the launch when the episode
//! is over; its report must say the vehicle reached the goal with no intervention.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use farsight_courses::{EpisodeReport, Outcome};
use farsight_graph_tests::bin;
use farsight_testkit::repo_root;

/// Wall-clock limit of the drive; the episode's own limit is 90 s of simulated time.
const LIMIT: Duration = Duration::from_secs(600);

#[test]
fn the_graph_drives_60_m_along_a_trail_to_the_goal() {
    farsight_testkit::isolated_dds_domain();
    let reports = tempfile::tempdir().unwrap();
    let started = Instant::now();
    let mut launch = Command::new(bin("farsight"))
        .current_dir(repo_root())
        .args(["launch", "launch_specs/sim.launch.yaml"])
        .arg("course:=courses/test/trail_60m.yaml")
        .arg(format!("report_dir:={}", reports.path().display()))
        .arg("--bin-dir")
        .arg(bin("farsight").parent().unwrap())
        .env("ORT_DYLIB_PATH", farsight_testkit::onnxruntime_library())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let status = loop {
        if let Some(status) = launch.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > LIMIT {
            let _ = Command::new("kill")
                .args(["-INT", &launch.id().to_string()])
                .status();
            let _ = launch.wait();
            panic!("the drive did not end within {LIMIT:?}");
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    assert!(status.success(), "the launch ended with {status}");
    let file = reports.path().join("trail_60m.json");
    let report = EpisodeReport::from_json(&std::fs::read_to_string(&file).unwrap()).unwrap();
    println!(
        "{:?} in {:.1} s of episode time ({:.0} s wall), {:.1} m driven, {} interventions; cost map vs truth: {:?}",
        report.outcome,
        report.time_s,
        started.elapsed().as_secs_f64(),
        report.distance_m,
        report.interventions.len(),
        report
            .costmap_agreement
            .iter()
            .map(|a| (
                a.time_s.round(),
                (a.spearman * 100.0).round() / 100.0,
                a.cells
            ))
            .collect::<Vec<_>>()
    );
    assert_eq!(report.outcome, Outcome::Goal, "{}", file.display());
    assert!(
        report.interventions.is_empty(),
        "interventions: {:?}",
        report.interventions
    );
    assert!(
        !report.costmap_agreement.is_empty(),
        "viking_sim saw no cost map from salon_costmap"
    );
}
