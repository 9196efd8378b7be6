//! Replays are bit-identical: the same commands at the same times give the same states and readings, whether
//! the commands are queued one by one or all at once, and whether time advances in substeps or in sample ticks.

mod common;

use common::{ORIGIN, secs, world};
use farsight_vehicle::{
    DriveCommand, EventKind, Gps, GpsParams, Imu, ImuParams, OdometryParams, Pose2, Vehicle,
    VehicleParams, VehicleState,
};
use farsight_world::{Material, World};
use std::time::Duration;

fn hills() -> World {
    let mut w = world(240.0, 240.0, Material::Trail, |x, y| {
        2.0 * (x / 17.0).sin() * (y / 23.0).cos() + 0.3 * (x / 5.0).sin()
    });
    let patch = [
        Material::Trail,
        Material::ShortGrass,
        Material::TallGrass,
        Material::Brush,
        Material::Rock,
    ];
    for row in 0..w.materials.height {
        for col in 0..w.materials.width {
            w.materials.data[row * w.materials.width + col] =
                patch[(col / 20 + row / 30) % patch.len()];
        }
    }
    w
}

/// A scripted, irregular command sequence with a gap long enough to trip the watchdog.
fn script() -> Vec<(Duration, DriveCommand)> {
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut t = 0u64;
    let mut out = Vec::new();
    while t < 30_000_000_000 {
        let cmd = DriveCommand {
            steering_angle: 1.2 * next() - 0.6,
            steering_angle_velocity: if next() < 0.5 { 0.0 } else { next() },
            speed: 7.0 * next() - 1.0,
            acceleration: if next() < 0.5 { 0.0 } else { 4.0 * next() },
        };
        out.push((Duration::from_nanos(t), cmd));
        // 40–160 ms apart, off the substep grid; once a 400 ms gap.
        t += if out.len() == 100 {
            400_000_000
        } else {
            40_000_000 + (next() * 120e6) as u64
        };
    }
    out
}

fn state_bits(s: &VehicleState, out: &mut Vec<u64>) {
    out.push(s.time.as_nanos() as u64);
    let f = [
        s.x,
        s.y,
        s.z,
        s.roll,
        s.pitch,
        s.yaw,
        s.speed,
        s.steering,
        s.acceleration,
        s.roll_rate,
        s.pitch_rate,
        s.yaw_rate,
        s.roughness_m,
    ];
    out.extend(f.map(f64::to_bits));
    out.push(
        u64::from(s.watchdog_tripped)
            | u64::from(s.at_map_edge) << 1
            | u64::from(s.lethal.is_some()) << 2,
    );
}

/// Runs the script, sampling every sensor at every IMU tick; returns every bit of every state and reading.
fn run(all_commands_first: bool, substep_by_substep: bool) -> (Vec<u64>, Vec<EventKind>) {
    let w = hills();
    let start = Pose2 {
        x: 120.0,
        y: 120.0,
        yaw: 0.3,
    };
    let mut v = Vehicle::new(VehicleParams::default(), &w, start, Duration::ZERO).unwrap();
    let mut imu = Imu::new(ImuParams::default(), 11).unwrap();
    let mut gps = Gps::new(GpsParams::default(), ORIGIN, 12).unwrap();
    let odom = OdometryParams::default();
    let mut commands = script().into_iter().peekable();
    if all_commands_first {
        for (t, c) in commands.by_ref() {
            v.command(c, t).unwrap();
        }
    }
    let mut bits = Vec::new();
    let mut events = Vec::new();
    for tick in 1..=3000u32 {
        let now = imu.period() * tick;
        while let Some((t, c)) = commands.next_if(|(t, _)| *t <= now) {
            v.command(c, t).unwrap();
        }
        if substep_by_substep {
            while v.state().time < now {
                events.extend(v.advance_to(&w, v.state().time + v.substep()));
            }
        } else {
            events.extend(v.advance_to(&w, now));
        }
        state_bits(v.state(), &mut bits);
        let r = imu.sample(v.state());
        for a in [
            &r.orientation[..],
            &r.angular_velocity,
            &r.linear_acceleration,
        ] {
            bits.extend(a.iter().map(|x| x.to_bits()));
        }
        if tick % 10 == 0 {
            let f = gps.sample(v.state());
            bits.extend([f.latitude_deg, f.longitude_deg, f.altitude_m].map(f64::to_bits));
            let o = odom.reading(v.state());
            bits.extend(
                o.position
                    .iter()
                    .chain(&o.orientation)
                    .chain(&o.angular_velocity)
                    .map(|x| x.to_bits()),
            );
        }
    }
    assert!(v.state().time == secs(30.0));
    (bits, events.iter().map(|e| e.kind).collect())
}

#[test]
fn the_same_commands_give_bit_identical_states_and_readings() {
    let a = run(false, false);
    assert_eq!(a, run(false, false));
    assert_eq!(
        a,
        run(true, true),
        "queueing and slicing of time must not matter"
    );
    assert_eq!(a, run(true, false));
    // The script exercised the model: the watchdog tripped in the gap and the drive resumed.
    let tripped =
        a.1.iter()
            .filter(|k| **k == EventKind::WatchdogTripped)
            .count();
    assert_eq!(tripped, 1, "{:?}", a.1);
}
