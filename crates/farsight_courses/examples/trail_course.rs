//! Finds a short course for the end-to-end graph test: start on a trail, goal a given distance further along
//! the same trail, the trail nearly straight in between (so the goal heading stays on it) and the straight
//! driver arriving without intervention. Prints the course file.
//!
//! `cargo run --release -p farsight_courses --example trail_course -- NAME [SEED] [DISTANCE_M] > courses/test/NAME.yaml`

use farsight_courses::evaluate::failed;
use farsight_courses::{Course, Evaluation, Point2, Pose2, ProtocolParams, WorldSource};
use farsight_world::{WorldParams, generate};

/// Largest distance of the trail from the start–goal chord [m]: within half a trail width.
const MAX_BEND_M: f64 = 1.2;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let name = args
        .next()
        .ok_or("usage: trail_course NAME [SEED] [DISTANCE_M]")?;
    let seed: u64 = args.next().map_or(Ok(7), |s| s.parse())?;
    let distance: f64 = args.next().map_or(Ok(60.0), |s| s.parse())?;
    let params = WorldParams {
        seed,
        ..WorldParams::default()
    };
    let generated = generate(&params)?;
    let round = |v: f64| (v * 10.0).round() / 10.0;
    for trail in &generated.trails.trails {
        let mut s = 10.0;
        while s + distance < trail.length_m() - 5.0 {
            let (a, b) = (trail.point_at(s), trail.point_at(s + distance));
            let chord = [b[0] - a[0], b[1] - a[1]];
            let length = chord[0].hypot(chord[1]);
            let bend = (0..=60)
                .map(|i| {
                    let p = trail.point_at(s + distance * f64::from(i) / 60.0);
                    ((p[0] - a[0]) * chord[1] - (p[1] - a[1]) * chord[0]).abs() / length
                })
                .fold(0.0, f64::max);
            s += 5.0;
            if bend > MAX_BEND_M {
                continue;
            }
            let course = Course {
                name: name.clone(),
                world: WorldSource::Procedural(params.clone()),
                start: Pose2 {
                    x: round(a[0]),
                    y: round(a[1]),
                    yaw: (chord[1].atan2(chord[0]) * 1000.0).round() / 1000.0,
                },
                goal: Point2 {
                    x: round(b[0]),
                    y: round(b[1]),
                },
                // The expert's time at 4 m/s, twice over, and a minute for the operator.
                time_limit_s: (2.0 * distance / 4.0 / 10.0).ceil() * 10.0 + 60.0,
                goal_tolerance_m: 5.0,
            };
            let eval = Evaluation::run(
                &course,
                generated.world.clone(),
                params.lethal_slope_rad,
                ProtocolParams::default(),
            )?;
            if failed(&eval.expert) || failed(&eval.straight) {
                continue;
            }
            eprintln!(
                "seed {seed}: trail {} from station {:.0} m, bend {bend:.2} m, straight {length:.1} m",
                trail.id,
                s - 5.0
            );
            print!("{}", course.to_yaml());
            return Ok(());
        }
    }
    Err(format!("seed {seed}: no straight {distance} m stretch of trail").into())
}
