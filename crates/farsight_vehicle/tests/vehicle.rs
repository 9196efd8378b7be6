//! The vehicle model against closed forms: circle radius and yaw rate of the bicycle, the actuator limits and
//! lags, the watchdog, the ground under the wheels and the events.

mod common;

use common::{flat, secs, world};
use farsight_vehicle::{
    DriveCommand, EventKind, Lethal, Pose2, Vehicle, VehicleEvent, VehicleParams, VehicleState,
};
use farsight_world::{Material, World};
use nalgebra::Vector3;
use std::time::Duration;

fn vehicle(world: &World, x: f64, y: f64, yaw: f64) -> Vehicle {
    Vehicle::new(
        VehicleParams::default(),
        world,
        Pose2 { x, y, yaw },
        Duration::ZERO,
    )
    .unwrap()
}

/// Sends `cmd` every 50 ms (so the watchdog stays quiet) from the vehicle's time up to `until`, recording the
/// state after every substep and every event.
fn drive(
    v: &mut Vehicle,
    world: &World,
    cmd: DriveCommand,
    until: Duration,
) -> (Vec<VehicleState>, Vec<VehicleEvent>) {
    let (mut states, mut events) = (Vec::new(), Vec::new());
    let mut next_cmd = v.state().time;
    while v.state().time < until {
        if v.state().time >= next_cmd {
            v.command(cmd, v.state().time).unwrap();
            next_cmd += Duration::from_millis(50);
        }
        let t = v.state().time + v.substep();
        events.extend(v.advance_to(world, t));
        states.push(*v.state());
    }
    (states, events)
}

fn cmd(speed: f64, steering_angle: f64) -> DriveCommand {
    DriveCommand {
        speed,
        steering_angle,
        ..Default::default()
    }
}

/// Centre and radius of the circle through three points.
fn circumcircle(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> ([f64; 2], f64) {
    let d = 2.0 * (a[0] * (b[1] - c[1]) + b[0] * (c[1] - a[1]) + c[0] * (a[1] - b[1]));
    let n = |p: [f64; 2]| p[0] * p[0] + p[1] * p[1];
    let ux = (n(a) * (b[1] - c[1]) + n(b) * (c[1] - a[1]) + n(c) * (a[1] - b[1])) / d;
    let uy = (n(a) * (c[0] - b[0]) + n(b) * (a[0] - c[0]) + n(c) * (b[0] - a[0])) / d;
    ([ux, uy], (a[0] - ux).hypot(a[1] - uy))
}

#[test]
fn constant_steering_drives_a_circle_of_radius_l_over_tan_delta() {
    let w = flat(200.0, 200.0, Material::ShortGrass);
    for (speed, delta) in [(3.0f64, 0.3f64), (5.0, -0.45), (-1.5, 0.2)] {
        let mut v = vehicle(&w, 100.0, 100.0, 0.4);
        let expected_radius = 3.0 / f64::tan(delta.abs());
        let expected_yaw_rate = speed * f64::tan(delta) / 3.0;
        // Transients: the steering reaches delta within 1.2 s, the speed lag settles to rounding in 20 s.
        drive(&mut v, &w, cmd(speed, delta), secs(20.0));
        let lap = 2.0 * std::f64::consts::PI * expected_radius / speed.abs();
        let (states, _) = drive(&mut v, &w, cmd(speed, delta), secs(20.0 + lap));
        let p = |s: &VehicleState| [s.x, s.y];
        let n = states.len();
        let (centre, radius) =
            circumcircle(p(&states[0]), p(&states[n / 3]), p(&states[2 * n / 3]));
        assert!(
            (radius - expected_radius).abs() < 1e-6,
            "{radius} vs {expected_radius}"
        );
        for s in &states {
            let r = (s.x - centre[0]).hypot(s.y - centre[1]);
            assert!(
                (r - expected_radius).abs() < 1e-6,
                "{r} vs {expected_radius}"
            );
            assert!(
                (s.yaw_rate - expected_yaw_rate).abs() < 1e-9,
                "{}",
                s.yaw_rate
            );
        }
        // The yaw rate measured from the headings, not from the model's own rate.
        let (a, b) = (&states[0], &states[1000]);
        let turned = (b.yaw - a.yaw + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        let measured = turned / (b.time - a.time).as_secs_f64();
        assert!((measured - expected_yaw_rate).abs() < 1e-9, "{measured}");
    }
}

#[test]
fn steering_stays_within_its_angle_and_rate_limits() {
    let w = flat(300.0, 300.0, Material::ShortGrass);
    let mut v = vehicle(&w, 150.0, 150.0, 0.0);
    let dt = v.substep().as_secs_f64();
    let mut previous = 0.0;
    let mut max_seen = 0.0f64;
    // Steering flips between beyond-limit extremes at awkward intervals, some commands asking for a slower rate,
    // some for a faster one than the actuator has.
    for (i, (angle, rate)) in [
        (1.0, 0.0),
        (-2.0, 5.0),
        (0.6, 0.2),
        (-0.1, 0.0),
        (3.0, 0.0),
        (-3.0, 0.3),
    ]
    .into_iter()
    .enumerate()
    {
        let mut c = cmd(2.0, angle);
        c.steering_angle_velocity = rate;
        let until = v.state().time + Duration::from_millis(2600 + 611 * i as u64 % 1700);
        let allowed = if rate == 0.0 { 0.45 } else { rate.min(0.45) };
        let (states, _) = drive(&mut v, &w, c, until);
        // The lag may still be catching up with the previous setpoint's motion for a few time constants.
        for (k, s) in states.iter().enumerate() {
            assert!(s.steering.abs() <= 0.52, "{}", s.steering);
            let rate_seen = (s.steering - previous).abs() / dt;
            assert!(rate_seen <= 0.45 + 1e-9, "{rate_seen}");
            if k > 1000 {
                assert!(
                    rate_seen <= allowed + 1e-9,
                    "{rate_seen} > {allowed} at step {k}"
                );
            }
            previous = s.steering;
            max_seen = max_seen.max(s.steering.abs());
        }
    }
    assert!(max_seen > 0.519, "the limit is reached: {max_seen}");
}

#[test]
fn speed_lags_with_its_time_constant_and_its_acceleration_limits() {
    let w = flat(200.0, 50.0, Material::Trail);
    // Unsaturated step: 63.2 % at one time constant, 86.5 % at two.
    let mut v = vehicle(&w, 10.0, 25.0, 0.0);
    let (states, _) = drive(&mut v, &w, cmd(1.0, 0.0), secs(1.0));
    let at = |t: f64| states.iter().find(|s| s.time == secs(t)).unwrap().speed;
    assert!(
        (at(0.5) - (1.0 - (-1.0f64).exp())).abs() < 1e-9,
        "{}",
        at(0.5)
    );
    assert!(
        (at(1.0) - (1.0 - (-2.0f64).exp())).abs() < 1e-9,
        "{}",
        at(1.0)
    );

    // A step to full speed is held to 3 m/s² at first.
    let mut v = vehicle(&w, 10.0, 25.0, 0.0);
    let (states, _) = drive(&mut v, &w, cmd(9.0, 0.0), secs(12.0));
    let at = |t: f64| states.iter().find(|s| s.time == secs(t)).unwrap().speed;
    assert!((at(0.5) - 1.5).abs() < 1e-9, "{}", at(0.5));
    assert!(
        (at(12.0) - 6.0).abs() < 1e-6,
        "clamped to 6 m/s: {}",
        at(12.0)
    );
    // Braking with a requested deceleration of 1 m/s².
    let mut slow = cmd(0.0, 0.0);
    slow.acceleration = 1.0;
    let (states, _) = drive(&mut v, &w, slow, secs(14.0));
    let last = states.last().unwrap().speed;
    assert!((last - 4.0).abs() < 1e-6, "{last}");
    // Reverse is limited to 2 m/s.
    let (states, _) = drive(&mut v, &w, cmd(-5.0, 0.0), secs(30.0));
    assert!((states.last().unwrap().speed + 2.0).abs() < 1e-6);
}

#[test]
fn without_commands_for_a_quarter_second_it_brakes_to_a_stop_and_says_so() {
    let w = flat(200.0, 50.0, Material::Trail);
    let mut v = vehicle(&w, 10.0, 25.0, 0.0);
    assert!(v.state().watchdog_tripped, "no command yet");
    let (_, events) = drive(&mut v, &w, cmd(4.0, 0.1), secs(5.0));
    assert_eq!(events[0].kind, EventKind::WatchdogCleared);
    // The last command came at 4.95 s.
    let mut states = Vec::new();
    let mut events = Vec::new();
    while v.state().time < secs(7.0) {
        let t = v.state().time + v.substep();
        events.extend(v.advance_to(&w, t));
        states.push(*v.state());
    }
    assert_eq!(
        events,
        [VehicleEvent {
            time: secs(5.2),
            kind: EventKind::WatchdogTripped
        }]
    );
    let at = |t: f64| *states.iter().find(|s| s.time >= secs(t)).unwrap();
    assert!(!at(5.2).watchdog_tripped && at(5.201).watchdog_tripped);
    let v0 = at(5.2).speed;
    assert!(v0 > 3.9, "{v0}");
    // 5 m/s² of braking stops it in v0 / 5 seconds, and it stays put.
    let stop = 5.2 + v0 / 5.0;
    assert!(at(stop - 0.01).speed > 0.0);
    assert_eq!(at(stop + 0.002).speed, 0.0);
    let parked = at(stop + 0.002);
    let end = states.last().unwrap();
    assert_eq!((parked.x, parked.y, parked.yaw), (end.x, end.y, end.yaw));
    assert!(end.watchdog_tripped);
    // A fresh command clears it.
    v.command(cmd(1.0, 0.0), secs(7.0)).unwrap();
    let events = v.advance_to(&w, secs(7.1));
    assert_eq!(events[0].kind, EventKind::WatchdogCleared);
    assert!(v.state().speed > 0.0 && !v.state().watchdog_tripped);
}

#[test]
fn on_a_tilted_plane_roll_and_pitch_are_the_planes() {
    // Rises 0.2 m per metre east and falls 0.1 m per metre north.
    let (gx, gy) = (0.2, -0.1);
    let w = world(60.0, 60.0, Material::ShortGrass, |x, y| gx * x + gy * y);
    let normal = Vector3::new(-gx, -gy, 1.0).normalize();
    for yaw in [0.0, 0.7, std::f64::consts::FRAC_PI_2, 2.5, -2.0] {
        let s = *vehicle(&w, 30.0, 30.0, yaw).state();
        let r = s.orientation();
        // The body's up axis is the plane's normal, and its forward axis lies in the plane along the heading.
        assert!((r * Vector3::z() - normal).norm() < 1e-6, "yaw {yaw}");
        let forward = r * Vector3::x();
        assert!(forward.dot(&normal).abs() < 1e-6);
        assert!((forward.y.atan2(forward.x) - yaw).abs() < 1e-6);
        assert!((s.z - (gx * 30.0 + gy * 30.0)).abs() < 1e-4, "{}", s.z);
    }
    // Axis-aligned headings by hand: facing east the nose is up the 0.2 slope (REP 103: negative pitch) and the
    // left (north) side is down 0.1 per metre (negative roll).
    let east = *vehicle(&w, 30.0, 30.0, 0.0).state();
    assert!((east.pitch + 0.2f64.atan()).abs() < 1e-6, "{}", east.pitch);
    let expected_roll = (-0.1 / (1.0f64 + 0.04 + 0.01).sqrt()).asin();
    assert!((east.roll - expected_roll).abs() < 1e-6, "{}", east.roll);
    let single = world(60.0, 60.0, Material::ShortGrass, |x, _| 0.2 * x);
    let north = *vehicle(&single, 30.0, 30.0, std::f64::consts::FRAC_PI_2).state();
    assert!((north.roll + 0.2f64.atan()).abs() < 1e-6 && north.pitch.abs() < 1e-6);
}

#[test]
fn driving_up_a_ramp_pitches_the_nose_up_and_reports_roll_and_pitch_rates() {
    // Flat until x = 40, then a 0.1 ramp.
    let w = world(120.0, 30.0, Material::Trail, |x, _| {
        0.1 * (x - 40.0).max(0.0)
    });
    let mut v = vehicle(&w, 20.0, 15.0, 0.0);
    let (states, events) = drive(&mut v, &w, cmd(3.0, 0.0), secs(20.0));
    assert!(events.iter().all(|e| e.kind == EventKind::WatchdogCleared));
    let last = states.last().unwrap();
    assert!((last.pitch + 0.1f64.atan()).abs() < 1e-5, "{}", last.pitch);
    // Crossing the kink, the pitch rate is negative (nose coming up).
    assert!(states.iter().any(|s| s.pitch_rate < -0.01));
    assert!(states.iter().all(|s| s.roll.abs() < 1e-9));
}

#[test]
fn map_edges_stop_the_vehicle_with_an_event_and_it_can_back_out() {
    let w = flat(60.0, 20.0, Material::ShortGrass);
    let mut v = vehicle(&w, 40.0, 10.0, 0.0);
    let (states, events) = drive(&mut v, &w, cmd(3.0, 0.0), secs(15.0));
    let edges: Vec<_> = events
        .iter()
        .filter(|e| e.kind == EventKind::MapEdge)
        .collect();
    assert_eq!(edges.len(), 1, "{events:?}");
    let last = states.last().unwrap();
    assert!(last.at_map_edge && last.speed.abs() < 0.05, "{last:?}");
    // The front wheels are on the last cell; nothing left the map.
    assert!(last.x + 3.0 < 60.0 && last.x + 3.0 > 59.9, "{}", last.x);
    let (states, _) = drive(&mut v, &w, cmd(-1.0, 0.0), secs(18.0));
    let last = states.last().unwrap();
    assert!(!last.at_map_edge && last.speed < -0.5);
    assert!(
        Vehicle::new(
            VehicleParams::default(),
            &w,
            Pose2 {
                x: 58.0,
                y: 10.0,
                yaw: 0.0
            },
            Duration::ZERO
        )
        .is_err()
    );
}

#[test]
fn lethal_ground_is_reported_on_entry_and_exit() {
    let mut w = flat(120.0, 20.0, Material::Trail);
    // A water crossing from x = 50 to 55.
    for row in 0..w.materials.height {
        for col in 100..110 {
            *w.materials.get_mut(col, row).unwrap() = Material::Water;
        }
    }
    let mut v = vehicle(&w, 20.0, 10.0, 0.0);
    let (_, events) = drive(&mut v, &w, cmd(4.0, 0.0), secs(20.0));
    let kinds: Vec<_> = events.iter().map(|e| e.kind).collect();
    assert_eq!(
        kinds,
        [
            EventKind::WatchdogCleared,
            EventKind::EnteredLethal(Lethal::Material(Material::Water)),
            EventKind::LeftLethal
        ]
    );
    // Steep ground is lethal too.
    let steep = world(60.0, 20.0, Material::Rock, |x, _| 0.6 * x);
    let s = *vehicle(&steep, 30.0, 10.0, 0.0).state();
    assert!(matches!(s.lethal, Some(Lethal::Slope(a)) if (a - 0.6f64.atan()).abs() < 1e-5));
}

#[test]
fn bad_parameters_and_commands_are_refused_one_line_per_key() {
    let params = VehicleParams {
        wheelbase_m: -3.0,
        substep_s: 0.5,
        ..Default::default()
    };
    let err = params.validate().unwrap_err();
    let keys: Vec<_> = err.0.iter().map(|p| p.key).collect();
    assert_eq!(keys, ["wheelbase_m", "substep_s"]);
    assert_eq!(err.to_string().lines().count(), 2);
    let parsed: VehicleParams = serde_json::from_str(r#"{"max_speed_m_s": 4.0}"#).unwrap();
    assert_eq!(parsed.max_speed_m_s, 4.0);
    assert_eq!(parsed.wheelbase_m, 3.0);
    assert!(serde_json::from_str::<VehicleParams>(r#"{"max_sped": 4.0}"#).is_err());

    let w = flat(20.0, 20.0, Material::Trail);
    let mut v = vehicle(&w, 5.0, 10.0, 0.0);
    assert!(v.command(cmd(f64::NAN, 0.0), Duration::ZERO).is_err());
}
