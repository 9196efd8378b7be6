//! The whole prior on real imagery: the CC0 aerial `cogeo.tif` (snowy forest, fields and a road, 0.47 m
//! ground pixels), DINOv2 features, traversability labels placed as local maps along two stretches of the road
//! would register them (the road good, the fields 20–40 m off it costly, the dark forest within 50 m bad), the
//! sparse GP over the whole image, then Fast Marching between two far points of the road and the frontier
//! labels of one pose on it. The eastern 624 columns (road, fields, forest) are used, and the VFM sees them at
//! twice the resolution (3.3 m patches): at 6.6 m patches a 6 m road is less than a patch wide.
//!
//! The road's centreline was read off the image by eye (pixel col, row); the held-out middle stretch, the
//! forest and the fields are where the prior is judged. With FARSIGHT_FIGURES=DIR the test writes the README's
//! pictures there.

use std::f64::consts::FRAC_PI_2;

use farsight_fmm::{Grid, Point, travel_time_from_point};
use farsight_heading::HeadingBins;
use farsight_label::frontier::FrontierRule;
use farsight_label::preview::preview;
use farsight_label::sample::{LabelParams, PriorView, label_pose};
use farsight_prior::layers::Layer;
use farsight_prior::prior::{FitParams, fit_prior};
use farsight_satellite::{FeatureParams, SatelliteImage, Vfm, satellite_features};
use farsight_testkit::{onnxruntime_library, repo_root, shared_data};

const CENTRELINE: [[f64; 2]; 13] = [
    [1020.0, 70.0],
    [900.0, 95.0],
    [850.0, 112.0],
    [800.0, 132.0],
    [750.0, 160.0],
    [700.0, 195.0],
    [660.0, 230.0],
    [625.0, 270.0],
    [600.0, 300.0],
    [575.0, 340.0],
    [550.0, 380.0],
    [525.0, 430.0],
    [505.0, 470.0],
];
/// Labelled stretches (indices into the centreline) and the held-out one between them.
const LABELLED: [(usize, usize); 2] = [(0, 2), (8, 11)];
const HELD_OUT: (usize, usize) = (3, 6);
/// The crop of the image used (col, row; size).
const CROP: ([u32; 2], [u32; 2]) = ([400, 0], [624, 1024]);
/// Boxes (col0, row0, col1, row1, in full-image pixels) of dense conifer forest and of open snow fields, away
/// from the labels.
const FOREST: [[usize; 4]; 2] = [[500, 790, 700, 950], [850, 500, 950, 600]];
const FIELDS: [[usize; 4]; 2] = [[460, 130, 560, 240], [700, 290, 760, 380]];

/// Distance from p to the centreline's segments a..=b.
fn to_road(p: [f64; 2], (a, b): (usize, usize)) -> f64 {
    CENTRELINE[a..=b]
        .windows(2)
        .map(|s| {
            let (d, q) = (
                [s[1][0] - s[0][0], s[1][1] - s[0][1]],
                [p[0] - s[0][0], p[1] - s[0][1]],
            );
            let t = ((q[0] * d[0] + q[1] * d[1]) / (d[0] * d[0] + d[1] * d[1])).clamp(0.0, 1.0);
            (q[0] - t * d[0]).hypot(q[1] - t * d[1])
        })
        .fold(f64::INFINITY, f64::min)
}

fn box_mean(layer: &Layer, b: [usize; 4]) -> f64 {
    let c0 = CROP.0[0] as usize;
    let mut sum = 0.0;
    for r in b[1]..b[3] {
        for c in b[0]..b[2] {
            sum += f64::from(layer.at(c - c0, r));
        }
    }
    sum / ((b[2] - b[0]) * (b[3] - b[1])) as f64
}

#[test]
fn the_prior_rates_the_road_above_forest_and_fields_and_fmm_keeps_to_the_road() {
    let Some(path) = shared_data("aerial/rasterio_cogeo_0p6m/cogeo.tif") else {
        return;
    };
    let model = repo_root().join(".cache/models/dinov2_vits14_backbone.onnx");
    assert!(
        model.exists(),
        "{} is missing: `cargo xtask setup` makes it",
        model.display()
    );
    farsight_vision::environment(&onnxruntime_library().display().to_string()).unwrap();
    let image = SatelliteImage::read(&path).unwrap().crop(CROP.0, CROP.1);
    let (w, h) = (image.rgb.width() as usize, image.rgb.height() as usize);
    let offset = f64::from(CROP.0[0]);
    let mut vfm = Vfm::dinov2(&model, 2).unwrap();
    let params = FeatureParams {
        patch_ground_m: Some(3.3),
        dim: 8,
        ..FeatureParams::default()
    };
    let features = satellite_features(&image, &params, &mut vfm, &mut |_, _| {})
        .unwrap()
        .map;

    // Labels as local maps along the two stretches would register them.
    let mut registered = vec![f32::NAN; w * h];
    for (i, label) in registered.iter_mut().enumerate() {
        let (c, r) = (i % w, i / w);
        let p = [c as f64 + offset + 0.5, r as f64 + 0.5];
        let dark = image
            .rgb
            .get_pixel(c as u32, r as u32)
            .0
            .iter()
            .map(|&v| u32::from(v))
            .sum::<u32>()
            < 240;
        for stretch in LABELLED {
            let d = to_road(p, stretch);
            if d < 4.0 {
                *label = 0.95;
            } else if (40.0..90.0).contains(&d) {
                *label = 0.35;
            } else if d < 110.0 && dark {
                *label = 0.1;
            }
        }
    }
    let registered = Layer::new(w, h, registered).unwrap();
    let mut params = FitParams {
        training_max: 6000,
        ..FitParams::default()
    };
    params.sparse.inducing = 128;
    params.hyper.max_points = 600;
    let prior = fit_prior(
        &features.data,
        features.dim,
        &registered,
        None,
        None,
        &params,
        &mut |_, _| {},
    )
    .unwrap();
    let t = &prior.traversability;
    let figures = std::env::var_os("FARSIGHT_FIGURES").map(std::path::PathBuf::from);
    if let Some(dir) = &figures {
        std::fs::create_dir_all(dir).unwrap();
        registered
            .traversability_image()
            .save(dir.join("aerial_labels.png"))
            .unwrap();
        t.traversability_image()
            .save(dir.join("aerial_prior.png"))
            .unwrap();
    }

    let (mut road, mut n) = (0.0, 0usize);
    for r in 0..h {
        for c in 0..w {
            let p = [c as f64 + offset + 0.5, r as f64 + 0.5];
            if to_road(p, HELD_OUT) < 3.0 {
                road += f64::from(t.at(c, r));
                n += 1;
            }
        }
    }
    let road = road / n as f64;
    let forest: Vec<f64> = FOREST.iter().map(|&b| box_mean(t, b)).collect();
    let fields: Vec<f64> = FIELDS.iter().map(|&b| box_mean(t, b)).collect();
    println!(
        "held-out road {road:.3} ({n} px); forest {forest:.3?}; fields {fields:.3?}; {} training pixels, \
         lengthscales {:.2?}",
        prior.training_points,
        prior.kernel.lengthscales()
    );
    for other in forest.iter().chain(&fields) {
        assert!(road > other + 0.03, "road {road} vs {other}");
    }

    // Fast Marching between two far points of the road, on the prior as speed.
    let grid = Grid::new(w, h, 1.0).unwrap();
    let speed: Vec<f64> = t.data.iter().map(|&v| f64::from(v).max(0.01)).collect();
    let (from, to) = (CENTRELINE[1], CENTRELINE[11]);
    let times = travel_time_from_point(
        &grid,
        &speed,
        Point {
            x: from[0] - offset - 0.5,
            y: from[1] - 0.5,
        },
    )
    .unwrap();
    let path = times
        .trace(Point {
            x: to[0] - offset - 0.5,
            y: to[1] - 0.5,
        })
        .unwrap();
    let on_road = path
        .iter()
        .filter(|p| to_road([p.x + offset + 0.5, p.y + 0.5], (0, CENTRELINE.len() - 1)) < 10.0)
        .count();
    let fraction = on_road as f64 / path.len() as f64;
    println!(
        "FMM path: {} points, {:.1} % within 10 px of the road",
        path.len(),
        100.0 * fraction
    );
    assert!(fraction > 0.9, "{fraction}");

    if let Some(dir) = std::env::var_os("FARSIGHT_FIGURES") {
        write_figures(std::path::Path::new(&dir), &image, t, times.times(), &path);
    }
}

/// The README's pictures: the prior, the arrival-time field with its path, the frontiers of one pose.
fn write_figures(
    dir: &std::path::Path,
    image: &SatelliteImage,
    prior: &Layer,
    times: &[f64],
    path: &[Point],
) {
    std::fs::create_dir_all(dir).unwrap();
    let (w, h) = (prior.width, prior.height);
    prior
        .traversability_image()
        .save(dir.join("aerial_prior.png"))
        .unwrap();
    let finite_max = times
        .iter()
        .copied()
        .filter(|t| t.is_finite())
        .fold(0.0, f64::max);
    let mut field = Layer::new(
        w,
        h,
        times.iter().map(|&t| (t / finite_max) as f32).collect(),
    )
    .unwrap()
    .grey_image(1.0);
    for p in path {
        field.put_pixel(
            p.x.round() as u32,
            p.y.round() as u32,
            image::Rgb([255, 40, 40]),
        );
    }
    field.save(dir.join("aerial_fmm.png")).unwrap();
    // A pose on the held-out stretch, facing along the road towards the south-west.
    let bins = HeadingBins {
        count: 128,
        min: -FRAC_PI_2,
        max: FRAC_PI_2,
    };
    let params = LabelParams {
        radius_m: 150.0,
        cell_m: 1.0,
        goals: 64,
        rule: FrontierRule {
            visible_bins: (0..128).map(|k| bins.centre(k).abs() < 0.8).collect(),
            bins,
            min_distance_m: 5.0,
        },
    };
    let [gx, gy] = image.georef.pixel_size_m();
    let view = PriorView {
        width: w,
        height: h,
        pixel_m: 0.5 * (gx + gy),
        traversability: &prior.data,
    };
    let at = [CENTRELINE[5][0] - f64::from(CROP.0[0]), CENTRELINE[5][1]];
    let yaw = (CENTRELINE[5][1] - CENTRELINE[6][1]).atan2(CENTRELINE[6][0] - CENTRELINE[5][0]);
    let labels = label_pose(&view, at, yaw, &[], &params).unwrap();
    preview(&image.rgb, &labels)
        .save(dir.join("aerial_frontiers.png"))
        .unwrap();
}
