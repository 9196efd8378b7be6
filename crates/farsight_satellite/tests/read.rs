//! Reading georeferenced images: the simulator's products, a real cloud-optimised GeoTIFF (JPEG tiles,
//! YCbCr, EPSG:3857) against Pillow, a geographic GeoTIFF, and the errors for what is not supported.

use std::path::Path;

use farsight_satellite::{Crs, Georef, ReadError, SatelliteImage};
use farsight_testkit::{peer, run_ok, shared_data};
use farsight_vehicle::geodesy::EnuFrame;
use farsight_world::generate::{WorldParams, generate};
use farsight_world::products::{self, SatelliteParams};
use tiff::encoder::{TiffEncoder, colortype};
use tiff::tags::Tag;

#[test]
fn simulator_products_read_back_as_their_sidecar_says() {
    let g = generate(&WorldParams {
        size_m: [128.0, 160.0],
        resolution_m: 1.0,
        ..WorldParams::default()
    })
    .unwrap();
    let rgb = products::satellite_image(&g.world, &SatelliteParams::default());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("satellite.tif");
    let meta = products::write_satellite_geotiff(&path, &g.world, &rgb).unwrap();

    let image = SatelliteImage::read(&path).unwrap();
    assert_eq!(image.rgb, rgb);
    let geo = image.georef;
    assert_eq!(geo.crs, Crs::LocalEnu(meta.origin));
    assert_eq!((geo.width, geo.height), (256, 320));
    assert_eq!(geo.pixel_size_m(), [0.5, 0.5]);
    // In the world's own frame, pixel ↔ ENU is the sidecar's affine, exactly.
    let frame = EnuFrame::new(meta.origin);
    assert_eq!(
        geo.pixel_to_enu(&frame, [0.0, 0.0]),
        [meta.west_m, meta.north_m]
    );
    assert_eq!(
        geo.pixel_to_enu(&frame, [256.0, 320.0]),
        [meta.east_m, meta.south_m]
    );
    let centre = geo.pixel_to_enu(&frame, [10.5, 20.5]);
    assert_eq!(centre, [meta.west_m + 5.25, meta.north_m - 10.25]);
    assert_eq!(geo.enu_to_pixel(&frame, centre), [10.5, 20.5]);
    // WGS84 of the world's origin lands on the pixel the affine puts ENU (0, 0) at.
    let p = geo.geodetic_to_pixel(frame.origin());
    assert!(
        (p[0] - 128.0).abs() < 1e-9 && (p[1] - 160.0).abs() < 1e-9,
        "{p:?}"
    );
}

#[test]
fn a_satellite_image_at_the_world_resolution_is_georeferenced_as_the_world_grid() {
    let g = generate(&WorldParams {
        size_m: [128.0, 160.0],
        resolution_m: 0.5,
        ..WorldParams::default()
    })
    .unwrap();
    let rgb = products::satellite_image(&g.world, &SatelliteParams::default());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("satellite.tif");
    products::write_satellite_geotiff(&path, &g.world, &rgb).unwrap();
    assert_eq!(
        SatelliteImage::read(&path).unwrap().georef,
        Georef::of_grid(g.world.origin, &g.world.materials)
    );
}

#[test]
fn cogeo_reads_as_pillow_decodes_it_at_the_place_its_tags_say() {
    let Some(path) = shared_data("aerial/rasterio_cogeo_0p6m/cogeo.tif") else {
        return;
    };
    let image = SatelliteImage::read(&path).unwrap();
    let geo = image.georef;
    assert_eq!(geo.crs, Crs::WebMercator);
    assert_eq!((geo.width, geo.height), (1024, 1024));

    // Pixels: Pillow goes through libtiff and libjpeg; zune-jpeg's chroma upsampling and IDCT differ by
    // a level or so.
    let dir = tempfile::tempdir().unwrap();
    let raw = dir.path().join("cogeo.rgb");
    run_ok(
        peer("satellite_reference.py")
            .arg("decode")
            .arg(&path)
            .arg(&raw),
    );
    let theirs = std::fs::read(&raw).unwrap();
    let ours = image.rgb.as_raw();
    assert_eq!(theirs.len(), ours.len());
    let diffs: Vec<u32> = ours
        .iter()
        .zip(&theirs)
        .map(|(a, b)| u32::from(a.abs_diff(*b)))
        .collect();
    let mean = diffs.iter().sum::<u32>() as f64 / diffs.len() as f64;
    let max = diffs.iter().max().unwrap();
    let within_2 = diffs.iter().filter(|&&d| d <= 2).count() as f64 / diffs.len() as f64;
    eprintln!(
        "cogeo.tif vs Pillow: mean |Δ| {mean:.3}, max {max}, {:.2} % within 2 levels",
        100.0 * within_2
    );
    assert!(mean <= 0.5 && *max <= 8, "mean |Δ| {mean}, max {max}");

    // A crop keeps its pixels' places.
    let crop = image.crop([380, 120], [448, 448]);
    assert_eq!(crop.rgb.get_pixel(0, 0), image.rgb.get_pixel(380, 120));
    assert_eq!(
        crop.georef.pixel_to_geodetic([0.5, 0.5]),
        geo.pixel_to_geodetic([380.5, 120.5])
    );

    // The centre by hand from the tags (ModelTiepoint (0, 0) → (14321853.1157, 4533021.5254), scale
    // 0.597164 m) and EPSG:3857's inverse: lon = x/R, lat = 2·atan(e^(y/R)) − π/2.
    let r = 6_378_137.0_f64;
    let s = 0.597_164_034_843_444_8;
    let (x, y) = (
        14_321_853.115_736_904 + 512.0 * s,
        4_533_021.525_424_092 - 512.0 * s,
    );
    let lon = (x / r).to_degrees();
    let lat = (2.0 * (y / r).exp().atan() - std::f64::consts::FRAC_PI_2).to_degrees();
    let c = geo.centre();
    eprintln!(
        "cogeo.tif centre: {:.9}°N {:.9}°E",
        c.latitude_deg, c.longitude_deg
    );
    assert!((c.latitude_deg - lat).abs() < 1e-12 && (c.longitude_deg - lon).abs() < 1e-12);

    // The top edge on the ground: 1024 Mercator pixels shrink by cos(lat); the ellipsoid adds up to 0.7 %.
    let frame = EnuFrame::new(c);
    let [w, e] = [[0.0, 0.0], [1024.0, 0.0]].map(|p| geo.pixel_to_enu(&frame, p));
    let ground = (e[0] - w[0]).hypot(e[1] - w[1]);
    let lat_top = geo
        .pixel_to_geodetic([512.0, 0.0])
        .latitude_deg
        .to_radians();
    let spherical = 1024.0 * s * lat_top.cos();
    let size = geo.pixel_size_m();
    eprintln!(
        "cogeo.tif top edge {ground:.3} m (1024·scale·cos(lat) = {spherical:.3} m); pixel {:.5} × {:.5} m",
        size[0], size[1]
    );
    assert!(
        (ground / spherical - 1.0).abs() < 0.007,
        "{ground} vs {spherical}"
    );
    assert!((size[0] / (s * lat.to_radians().cos()) - 1.0).abs() < 0.007);
}

/// Writes a 4×3 RGB GeoTIFF with the given GeoKeys, tiepoint and scale.
fn write_geotiff(path: &Path, keys: &[u16], tiepoint: &[f64], scale: &[f64]) {
    let file = std::fs::File::create(path).unwrap();
    let mut enc = TiffEncoder::new(file).unwrap();
    let mut img = enc.new_image::<colortype::RGB8>(4, 3).unwrap();
    let e = img.encoder();
    e.write_tag(Tag::GeoKeyDirectoryTag, keys).unwrap();
    e.write_tag(Tag::ModelTiepointTag, tiepoint).unwrap();
    e.write_tag(Tag::ModelPixelScaleTag, scale).unwrap();
    img.write_data(&[7u8; 36]).unwrap();
}

#[test]
fn geographic_tiffs_with_pixel_is_point_tiepoints() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("wgs84.tif");
    // Geographic, PixelIsPoint, EPSG:4326; the tiepoint names the centre of pixel (1, 1).
    let keys = [1, 1, 0, 3, 1024, 0, 1, 2, 1025, 0, 1, 2, 2048, 0, 1, 4326];
    write_geotiff(
        &path,
        &keys,
        &[1.0, 1.0, 0.0, -79.5, 40.25, 0.0],
        &[1e-4, 2e-4, 0.0],
    );
    let geo = SatelliteImage::read(&path).unwrap().georef;
    assert_eq!(geo.crs, Crs::Geographic);
    let p = geo.pixel_to_geodetic([1.5, 1.5]);
    assert!((p.longitude_deg + 79.5).abs() < 1e-12 && (p.latitude_deg - 40.25).abs() < 1e-12);
}

fn read_error(keys: &[u16]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.tif");
    write_geotiff(
        &path,
        keys,
        &[0.0, 0.0, 0.0, 500_000.0, 4_400_000.0, 0.0],
        &[1.0, 1.0, 0.0],
    );
    match SatelliteImage::read(&path) {
        Err(e @ ReadError::Unsupported(..)) => e.to_string(),
        other => panic!("{other:?}"),
    }
}

#[test]
fn unsupported_georeferences_say_what_they_found() {
    // UTM zone 17N.
    let utm = read_error(&[1, 1, 0, 2, 1024, 0, 1, 1, 3072, 0, 1, 32617]);
    assert!(utm.contains("EPSG:32617"), "{utm}");
    // NAD83 geographic.
    let nad = read_error(&[1, 1, 0, 2, 1024, 0, 1, 2, 2048, 0, 1, 4269]);
    assert!(nad.contains("EPSG:4269"), "{nad}");
    // The simulator's user-defined CRS without its sidecar.
    let local = read_error(&[1, 1, 0, 2, 1024, 0, 1, 1, 3072, 0, 1, 32767]);
    assert!(local.contains("sidecar"), "{local}");
    eprintln!("{utm}\n{nad}\n{local}");
}

#[test]
fn unsupported_pixels_say_what_they_are() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rgb16.tif");
    let mut enc = TiffEncoder::new(std::fs::File::create(&path).unwrap()).unwrap();
    let mut img = enc.new_image::<colortype::RGB16>(2, 2).unwrap();
    let e = img.encoder();
    e.write_tag(
        Tag::GeoKeyDirectoryTag,
        &[1u16, 1, 0, 1, 1024, 0, 1, 2, 2048, 0, 1, 4326][..],
    )
    .unwrap();
    e.write_tag(Tag::ModelTiepointTag, &[0.0, 0.0, 0.0, 10.0, 50.0, 0.0][..])
        .unwrap();
    e.write_tag(Tag::ModelPixelScaleTag, &[1e-4, 1e-4, 0.0][..])
        .unwrap();
    img.write_data(&[1000u16; 12]).unwrap();
    let err = SatelliteImage::read(&path).unwrap_err().to_string();
    eprintln!("{err}");
    assert!(err.contains("RGB(16)"), "{err}");
}
