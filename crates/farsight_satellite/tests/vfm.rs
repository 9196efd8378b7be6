//! The real VFM (DINOv2 ViT-S/14 through ONNX Runtime) on a 448×448 crop of the real cogeo.tif: features
//! tell the road from the forest.
//!
//! The crop (cols 380..828, rows 120..568 of the 0.47 m image) holds the road's diagonal (asphalt, about 25 px
//! wide), snow fields and a dense conifer stand at the bottom right. The labelled points were picked by eye
//! and are checked against their colours below, so a wrong label fails loudly instead of passing quietly.

use farsight_satellite::{FeatureMap, FeatureParams, SatelliteImage, Vfm, satellite_features};
use farsight_testkit::{onnxruntime_library, repo_root, shared_data};

/// Along the road's centreline (crop pixels, col, row).
const ROAD: [[u32; 2]; 12] = [
    [346, 60],
    [321, 80],
    [301, 100],
    [279, 120],
    [262, 140],
    [246, 160],
    [229, 180],
    [212, 200],
    [197, 220],
    [181, 250],
    [161, 280],
    [150, 310],
];
const FOREST: [[u32; 2]; 9] = [
    [364, 308],
    [336, 336],
    [392, 336],
    [308, 364],
    [364, 364],
    [336, 392],
    [392, 392],
    [364, 420],
    [392, 420],
];
const SNOW: [[u32; 2]; 10] = [
    [56, 56],
    [112, 84],
    [168, 56],
    [224, 28],
    [56, 196],
    [112, 224],
    [252, 196],
    [280, 224],
    [224, 280],
    [308, 252],
];

fn mean_colour(image: &SatelliteImage, [c, r]: [u32; 2]) -> [f64; 3] {
    let mut s = [0.0; 3];
    for y in r - 3..=r + 3 {
        for x in c - 3..=c + 3 {
            let p = image.rgb.get_pixel(x, y).0;
            (0..3).for_each(|k| s[k] += f64::from(p[k]) / 49.0);
        }
    }
    s
}

fn distance(map: &FeatureMap, a: [u32; 2], b: [u32; 2]) -> f64 {
    let (a, b) = (
        map.at(a[0] as usize, a[1] as usize),
        map.at(b[0] as usize, b[1] as usize),
    );
    a.iter()
        .zip(b)
        .map(|(x, y)| f64::from(x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// Mean distance from `p` to the points of `set` other than itself.
fn mean_distance(map: &FeatureMap, p: [u32; 2], set: &[[u32; 2]]) -> f64 {
    let others: Vec<f64> = set
        .iter()
        .filter(|&&q| q != p)
        .map(|&q| distance(map, p, q))
        .collect();
    others.iter().sum::<f64>() / others.len() as f64
}

#[test]
fn road_features_are_closer_to_road_than_to_forest() {
    let model = repo_root().join(".cache/models/dinov2_vits14_backbone.onnx");
    let library = onnxruntime_library();
    if !model.exists() || !library.exists() {
        eprintln!(
            "SKIP: needs the VFM {} and ONNX Runtime {} (`cargo xtask setup` makes both)",
            model.display(),
            library.display()
        );
        return;
    }
    let Some(path) = shared_data("aerial/rasterio_cogeo_0p6m/cogeo.tif") else {
        return;
    };
    farsight_vision::environment(&library.display().to_string()).unwrap();
    let image = SatelliteImage::read(&path)
        .unwrap()
        .crop([380, 120], [448, 448]);

    // The labels look like what they claim to be.
    let grey = |c: [f64; 3]| {
        c.iter().fold(0.0f64, |m, &v| m.max(v)) - c.iter().fold(255.0f64, |m, &v| m.min(v))
    };
    for p in ROAD {
        let c = mean_colour(&image, p);
        let m = c.iter().sum::<f64>() / 3.0;
        assert!(
            (70.0..160.0).contains(&m) && grey(c) < 40.0,
            "road {p:?}: {c:?}"
        );
    }
    for p in FOREST {
        let c = mean_colour(&image, p);
        assert!(c.iter().sum::<f64>() / 3.0 < 90.0, "forest {p:?}: {c:?}");
    }
    for p in SNOW {
        let c = mean_colour(&image, p);
        assert!(c.iter().sum::<f64>() / 3.0 > 215.0, "snow {p:?}: {c:?}");
    }

    let mut vfm = Vfm::dinov2(&model, 2).unwrap();
    let mut tiles = Vec::new();
    let started = std::time::Instant::now();
    let features = satellite_features(
        &image,
        &FeatureParams::default(),
        &mut vfm,
        &mut |done, total| tiles.push((done, total)),
    )
    .unwrap();
    eprintln!(
        "448×448 crop: {} tiles in {:.2} s",
        tiles.len(),
        started.elapsed().as_secs_f64()
    );
    assert_eq!(tiles.last(), Some(&(9, 9)));
    let map = &features.map;
    assert_eq!((map.width, map.height, map.dim), (448, 448, 16));
    let ratio = &features.pca.explained_variance_ratio;
    eprintln!(
        "explained variance ratio: first {:.3}, 16 together {:.3}",
        ratio[0],
        ratio.iter().sum::<f64>()
    );

    let mut road_wins = 0;
    for p in ROAD {
        let (road, forest, snow) = (
            mean_distance(map, p, &ROAD),
            mean_distance(map, p, &FOREST),
            mean_distance(map, p, &SNOW),
        );
        eprintln!("road {p:?}: to road {road:.2}, to forest {forest:.2}, to snow {snow:.2}");
        road_wins += usize::from(road < forest);
    }
    let mean = |from: &[[u32; 2]], to: &[[u32; 2]]| {
        from.iter().map(|&p| mean_distance(map, p, to)).sum::<f64>() / from.len() as f64
    };
    let (rr, rf, rs, ff, ss, sf) = (
        mean(&ROAD, &ROAD),
        mean(&ROAD, &FOREST),
        mean(&ROAD, &SNOW),
        mean(&FOREST, &FOREST),
        mean(&SNOW, &SNOW),
        mean(&SNOW, &FOREST),
    );
    eprintln!(
        "mean distances: road–road {rr:.2}, road–forest {rf:.2}, road–snow {rs:.2}, forest–forest {ff:.2}, \
         snow–snow {ss:.2}, snow–forest {sf:.2}; {road_wins} of {} road points nearer road than forest",
        ROAD.len()
    );
    assert_eq!(road_wins, ROAD.len());
    assert!(rr < 0.8 * rf, "road–road {rr} vs road–forest {rf}");
    assert!(ff < sf && ss < sf, "forest and snow are apart");
}
