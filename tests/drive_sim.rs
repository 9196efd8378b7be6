//! The whole graph drives: `launch_specs/sim.launch.yaml` (viking_sim and the five nodes over real DDS, the
//! simulator in lockstep) on a short course, 60 m along a trail. viking_sim ends the launch when the episode
//! is over; its report must say the vehicle reached the goal with no intervention.

use std::time::Duration;

use farsight_courses::Outcome;
use farsight_graph_tests::drive_course;

/// Wall-clock limit of the drive; the episode's own limit is 90 s of simulated time.
const LIMIT: Duration = Duration::from_secs(600);

#[test]
fn the_graph_drives_60_m_along_a_trail_to_the_goal() {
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
}
