//! Our preprocessing against PIL + NumPy (tests/peers/vfm_preprocess.py) on the real ORFD frames: every
//! tensor value within 1/255 of the reference (in [0, 1] units, i.e. before dividing by std).

use std::borrow::Cow;

use farsight_testkit::{peer, run_ok, shared_data};
use farsight_vision::{Fit, Frame, Normalize, Pixels, Preprocessor};

fn read_f32(path: &std::path::Path) -> Vec<f32> {
    std::fs::read(path)
        .unwrap()
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
        .collect()
}

#[test]
fn preprocessing_matches_pil_on_orfd_frames() {
    let Some(dir) = shared_data("camera/orfd_offroad/y0613_1242/image_data") else {
        return;
    };
    let mut frames: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "png"))
        .collect();
    frames.sort();
    assert_eq!(frames.len(), 6, "the six ORFD frames");
    let tmp = tempfile::tempdir().unwrap();
    let n = Normalize::IMAGENET;
    let cases = [
        ([448, 448], Fit::Crop, Some(n)),
        ([448, 252], Fit::Crop, Some(n)),
        ([224, 224], Fit::Pad, None),
        ([518, 294], Fit::Pad, Some(n)),
    ];
    let mut worst = 0.0f32;
    let (mut off_by_one, mut values) = (0usize, 0usize);
    for (i, path) in frames.iter().enumerate() {
        let rgb = image::open(path).unwrap().into_rgb8();
        assert_eq!(rgb.dimensions(), (1280, 720));
        let frame = Frame {
            width: 1280,
            height: 720,
            pixels: Pixels::Rgb,
            data: Cow::Borrowed(rgb.as_raw()),
        };
        // Two frames suffice for every case; all six go through the first.
        for (input, fit, norm) in cases.iter().take(if i < 2 { 4 } else { 1 }) {
            let mut ours = Vec::new();
            Preprocessor::new(*input, *fit, *norm).run(&frame, &mut ours);
            let out = tmp.path().join("ref.f32");
            let mut cmd = peer("vfm_preprocess.py");
            cmd.arg(path)
                .args([input[0].to_string(), input[1].to_string()])
                .arg(if *fit == Fit::Crop { "crop" } else { "pad" })
                .arg(&out);
            if let Some(n) = norm {
                cmd.args(n.mean.iter().chain(&n.std).map(|v| v.to_string()));
            }
            run_ok(&mut cmd);
            let reference = read_f32(&out);
            assert_eq!(reference.len(), ours.len());
            let plane = (input[0] * input[1]) as usize;
            for (k, (a, b)) in ours.iter().zip(&reference).enumerate() {
                let std = norm.map_or(1.0, |n| n.std[k / plane]);
                let diff = (a - b).abs() * std;
                worst = worst.max(diff);
                off_by_one += usize::from(diff > 0.5 / 255.0);
                values += 1;
                assert!(
                    diff <= 1.0 / 255.0 + 1e-6,
                    "{} {input:?} {fit:?}: value {k} is {a}, PIL says {b}",
                    path.display()
                );
            }
        }
    }
    eprintln!(
        "largest difference from PIL: {:.2}/255; {off_by_one} of {values} values differ by one level",
        worst * 255.0
    );
}
