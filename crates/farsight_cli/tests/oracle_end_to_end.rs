//! The training chain end to end through the `farsight` binary on a small simulated world, with labels from
//! the true map (the oracle ablation, which needs no SALON samples, so a short drive suffices): `record` a
//! demonstration, `label` it on `truth/`, cache its `features`, `train` ours, `eval` it against the
//! simulator's ground truth. The decoder must have learnt the frontiers of its own world: its threshold-free
//! average precision over heading bins must clearly beat a constant predictor's, which is the base rate.

mod common;

use common::farsight;
use std::path::Path;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn a_decoder_trained_on_oracle_labels_finds_the_frontiers_of_its_world() {
    let dir = tempfile::tempdir().unwrap();
    let params = dir.path().join("small_world.yaml");
    std::fs::write(&params, "size_m: [200.0, 200.0]\nwater: 0.0\n").unwrap();
    let world = dir.path().join("world");
    farsight(&[
        "record",
        "--world-seed",
        "3",
        "--world-params",
        s(&params),
        "--drives",
        "1",
        "--min-distance",
        "50",
        "--max-distance",
        "70",
        "--time-limit",
        "40",
        "-o",
        s(&world),
    ]);
    let drives: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(world.join("drives.json")).unwrap()).unwrap();
    assert_eq!(drives[0]["summary"]["reached_goal"], true, "{drives}");

    let labels = world.join("labels_oracle");
    farsight(&[
        "label",
        "--satellite",
        s(&world.join("satellite.tif")),
        "--prior",
        s(&world.join("truth")),
        "--bag",
        s(&world.join("drive_00")),
        "--radius",
        "40",
        "--goals",
        "128",
        "--camera-pitch",
        "0.1",
        "-o",
        s(&labels),
    ]);
    farsight(&["features", "--dataset", s(&labels)]);
    // Labels compared with themselves agree exactly.
    let agreement: serde_json::Value = serde_json::from_str(&farsight(&[
        "compare-labels",
        "--dataset",
        s(&labels),
        "--reference",
        s(&labels),
    ]))
    .unwrap();
    assert_eq!(
        (
            agreement["precision"].as_f64(),
            agreement["recall"].as_f64()
        ),
        (Some(1.0), Some(1.0)),
        "{agreement}"
    );

    let model = dir.path().join("oracle");
    farsight(&[
        "train",
        "--dataset",
        s(&labels),
        "--method",
        "ours",
        "--epochs",
        "15",
        "--batch-size",
        "4",
        "--validation-fraction",
        "0",
        "-o",
        s(&model),
    ]);
    let history: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(model.join("history.json")).unwrap())
            .unwrap();
    let emd = |epoch: usize| history["history"][epoch]["train"]["emd"].as_f64().unwrap();
    assert!(emd(14) < emd(0), "training EMD did not fall: {history}");

    let eval = dir.path().join("eval");
    let split = format!("own={}", labels.display());
    let oracle = format!("Oracle={}", model.join("decoder.onnx").display());
    farsight(&[
        "eval",
        "--split",
        &split,
        "--model",
        &oracle,
        "--horizon",
        "10",
        "-o",
        s(&eval),
    ]);
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(eval.join("metrics.json")).unwrap()).unwrap();
    let bins = &metrics["splits"]["own"]["methods"]["Oracle"]["bins"];
    let (ap, auroc, base_rate) = (
        bins["average_precision"].as_f64().unwrap(),
        bins["auroc"].as_f64().unwrap(),
        bins["base_rate"].as_f64().unwrap(),
    );
    println!("over heading bins: AP {ap:.3} (base rate {base_rate:.3}), AUROC {auroc:.3}");
    // On this small open world half the bins in view hold a frontier (base rate ~0.5), so the margin a
    // decoder can win is narrower than on the datasets' worlds; 15 epochs gave AP 0.60 and AUROC 0.63 here.
    assert!(
        ap > base_rate + 0.05 && auroc > 0.55,
        "AP {ap} (AUROC {auroc}) does not beat a constant predictor's ({base_rate}, 0.5): {bins}"
    );
    assert!(eval.join("tables.md").exists() && eval.join("ap_bins.png").exists());
}
