//! Bad input is refused before any training step, one error each that names what is wrong; the loss curve
//! is a PNG with both series and the loss's parts.

use farsight_heading::{HeadingBins, HeadingTable, Intrinsics, Mount};
use farsight_train::{
    EpochLosses, Losses, Method, Samples, TrainError, TrainParams, loss_curve_png, predict, train,
};

fn table(width: u32, height: u32) -> HeadingTable {
    let camera = Intrinsics {
        fx: 10.0,
        fy: 10.0,
        cx: f64::from(width) / 2.0 - 0.5,
        cy: f64::from(height) / 2.0 - 0.5,
        width,
        height,
    };
    let bins = HeadingBins {
        count: 8,
        min: -std::f64::consts::FRAC_PI_2,
        max: std::f64::consts::FRAC_PI_2,
    };
    HeadingTable::new(camera, &Mount::from_rpy(0.0, 0.0, 0.0), bins).unwrap()
}

/// Four good samples of 2 channels at 2×3 (an 8×12 heatmap), 8 bins.
fn samples() -> Samples {
    let n = 4;
    Samples {
        features: (0..n * 12).map(|i| i as f32 / 48.0).collect(),
        n,
        channels: 2,
        height: 2,
        width: 3,
        heading_labels: (0..n * 24).map(|i| (i % 5) as f32 / 4.0).collect(),
        demonstrated_bin: vec![Some(3), None, Some(4), Some(2)],
        image_targets: Some(vec![0; n * 96]),
        drive: vec!["a.bag".into(); n],
    }
}

/// DOS with no neighbours left out of the hinge: the 62° camera sees 4 of the 8 bins of 22.5°.
const DOS: Method = Method::Dos {
    rank_weight: 1.0,
    margin: 0.1,
    sigma_bins: 1.0,
    exclude_bins: 0,
};

fn error(samples: &Samples, method: Method, params: &TrainParams) -> String {
    train(samples, &table(12, 8), &method, params, None, &mut |_| {})
        .unwrap_err()
        .to_string()
}

#[test]
fn each_bad_input_gives_one_clear_error() {
    let ok = TrainParams {
        epochs: 1,
        ..Default::default()
    };
    let mut s = samples();
    s.features[13] = f32::NAN;
    assert_eq!(
        error(&s, Method::OURS, &ok),
        "features of sample 1 hold a non-finite value (NaN) at index 1"
    );

    let mut s = samples();
    s.heading_labels.pop();
    assert_eq!(
        error(&s, Method::OURS, &ok),
        "heading labels: 95 values, expected 96"
    );
    let mut s = samples();
    s.heading_labels[24 + 2] = -1.0;
    assert_eq!(
        error(&s, Method::OURS, &ok),
        "heading label A* of sample 1, bin 2 is -1: expected a finite value >= 0, or NaN outside the view"
    );

    let empty = Samples { n: 0, ..samples() };
    assert_eq!(error(&empty, Method::OURS, &ok), "no samples to train on");

    let zero_batch = TrainParams {
        batch_size: 0,
        ..ok.clone()
    };
    assert_eq!(
        error(&samples(), Method::OURS, &zero_batch),
        "batch_size = 0: expected at least 1"
    );
    let all_held_out = TrainParams {
        validation_fraction: 1.0,
        ..ok.clone()
    };
    assert_eq!(
        error(&samples(), Method::OURS, &all_held_out),
        "validation_fraction = 1: expected a value in [0, 1)"
    );

    let mut s = samples();
    s.features.truncate(40);
    assert_eq!(
        error(&s, Method::OURS, &ok),
        "features: 40 values, expected 48"
    );
    let no_targets = Samples {
        image_targets: None,
        ..samples()
    };
    assert_eq!(
        error(&no_targets, Method::LRN, &ok),
        "LRN trains on image targets, and the samples have none"
    );
    let mut s = samples();
    s.image_targets.as_mut().unwrap()[100] = 255;
    assert_eq!(
        error(&s, Method::LRN, &ok),
        "image target of sample 1, pixel 4 is 255: expected 0 or 1"
    );
    let mut s = samples();
    s.drive.pop();
    assert_eq!(error(&s, Method::OURS, &ok), "drives: 3 values, expected 4");
    let mut s = samples();
    s.demonstrated_bin[2] = Some(8);
    assert_eq!(
        error(&s, DOS, &ok),
        "demonstrated bin 8 of sample 2: there are 8 bins"
    );
    assert_eq!(
        error(&samples(), Method::DOS, &ok),
        "exclude_bins = 3: expected a value that leaves each bin in view a rival further away"
    );
    let flat = Method::Dos {
        rank_weight: 1.0,
        margin: 0.1,
        sigma_bins: 0.0,
        exclude_bins: 0,
    };
    assert_eq!(
        error(&samples(), flat, &ok),
        "sigma_bins = 0: expected a finite value > 0"
    );
    assert_eq!(
        error(&samples(), Method::Lrn { pos_weight: 0.0 }, &ok),
        "pos_weight = 0: expected a finite value > 0"
    );
    assert_eq!(
        train(
            &samples(),
            &table(16, 8),
            &Method::OURS,
            &ok,
            None,
            &mut |_| {}
        )
        .unwrap_err()
        .to_string(),
        "the heading table is for a 16x8 heatmap, the decoder makes 12x8 from 4x the features"
    );

    // DOS skips the sample without a demonstration and says so; with none left there is nothing to train.
    let trained = train(&samples(), &table(12, 8), &DOS, &ok, None, &mut |_| {}).unwrap();
    assert_eq!(trained.skipped, 1);
    let undemonstrated = Samples {
        demonstrated_bin: vec![None; 4],
        ..samples()
    };
    assert!(matches!(
        train(&undemonstrated, &table(12, 8), &DOS, &ok, None, &mut |_| {}),
        Err(TrainError::NoTrainingSamples { skipped: 4, .. })
    ));

    let decoder = farsight_decoder::Decoder::untrained(2, 0);
    assert_eq!(
        predict(&decoder, &[0.0; 12], 3, 2, 2)
            .unwrap_err()
            .to_string(),
        "features have 3 channels, the decoder takes 2"
    );
    assert_eq!(
        predict(&decoder, &[0.0; 13], 2, 2, 3)
            .unwrap_err()
            .to_string(),
        "features: 13 values, expected 12"
    );
}

#[test]
fn the_loss_curve_is_a_png_with_both_series_and_the_parts() {
    let losses = |total: f32| Losses {
        total,
        parts: vec![("emd", 0.7 * total), ("regulariser", 0.3 * total)],
    };
    let history: Vec<EpochLosses> = (1..=12)
        .map(|epoch| EpochLosses {
            epoch,
            train: losses(1e-3 / epoch as f32),
            validation: Some(losses(1.2e-3 / (epoch as f32).sqrt())),
            seconds: 1.0,
        })
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("loss.png");
    loss_curve_png(&history, "ours", &path).unwrap();
    let img = image::open(&path).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (960, 600));
    let count = |rgb: [u8; 3]| img.pixels().filter(|p| p.0 == rgb).count();
    assert!(count([31, 119, 180]) > 500, "the training curve is drawn");
    assert!(count([255, 127, 14]) > 500, "the validation curve is drawn");
    for (rgb, what) in [
        ([44, 160, 44], "training EMD"),
        ([214, 39, 40], "validation EMD"),
        ([148, 103, 189], "training regulariser"),
        ([140, 86, 75], "validation regulariser"),
    ] {
        assert!(count(rgb) > 500, "the {what} curve is drawn");
    }
    assert!(count([0, 0, 0]) > 1000, "axes and text are drawn");
    assert_eq!(
        loss_curve_png(&[], "ours", &path).unwrap_err().to_string(),
        "history = []: expected at least one epoch"
    );
}
