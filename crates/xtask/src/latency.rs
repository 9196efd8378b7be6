//! `cargo xtask latency`: the graph's camera frame → `/viking/cmd` latency on this machine, with the VFM at
//! 224×126 and at 448×252. Causal lockstep makes each frame's command wait for that frame to pass through every
//! node (radio_features, salon_costmap and affordance_head, frontier_selector, mppi_controller), and viking_sim
//! reports the wall time from sending each frame to its command; one drive of the 60 m trail course per size.
//! Writes OUT/latency.md and the README's table between its `latency` markers.

use std::path::Path;

use anyhow::{Context, Result};
use serde_json::Value;

use crate::dataset::replace_between;
use crate::{root, run, sim_launch};

const COURSE: &str = "courses/test/trail_60m.yaml";
/// VFM input sizes [px]: this CPU's default, and the paper's (a GPU's).
const SIZES: [[u32; 2]; 2] = [[224, 126], [448, 252]];

pub fn latency(out: &Path, bin: &Path, ort: &Path, limit_s: u64) -> Result<()> {
    let mut rows = Vec::new();
    for [w, h] in SIZES {
        let dir = out.join(format!("vfm_{w}x{h}"));
        std::fs::create_dir_all(&dir)?;
        eprintln!("xtask: driving {COURSE} with the VFM at {w}×{h}");
        let log = std::fs::File::create(dir.join("drive.log"))?;
        let mut launch = sim_launch(bin, ort, Path::new(COURSE), &dir, limit_s);
        launch
            .arg(format!("vfm_width:={w}"))
            .arg(format!("vfm_height:={h}"))
            .stdout(log.try_clone()?)
            .stderr(log);
        run(&mut launch)?;
        let file = dir.join("trail_60m.json");
        let report: Value = serde_json::from_str(&std::fs::read_to_string(&file)?)
            .with_context(|| format!("{}: not an episode report", file.display()))?;
        let l = &report["answer_latency"];
        let field = |key: &str| {
            l[key].as_f64().with_context(|| {
                format!(
                    "{}: no answer_latency.{key} (not lockstep?)",
                    file.display()
                )
            })
        };
        let latency = Latency {
            samples: field("samples")? as usize,
            p50_s: field("p50_s")?,
            p95_s: field("p95_s")?,
            max_s: field("max_s")?,
        };
        rows.push((
            [w, h],
            latency,
            report["time_s"].as_f64().unwrap_or(f64::NAN),
        ));
    }
    let table = table(&rows);
    std::fs::write(out.join("latency.md"), &table)?;
    println!("{table}");
    let readme_path = root().join("README.md");
    let readme = std::fs::read_to_string(&readme_path)?;
    std::fs::write(&readme_path, replace_between(&readme, "latency", &table)?)?;
    Ok(())
}

/// viking_sim's `answer_latency` (farsight_courses::Latency) [s].
struct Latency {
    samples: usize,
    p50_s: f64,
    p95_s: f64,
    max_s: f64,
}

fn table(rows: &[([u32; 2], Latency, f64)]) -> String {
    let ms = |s: f64| format!("{:.0}", s * 1e3);
    let mut t = String::from(
        "| VFM input | Frames | p50 [ms] | p95 [ms] | max [ms] | Wall per second driven |\n| --- | ---: | ---: | ---: | ---: | ---: |\n",
    );
    for ([w, h], l, time_s) in rows {
        // Ten frames per second of episode time, each waited for: the slowdown against real time.
        let per_second = l.p50_s * 10.0;
        t += &format!(
            "| DINOv2-S/14 {w}×{h} | {} | {} | {} | {} | {per_second:.1} s (p50 × 10 Hz; {time_s:.1} s driven) |\n",
            l.samples,
            ms(l.p50_s),
            ms(l.p95_s),
            ms(l.max_s)
        );
    }
    t
}
