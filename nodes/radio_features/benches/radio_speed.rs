//! radio_features' speed: preprocessing on one core, and our ort inference against onnxruntime-Python on the
//! same model, input tensor and thread count, in the same run (`cargo bench -p radio_features`; needs
//! `cargo xtask setup` and ORT_DYLIB_PATH).

use std::borrow::Cow;
use std::time::Instant;

use farsight_testkit::{peer, repo_root, run_ok};
use farsight_vision::{Fit, Frame, Model, Normalize, Pixels, Preprocessor, Provider};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// A 1920×1200 rgb8 frame with texture at every scale (a flat one would flatter the resizer's caches).
fn frame() -> Frame<'static> {
    let (w, h) = (1920u32, 1200u32);
    let data = (0..h)
        .flat_map(|y| (0..w).flat_map(move |x| [x ^ y, x.wrapping_mul(7) + y, (x * y) >> 5]))
        .map(|v| v as u8)
        .collect();
    Frame {
        width: w,
        height: h,
        pixels: Pixels::Rgb,
        data: Cow::Owned(data),
    }
}

fn preprocessing() {
    let frame = frame();
    for (input, fit) in [
        ([448, 448], Fit::Crop),
        ([448, 448], Fit::Pad),
        ([448, 252], Fit::Crop),
    ] {
        let mut p = Preprocessor::new(input, fit, Some(Normalize::IMAGENET));
        let mut tensor = Vec::new();
        p.run(&frame, &mut tensor);
        let times: Vec<f64> = (0..200)
            .map(|_| {
                let t = Instant::now();
                p.run(&frame, &mut tensor);
                t.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        println!(
            "preprocess 1920×1200 rgb8 → {}×{} ({fit:?}, normalised NCHW f32), one core: median {:.2} ms",
            input[0],
            input[1],
            median(times)
        );
    }
}

fn inference(threads: usize) {
    let model_path = repo_root().join(".cache/models/dinov2_vits14_backbone.onnx");
    let mut model = Model::load(&model_path, threads, &[Provider::Cpu], "", "").unwrap();
    let tmp = tempfile::tempdir().unwrap();
    // (size, alternating rounds, runs per round per side)
    for (size, rounds, runs) in [(224usize, 4, 6), (448, 3, 3)] {
        let shape = [1, 3, size, size];
        let x: Vec<f32> = (0..3 * size * size)
            .map(|i| ((i * 7919) % 1000) as f32 / 500.0 - 1.0)
            .collect();
        let input = tmp.path().join("x.f32");
        std::fs::write(
            &input,
            x.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>(),
        )
        .unwrap();
        let (mut ours, mut theirs) = (Vec::new(), Vec::new());
        // Alternating rounds, so load from elsewhere on the machine falls on both alike.
        for _ in 0..rounds {
            model.run(&shape, &x).unwrap();
            for _ in 0..runs {
                let t = Instant::now();
                model.run(&shape, &x).unwrap();
                ours.push(t.elapsed().as_secs_f64() * 1e3);
            }
            let out = run_ok(
                peer("vfm_infer.py")
                    .arg(&model_path)
                    .arg(&input)
                    .args(shape.map(|d| d.to_string()))
                    .arg(threads.to_string())
                    .arg(tmp.path().join("y.f32"))
                    .arg(runs.to_string()),
            );
            let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
            theirs.extend(
                report["ms"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|v| v.as_f64().unwrap()),
            );
        }
        let (o, t) = (median(ours), median(theirs));
        println!(
            "DINOv2-S/14 {size}², {threads} threads: ours (ort) {o:.1} ms, onnxruntime-Python {t:.1} ms, ratio {:.3}",
            o / t
        );
    }
}

fn main() {
    // `cargo bench` passes `--bench`; a filter is not supported.
    preprocessing();
    inference(2);
}
