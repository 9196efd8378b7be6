//! The projection against closed forms: headings of a forward, yawed, pitched and rolled camera, the bins of
//! the field of view, and eq. 8 against a brute-force softmax per bin.

use std::f64::consts::{FRAC_PI_2, PI};

use farsight_heading::{HeadingBins, HeadingTable, Intrinsics, Mount};
use rand::{RngExt, SeedableRng, rngs::ChaCha8Rng};

/// A 64×48 pinhole camera, 90° horizontal field of view, off-centre principal point.
const CAMERA: Intrinsics = Intrinsics {
    fx: 32.0,
    fy: 30.0,
    cx: 30.5,
    cy: 22.0,
    width: 64,
    height: 48,
};

const BINS: HeadingBins = HeadingBins {
    count: 128,
    min: -FRAC_PI_2,
    max: FRAC_PI_2,
};

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

#[test]
fn forward_camera_column_u_has_heading_atan_of_its_offset() {
    let mount = Mount::from_rpy(0.0, 0.0, 0.0);
    for v in [0, 22, 47] {
        for u in 0..CAMERA.width {
            let (u, v) = (f64::from(u), f64::from(v));
            let expected = (-(u - CAMERA.cx) / CAMERA.fx).atan2(1.0);
            assert_eq!(
                mount.heading(&CAMERA, u, v),
                Some(expected),
                "pixel ({u}, {v})"
            );
        }
    }
    assert_eq!(mount.heading(&CAMERA, CAMERA.cx, 3.0), Some(0.0));
    let left_edge = mount.heading(&CAMERA, 0.0, 0.0).unwrap();
    assert!((left_edge - (CAMERA.cx / CAMERA.fx).atan()).abs() < 1e-15);
    assert!(left_edge > 0.0, "left of the image is +y in base_link");
}

#[test]
fn a_yawed_mount_shifts_every_heading_by_the_yaw() {
    let straight = Mount::from_rpy(0.0, 0.0, 0.0);
    for yaw in [0.3, -1.2, 2.9] {
        let yawed = Mount::from_rpy(0.0, 0.0, yaw);
        for (u, v) in [(0.0, 0.0), (30.5, 22.0), (63.0, 47.0), (10.0, 40.0)] {
            let shift =
                yawed.heading(&CAMERA, u, v).unwrap() - straight.heading(&CAMERA, u, v).unwrap();
            assert!(
                (wrap(shift - yaw)).abs() < 1e-12,
                "yaw {yaw} at ({u}, {v}): {shift}"
            );
        }
    }
}

#[test]
fn pitched_and_rolled_mounts_match_their_closed_forms() {
    for angle in [0.2, -0.5] {
        let (pitched, rolled) = (
            Mount::from_rpy(0.0, angle, 0.0),
            Mount::from_rpy(angle, 0.0, 0.0),
        );
        for (u, v) in [(0.0, 0.0), (63.0, 10.0), (12.0, 47.0)] {
            let (xn, yn) = ((u - CAMERA.cx) / CAMERA.fx, (v - CAMERA.cy) / CAMERA.fy);
            // camera_link ray (1, -xn, -yn); pitch about y, roll about x.
            let pitch = (-xn).atan2(angle.cos() - angle.sin() * yn);
            let roll = (-xn * angle.cos() + yn * angle.sin()).atan2(1.0);
            assert!((pitched.heading(&CAMERA, u, v).unwrap() - pitch).abs() < 1e-12);
            assert!((rolled.heading(&CAMERA, u, v).unwrap() - roll).abs() < 1e-12);
        }
    }
    let down = Mount::from_rpy(0.0, FRAC_PI_2, 0.0);
    assert_eq!(
        down.heading(&CAMERA, CAMERA.cx, CAMERA.cy),
        None,
        "straight down has no heading"
    );
}

#[test]
fn bins_outside_the_field_of_view_are_nan_and_inside_hold_the_mean() {
    // At 4× the test camera's resolution a pixel spans at most 0.36° < one 1.41° bin, so every bin inside
    // the view holds pixels (a coarser heatmap leaves some inner bins empty, and NaN).
    let camera = CAMERA.rescaled(256, 192);
    let table = HeadingTable::new(camera, &Mount::from_rpy(0.0, 0.0, 0.0), BINS).unwrap();
    let scores = table.fold(&vec![0.25; 256 * 192]);
    // Pixel centres span headings atan((cx - 255)/fx) .. atan(cx/fx).
    let (right, left) = (
        ((camera.cx - 255.0) / camera.fx).atan(),
        (camera.cx / camera.fx).atan(),
    );
    let (first, last) = (BINS.bin_of(right).unwrap(), BINS.bin_of(left).unwrap());
    for (k, s) in scores.iter().enumerate() {
        if (first..=last).contains(&k) {
            assert_eq!(*s, 0.25, "bin {k}");
        } else {
            assert!(
                s.is_nan(),
                "bin {k} at {:.3} rad is outside the view: {s}",
                BINS.centre(k)
            );
        }
    }
    assert!(
        first > 30 && last < 97,
        "90° of 180° is about the middle half: {first}..={last}"
    );
}

#[test]
fn orfd_camera_valid_bins_span_its_horizontal_field_of_view() {
    // The calibrated ORFD camera (1280×720, fx = 1487.75, cx = 625.01), folded at a 320×180 heatmap.
    let orfd = Intrinsics {
        fx: 1487.75,
        fy: 1487.75,
        cx: 625.01,
        cy: 360.0,
        width: 1280,
        height: 720,
    };
    let heatmap = orfd.rescaled(320, 180);
    let table = HeadingTable::new(heatmap, &Mount::from_rpy(0.0, 0.0, 0.0), BINS).unwrap();
    let valid: Vec<usize> = (0..BINS.count)
        .filter(|&k| !table.fold(&vec![0.5; 320 * 180])[k].is_nan())
        .collect();
    // The outermost heatmap pixel centres, in full-resolution pixels, are 1.5 px inside the image edges.
    let left = ((orfd.cx - 1.5) / orfd.fx).atan();
    let right = -((1278.5 - orfd.cx) / orfd.fx).atan();
    let expected: Vec<usize> = (BINS.bin_of(right).unwrap()..=BINS.bin_of(left).unwrap()).collect();
    assert_eq!(valid, expected);
    assert!(
        (left.to_degrees() - 22.738).abs() < 1e-3 && (right.to_degrees() + 23.713).abs() < 1e-3
    );
}

#[test]
fn fold_equals_a_brute_force_softmax_weighted_mean_per_bin() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mount = Mount::from_rpy(0.05, 0.15, -0.4);
    let table = HeadingTable::new(CAMERA, &mount, BINS).unwrap();
    let p: Vec<f32> = (0..64 * 48).map(|_| rng.random::<f32>()).collect();
    let scores = table.fold(&p);
    for (k, score) in scores.iter().enumerate() {
        let members: Vec<f64> = (0..64 * 48)
            .filter(|&i| {
                let (u, v) = ((i % 64) as f64, (i / 64) as f64);
                mount.heading(&CAMERA, u, v).and_then(|t| BINS.bin_of(t)) == Some(k)
            })
            .map(|i| f64::from(p[i]))
            .collect();
        if members.is_empty() {
            assert!(score.is_nan(), "bin {k}");
            continue;
        }
        let z: f64 = members.iter().map(|p| p.exp()).sum();
        let expected: f64 = members.iter().map(|p| p.exp() / z * p).sum();
        assert!(
            (f64::from(*score) - expected).abs() < 1e-6,
            "bin {k}: {score} vs {expected}"
        );
    }
    assert!(scores.iter().filter(|s| !s.is_nan()).count() > 20);
}

#[test]
fn table_pairs_are_the_sparse_matrix_that_training_scatters_with() {
    let table = HeadingTable::new(CAMERA, &Mount::from_rpy(0.0, 0.0, 0.0), BINS).unwrap();
    assert_eq!(table.pixel_indices().len(), table.bin_indices().len());
    assert_eq!(
        table.pixel_indices().len(),
        64 * 48,
        "a forward camera bins every pixel"
    );
    assert!(table.pixel_indices().windows(2).all(|w| w[0] < w[1]));
    // Column u of a forward camera: one bin for the whole column.
    let column: Vec<u32> = (0..48).map(|v| table.bin_indices()[v * 64 + 5]).collect();
    assert!(column.iter().all(|&b| b == column[0]));
}

#[test]
fn rescaling_keeps_the_image_edges_in_place() {
    let half = CAMERA.rescaled(32, 24);
    assert_eq!((half.fx, half.cx, half.cy), (16.0, 15.0, 10.75));
    // The left edge of the image (u = -0.5) stays at the left edge.
    assert_eq!((-0.5 - CAMERA.cx) / CAMERA.fx, (-0.5 - half.cx) / half.fx);
    let bad = Intrinsics { fx: 0.0, ..CAMERA };
    let err = HeadingTable::new(bad, &Mount::from_rpy(0.0, 0.0, 0.0), BINS).unwrap_err();
    assert_eq!(
        err.to_string(),
        "focal length fx = 0, fy = 30: both must be finite and > 0 pixels"
    );
}
