//! `cargo xtask dataset`: the simulated datasets of the offline evaluation, made by the `farsight` tools
//! exactly as a researcher would run them on logged drives. Each step is skipped when its output exists, so
//! an interrupted run resumes.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result};

use crate::{root, run};

/// A set of worlds with the same camera and terrain style.
pub struct Split {
    pub name: &'static str,
    pub seeds: &'static [u64],
    pub drives: usize,
    /// `farsight record --camera`.
    pub camera: &'static str,
    /// Camera pitch on its mount [rad] (the label pipeline's field of view depends on it).
    pub camera_pitch: f64,
    pub world_params: Option<&'static str>,
}

/// Training worlds, held-out worlds of the same kind (1 and 2 are the worlds of courses 1 and 2), and the
/// out-of-distribution split: another camera (98° field of view, higher, pitched further down) in another
/// terrain style (params/worlds/ood_terrain.yaml).
pub const SPLITS: [Split; 3] = [
    Split {
        name: "train",
        seeds: &[11, 12, 13, 14, 15],
        drives: 3,
        camera: "viking",
        camera_pitch: 0.1,
        world_params: None,
    },
    Split {
        name: "similar",
        seeds: &[1, 2],
        drives: 2,
        camera: "viking",
        camera_pitch: 0.1,
        world_params: None,
    },
    Split {
        name: "ood",
        seeds: &[21, 22],
        drives: 2,
        camera: "wide",
        camera_pitch: 0.2,
        world_params: Some("params/worlds/ood_terrain.yaml"),
    },
];

/// Straight distance from a drive's start to its goal [m]: long enough to leave the trail network's
/// obvious branches behind, short enough for ~1 min drives.
const MIN_DISTANCE_M: &str = "100";
const MAX_DISTANCE_M: &str = "200";

/// Goals on a circle of this radius: R ≫ H = 20 m, inside the 512 m worlds.
const RADIUS_M: &str = "150";

/// The labelled dataset folders of a split.
pub fn datasets(out: &Path, split: &Split) -> Vec<PathBuf> {
    split
        .seeds
        .iter()
        .map(|seed| world_dir(out, split, *seed).join("labels"))
        .collect()
}

fn world_dir(out: &Path, split: &Split, seed: u64) -> PathBuf {
    out.join(split.name).join(format!("world_{seed}"))
}

pub fn build(out: &Path, farsight: &Path, ort: &Path) -> Result<()> {
    for split in &SPLITS {
        for &seed in split.seeds {
            world(out, farsight, ort, split, seed)
                .with_context(|| format!("{} world {seed}", split.name))?;
        }
    }
    Ok(())
}

fn world(out: &Path, farsight: &Path, ort: &Path, split: &Split, seed: u64) -> Result<()> {
    let dir = world_dir(out, split, seed);
    let step = |done: &Path, args: &[&str]| -> Result<()> {
        if done.exists() {
            eprintln!("xtask: {} exists", done.display());
            return Ok(());
        }
        let mut command = Command::new(farsight);
        command
            .current_dir(root())
            .env("ORT_DYLIB_PATH", ort)
            .args(args);
        run(&mut command)
    };
    let s = |p: &Path| p.display().to_string();
    let seed_text = seed.to_string();
    let drives = split.drives.to_string();
    let mut record = vec![
        "record",
        "--world-seed",
        &seed_text,
        "--seed",
        &seed_text,
        "--drives",
        &drives,
        "--camera",
        split.camera,
        "--min-distance",
        MIN_DISTANCE_M,
        "--max-distance",
        MAX_DISTANCE_M,
    ];
    if let Some(params) = split.world_params {
        record.extend(["--world-params", params]);
    }
    let dir_s = s(&dir);
    record.extend(["-o", &dir_s]);
    // A recording cut short left bags but no drives.json: it starts again from nothing.
    if dir.exists() && !dir.join("drives.json").exists() {
        std::fs::remove_dir_all(&dir)
            .with_context(|| format!("cannot remove {}", dir.display()))?;
    }
    step(&dir.join("drives.json"), &record)?;

    let satellite = s(&dir.join("satellite.tif"));
    let prior = dir.join("prior");
    let prior_s = s(&prior);
    let bags: Vec<String> = (0..split.drives)
        .map(|i| s(&dir.join(format!("drive_{i:02}"))))
        .collect();
    let mut register = vec![
        "prior",
        "register",
        "--satellite",
        &satellite,
        "-o",
        &prior_s,
    ];
    for bag in &bags {
        register.extend(["--bag", bag]);
    }
    step(&prior.join("registered.npy"), &register)?;
    step(
        &prior.join("features.npy"),
        &[
            "prior",
            "features",
            "--satellite",
            &satellite,
            "-o",
            &prior_s,
        ],
    )?;
    let dem = s(&dir.join("dem.tif"));
    step(
        &prior.join("traversability.npy"),
        &[
            "prior",
            "fit",
            "--satellite",
            &satellite,
            "--dir",
            &prior_s,
            "--dem",
            &dem,
        ],
    )?;
    let labels = dir.join("labels");
    let labels_s = s(&labels);
    let pitch = split.camera_pitch.to_string();
    let mut label = vec![
        "label",
        "--satellite",
        &satellite,
        "--prior",
        &prior_s,
        "--radius",
        RADIUS_M,
        "--camera-pitch",
        &pitch,
        "-o",
        &labels_s,
    ];
    for bag in &bags {
        label.extend(["--bag", bag]);
    }
    step(&labels.join("dataset.json"), &label)?;
    step(
        &labels.join("features.json"),
        &["features", "--dataset", &labels_s],
    )?;
    Ok(())
}

/// The methods compared, in the tables' column order: `farsight train --method` and the column's name.
pub const METHODS: [(&str, &str); 3] = [("lrn", "LRN"), ("dos", "DOS"), ("ours", "Ours")];

/// Trains every method on the training split and evaluates them on the held-out splits (Tables I and II).
pub fn evaluate(out: &Path, farsight: &Path, ort: &Path, epochs: usize) -> Result<()> {
    let train = &SPLITS[0];
    let epochs = epochs.to_string();
    let mut models = Vec::new();
    for (method, column) in METHODS {
        let dir = out.join("models").join(method);
        let onnx = dir.join("decoder.onnx");
        if onnx.exists() {
            eprintln!("xtask: {} exists", onnx.display());
        } else {
            let mut command = Command::new(farsight);
            command
                .current_dir(root())
                .env("ORT_DYLIB_PATH", ort)
                .args(["train", "--method", method, "--epochs", &epochs, "-o"])
                .arg(&dir);
            for dataset in datasets(out, train) {
                command.arg("--dataset").arg(dataset);
            }
            run(&mut command)?;
        }
        models.push(format!("{column}={}", onnx.display()));
    }
    let mut command = Command::new(farsight);
    command
        .current_dir(root())
        .env("ORT_DYLIB_PATH", ort)
        .arg("eval")
        .arg("-o")
        .arg(out.join("eval"));
    for split in &SPLITS[1..] {
        let list: Vec<String> = datasets(out, split)
            .iter()
            .map(|d| d.display().to_string())
            .collect();
        command
            .arg("--split")
            .arg(format!("{}={}", split.name, list.join(",")));
    }
    for model in &models {
        command.arg("--model").arg(model);
    }
    run(&mut command)
}
