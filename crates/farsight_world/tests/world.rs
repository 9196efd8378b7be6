//! World generation, DEM reading and the offline products, checked against independent readings.

use std::path::PathBuf;

use farsight_world::dem::{self, DemOptions, Nodata};
use farsight_world::generate::{TrailKind, TrailNetwork};
use farsight_world::products::{self, SatelliteParams};
use farsight_world::{GeneratedWorld, GeoOrigin, Material, WorldParams, generate, truth};

/// A smaller world than the default, so the debug-build tests stay quick; the layout is the same at any size.
fn small(seed: u64) -> GeneratedWorld {
    generate(&WorldParams {
        seed,
        size_m: [384.0, 384.0],
        resolution_m: 1.0,
        ..WorldParams::default()
    })
    .unwrap()
}

/// A DEM under `../shared/data/dem`, or `None` (the test says SKIP) where the shared data is absent.
fn data(rel: &str) -> Option<PathBuf> {
    farsight_testkit::shared_data(&format!("dem/{rel}"))
}

#[test]
fn same_seed_same_world_other_seed_other_world() {
    let (a, b, c) = (small(5), small(5), small(6));
    assert_eq!(a.world.heights, b.world.heights);
    assert_eq!(a.world.materials, b.world.materials);
    assert_eq!(a.world.trees.all(), b.world.trees.all());
    assert_eq!(a.trails, b.trails);
    assert_ne!(a.world.heights, c.world.heights);
    assert_ne!(a.trails, c.trails);
}

fn along(net: &TrailNetwork, step: f64) -> Vec<(u32, [f64; 2])> {
    let mut out = Vec::new();
    for t in &net.trails {
        let n = (t.length_m() / step) as usize;
        out.extend((0..=n).map(|k| (t.id, t.point_at(k as f64 * step))));
    }
    out
}

#[test]
fn trail_network_has_the_papers_situations_and_is_drivable() {
    for seed in [1, 2, 3] {
        let g = small(seed);
        let net = &g.trails;
        assert_eq!(
            net.components().len(),
            1,
            "seed {seed}: one connected network"
        );
        // A fork where both branches go on: a loop leaves and rejoins.
        assert!(net.trails.iter().any(|t| t.kind == TrailKind::Loop));
        assert!(net.dead_ends().count() >= 2, "dead ends and a cul-de-sac");
        assert!(net.trails.iter().any(|t| t.kind == TrailKind::CulDeSac));
        let covered: f64 = net
            .trails
            .iter()
            .flat_map(|t| &t.under_canopy)
            .map(|iv| iv[1] - iv[0])
            .sum();
        assert!(
            covered >= 30.0,
            "seed {seed}: only {covered} m of trail under canopy"
        );
        // Every junction lies on each trail it names.
        for j in &net.junctions {
            for &id in &j.trails {
                let t = net.trail(id).unwrap();
                let d = t
                    .points
                    .iter()
                    .map(|p| (p[0] - j.position[0]).hypot(p[1] - j.position[1]))
                    .fold(f64::MAX, f64::min);
                assert!(d < 1e-6, "junction {} is {d} m off trail {id}", j.id);
            }
        }
        // Cheap, never lethal, no trunk on it.
        let cost = truth::true_cost(&g.world, g.params.lethal_slope_rad);
        let half = 0.5 * g.params.trail_width_m;
        for (id, p) in along(net, 1.0) {
            let c = *cost.at(p[0], p[1]).unwrap();
            assert!(c < 0.4, "seed {seed}: trail {id} costs {c} at {p:?}");
            assert_eq!(g.world.material_at(p[0], p[1]), Some(Material::Trail));
        }
        for t in g.world.trees.all() {
            let near = net.nearest(t.x, t.y).unwrap();
            assert!(
                near.distance_m > half + t.trunk_radius,
                "seed {seed}: trunk {t:?} on trail {}",
                near.trail
            );
        }
    }
}

#[test]
fn default_world_is_a_landscape() {
    let g = generate(&WorldParams::default()).unwrap();
    let n = g.world.materials.data.len() as f64;
    let share = |m: Material| g.world.materials.data.iter().filter(|&&x| x == m).count() as f64 / n;
    for (m, lo, hi) in [
        (Material::ForestFloor, 0.2, 0.6),
        (Material::ShortGrass, 0.05, 0.6),
        (Material::TallGrass, 0.03, 0.5),
        (Material::Brush, 0.02, 0.3),
        (Material::Water, 0.002, 0.05),
        (Material::Mud, 0.002, 0.05),
        (Material::Rock, 0.005, 0.2),
        (Material::Trail, 0.005, 0.05),
    ] {
        let s = share(m);
        assert!((lo..=hi).contains(&s), "{m:?} covers {s}");
    }
    let trees = g.world.trees.all();
    assert!(trees.len() > 2000);
    for t in trees {
        assert!(
            (0.15..=0.4).contains(&t.trunk_radius)
                && (8.0..=25.0).contains(&t.height)
                && (2.0..=5.0).contains(&t.canopy_radius)
        );
    }
    let cost = truth::true_cost(&g.world, g.params.lethal_slope_rad);
    let lethal = cost.data.iter().filter(|&&c| c >= 1.0).count() as f64 / n;
    assert!((0.01..0.2).contains(&lethal), "lethal share {lethal}");
}

/// The numbers of an ESRI ASCII file, parsed here without the crate: (header, values north row first).
fn parse_asc(text: &str) -> (Vec<(String, f64)>, Vec<f64>) {
    let lines: Vec<&str> = text.lines().collect();
    let header = lines[..6].iter().map(|l| {
        let mut it = l.split_whitespace();
        (
            it.next().unwrap().to_lowercase(),
            it.next().unwrap().parse().unwrap(),
        )
    });
    let values = lines[6..]
        .iter()
        .flat_map(|l| l.split_whitespace().map(|v| v.parse::<f64>().unwrap()));
    (header.collect(), values.collect())
}

#[test]
fn ascii_dem_reads_back_the_files_numbers_and_georeference() {
    for name in [
        "SRTMGL3_front_range_40.09_-105.55.asc",
        "hugo_site.asc",
        "west_bijou_gully.asc",
    ] {
        let Some(path) = data(&format!("landlab_asc/{name}")) else {
            return;
        };
        let (header, values) = parse_asc(&std::fs::read_to_string(&path).unwrap());
        let key = |k: &str| header.iter().find(|(n, _)| n == k).unwrap().1;
        let r = dem::read_esri_ascii(&path).unwrap();
        assert_eq!(
            (r.width, r.height),
            (key("ncols") as usize, key("nrows") as usize)
        );
        assert_eq!(r.west, key("xllcorner"));
        assert!((r.north - (key("yllcorner") + key("nrows") * key("cellsize"))).abs() < 1e-9);
        let nodata = key("nodata_value");
        for (col, row) in [
            (0, 0),
            (r.width / 2, r.height / 3),
            (r.width - 1, r.height - 1),
            (7, r.height / 2),
        ] {
            let v = values[row * r.width + col];
            assert_eq!(
                r.get(col, row),
                (v != nodata).then_some(v),
                "{name} ({col}, {row})"
            );
        }
    }
    let Some(srtm_path) = data("landlab_asc/SRTMGL3_front_range_40.09_-105.55.asc") else {
        return;
    };
    let srtm = dem::read_esri_ascii(&srtm_path).unwrap();
    assert!(srtm.geographic);
    let o = srtm.origin.unwrap();
    assert!(
        (o.latitude_deg - 40.15).abs() < 0.01 && (o.longitude_deg + 105.45).abs() < 0.01,
        "{o:?}"
    );
}

#[test]
fn ascii_dem_world_and_nodata() {
    let Some(path) = data("landlab_asc/SRTMGL3_front_range_40.09_-105.55.asc") else {
        return;
    };
    let world = dem::load_world(
        &path,
        &DemOptions {
            resolution_m: 10.0,
            ..DemOptions::default()
        },
    )
    .unwrap();
    // 0.2° of longitude at 40.15° N is about 17.0 km, 0.12° of latitude about 13.3 km.
    let [sx, sy] = world.heights.size_m();
    assert!(
        (sx - 17_020.0).abs() < 100.0 && (sy - 13_270.0).abs() < 100.0,
        "{sx} × {sy}"
    );
    let z = world
        .heights
        .data
        .iter()
        .map(|&z| f64::from(z) + world.origin.altitude_m);
    let (lo, hi) = z.fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
    assert!(lo > 1800.0 && hi < 3800.0, "{lo}..{hi}");
    // hugo_site is ringed by nodata: an error names the file, a fill gives a world.
    let Some(hugo) = data("landlab_asc/hugo_site.asc") else {
        return;
    };
    let opts = DemOptions {
        resolution_m: 5.0,
        origin: Some(GeoOrigin {
            latitude_deg: 39.1,
            longitude_deg: -103.5,
            altitude_m: 0.0,
        }),
        ..DemOptions::default()
    };
    let err = dem::load_world(
        &hugo,
        &DemOptions {
            nodata: Nodata::Error,
            ..opts.clone()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("hugo_site.asc") && err.contains("nodata"),
        "{err}"
    );
    let filled = dem::load_world(&hugo, &opts).unwrap();
    assert!(filled.heights.data.iter().all(|z| z.is_finite()));
    let bad = dem::load_world(
        &hugo,
        &DemOptions {
            origin: None,
            ..opts
        },
    )
    .unwrap_err()
    .to_string();
    assert!(bad.contains("origin"), "{bad}");
}

#[test]
fn geotiff_dem_big_tujunga() {
    let Some(path) = data("topotoolbox_bigtujunga_30m/srtm_bigtujunga30m_utm11.tif") else {
        return;
    };
    let r = dem::read_geotiff_dem(&path).unwrap();
    assert_eq!((r.width, r.height), (1197, 643));
    assert!(!r.geographic);
    // The world file names the centre of the upper-left pixel.
    let tfw: Vec<f64> = std::fs::read_to_string(path.with_extension("tfw"))
        .unwrap()
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    assert!((r.west - (tfw[4] - 15.0)).abs() < 1e-6 && (r.north - (tfw[5] + 15.0)).abs() < 1e-6);
    let valid: Vec<f64> = r.data.iter().flatten().copied().collect();
    assert!(valid.len() > r.data.len() / 2);
    assert!(
        valid.iter().all(|&z| (250.0..3100.0).contains(&z)),
        "heights outside 250..3100 m"
    );
    let origin = GeoOrigin {
        latitude_deg: 34.3,
        longitude_deg: -118.2,
        altitude_m: 0.0,
    };
    let opts = DemOptions {
        resolution_m: 5.0,
        size_m: Some([2000.0, 2000.0]),
        origin: Some(origin),
        ..DemOptions::default()
    };
    let w = dem::load_world(&path, &opts).unwrap();
    assert!((300.0..3000.0).contains(&w.origin.altitude_m));
    for &z in &w.heights.data {
        assert!((300.0..3000.0).contains(&(f64::from(z) + w.origin.altitude_m)));
    }
}

#[test]
fn satellite_hides_trails_under_canopy_and_shows_them_elsewhere() {
    let g = small(2);
    let img = products::satellite_image(
        &g.world,
        &SatelliteParams {
            resolution_m: 1.0,
            ..SatelliteParams::default()
        },
    );
    let trail_like = |p: [f64; 2]| {
        let (w, n) = (
            g.world.heights.origin[0],
            g.world.heights.origin[1] + g.world.heights.size_m()[1],
        );
        let px = img
            .get_pixel(((p[0] - w) / 1.0) as u32, ((n - p[1]) / 1.0) as u32)
            .0;
        // Trail dirt is reddish brown, in the sun or in a shadow; crowns are green.
        px[0] > px[1] && px[1] > px[2]
    };
    let (mut open, mut open_seen, mut hidden, mut hidden_seen) = (0, 0, 0, 0);
    for t in &g.trails.trails {
        for k in 0..(t.length_m() as usize) {
            let s = k as f64;
            let p = t.point_at(s);
            let covered = g.world.trees.canopy_at(p[0], p[1]).is_some();
            let near_shadow_or_edge = t
                .under_canopy
                .iter()
                .any(|iv| s > iv[0] - 6.0 && s < iv[1] + 6.0);
            if covered {
                hidden += 1;
                hidden_seen += usize::from(trail_like(p));
            } else if !near_shadow_or_edge {
                open += 1;
                open_seen += usize::from(trail_like(p));
            }
        }
    }
    assert!(hidden > 20 && open > 200);
    assert!(
        open_seen as f64 > 0.85 * open as f64,
        "open trail visible {open_seen}/{open}"
    );
    assert!(
        (hidden_seen as f64) < 0.1 * hidden as f64,
        "covered trail visible {hidden_seen}/{hidden}"
    );
}

#[test]
fn written_products_read_back() {
    let g = small(3);
    let dir = tempfile::tempdir().unwrap();
    let dem_path = dir.path().join("dem.tif");
    let meta =
        products::write_grid_geotiff(&dem_path, &g.world.heights, g.world.origin, "height_m")
            .unwrap();
    assert_eq!(products::RasterMeta::read(&dem_path).unwrap(), meta);
    let r = dem::read_geotiff_dem(&dem_path).unwrap();
    assert_eq!((r.west, r.north, r.cell_x), (-192.0, 192.0, 1.0));
    assert_eq!(r.origin, Some(g.world.origin));
    let h = &g.world.heights;
    for (col, row) in [(0, 0), (10, 300), (383, 383)] {
        // The file's row 0 is the north row.
        assert_eq!(
            r.get(col, h.height - 1 - row),
            Some(f64::from(*h.get(col, row).unwrap()))
        );
    }
    let asc = dir.path().join("dem.asc");
    products::write_esri_ascii(&asc, h).unwrap();
    let a = dem::read_esri_ascii(&asc).unwrap();
    assert!(
        (a.get(10, h.height - 1 - 300).unwrap() - f64::from(*h.get(10, 300).unwrap())).abs() < 1e-3
    );

    // The satellite image as an aerial for the same DEM gives back mostly the same materials.
    let img = products::satellite_image(
        &g.world,
        &SatelliteParams {
            resolution_m: 1.0,
            ..SatelliteParams::default()
        },
    );
    let sat = dir.path().join("sat.tif");
    products::write_satellite_geotiff(&sat, &g.world, &img).unwrap();
    let opts = DemOptions {
        resolution_m: 1.0,
        aerial: Some(sat),
        detail_m: 0.0,
        ..DemOptions::default()
    };
    let back = dem::load_world(&dem_path, &opts).unwrap();
    assert_eq!(back.heights.width, h.width);
    let open = |m: Material| {
        matches!(
            m,
            Material::ShortGrass | Material::TallGrass | Material::Brush
        )
    };
    let agree = back
        .materials
        .data
        .iter()
        .zip(&g.world.materials.data)
        .filter(|(a, b)| a == b || (open(**a) && open(**b)))
        .count();
    let share = agree as f64 / h.data.len() as f64;
    assert!(
        share > 0.6,
        "materials from the satellite image agree on {share}"
    );
}
