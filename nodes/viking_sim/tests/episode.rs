//! A drive on a default course under the paper's protocol: an expert following the optimal path reaches the
//! goal with no intervention and leaves its report, and driving straight at the goal is stopped and put back
//! on the right route by the operator.

use farsight_courses::Outcome;
use farsight_msgs::ackermann_msgs::msg::{AckermannDrive, AckermannDriveStamped};
use viking_sim::{Scenario, Sim, SimEvent, SimParams};

/// Steering toward `target` by pure pursuit (wheelbase 3 m).
fn steer_to(sim: &Sim, target: [f64; 2]) -> f32 {
    let s = sim.state();
    let (dx, dy) = (target[0] - s.x, target[1] - s.y);
    let alpha = dy.atan2(dx) - s.yaw;
    let distance = dx.hypot(dy).max(1.0);
    (2.0 * 3.0 * alpha.sin() / distance).atan() as f32
}

/// Drives up to `seconds` of simulated time with sensors off, steering toward `aim(sim)` at 4 m/s.
fn drive(
    params: &SimParams,
    scenario: &Scenario,
    seconds: u32,
    aim: impl Fn(&Sim) -> [f64; 2],
) -> (Vec<SimEvent>, Sim) {
    let mut sim = Sim::new(params, scenario).unwrap();
    let mut events = Vec::new();
    for step in 0..seconds * 100 {
        sim.outputs();
        if step % 10 == 0 {
            let drive = AckermannDrive {
                speed: 4.0,
                steering_angle: steer_to(&sim, aim(&sim)),
                ..Default::default()
            };
            sim.command(&AckermannDriveStamped {
                drive,
                ..Default::default()
            })
            .unwrap();
        }
        events.extend(sim.advance());
        if events
            .iter()
            .any(|e| matches!(e, SimEvent::EpisodeFinished(..)))
        {
            break;
        }
    }
    (events, sim)
}

fn params(report_dir: &std::path::Path) -> SimParams {
    SimParams {
        camera_hz: 0,
        lidar_hz: 0,
        report_dir: report_dir.display().to_string(),
        ..Default::default()
    }
}

#[test]
fn expert_reaches_the_goal_and_straight_is_stopped() {
    let course = farsight_testkit::repo_root().join("courses/course_1.yaml");
    let scenario = Scenario::course(&course).unwrap();
    let dir = tempfile::tempdir().unwrap();

    // The expert: 6 m ahead on the optimal path from wherever the vehicle is.
    let (events, sim) = drive(&params(dir.path()), &scenario, 200, |sim| {
        let referee = sim.episode().unwrap().referee();
        let s = sim.state();
        referee
            .field
            .path_from([s.x, s.y])
            .map(|p| p.point_at(6.0).0)
            .unwrap_or(referee.optimal.points[referee.optimal.points.len() - 1])
    });
    let interventions = events
        .iter()
        .filter(|e| matches!(e, SimEvent::Intervention(_)))
        .count();
    let finished = events.iter().find_map(|e| match e {
        SimEvent::EpisodeFinished(outcome, files) => Some((*outcome, files.clone())),
        _ => None,
    });
    let (outcome, files) = finished.expect("the episode ends");
    assert_eq!((outcome, interventions), (Outcome::Goal, 0));
    let report =
        farsight_courses::EpisodeReport::from_json(&std::fs::read_to_string(&files[0]).unwrap())
            .unwrap();
    assert_eq!(report.outcome, Outcome::Goal);
    assert!(report.distance_m > 180.0, "drove {} m", report.distance_m);
    assert!(
        image::open(&files[1]).is_ok(),
        "the top-down PNG is readable"
    );
    drop(sim);

    // Straight at the goal: the operator intervenes and puts the vehicle back on the route.
    let goal = scenario.goal.unwrap();
    let straight_dir = tempfile::tempdir().unwrap();
    let (events, sim) = drive(&params(straight_dir.path()), &scenario, 60, move |_| goal);
    let first = events.iter().find_map(|e| match e {
        SimEvent::Intervention(i) => Some(i.clone()),
        _ => None,
    });
    let i = first.expect("driving straight needs an intervention");
    let moved = (i.reset_to.x - i.position[0]).hypot(i.reset_to.y - i.position[1]);
    assert!(
        moved > 1.0,
        "the vehicle was moved back onto the route ({moved:.1} m)"
    );
    drop(sim);
    let report = farsight_courses::EpisodeReport::from_json(
        &std::fs::read_to_string(straight_dir.path().join("course_1.json")).unwrap(),
    )
    .unwrap();
    assert!(!report.interventions.is_empty());

    // A node stopped mid-episode still leaves its report.
    let short_dir = tempfile::tempdir().unwrap();
    let (_, sim) = drive(&params(short_dir.path()), &scenario, 5, move |_| goal);
    drop(sim);
    let report = farsight_courses::EpisodeReport::from_json(
        &std::fs::read_to_string(short_dir.path().join("course_1.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(report.outcome, Outcome::Unfinished);
}

#[test]
fn the_oracle_map_is_the_true_cost_around_the_vehicle_with_each_scan() {
    let course_file = farsight_testkit::repo_root().join("courses/course_1.yaml");
    let scenario = Scenario::course(&course_file).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let params = SimParams {
        camera_hz: 0,
        true_costmap: true,
        ..params(dir.path())
    };
    let mut sim = Sim::new(
        &SimParams {
            lidar_hz: 10,
            ..params.clone()
        },
        &scenario,
    )
    .unwrap();
    let course = farsight_courses::Course::load(&course_file).unwrap();
    let truth = farsight_world::truth::true_cost(&scenario.world, course.lethal_slope_rad());
    let mut maps = 0;
    for step in 0..20 {
        for output in sim.outputs() {
            let viking_sim::Output::TrueCostMap(map) = output else {
                continue;
            };
            maps += 1;
            assert_eq!(step % 10, 0, "with the scans only");
            assert_eq!(map.header.frame_id, "odom");
            let (n, res) = (map.info.width as usize, f64::from(map.info.resolution));
            assert_eq!((n, map.info.height as usize, res), (200, 200, 0.5));
            assert_eq!(map.cost.len(), n * n);
            let (ox, oy) = (map.info.origin.position.x, map.info.origin.position.y);
            // Centred on the vehicle, on a multiple of the cell size.
            let s = sim.state();
            assert!((ox + 50.0 - s.x).abs() <= res && (oy + 50.0 - s.y).abs() <= res);
            assert_eq!(((ox / res).fract(), (oy / res).fract()), (0.0, 0.0));
            let mut lethal = 0;
            for (i, &c) in map.cost.iter().enumerate() {
                let x = ox + ((i % n) as f64 + 0.5) * res;
                let y = oy + ((i / n) as f64 + 0.5) * res;
                assert_eq!(Some(&c), truth.at(x, y), "cell {i}");
                lethal += usize::from(c >= 1.0);
            }
            // Course 1 starts in a forest: trunks and water are within 50 m.
            assert!(lethal > 100, "{lethal} lethal cells");
        }
        sim.advance();
    }
    assert_eq!(maps, 2);
}
