//! `cargo xtask closed-loop`: the paper's Table III in the simulator. Every method drives every course with
//! every seed, one drive at a time, each the real graph (`launch_specs/sim.launch.yaml`) over DDS in its own
//! network namespace; then `farsight closed-loop-table` makes the table, results.json and the overlays, and the
//! README's table is rewritten from them. A drive whose episode ended is not driven again (resumable).
//!
//! The drives of record are kept in git (`results/closed_loop/drives/`, a report with a pose every 0.5 s, ~15 KB
//! a drive), because the table takes many machine-hours and each session's machine is new: what one session
//! drove, the next one tabulates with its own. Each drive's log, full picture and report stay in `OUT/raw/`.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use anyhow::{Context, Result, bail};

use crate::dataset::replace_between;
use crate::{root, run, sim_launch};

/// How a method drives: its decoder (none for NFE, `use_frontiers:=false`), whether on the true local map
/// instead of SALON's, and whether on the true frontiers instead of a decoder's (the oracle rows: what is
/// left is the frontier choice's and the controller's, or with both only the controller's).
pub struct Method {
    pub name: String,
    pub decoder: Option<PathBuf>,
    pub true_map: bool,
    pub true_frontiers: bool,
}

impl Method {
    fn new(name: &str, decoder: Option<PathBuf>, true_map: bool) -> Self {
        Self {
            name: name.to_owned(),
            decoder,
            true_map,
            true_frontiers: false,
        }
    }

    /// Its arguments of `launch_specs/sim.launch.yaml`.
    fn launch_args(&self) -> Vec<String> {
        let mut args = match &self.decoder {
            _ if self.true_frontiers => vec!["true_frontiers:=true".to_owned()],
            Some(decoder) => vec![format!("decoder_path:={}", decoder.display())],
            None => vec!["use_frontiers:=false".to_owned()],
        };
        if self.true_map {
            args.extend([
                "true_costmap:=true".to_owned(),
                "costmap_topic:=/oracle/costmap".to_owned(),
            ]);
            // On the true map only a decoder needs the VFM. Without one, oracle_frontiers answers each frame
            // (for NFE only as the lockstep's clock: its scores are not used), which is cheaper than
            // radio_features and salon_costmap, whose outputs nobody would read.
            if self.decoder.is_none() {
                args.push("perception:=false".to_owned());
                if !self.true_frontiers {
                    args.push("true_frontiers:=true".to_owned());
                }
            }
        }
        args
    }
}

/// Ours (the trained default decoder), LRN and DOS (from `cargo xtask evaluate`), NFE, the three oracle rows
/// on the true local map (NFE, ours, the true frontiers), then `extra`.
pub fn methods(data: &Path, extra: &[String]) -> Result<Vec<Method>> {
    let ours = root().join("crates/farsight_decoder/trained/affordance_decoder_dinov2_vits14.onnx");
    let mut methods = vec![
        Method::new("Ours", Some(ours.clone()), false),
        Method::new("LRN", Some(data.join("models/lrn/decoder.onnx")), false),
        Method::new("DOS", Some(data.join("models/dos/decoder.onnx")), false),
        Method::new("NFE", None, false),
        Method::new("NFE-true-map", None, true),
        Method::new("Ours-true-map", Some(ours), true),
        Method {
            true_frontiers: true,
            ..Method::new("True-frontiers-true-map", None, true)
        },
    ];
    for arg in extra {
        let (name, decoder) = arg
            .split_once('=')
            .with_context(|| format!("--model {arg:?}: expected NAME=DECODER.onnx"))?;
        methods.push(Method::new(name, Some(PathBuf::from(decoder)), false));
    }
    Ok(methods)
}

/// What `cargo xtask closed-loop` drives: every course × seed × method (of those named in `only`, if any),
/// each drive cut after `limit_s` of wall time.
pub struct Plan {
    pub courses: Vec<PathBuf>,
    pub seeds: Vec<u64>,
    pub methods: Vec<Method>,
    pub only: Vec<String>,
    pub limit_s: u64,
    /// Rewrite the README's Table III and docs/img/ from the result.
    pub publish: bool,
}

/// Drives each drive of `plan` not in `out/drives/<method>/seed_<n>/` yet (its log and picture into
/// `out/raw/…`), then tabulates every method driven so far.
pub fn closed_loop(out: &Path, farsight: &Path, ort: &Path, plan: &Plan) -> Result<()> {
    let Plan {
        courses,
        seeds,
        methods,
        only,
        limit_s,
        publish: to_readme,
    } = plan;
    let limit_s = *limit_s;
    if let Some(unknown) = only.iter().find(|o| !methods.iter().any(|m| &m.name == *o)) {
        let names: Vec<&str> = methods.iter().map(|m| m.name.as_str()).collect();
        bail!("--only {unknown}: no such method (there are {names:?})");
    }
    let driven: Vec<&Method> = methods
        .iter()
        .filter(|m| only.is_empty() || only.contains(&m.name))
        .collect();
    // Only the methods driven need their decoders: `--only NFE` runs before `cargo xtask evaluate`.
    for m in &driven {
        if let Some(d) = &m.decoder
            && !d.exists()
        {
            bail!(
                "{}: no decoder at {} (LRN's and DOS's come from `cargo xtask evaluate`)",
                m.name,
                d.display()
            );
        }
    }
    let bin = farsight.parent().context("the farsight binary's folder")?;
    let drives = out.join("drives");
    let raw = out.join("raw");
    let total = courses.len() * seeds.len() * driven.len();
    let progress = indicatif::ProgressBar::new(total as u64).with_style(
        indicatif::ProgressStyle::with_template(
            "{prefix} [{bar:30}] {pos}/{len} drives, {elapsed} ({eta} left) {msg}",
        )?
        .progress_chars("=> "),
    );
    progress.set_prefix("closed loop");
    for course in courses {
        let name = course
            .file_stem()
            .and_then(|s| s.to_str())
            .with_context(|| format!("{}: not a course file", course.display()))?;
        for &seed in seeds {
            for &method in &driven {
                progress.set_message(format!("{} {name} seed {seed}", method.name));
                let at = Path::new(&method.name).join(format!("seed_{seed}"));
                let record = drives.join(&at).join(format!("{name}.json"));
                if finished(&record).is_none() {
                    let dir = raw.join(&at);
                    std::fs::create_dir_all(&dir)?;
                    drive(bin, ort, course, seed, method, &dir, limit_s)?;
                    let Some(report) = finished(&dir.join(format!("{name}.json"))) else {
                        bail!(
                            "{} on {name}, seed {seed}: no finished episode (cut short by --limit-s, or the graph failed); see {}",
                            method.name,
                            dir.join(format!("{name}.log")).display()
                        );
                    };
                    std::fs::create_dir_all(drives.join(&at))?;
                    std::fs::write(&record, serde_json::to_string(&report)?)?;
                }
                progress.inc(1);
            }
        }
    }
    progress.finish();

    let mut table = Command::new(farsight);
    table
        .current_dir(root())
        .arg("closed-loop-table")
        .arg("--drives")
        .arg(&drives)
        .arg("-o")
        .arg(out);
    // Every method driven so far, not only this run's.
    for m in methods.iter().filter(|m| drives.join(&m.name).is_dir()) {
        table.arg("--method").arg(&m.name);
    }
    for c in courses {
        table.arg("--course").arg(c);
    }
    run(&mut table)?;
    if *to_readme {
        publish(out)
    } else {
        eprintln!(
            "xtask: the README keeps its table (only all ten courses in results/closed_loop replace it)"
        );
        Ok(())
    }
}

/// The report at `path` if it is an episode that ended (at the goal or the time limit): viking_sim also writes
/// an unfinished one when a run is interrupted, and that drive is driven again.
fn finished(path: &Path) -> Option<serde_json::Value> {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|text| serde_json::from_str::<serde_json::Value>(&text).ok())
        .filter(|r| r["outcome"] != "unfinished")
}

/// A pose of the track every this many seconds keeps a drive's report small enough for git (it draws the same
/// overlay).
const REPORT_EVERY_S: f64 = 0.5;

/// One drive: the launch in a fresh network namespace, its log in `dir/<course>.log`.
fn drive(
    bin: &Path,
    ort: &Path,
    course: &Path,
    seed: u64,
    method: &Method,
    dir: &Path,
    limit_s: u64,
) -> Result<()> {
    let name = course.file_stem().unwrap_or_default().to_string_lossy();
    let log = std::fs::File::create(dir.join(format!("{name}.log")))?;
    let mut launch = sim_launch(bin, ort, course, dir, limit_s);
    launch
        .arg(format!("noise_seed:={seed}"))
        .arg(format!("report_every_s:={REPORT_EVERY_S}"))
        .args(method.launch_args())
        .stdout(Stdio::from(log.try_clone()?))
        .stderr(Stdio::from(log));
    // `timeout` (124) cuts a drive short; viking_sim still writes the unfinished report on SIGINT.
    let status = launch.status()?;
    if !status.success() && status.code() != Some(124) {
        eprintln!(
            "xtask: {} on {name}, seed {seed} ended with {status}",
            method.name
        );
    }
    Ok(())
}

/// The table into the README between its `closed-loop` markers, the overlays into docs/img/.
fn publish(out: &Path) -> Result<()> {
    let tables = std::fs::read_to_string(out.join("tables.md"))?;
    let readme_path = root().join("README.md");
    let readme = std::fs::read_to_string(&readme_path)?;
    std::fs::write(
        &readme_path,
        replace_between(&readme, "closed-loop", &tables)?,
    )?;
    for entry in std::fs::read_dir(out)? {
        let path = entry?.path();
        let name = path.file_name().unwrap_or_default().to_string_lossy();
        if name.starts_with("overlay_") && name.ends_with(".png") {
            std::fs::copy(
                &path,
                root().join("docs/img").join(format!("closed_loop_{name}")),
            )?;
        }
    }
    eprintln!(
        "xtask: README.md Table III and docs/img/closed_loop_overlay_*.png updated from {}",
        out.display()
    );
    Ok(())
}
