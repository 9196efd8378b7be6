//! The whole graph drives: `launch_specs/sim.launch.yaml` (viking_sim and the five nodes over real DDS, the
//! simulator in lockstep) on a short course, 60 m along a trail. viking_sim ends the launch when the episode
//! is over; its report must say the vehicle reached the goal with no intervention. Lockstep is causal — each
//! frame's command comes from that frame through every node — so a second drive gives the same report, to
//! the bit, however differently the machine's load timed the two.

use std::time::Duration;

use farsight_courses::Outcome;
use farsight_graph_tests::drive_course;

/// Wall-clock limit of the drive; the episode's own limit is 90 s of simulated time.
const LIMIT: Duration = Duration::from_secs(600);

#[test]
fn the_graph_drives_60_m_along_a_trail_to_the_goal_and_again_the_same_way() {
    farsight_testkit::isolated_dds_domain();
    let (report, wall) = drive_course("courses/test/trail_60m.yaml", &[], LIMIT);
    println!(
        "{:?} in {:.1} s of episode time ({:.0} s wall), {:.1} m driven, {} interventions; cost map vs truth: {:?}",
        report.outcome,
        report.time_s,
        wall.as_secs_f64(),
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
    assert_eq!(report.outcome, Outcome::Goal);
    assert!(
        report.interventions.is_empty(),
        "interventions: {:?}",
        report.interventions
    );
    assert!(
        !report.costmap_agreement.is_empty(),
        "viking_sim saw no cost map from salon_costmap"
    );
    let (again, wall_again) = drive_course("courses/test/trail_60m.yaml", &[], LIMIT);
    println!(
        "again: {:?} in {:.2} s ({:.0} s wall), {:.3} m",
        again.outcome,
        again.time_s,
        wall_again.as_secs_f64(),
        again.distance_m
    );
    assert_eq!(again.time_s, report.time_s, "episode time");
    assert_eq!(again.distance_m, report.distance_m, "distance");
    let diverged = report.legs[0]
        .iter()
        .zip(&again.legs[0])
        .find(|(a, b)| a != b);
    assert!(diverged.is_none(), "the tracks part at {diverged:?}");
    // The whole report, but for the answer latency: that is wall time, this machine's.
    let mut again = again;
    again.answer_latency = report.answer_latency;
    assert_eq!(again, report);
}
