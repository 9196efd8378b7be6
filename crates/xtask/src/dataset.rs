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
/// out-of-distribution split: another camera (a narrow 47° lens instead of the Viking's 94°, higher, pitched further down) in another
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
        camera: "narrow",
        camera_pitch: 0.14,
        world_params: Some("params/worlds/ood_terrain.yaml"),
    },
];

/// Straight distance from a drive's start to its goal [m]: long enough to leave the trail network's
/// obvious branches behind, short enough for ~1 min drives.
pub const MIN_DISTANCE_M: &str = "100";
pub const MAX_DISTANCE_M: &str = "200";

/// Goals on a circle of this radius: R ≫ H = 20 m, inside the 512 m worlds.
const RADIUS_M: &str = "150";

/// Goals on the circle: 1.4° apart, as the heading bins are.
const GOALS: &str = "256";

/// The prior-based labels (ours) and the ablation's labels from the true map (ours-oracle: the same pipeline
/// on evaluation-only data, never the default), beside each other in every world folder.
pub const LABELS: &str = "labels";
pub const ORACLE_LABELS: &str = "labels_oracle";

/// The labelled dataset folders (`labels` or `labels_oracle`) of a split.
pub fn datasets(out: &Path, split: &Split, labels: &str) -> Vec<PathBuf> {
    split
        .seeds
        .iter()
        .map(|seed| world_dir(out, split, *seed).join(labels))
        .collect()
}

pub fn world_dir(out: &Path, split: &Split, seed: u64) -> PathBuf {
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

/// `farsight ARGS` unless `done` exists (so that an interrupted run resumes).
pub fn step(farsight: &Path, ort: &Path, done: &Path, args: &[&str]) -> Result<()> {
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
}

/// `farsight prior register` of `bags` on `satellite` into `out`.
pub fn register_args<'a>(satellite: &'a str, out: &'a str, bags: &'a [String]) -> Vec<&'a str> {
    let mut args = vec!["prior", "register", "--satellite", satellite, "-o", out];
    for bag in bags {
        args.extend(["--bag", bag.as_str()]);
    }
    args
}

fn world(out: &Path, farsight: &Path, ort: &Path, split: &Split, seed: u64) -> Result<()> {
    let dir = world_dir(out, split, seed);
    let step = |done: &Path, args: &[&str]| step(farsight, ort, done, args);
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
    step(
        &prior.join("registered.npy"),
        &register_args(&satellite, &prior_s, &bags),
    )?;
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
    step(
        &prior.join("quality.json"),
        &[
            "prior",
            "quality",
            "--dir",
            &prior_s,
            "--truth",
            &s(&dir.join("truth/traversability.npy")),
        ],
    )?;
    let pitch = split.camera_pitch.to_string();
    // Ours-oracle is trained on the training worlds only; held-out worlds need no oracle labels.
    let mut sources = vec![(LABELS, prior_s.clone())];
    if split.name == "train" {
        sources.push((ORACLE_LABELS, s(&dir.join("truth"))));
    }
    for (name, source) in sources {
        let labels = dir.join(name);
        let labels_s = s(&labels);
        let mut label = vec![
            "label",
            "--satellite",
            &satellite,
            "--prior",
            &source,
            "--radius",
            RADIUS_M,
            "--goals",
            GOALS,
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
    }
    // What the prior costs the labels: its frontiers against the oracle's on the same images.
    if split.name == "train" {
        let (labels, oracle) = (dir.join(LABELS), dir.join(ORACLE_LABELS));
        step(
            &labels.join("agreement.json"),
            &[
                "compare-labels",
                "--dataset",
                &s(&labels),
                "--reference",
                &s(&oracle),
            ],
        )?;
    }
    Ok(())
}

/// The decoders compared, in the tables' column order: the column's name, `farsight train --method`, and the
/// labels it learns from. Ours-oracle is the ablation that tells the prior's quality from the rest of the chain.
pub const MODELS: [(&str, &str, &str); 4] = [
    ("LRN", "lrn", LABELS),
    ("DOS", "dos", LABELS),
    ("Ours", "ours", LABELS),
    ("Ours-oracle", "ours", ORACLE_LABELS),
];

/// affordance_head's default decoder (params/affordance_head.yaml), replaced by the chosen ours.
const DEFAULT_DECODER: &str =
    "crates/farsight_decoder/trained/affordance_decoder_dinov2_vits14.onnx";

/// λ_reg of eq. 9 tried for ours; the one with the lowest validation EMD (held-out training drives, never the
/// test worlds) is used for ours and ours-oracle.
const LAMBDA_SWEEP: [&str; 3] = ["0", "1e-7", "1e-6"];

/// Trains every decoder on the training split and evaluates them and NFE on the held-out splits (Tables I
/// and II), then writes the tables, the prior-quality table and the charts into the README.
pub fn evaluate(out: &Path, farsight: &Path, ort: &Path, epochs: usize) -> Result<()> {
    let train = &SPLITS[0];
    let train_model = |dir: &Path, method: &str, labels: &str, extra: &[&str]| -> Result<PathBuf> {
        let onnx = dir.join("decoder.onnx");
        if onnx.exists() {
            eprintln!("xtask: {} exists", onnx.display());
            return Ok(onnx);
        }
        let mut command = Command::new(farsight);
        command
            .current_dir(root())
            .env("ORT_DYLIB_PATH", ort)
            .args(["train", "--method", method, "--epochs", &epochs.to_string()])
            .args(extra)
            .arg("-o")
            .arg(dir);
        for dataset in datasets(out, train, labels) {
            command.arg("--dataset").arg(dataset);
        }
        run(&mut command)?;
        Ok(onnx)
    };
    let mut sweep =
        String::from("| λ_reg | best validation EMD | its epoch |\n| ---: | ---: | ---: |\n");
    let mut best: Option<(f64, &str)> = None;
    for lambda in LAMBDA_SWEEP {
        let dir = out.join("models").join(format!("ours_lambda_{lambda}"));
        train_model(&dir, "ours", LABELS, &["--lambda-reg", lambda])?;
        let (emd, epoch) = best_validation_emd(&dir.join("history.json"))?;
        sweep += &format!("| {lambda} | {emd:.4e} | {epoch} |\n");
        if best.is_none_or(|(b, _)| emd < b) {
            best = Some((emd, lambda));
        }
    }
    let (_, lambda) = best.context("an empty λ_reg sweep")?;
    // The chosen ours is the graph's default decoder, and its loss curve the README's.
    let chosen = out.join("models").join(format!("ours_lambda_{lambda}"));
    std::fs::copy(chosen.join("decoder.onnx"), root().join(DEFAULT_DECODER))?;
    std::fs::copy(
        chosen.join("loss_curve.png"),
        root().join("docs/img/train_loss_ours.png"),
    )?;
    sweep += &format!("\nChosen: λ_reg = {lambda} (lowest validation EMD).\n");
    std::fs::create_dir_all(out.join("eval"))?;
    std::fs::write(out.join("eval").join("lambda_sweep.md"), &sweep)?;
    let mut models = Vec::new();
    for (column, method, labels) in MODELS {
        let onnx = match (column, method) {
            ("Ours", _) => out
                .join("models")
                .join(format!("ours_lambda_{lambda}"))
                .join("decoder.onnx"),
            (_, "ours") => train_model(
                &out.join("models").join(column.to_lowercase()),
                method,
                labels,
                &["--lambda-reg", lambda],
            )?,
            _ => train_model(
                &out.join("models").join(column.to_lowercase()),
                method,
                labels,
                &[],
            )?,
        };
        models.push(format!("{column}={}", onnx.display()));
    }
    let eval = out.join("eval");
    let mut command = Command::new(farsight);
    command
        .current_dir(root())
        .env("ORT_DYLIB_PATH", ort)
        .arg("eval")
        .arg("-o")
        .arg(&eval);
    for split in &SPLITS[1..] {
        let list: Vec<String> = datasets(out, split, LABELS)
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
    run(&mut command)?;
    publish(out, &eval)
}

/// The README's results come from here, never typed: the tables of `farsight eval` and the priors' quality
/// between the README's markers, the charts into docs/img/.
fn publish(out: &Path, eval: &Path) -> Result<()> {
    let tables = std::fs::read_to_string(eval.join("tables.md"))
        .with_context(|| format!("{}/tables.md", eval.display()))?;
    let quality = prior_quality_table(out)?;
    std::fs::write(eval.join("prior_quality.md"), &quality)?;
    let readme_path = root().join("README.md");
    let mut readme = std::fs::read_to_string(&readme_path)?;
    let sweep = std::fs::read_to_string(eval.join("lambda_sweep.md"))?;
    for (marker, text) in [
        ("eval-tables", &tables),
        ("prior-quality", &quality),
        ("lambda-sweep", &sweep),
    ] {
        readme = replace_between(&readme, marker, text)?;
    }
    std::fs::write(&readme_path, readme)?;
    for entry in std::fs::read_dir(eval)? {
        let path = entry?.path();
        if path.extension().is_some_and(|e| e == "png") {
            let name = format!(
                "eval_{}",
                path.file_name().unwrap_or_default().to_string_lossy()
            );
            std::fs::copy(&path, root().join("docs/img").join(name))?;
        }
    }
    eprintln!(
        "xtask: README.md tables and docs/img/eval_*.png updated from {}",
        eval.display()
    );
    Ok(())
}

/// The lowest validation EMD of a `farsight train --method ours` run and its epoch (1-based).
fn best_validation_emd(history: &Path) -> Result<(f64, u64)> {
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(history)?)?;
    json["history"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|e| Some((e["validation"]["emd"].as_f64()?, e["epoch"].as_u64()?)))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .with_context(|| format!("{}: no validation EMD", history.display()))
}

/// `text` in place of what stands between `<!-- NAME -->` and `<!-- /NAME -->`.
pub fn replace_between(document: &str, name: &str, text: &str) -> Result<String> {
    let (open, close) = (format!("<!-- {name} -->"), format!("<!-- /{name} -->"));
    let (Some(start), Some(end)) = (document.find(&open), document.find(&close)) else {
        anyhow::bail!("README.md lacks the markers {open} … {close}");
    };
    Ok(format!(
        "{}{open}\n{}\n{close}{}",
        &document[..start],
        text.trim(),
        &document[end + close.len()..]
    ))
}

/// One row per world: what `farsight prior quality` measured of its prior against the truth.
fn prior_quality_table(out: &Path) -> Result<String> {
    let mut table = String::from(
        "| split | world | registered pixels | true lethal | lethal AUROC ↑ | lethal recall ↑ | lethal precision ↑ | passable ρ ↑ | overall ρ | label precision ±2 ↑ | label recall ±2 ↑ |\n\
         | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n",
    );
    for split in &SPLITS {
        for &seed in split.seeds {
            let prior = world_dir(out, split, seed).join("prior");
            let q: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(prior.join("quality.json"))?)?;
            let fit: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(prior.join("prior.json"))?)?;
            // Only the training worlds have oracle labels to compare with.
            let agreement: serde_json::Value = std::fs::read_to_string(
                world_dir(out, split, seed)
                    .join(LABELS)
                    .join("agreement.json"),
            )
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .unwrap_or_default();
            let two =
                |v: &serde_json::Value| v.as_f64().map_or("–".into(), |v| format!("{v:.2}"));
            let f = |key: &str| two(&q[key]);
            table += &format!(
                "| {} | {seed} | {} | {:.1} % | {} | {} | {} | {} | {} | {} | {} |\n",
                split.name,
                fit["visited_pixels"],
                100.0 * q["true_lethal_rate"].as_f64().unwrap_or(f64::NAN),
                f("lethal_auroc"),
                f("lethal_recall"),
                f("lethal_precision"),
                f("passable_spearman"),
                f("overall_spearman"),
                two(&agreement["precision"]),
                two(&agreement["recall"]),
            );
        }
    }
    Ok(table)
}
