//! Searches procedural worlds for courses that need a non-obvious decision and writes them as course files:
//! start and goal on trails, 160–350 m apart, the expert arriving untouched and both baselines failing.
//!
//! Names them `course_<FIRST_INDEX>.yaml` onwards (FIRST_INDEX defaults to 1, FIRST_SEED to 1, COUNT to 5).
//! Each course's time limit is [`time_limit_s`] of its optimal path.
//!
//! `cargo run --release -p farsight_courses --example find_courses -- OUT_DIR [FIRST_SEED] [COUNT] [FIRST_INDEX]`
//!
//! With `--retime FILE...` it instead sets the time limit of existing course files by the same rule, keeping
//! their worlds, starts and goals:
//!
//! `cargo run --release -p farsight_courses --example find_courses -- --retime courses/course_*.yaml`

use std::path::{Path, PathBuf};

use farsight_courses::course::time_limit_s;
use farsight_courses::evaluate::failed;
use farsight_courses::{Course, Evaluation, Point2, Pose2, ProtocolParams, Referee, WorldSource};
use farsight_world::generate::TrailKind;
use farsight_world::{WorldParams, generate, truth::true_cost};

/// Metres between candidate points along each trail.
const STEP_M: f64 = 30.0;
/// Straight start–goal distance band of each course in turn, so that together they span the paper's 160–350 m.
const BANDS: [[f64; 2]; 5] = [
    [170.0, 210.0],
    [210.0, 250.0],
    [250.0, 290.0],
    [290.0, 340.0],
    [170.0, 340.0],
];
/// The paper's courses were 250–400 m to drive.
const DRIVEN_M: [f64; 2] = [220.0, 420.0];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = args.next().ok_or(
        "usage: find_courses OUT_DIR [FIRST_SEED] [COUNT] [FIRST_INDEX] | find_courses --retime FILE...",
    )?;
    if out == "--retime" {
        for file in args {
            retime(Path::new(&file))?;
        }
        return Ok(());
    }
    let out = PathBuf::from(out);
    let first: u64 = args.next().map_or(Ok(1), |s| s.parse())?;
    let count: usize = args.next().map_or(Ok(5), |s| s.parse())?;
    let first_index: usize = args.next().map_or(Ok(1), |s| s.parse())?;
    std::fs::create_dir_all(&out)?;
    let mut found = 0;
    for seed in first.. {
        if found == count {
            break;
        }
        let params = WorldParams {
            seed,
            ..WorldParams::default()
        };
        let generated = generate(&params)?;
        let cost = true_cost(&generated.world, params.lethal_slope_rad);
        // Candidate points with the trail's direction there; goals are also the far ends of spurs (clearings).
        let mut points = Vec::new();
        for t in &generated.trails.trails {
            let len = t.length_m();
            let mut s = 10.0;
            while s < len - 10.0 {
                let (a, b) = (t.point_at(s - 2.0), t.point_at(s + 2.0));
                points.push((t.point_at(s), (b[1] - a[1]).atan2(b[0] - a[0])));
                s += STEP_M;
            }
        }
        let mut goals: Vec<[f64; 2]> = generated
            .trails
            .trails
            .iter()
            .filter(|t| t.kind == TrailKind::Spur)
            .map(|t| *t.points.last().expect("a trail has points"))
            .collect();
        goals.extend(points.iter().step_by(4).map(|p| p.0));
        'goals: for goal in goals {
            // Course files hold decimetres.
            let round = |v: f64| (v * 10.0).round() / 10.0;
            let goal = goal.map(round);
            let mut course = Course {
                name: format!("seed{seed}"),
                world: WorldSource::Procedural(params.clone()),
                start: Pose2 {
                    x: 0.0,
                    y: 0.0,
                    yaw: 0.0,
                },
                goal: Point2 {
                    x: goal[0],
                    y: goal[1],
                },
                time_limit_s: 0.0,
                goal_tolerance_m: 5.0,
            };
            let Ok(referee) = Referee::new(&course, &cost, ProtocolParams::default()) else {
                continue;
            };
            for &(p, heading) in &points {
                let p = p.map(round);
                let d = (goal[0] - p[0]).hypot(goal[1] - p[1]);
                let band = BANDS[found % BANDS.len()];
                if !(band[0]..=band[1]).contains(&d) {
                    continue;
                }
                // Face along the trail, the way that is nearer the goal's bearing.
                let bearing = (goal[1] - p[1]).atan2(goal[0] - p[0]);
                let yaw = if (heading - bearing).cos() >= 0.0 {
                    heading
                } else {
                    heading + std::f64::consts::PI
                };
                let yaw = (yaw.sin().atan2(yaw.cos()) * 1000.0).round() / 1000.0;
                course.start = Pose2 {
                    x: p[0],
                    y: p[1],
                    yaw,
                };
                let Some(path) = referee.field.path_from(p) else {
                    continue;
                };
                if !(DRIVEN_M[0]..=DRIVEN_M[1]).contains(&path.length_m) {
                    continue;
                }
                course.time_limit_s = time_limit_s(path.length_m);
                let eval = Evaluation::run(
                    &course,
                    generated.world.clone(),
                    params.lethal_slope_rad,
                    ProtocolParams::default(),
                )?;
                if !eval.needs_a_decision() {
                    continue;
                }
                course.name = format!("course_{}", first_index + found);
                let file = out.join(format!("{}.yaml", course.name));
                std::fs::write(&file, course.to_yaml())?;
                println!(
                    "{}: seed {seed}, {d:.0} m straight, optimal {:.0} m, limit {} s; straight {} interventions ({:?}), nearest trail {} ({:?}); failed {} {}",
                    file.display(),
                    path.length_m,
                    course.time_limit_s,
                    eval.straight.interventions.len(),
                    eval.straight.outcome,
                    eval.nearest_trail.interventions.len(),
                    eval.nearest_trail.outcome,
                    failed(&eval.straight),
                    failed(&eval.nearest_trail),
                );
                found += 1;
                break 'goals;
            }
        }
    }
    Ok(())
}

/// Sets `file`'s time limit by [`time_limit_s`] of its optimal path and says whether the course still needs a
/// decision (a longer limit may let a baseline arrive).
fn retime(file: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let mut course = Course::load(file)?;
    let world = course.world()?;
    let cost = true_cost(&world, course.lethal_slope_rad());
    // The referee's optimal path is `field.path_from(start)`, the path the search above times.
    let length_m = Referee::new(&course, &cost, ProtocolParams::default())?
        .optimal
        .length_m;
    let old = course.time_limit_s;
    course.time_limit_s = time_limit_s(length_m);
    let eval = Evaluation::run(
        &course,
        world,
        course.lethal_slope_rad(),
        ProtocolParams::default(),
    )?;
    // `to_yaml` drops comments: keep the file's header ones.
    let header: String = std::fs::read_to_string(file)?
        .lines()
        .take_while(|l| l.starts_with('#'))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(file, header + &course.to_yaml())?;
    let seed = match &course.world {
        WorldSource::Procedural(params) => params.seed.to_string(),
        WorldSource::Dem { path, .. } => path.display().to_string(),
    };
    println!(
        "{}: seed {seed}, {:.0} m straight, optimal {:.0} m, limit {old} s -> {} s; needs a decision {}",
        file.display(),
        course.straight_distance_m(),
        length_m,
        course.time_limit_s,
        eval.needs_a_decision(),
    );
    Ok(())
}
