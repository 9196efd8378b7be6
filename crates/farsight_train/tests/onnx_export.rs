//! The trained decoder's ONNX file, run by onnxruntime-Python (`tests/peers/vfm_infer.py`), gives burn's
//! logits within 1e-5; `onnx.checker` accepts it and its metadata says how it was trained; the checkpoint
//! folder holds the best epoch's model and the losses.

use farsight_heading::{HeadingBins, HeadingTable, Intrinsics, Mount};
use farsight_train::{Method, Progress, Samples, TrainParams, logits, train};
use rand::{RngExt, SeedableRng, rngs::ChaCha8Rng};

const C: usize = 12;
// Odd sizes, so the resizes' edge clamping is exercised on both axes.
const H: usize = 5;
const W: usize = 7;

fn trained_on_random_samples(checkpoints: &std::path::Path) -> farsight_train::Trained {
    let camera = Intrinsics {
        fx: 30.0,
        fy: 30.0,
        cx: 13.5,
        cy: 9.5,
        width: 4 * W as u32,
        height: 4 * H as u32,
    };
    let bins = HeadingBins {
        count: 32,
        min: -std::f64::consts::FRAC_PI_2,
        max: std::f64::consts::FRAC_PI_2,
    };
    let table = HeadingTable::new(camera, &Mount::from_rpy(0.0, 0.1, 0.0), bins).unwrap();
    let covered = table.covered_bins();
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let n = 24;
    let mut samples = Samples {
        features: (0..n * C * H * W)
            .map(|_| rng.random::<f32>() * 2.0 - 1.0)
            .collect(),
        n,
        channels: C,
        height: H,
        width: W,
        ..Default::default()
    };
    for _ in 0..n {
        let a: Vec<f32> = covered
            .iter()
            .map(|&c| if c { rng.random() } else { f32::NAN })
            .collect();
        samples.heading_labels.extend(a.iter().chain(&a).chain(&a));
    }
    let params = TrainParams {
        epochs: 3,
        batch_size: 4,
        learning_rate: 1e-2,
        validation_fraction: 0.25,
        dataset: "random".into(),
        ..Default::default()
    };
    let mut epochs = 0;
    let trained = train(
        &samples,
        &table,
        &Method::Ours { lambda_reg: 1e-4 },
        &params,
        Some(checkpoints),
        &mut |p| epochs += usize::from(matches!(p, Progress::Epoch(_))),
    )
    .unwrap();
    assert_eq!(epochs, 3);
    trained
}

#[test]
fn onnx_runtime_runs_the_trained_decoder_as_burn_does() {
    let dir = tempfile::tempdir().unwrap();
    let trained = trained_on_random_samples(dir.path());
    let decoder = &trained.decoder;
    let initial = farsight_decoder::Decoder::untrained(C, 0);
    let moved = decoder.convs[1]
        .weight
        .iter()
        .zip(&initial.convs[1].weight)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f32::max);
    assert!(moved > 1e-3, "training moved the weights ({moved})");

    let model = dir.path().join("trained.onnx");
    std::fs::write(&model, decoder.to_onnx()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let mut worst = 0.0f32;
    for _ in 0..3 {
        let x: Vec<f32> = (0..C * H * W)
            .map(|_| rng.random::<f32>() * 4.0 - 2.0)
            .collect();
        let ours = logits(decoder, &x, C, H, W).unwrap();
        let (input, output) = (dir.path().join("x.f32"), dir.path().join("y.f32"));
        std::fs::write(
            &input,
            x.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>(),
        )
        .unwrap();
        let shape = [1, C, H, W].map(|d| d.to_string());
        let out = farsight_testkit::run_ok(
            farsight_testkit::peer("vfm_infer.py")
                .arg(&model)
                .arg(&input)
                .args(&shape)
                .arg("1")
                .arg(&output),
        );
        let reply: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(reply["shape"], serde_json::json!([1, 1, 4 * H, 4 * W]));
        let ort: Vec<f32> = std::fs::read(&output)
            .unwrap()
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
            .collect();
        assert_eq!(ort.len(), ours.len());
        assert!(ours.iter().any(|v| v.abs() > 0.1), "a non-trivial output");
        for (a, b) in ours.iter().zip(&ort) {
            worst = worst.max((a - b).abs());
        }
    }
    eprintln!("max |onnxruntime - burn| = {worst:e}");
    assert!(worst <= 1e-5, "max |onnxruntime - burn| = {worst}");
}

#[test]
fn onnx_checker_accepts_the_checkpoint_and_its_metadata_says_how_it_was_trained() {
    let dir = tempfile::tempdir().unwrap();
    let trained = trained_on_random_samples(dir.path());
    let training = trained.decoder.training.as_ref().unwrap();
    assert_eq!(
        (
            training.epochs,
            training.train_samples,
            training.validation_samples
        ),
        (3, 18, 6)
    );
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("checkpoint.json")).unwrap())
            .unwrap();
    assert_eq!(json["history"].as_array().unwrap().len(), 3);
    assert_eq!(json["best_epoch"], training.best_epoch);
    let validation = |e: &farsight_train::EpochLosses| e.validation.as_ref().unwrap().total;
    let best = trained
        .history
        .iter()
        .min_by(|a, b| validation(a).total_cmp(&validation(b)))
        .unwrap();
    assert_eq!(best.epoch, training.best_epoch);
    assert_eq!(Some(validation(best)), training.validation_loss);
    // The history holds ours' two parts, which add up to the loss.
    let parts = &json["history"][0]["validation"];
    let sum = parts["emd"].as_f64().unwrap() + parts["regulariser"].as_f64().unwrap();
    assert!(
        (sum - parts["total"].as_f64().unwrap()).abs() <= 1e-6 * sum,
        "{parts}"
    );

    let check = "import sys, onnx\nm = onnx.load(sys.argv[1])\nonnx.checker.check_model(m, full_check=True)\n\
                 meta = {p.key: p.value for p in m.metadata_props}\n\
                 print(meta['farsight.untrained'], meta['farsight.training.method'], meta['farsight.training.best_epoch'])";
    let out = farsight_testkit::run_ok(
        std::process::Command::new(farsight_testkit::python())
            .args(["-c", check])
            .arg(dir.path().join("best.onnx")),
    );
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        format!(
            "false ours (EMD, eq. 9, lambda_reg = 0.0001) {}",
            training.best_epoch
        )
    );
}
