//! A dead sensor stops the whole graph: `launch_specs/sim.launch.yaml` on the 60 m trail (10 s limit), with
//! salon_costmap's LiDAR, and then its features, remapped to a topic nobody publishes — a LiDAR driver or a
//! radio_features dead from the start. salon_costmap still publishes its map around the vehicle, but the map's
//! evidence never comes, so mppi_controller must command a stop the whole episode: the vehicle does not move.
//! (Before the map said how old its evidence was, this graph drove 143 m of course 1 with no LiDAR at all.)

use std::time::Duration;

use farsight_courses::Outcome;
use farsight_graph_tests::drive_course;

#[test]
fn with_a_dead_lidar_or_dead_features_the_vehicle_does_not_move() {
    farsight_testkit::isolated_dds_domain();
    for remap in [
        "salon_lidar_topic:=/dead/lidar",
        "salon_features_topic:=/dead/features",
    ] {
        // The nodes on their timers, as on the vehicle (in lockstep a missing map is waited for each frame).
        let (report, wall) = drive_course(
            "courses/test/trail_60m_10s.yaml",
            &[remap, "lockstep:=false"],
            Duration::from_secs(300),
        );
        println!(
            "{remap}: {:?} after {:.1} s ({:.0} s wall), {:.2} m driven",
            report.outcome,
            report.time_s,
            wall.as_secs_f64(),
            report.distance_m
        );
        assert_eq!(report.outcome, Outcome::TimeLimit, "{remap}");
        assert!(
            report.distance_m < 0.5,
            "{remap}: drove {:.2} m",
            report.distance_m
        );
        assert!(report.interventions.is_empty(), "{remap}");
    }
}
