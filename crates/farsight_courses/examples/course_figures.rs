//! Judges every course file in a folder and writes, per course, the top-down figure (optimal path in cyan, the
//! straight baseline in orange, the nearest-trail baseline in magenta, interventions as red crosses) and the
//! three episode reports as JSON.
//!
//! `cargo run --release -p farsight_courses --example course_figures -- COURSES_DIR FIGURE_DIR [REPORT_DIR]`

use std::path::PathBuf;

use farsight_courses::{Course, Evaluation, ProtocolParams};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let usage = "usage: course_figures COURSES_DIR FIGURE_DIR [REPORT_DIR]";
    let courses = PathBuf::from(args.next().ok_or(usage)?);
    let figures = PathBuf::from(args.next().ok_or(usage)?);
    let reports = args.next().map(PathBuf::from);
    std::fs::create_dir_all(&figures)?;
    let mut files: Vec<PathBuf> = std::fs::read_dir(&courses)?
        .map(|e| e.map(|e| e.path()))
        .collect::<Result<_, _>>()?;
    files.retain(|f| f.extension().is_some_and(|e| e == "yaml"));
    files.sort();
    for file in files {
        let course = Course::load(&file)?;
        let eval = Evaluation::run(
            &course,
            course.world()?,
            course.lethal_slope_rad(),
            ProtocolParams::default(),
        )?;
        eval.figure(0.5)
            .save(&figures.join(format!("{}.png", course.name)))?;
        if let Some(dir) = &reports {
            std::fs::create_dir_all(dir)?;
            for r in [&eval.expert, &eval.straight, &eval.nearest_trail] {
                std::fs::write(
                    dir.join(format!("{}_{}.json", course.name, r.driver)),
                    r.to_json(),
                )?;
            }
        }
        let summary = |r: &farsight_courses::EpisodeReport| {
            format!(
                "{:?} in {:.0} s, {} interventions",
                r.outcome,
                r.time_s,
                r.interventions.len()
            )
        };
        println!(
            "{}: {:.0} m straight, optimal {:.0} m; expert {}; straight {}; nearest trail {}",
            course.name,
            course.straight_distance_m(),
            eval.referee.optimal.length_m,
            summary(&eval.expert),
            summary(&eval.straight),
            summary(&eval.nearest_trail),
        );
    }
    Ok(())
}
