//! The exported decoder is an independent check of its own export: ONNX Runtime runs the file and its output
//! equals a plain-Rust evaluation of the same layers within 1e-5; `onnx.checker` accepts it; the core runs it.

use affordance_head::{AffordanceHead, Decoder, HeadParams, OrtDecoder};
use farsight_decoder::{Conv2d, Decoder as Layers, UPSAMPLE};

/// Same-padded stride-1 convolution, CHW.
fn conv(c: &Conv2d, x: &[f32], h: usize, w: usize) -> Vec<f32> {
    let (k, pad) = (c.kernel, c.kernel / 2);
    let mut y = vec![0.0f32; c.out_channels * h * w];
    for o in 0..c.out_channels {
        for r in 0..h {
            for q in 0..w {
                let mut acc = c.bias[o] as f64;
                for i in 0..c.in_channels {
                    for dr in 0..k {
                        for dq in 0..k {
                            let (rr, qq) = (
                                (r + dr) as isize - pad as isize,
                                (q + dq) as isize - pad as isize,
                            );
                            if rr < 0 || qq < 0 || rr >= h as isize || qq >= w as isize {
                                continue;
                            }
                            let wgt = c.weight[((o * c.in_channels + i) * k + dr) * k + dq];
                            acc += f64::from(wgt)
                                * f64::from(x[(i * h + rr as usize) * w + qq as usize]);
                        }
                    }
                }
                y[(o * h + r) * w + q] = acc as f32;
            }
        }
    }
    y
}

/// Bilinear ×2 with half-pixel centres, source coordinates clamped to the image (ONNX Resize linear,
/// half_pixel; PyTorch `align_corners=False`).
fn upsample2(x: &[f32], channels: usize, h: usize, w: usize) -> Vec<f32> {
    let taps = |out: usize, n: usize| {
        let src = ((out as f64 + 0.5) / 2.0 - 0.5).max(0.0);
        let i0 = (src.floor() as usize).min(n - 1);
        (i0, (i0 + 1).min(n - 1), src - i0 as f64)
    };
    let mut y = vec![0.0f32; channels * 4 * h * w];
    for c in 0..channels {
        for r in 0..2 * h {
            let (r0, r1, fr) = taps(r, h);
            for q in 0..2 * w {
                let (q0, q1, fq) = taps(q, w);
                let at = |rr: usize, qq: usize| f64::from(x[(c * h + rr) * w + qq]);
                let top = at(r0, q0) * (1.0 - fq) + at(r0, q1) * fq;
                let bottom = at(r1, q0) * (1.0 - fq) + at(r1, q1) * fq;
                y[(c * 2 * h + r) * 2 * w + q] = (top * (1.0 - fr) + bottom * fr) as f32;
            }
        }
    }
    y
}

fn reference(layers: &Layers, x: &[f32], h: usize, w: usize) -> Vec<f32> {
    let relu = |v: Vec<f32>| v.into_iter().map(|a| a.max(0.0)).collect::<Vec<_>>();
    let [c0, c1, c2] = &layers.convs;
    let a = upsample2(&relu(conv(c0, x, h, w)), c0.out_channels, h, w);
    let b = upsample2(
        &relu(conv(c1, &a, 2 * h, 2 * w)),
        c1.out_channels,
        2 * h,
        2 * w,
    );
    conv(c2, &b, 4 * h, 4 * w)
}

fn export(channels: usize, seed: u64) -> (Layers, tempfile::NamedTempFile) {
    let layers = Layers::untrained(channels, seed);
    let file = tempfile::Builder::new().suffix(".onnx").tempfile().unwrap();
    std::fs::write(file.path(), layers.to_onnx()).unwrap();
    (layers, file)
}

#[test]
fn onnx_runtime_output_equals_the_reference_layers() {
    let (layers, file) = export(12, 5);
    let mut decoder = OrtDecoder::load(
        file.path(),
        1,
        &farsight_testkit::onnxruntime_library()
            .display()
            .to_string(),
    )
    .unwrap();
    assert_eq!(decoder.channels(), 12);
    assert!(
        decoder.is_untrained(),
        "the metadata marks the seeded placeholder"
    );
    let (h, w) = (5, 7);
    let x: Vec<f32> = (0..12 * h * w)
        .map(|i| ((i * 37 % 101) as f32 / 50.0) - 1.0)
        .collect();
    let out = decoder.logits(&x, h, w).unwrap();
    assert_eq!((out.height, out.width), (UPSAMPLE * h, UPSAMPLE * w));
    let expected = reference(&layers, &x, h, w);
    let worst = out
        .values
        .iter()
        .zip(&expected)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f32::max);
    assert!(worst <= 1e-5, "max |ort - reference| = {worst}");
    assert!(
        expected.iter().any(|v| v.abs() > 0.1),
        "a non-trivial output"
    );
}

#[test]
fn onnx_checker_accepts_the_export() {
    let (_, file) = export(384, 0);
    let python = farsight_testkit::python();
    let check = "import sys, onnx\nm = onnx.load(sys.argv[1])\nonnx.checker.check_model(m, full_check=True)\n\
                 assert m.opset_import[0].version == 17\n\
                 assert {p.key: p.value for p in m.metadata_props}['farsight.untrained'] == 'true'\nprint('ok')";
    let has_onnx = std::process::Command::new(&python)
        .args(["-c", "import onnx"])
        .status()
        .unwrap()
        .success();
    if !has_onnx {
        eprintln!("SKIP: the venv has no onnx package");
        return;
    }
    let out = farsight_testkit::run_ok(
        std::process::Command::new(python)
            .args(["-c", check])
            .arg(file.path()),
    );
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), "ok");
}

#[test]
fn the_core_runs_the_exported_decoder_and_refuses_other_channel_counts() {
    let (_, file) = export(16, 1);
    let decoder = OrtDecoder::load(
        file.path(),
        1,
        &farsight_testkit::onnxruntime_library()
            .display()
            .to_string(),
    )
    .unwrap();
    let mut head = AffordanceHead::new(&HeadParams::default(), decoder);
    let mut map = farsight_msgs::FeatureMap {
        channels: 16,
        height: 8,
        width: 10,
        stride: 14,
        ..Default::default()
    };
    map.camera_info.width = 140;
    map.camera_info.height = 112;
    map.camera_info.k = [100.0, 0.0, 69.5, 0.0, 100.0, 55.5, 0.0, 0.0, 1.0];
    map.data = (0..16 * 80).map(|i| (i % 13) as f32 / 13.0).collect();
    let out = head.on_features(&map).unwrap();
    assert_eq!((out.heatmap.width, out.heatmap.height), (40, 32));
    assert!(
        out.scores
            .scores
            .iter()
            .filter(|v| !v.is_nan())
            .all(|v| (0.0..=1.0).contains(v))
    );
    map.channels = 8;
    map.data.truncate(8 * 80);
    assert_eq!(
        head.on_features(&map).unwrap_err().to_string(),
        "FeatureMap has 8 channels, the decoder takes 16"
    );
}
