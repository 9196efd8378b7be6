//! The ten default courses in `courses/` at the repository root (worlds 1–5 and 31–35, none a training
//! world): each is 160–350 m from start to goal, has an optimal path that the expert drives untouched, a time
//! limit of three optimal drives and a minute, and defeats both baselines (driving straight, and following
//! the nearest trail greedily). This fails when the generator's worlds change under the courses: rerun the
//! `find_courses` example then.

use std::path::PathBuf;

use farsight_courses::course::time_limit_s;
use farsight_courses::evaluate::failed;
use farsight_courses::{Course, Evaluation, Outcome, ProtocolParams};

fn course_files() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../courses");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "yaml"))
        .collect();
    files.sort();
    files
}

#[test]
fn every_default_course_needs_a_decision() {
    let files = course_files();
    assert_eq!(files.len(), 10, "{files:?}");
    for file in files {
        let course = Course::load(&file).unwrap();
        let d = course.straight_distance_m();
        assert!((160.0..=350.0).contains(&d), "{}: {d:.0} m", course.name);
        let world = course.world().unwrap();
        let eval = Evaluation::run(
            &course,
            world,
            course.lethal_slope_rad(),
            ProtocolParams::default(),
        )
        .unwrap();
        let optimal = &eval.referee.optimal;
        let end = optimal.points.last().unwrap();
        assert_eq!(*end, [course.goal.x, course.goal.y]);
        assert!(optimal.length_m >= d, "{}", course.name);
        assert_eq!(
            course.time_limit_s,
            time_limit_s(optimal.length_m),
            "{}: rerun `find_courses --retime`",
            course.name
        );
        assert_eq!(
            eval.expert.outcome,
            Outcome::Goal,
            "{}: {:?}",
            course.name,
            eval.expert.interventions
        );
        assert!(
            eval.expert.interventions.is_empty(),
            "{}: {:?}",
            course.name,
            eval.expert.interventions
        );
        assert!(
            failed(&eval.straight),
            "{}: driving straight succeeds",
            course.name
        );
        assert!(
            failed(&eval.nearest_trail),
            "{}: following the nearest trail succeeds",
            course.name
        );
    }
}
