//! `farsight compare-labels`: how far one dataset's frontier labels are from another's on the same images —
//! the prior's labels against the oracle's (the same pipeline on the true map), which is what the prior's
//! quality costs the learning before any decoder is trained.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use clap::Args;
use farsight_eval::Tolerant;
use serde::Deserialize;

use crate::features::read_index;

/// Compare the frontier bins P_k of two labelled datasets of the same drives, image by image
#[derive(Debug, Args)]
pub struct CompareLabelsCommand {
    /// The labels to judge (`farsight label` output)
    #[arg(long)]
    dataset: PathBuf,
    /// The labels taken as right (e.g. the oracle's, labelled on truth/)
    #[arg(long)]
    reference: PathBuf,
    /// A frontier bin counts as matched when one of the other side lies within this many bins
    #[arg(long, default_value_t = 2)]
    tolerance_bins: usize,
}

#[derive(Debug, Deserialize)]
struct Row {
    row: usize,
    bag: PathBuf,
    stamp_ns: i64,
}

/// A dataset's labels and each image's row in them, by bag and stamp.
struct Labelled {
    rows: HashMap<(PathBuf, i64), usize>,
    labels: ndarray::Array3<f32>,
}

fn read_labelled(dataset: &Path) -> anyhow::Result<Labelled> {
    let rows: Vec<Row> = read_index(dataset)?;
    let labels: ndarray::Array3<f32> = ndarray_npy::read_npy(dataset.join("labels.npy"))
        .with_context(|| format!("{}/labels.npy", dataset.display()))?;
    let rows = rows
        .into_iter()
        .map(|r| ((r.bag, r.stamp_ns), r.row))
        .collect();
    Ok(Labelled { rows, labels })
}

impl CompareLabelsCommand {
    pub fn run(self) -> anyhow::Result<()> {
        let Labelled { rows, labels } = read_labelled(&self.dataset)?;
        let Labelled {
            rows: reference_rows,
            labels: reference,
        } = read_labelled(&self.reference)?;
        if labels.shape()[2] != reference.shape()[2] {
            bail!(
                "{} bins against {} in the reference",
                labels.shape()[2],
                reference.shape()[2]
            );
        }
        let (mut counts, mut images) = (Tolerant::default(), 0usize);
        for (key, &row) in &rows {
            let Some(&other) = reference_rows.get(key) else {
                continue;
            };
            // Bins both label in view; P_k > 0 is a frontier.
            let (mut pred, mut truth) = (Vec::new(), Vec::new());
            for b in 0..labels.shape()[2] {
                let both = labels[[row, 0, b]].is_finite() && reference[[other, 0, b]].is_finite();
                pred.push(both && labels[[row, 1, b]] > 0.0);
                truth.push(both && reference[[other, 1, b]] > 0.0);
            }
            counts += Tolerant::from(&pred, &truth, self.tolerance_bins)?;
            images += 1;
        }
        if images == 0 {
            bail!(
                "{} and {} share no image (bag and stamp)",
                self.dataset.display(),
                self.reference.display()
            );
        }
        let json = serde_json::json!({
            "dataset": self.dataset,
            "reference": self.reference,
            "images": images,
            "tolerance_bins": self.tolerance_bins,
            "frontier_bins_per_image": counts.predictions as f64 / images as f64,
            "reference_frontier_bins_per_image": counts.truths as f64 / images as f64,
            "precision": counts.precision(),
            "recall": counts.recall(),
        });
        let text = serde_json::to_string_pretty(&json)?;
        let path = self.dataset.join("agreement.json");
        std::fs::write(&path, &text).with_context(|| format!("cannot write {}", path.display()))?;
        println!("{text}");
        Ok(())
    }
}
