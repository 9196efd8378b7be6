//! Issue 7's tools end to end through the `farsight` binary on a small simulated world: `record` a
//! demonstration, build its prior, `label` it, cache its `features`, `train` ours and both baselines, and
//! `eval` them against the simulator's ground truth.

mod common;

use common::farsight;
use std::path::Path;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn record_label_train_and_evaluate_a_small_world() {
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
        "40",
        "--max-distance",
        "60",
        "--time-limit",
        "40",
        "-o",
        s(&world),
    ]);
    let drives: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(world.join("drives.json")).unwrap()).unwrap();
    assert_eq!(drives[0]["summary"]["reached_goal"], true, "{drives}");
    for file in [
        "satellite.tif",
        "dem.tif",
        "world.yaml",
        "camera.json",
        "truth/traversability.npy",
    ] {
        assert!(world.join(file).exists(), "{file}");
    }

    let (sat, bag, prior) = (
        world.join("satellite.tif"),
        world.join("drive_00"),
        world.join("prior"),
    );
    farsight(&[
        "prior",
        "register",
        "--satellite",
        s(&sat),
        "--bag",
        s(&bag),
        "-o",
        s(&prior),
    ]);
    farsight(&[
        "prior",
        "features",
        "--satellite",
        s(&sat),
        "--dim",
        "8",
        "-o",
        s(&prior),
    ]);
    farsight(&[
        "prior",
        "fit",
        "--satellite",
        s(&sat),
        "--dir",
        s(&prior),
        "--dem",
        s(&world.join("dem.tif")),
        "--inducing",
        "64",
    ]);
    let labels = world.join("labels");
    farsight(&[
        "label",
        "--satellite",
        s(&sat),
        "--prior",
        s(&prior),
        "--bag",
        s(&bag),
        "--radius",
        "40",
        "--goals",
        "32",
        "--camera-pitch",
        "0.1",
        "-o",
        s(&labels),
    ]);
    farsight(&["features", "--dataset", s(&labels)]);
    let cache: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(labels.join("features.json")).unwrap())
            .unwrap();
    assert_eq!(
        (cache["channels"].as_u64(), cache["height"].as_u64()),
        (Some(384), Some(9))
    );

    let mut models = Vec::new();
    for method in ["lrn", "dos", "ours"] {
        let out = dir.path().join(method);
        farsight(&[
            "train",
            "--dataset",
            s(&labels),
            "--method",
            method,
            "--epochs",
            "2",
            "--batch-size",
            "4",
            "-o",
            s(&out),
        ]);
        let history: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("history.json")).unwrap())
                .unwrap();
        assert_eq!(
            history["history"].as_array().unwrap().len(),
            2,
            "{method}: {history}"
        );
        assert!(out.join("loss_curve.png").exists());
        let onnx = std::fs::read(out.join("decoder.onnx")).unwrap();
        // The exported model says how it was trained (its metadata), not "untrained".
        assert!(
            onnx.windows(method.len()).any(|w| w == method.as_bytes()),
            "{method}: the ONNX metadata does not name the method"
        );
        models.push(format!("{method}={}", out.join("decoder.onnx").display()));
    }

    let eval = dir.path().join("eval");
    let split = format!("test={}", labels.display());
    let mut args = vec!["eval", "--split", &split, "--horizon", "10", "-o", s(&eval)];
    for m in &models {
        args.extend(["--model", m]);
    }
    let stdout = farsight(&args);
    for row in [
        "AUROC",
        "AUPRC",
        "F1",
        "Precision",
        "Recall",
        "Heading error",
        "MHD",
    ] {
        assert!(stdout.contains(row), "no {row} row in\n{stdout}");
    }
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(eval.join("metrics.json")).unwrap()).unwrap();
    for method in ["lrn", "dos", "ours", "NFE"] {
        let m = &metrics["test"][method];
        assert!(
            m["goal_conditioned_samples"].as_u64().unwrap() > 0,
            "{method}: {m}"
        );
        let e = m["heading_error_rad"].as_f64().unwrap();
        assert!((0.0..=std::f64::consts::PI).contains(&e), "{method}: {e}");
    }
    assert!(metrics["test"]["ours"]["positive_pixels"].as_u64().unwrap() > 0);
    for png in [
        "auroc.png",
        "heading_recall.png",
        "heading_error.png",
        "mhd.png",
    ] {
        assert!(eval.join(png).exists(), "{png}");
    }
}
