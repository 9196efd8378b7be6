//! Eq. 8 against a NumPy implementation written from the paper (`tests/peers/heading_eq8.py`), on random
//! heatmaps and a tilted, yawed camera: the same empty bins, the same scores.

use std::io::Write;
use std::process::Stdio;

use farsight_heading::{HeadingBins, HeadingTable, Intrinsics, Mount};
use rand::{RngExt, SeedableRng, rngs::ChaCha8Rng};

#[test]
fn fold_equals_numpy_eq8_on_random_heatmaps() {
    let camera = Intrinsics {
        fx: 371.9,
        fy: 371.9,
        cx: 156.0,
        cy: 89.7,
        width: 320,
        height: 180,
    };
    let bins = HeadingBins {
        count: 128,
        min: -std::f64::consts::FRAC_PI_2,
        max: std::f64::consts::FRAC_PI_2,
    };
    let (roll, pitch, yaw) = (0.03, 0.21, -0.35);
    let table = HeadingTable::new(camera, &Mount::from_rpy(roll, pitch, yaw), bins).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for _ in 0..3 {
        let p: Vec<f32> = (0..320 * 180).map(|_| rng.random::<f32>()).collect();
        let input = serde_json::json!({
            "fx": camera.fx, "fy": camera.fy, "cx": camera.cx, "cy": camera.cy,
            "width": camera.width, "height": camera.height,
            "roll": roll, "pitch": pitch, "yaw": yaw,
            "bins": bins.count, "min": bins.min, "max": bins.max, "p": p,
        });
        let mut peer = farsight_testkit::peer("heading_eq8.py")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .unwrap();
        peer.stdin
            .take()
            .unwrap()
            .write_all(input.to_string().as_bytes())
            .unwrap();
        let out = peer.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let numpy: Vec<Option<f64>> = serde_json::from_slice(&out.stdout).unwrap();
        let ours = table.fold(&p);
        assert_eq!(numpy.len(), ours.len());
        for (k, (a, b)) in ours.iter().zip(&numpy).enumerate() {
            match b {
                None => assert!(a.is_nan(), "bin {k}: {a}, NumPy says empty"),
                Some(b) => assert!(
                    (f64::from(*a) - b).abs() < 1e-6,
                    "bin {k}: {a} vs NumPy {b}"
                ),
            }
        }
        // A 46° field of view over 1.4° bins.
        assert!(numpy.iter().filter(|b| b.is_some()).count() > 30);
    }
}
