//! DEM slopes against numpy.gradient on real DEMs, and the cell sizes of a geographic DEM against the
//! published lengths of a degree.

use farsight_prior::slope::{lethal_pixels, slope};
use farsight_testkit::{peer_exchange, shared_data};
use farsight_vehicle::geodesy::Geodetic;
use farsight_world::dem::{Raster, read_esri_ascii, read_geotiff_dem};

/// Our slopes equal numpy's within `tolerance` [rad], nodata included.
fn check_against_numpy(dem: &Raster, dx_per_row: Vec<f64>, dy: f64, tolerance: f64) -> usize {
    let z: Vec<Vec<Option<f64>>> = (0..dem.height)
        .map(|r| (0..dem.width).map(|c| dem.get(c, r)).collect())
        .collect();
    let request = serde_json::json!({ "z": z, "dx": dx_per_row, "dy": dy });
    let output = peer_exchange("slope_reference.py", &[], request.to_string().as_bytes());
    let reference: Vec<Vec<Option<f64>>> = serde_json::from_slice(&output).unwrap();
    let ours = slope(dem).unwrap();
    let mut compared = 0;
    for (r, row) in reference.iter().enumerate() {
        for (c, want) in row.iter().enumerate() {
            let got = ours.radians[r * dem.width + c];
            match want {
                None => assert!(got.is_nan(), "cell ({c}, {r}): {got}, numpy NaN"),
                Some(w) => {
                    assert!(
                        (f64::from(got) - w).abs() < tolerance,
                        "cell ({c}, {r}): {got} vs {w}"
                    );
                    compared += 1;
                }
            }
        }
    }
    compared
}

#[test]
fn projected_dem_slopes_equal_numpy_gradient() {
    let Some(path) = shared_data("dem/topotoolbox_bigtujunga_30m/srtm_bigtujunga30m_utm11.tif")
    else {
        return;
    };
    let dem = read_geotiff_dem(&path).unwrap();
    assert!(!dem.geographic);
    let compared = check_against_numpy(&dem, vec![dem.cell_x; dem.height], dem.cell_y, 1e-6);
    let s = slope(&dem).unwrap();
    let steep = s.radians.iter().filter(|&&a| f64::from(a) > 0.44).count();
    println!("Big Tujunga 30 m: {compared} cells equal numpy; {steep} steeper than 0.44 rad");
    assert!(compared > 700_000);
    // The San Gabriel Mountains are steep: a large share of 30 m cells exceed 25°.
    assert!(steep > compared / 10, "{steep} steep cells");
}

#[test]
fn geographic_dem_cells_shrink_with_latitude_and_slopes_equal_numpy() {
    let Some(path) = shared_data("dem/landlab_asc/SRTMGL3_front_range_40.09_-105.55.asc") else {
        return;
    };
    let dem = read_esri_ascii(&path).unwrap();
    assert!(dem.geographic);
    // The published series for the length of a degree on WGS84 (e.g. Wikipedia "Latitude", "Longitude").
    let lat_len = |lat: f64| {
        let p = lat.to_radians();
        111_132.954 - 559.822 * (2.0 * p).cos() + 1.175 * (4.0 * p).cos()
    };
    let lon_len = |lat: f64| {
        let p = lat.to_radians();
        111_412.84 * p.cos() - 93.5 * (3.0 * p).cos() + 0.118 * (5.0 * p).cos()
    };
    let row_40 = dem.height / 2;
    let lat = dem.north - (row_40 as f64 + 0.5) * dem.cell_y;
    let dx: Vec<f64> = (0..dem.height)
        .map(|r| dem.cell_x * lon_len(dem.north - (r as f64 + 0.5) * dem.cell_y))
        .collect();
    let dy = dem.cell_y * lat_len(lat);
    // The cell sizes used inside `slope` are checked through a flat tilted plane: a plane rising 1 m per
    // metre northwards has slope 45° everywhere only if dy is right.
    let plane = Raster {
        data: (0..dem.height * dem.width)
            .map(|i| Some(-((i / dem.width) as f64) * dy))
            .collect(),
        ..dem.clone()
    };
    let s = slope(&plane).unwrap();
    let mid = s.radians[row_40 * dem.width + dem.width / 2];
    assert!(
        (f64::from(mid) - std::f64::consts::FRAC_PI_4).abs() < 1e-4,
        "{mid}"
    );
    let east = Raster {
        data: (0..dem.height * dem.width)
            .map(|i| Some((i % dem.width) as f64 * dem.cell_x * lon_len(lat)))
            .collect(),
        ..dem.clone()
    };
    let s = slope(&east).unwrap();
    let mid = s.radians[row_40 * dem.width + dem.width / 2];
    assert!(
        (f64::from(mid) - std::f64::consts::FRAC_PI_4).abs() < 1e-4,
        "{mid}"
    );

    // The series and our ellipsoid radii agree to about 1e-5 relative, which bounds the difference.
    let compared = check_against_numpy(&dem, dx, dy, 2e-5);
    assert!(compared > 30_000, "{compared}");
}

#[test]
fn steep_cells_become_lethal_pixels_of_an_image_over_the_dem() {
    let Some(path) = shared_data("dem/landlab_asc/SRTMGL3_front_range_40.09_-105.55.asc") else {
        return;
    };
    let dem = read_esri_ascii(&path).unwrap();
    let slopes = slope(&dem).unwrap();
    // An "image" that is the DEM's own grid, pixel for cell: lethal pixels are exactly the steep cells.
    let (w, h) = (dem.width, dem.height);
    let to_geodetic = |p: [f64; 2]| Geodetic {
        latitude_deg: dem.north - p[1] * dem.cell_y,
        longitude_deg: dem.west + p[0] * dem.cell_x,
        altitude_m: 0.0,
    };
    let lethal = lethal_pixels(&dem, &slopes, 0.3, w, h, &to_geodetic).unwrap();
    for (i, &l) in lethal.iter().enumerate() {
        assert_eq!(l, f64::from(slopes.radians[i]) > 0.3, "pixel {i}");
    }
    assert!(lethal.iter().any(|&l| l) && !lethal.iter().all(|&l| l));
    // A projected DEM without a frame cannot be placed under an image, and says why.
    let Some(utm) = shared_data("dem/topotoolbox_bigtujunga_30m/srtm_bigtujunga30m_utm11.tif")
    else {
        return;
    };
    let utm = read_geotiff_dem(&utm).unwrap();
    let err = lethal_pixels(&utm, &slope(&utm).unwrap(), 0.3, 2, 2, &to_geodetic).unwrap_err();
    assert!(err.to_string().contains("reproject"), "{err}");
}
