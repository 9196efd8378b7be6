//! `cargo xtask prior-ablation`: what each choice of the prior costs or buys, on one training world of
//! `cargo xtask dataset`, scored against its truth by `farsight prior quality`: the lethal classifier off,
//! twice the drives, and VFM patches of half the ground size. Each variant is its own prior folder beside
//! the world's; the table goes to DATA/eval/prior_ablation.md and the README.

use std::path::Path;

use anyhow::{Context, Result};

use crate::dataset::{
    MAX_DISTANCE_M, MIN_DISTANCE_M, SPLITS, register_args, replace_between, step, world_dir,
};
use crate::root;

/// The training world the variants are built on.
const WORLD: u64 = 11;

pub fn prior_ablation(out: &Path, farsight: &Path, ort: &Path) -> Result<()> {
    let train = &SPLITS[0];
    let world = world_dir(out, train, WORLD);
    let base = world.join("prior");
    let dir = out.join("ablation").join(format!("world_{WORLD}"));
    let s = |p: &Path| p.display().to_string();
    let (satellite, dem) = (s(&world.join("satellite.tif")), s(&world.join("dem.tif")));
    let truth = s(&world.join("truth/traversability.npy"));
    let step = |done: &Path, args: &[&str]| step(farsight, ort, done, args);
    let copy = |from: &Path, names: &[&str], to: &Path| -> Result<()> {
        std::fs::create_dir_all(to)?;
        for name in names {
            if !to.join(name).exists() {
                std::fs::copy(from.join(name), to.join(name))
                    .with_context(|| format!("{}/{name}", from.display()))?;
            }
        }
        Ok(())
    };
    let fit = |prior: &Path| -> Result<()> {
        let p = s(prior);
        let fit = [
            "prior",
            "fit",
            "--satellite",
            &satellite,
            "--dir",
            &p,
            "--dem",
            &dem,
        ];
        step(&prior.join("traversability.npy"), &fit)?;
        let quality = ["prior", "quality", "--dir", &p, "--truth", &truth];
        step(&prior.join("quality.json"), &quality)
    };

    // The lethal classifier off: the same passable registration, no lethal evidence.
    let no_classifier = dir.join("no_lethal_classifier");
    copy(
        &base,
        &["registered.npy", "features.npy", "features.json"],
        &no_classifier,
    )?;
    fit(&no_classifier)?;

    // Twice the drives: as many again, with another seed, in the same world.
    let more = dir.join("more_drives");
    let seed = (WORLD * 10 + 1).to_string();
    let drives = train.drives.to_string();
    let record = [
        "record",
        "--world-seed",
        &WORLD.to_string(),
        "--seed",
        &seed,
        "--drives",
        &drives,
        "--camera",
        train.camera,
        "--min-distance",
        MIN_DISTANCE_M,
        "--max-distance",
        MAX_DISTANCE_M,
        "-o",
        &s(&more),
    ];
    step(&more.join("drives.json"), &record)?;
    let doubled = dir.join("twice_the_drives");
    let doubled_s = s(&doubled);
    let bags: Vec<String> = (0..train.drives)
        .flat_map(|i| {
            [
                world.join(format!("drive_{i:02}")),
                more.join(format!("drive_{i:02}")),
            ]
        })
        .map(|b| s(&b))
        .collect();
    step(
        &doubled.join("registered.npy"),
        &register_args(&satellite, &doubled_s, &bags),
    )?;
    copy(&base, &["features.npy", "features.json"], &doubled)?;
    fit(&doubled)?;

    // Half-size patches: the image resampled so that a DINOv2 patch covers 3.5 m, not 7 m.
    let patches = dir.join("patches_3.5m");
    copy(&base, &["registered.npy", "lethal.npy"], &patches)?;
    let features = [
        "prior",
        "features",
        "--satellite",
        &satellite,
        "--patch-ground-m",
        "3.5",
        "-o",
        &s(&patches),
    ];
    step(&patches.join("features.npy"), &features)?;
    fit(&patches)?;

    let mut table = String::from(
        "| prior of training world 11 | lethal AUROC ↑ | lethal recall ↑ | lethal precision ↑ | passable ρ ↑ | overall ρ ↑ |\n\
         | --- | ---: | ---: | ---: | ---: | ---: |\n",
    );
    for (name, prior) in [
        (
            "as in the dataset: 3 drives, 7 m patches, lethal classifier",
            &base,
        ),
        ("lethal classifier off (DEM slopes only)", &no_classifier),
        ("twice the drives (6)", &doubled),
        ("patches of 3.5 m", &patches),
    ] {
        let q: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(prior.join("quality.json"))?)?;
        let f = |k: &str| q[k].as_f64().map_or("–".into(), |v| format!("{v:.2}"));
        table += &format!(
            "| {name} | {} | {} | {} | {} | {} |\n",
            f("lethal_auroc"),
            f("lethal_recall"),
            f("lethal_precision"),
            f("passable_spearman"),
            f("overall_spearman")
        );
    }
    std::fs::create_dir_all(out.join("eval"))?;
    std::fs::write(out.join("eval").join("prior_ablation.md"), &table)?;
    let readme = root().join("README.md");
    let text = replace_between(&std::fs::read_to_string(&readme)?, "prior-ablation", &table)?;
    std::fs::write(&readme, text)?;
    println!("{table}");
    Ok(())
}
