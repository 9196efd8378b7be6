//! WGS84 conversions against published numbers and independent approximations, and ENU round trips.

use farsight_vehicle::geodesy::{EnuFrame, Geodetic, WGS84_B, ecef_to_geodetic, geodetic_to_ecef};

fn geo(latitude_deg: f64, longitude_deg: f64, altitude_m: f64) -> Geodetic {
    Geodetic {
        latitude_deg,
        longitude_deg,
        altitude_m,
    }
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// IOGP Guidance Note 7-2, the worked example of EPSG method 9602 (geographic ↔ geocentric) on WGS 84:
/// 53°48'33.820"N 2°07'46.380"E, 73.0 m ↔ X 3771793.968, Y 140253.342, Z 5124304.349 m.
const EPSG_LAT: f64 = 53.0 + 48.0 / 60.0 + 33.820 / 3600.0;
const EPSG_LON: f64 = 2.0 + 7.0 / 60.0 + 46.380 / 3600.0;
const EPSG_XYZ: [f64; 3] = [3_771_793.968, 140_253.342, 5_124_304.349];

#[test]
fn geodetic_to_ecef_matches_the_epsg_worked_example_and_the_axes() {
    let xyz = geodetic_to_ecef(geo(EPSG_LAT, EPSG_LON, 73.0));
    assert!(dist(xyz, EPSG_XYZ) < 1e-3, "{xyz:?}");
    // On the equator at the prime meridian: the semi-major axis; at the pole: the published semi-minor axis.
    assert!(
        dist(
            geodetic_to_ecef(geo(0.0, 0.0, 0.0)),
            [6_378_137.0, 0.0, 0.0]
        ) < 1e-9
    );
    assert!(
        dist(
            geodetic_to_ecef(geo(90.0, 0.0, 0.0)),
            [0.0, 0.0, 6_356_752.314_245]
        ) < 1e-6
    );
    assert!((WGS84_B - 6_356_752.314_245).abs() < 1e-6);
}

#[test]
fn ecef_to_geodetic_inverts_the_epsg_worked_example() {
    let g = ecef_to_geodetic(EPSG_XYZ);
    // The published XYZ are rounded to the millimetre; 1e-8° is about a millimetre on the ground.
    assert!((g.latitude_deg - EPSG_LAT).abs() < 2e-8, "{g:?}");
    assert!((g.longitude_deg - EPSG_LON).abs() < 2e-8, "{g:?}");
    assert!((g.altitude_m - 73.0).abs() < 2e-3, "{g:?}");
    // Far from the surface too: 400 km up and 3000 km down.
    for h in [400e3, -3000e3, 0.0] {
        for lat in [-89.9, -45.0, 0.0, 12.3, 60.0, 89.99] {
            let back = ecef_to_geodetic(geodetic_to_ecef(geo(lat, -120.0, h)));
            assert!(
                (back.latitude_deg - lat).abs() < 1e-9,
                "{lat} {h}: {back:?}"
            );
            assert!((back.altitude_m - h).abs() < 1e-5, "{lat} {h}: {back:?}");
        }
    }
}

#[test]
fn a_degree_at_45_degrees_is_111_km_north_and_79_km_east() {
    let frame = EnuFrame::new(geo(45.0, 7.0, 0.0));
    // Local scale from a 0.01° step (the chord is the arc to a micrometre). References: the series for the
    // length of a degree, 111132.954 − 559.822 cos 2φ + 1.175 cos 4φ (latitude) and
    // 111412.84 cos φ − 93.5 cos 3φ + 0.118 cos 5φ (longitude).
    let phi = 45f64.to_radians();
    let lat_ref = 111_132.954 - 559.822 * (2.0 * phi).cos() + 1.175 * (4.0 * phi).cos();
    let lon_ref = 111_412.84 * phi.cos() - 93.5 * (3.0 * phi).cos() + 0.118 * (5.0 * phi).cos();
    let n = frame.geodetic_to_enu(geo(45.005, 7.0, 0.0))[1]
        - frame.geodetic_to_enu(geo(44.995, 7.0, 0.0))[1];
    let e = frame.geodetic_to_enu(geo(45.0, 7.005, 0.0))[0]
        - frame.geodetic_to_enu(geo(45.0, 6.995, 0.0))[0];
    assert!(
        (n * 100.0 - lat_ref).abs() < 0.5,
        "{} vs {lat_ref}",
        n * 100.0
    );
    assert!(
        (e * 100.0 - lon_ref).abs() < 0.5,
        "{} vs {lon_ref}",
        e * 100.0
    );
    let whole = frame.geodetic_to_enu(geo(45.5, 7.0, 0.0))[1]
        - frame.geodetic_to_enu(geo(44.5, 7.0, 0.0))[1];
    assert!((whole - 111_132.0).abs() < 100.0, "{whole}");
}

#[test]
fn enu_round_trips_within_a_millimetre_over_five_kilometres() {
    let origins = [
        geo(45.0, 7.0, 300.0),
        geo(-33.87, 151.21, 50.0),
        geo(69.65, 18.96, 10.0),
        geo(0.05, -78.5, 2800.0),
    ];
    for origin in origins {
        let frame = EnuFrame::new(origin);
        let mut worst = 0.0f64;
        for i in -10..=10 {
            for j in -10..=10 {
                for up in [-200.0, 0.0, 600.0] {
                    let enu = [500.0 * i as f64, 500.0 * j as f64, up];
                    let fix = frame.enu_to_geodetic(enu);
                    worst = worst.max(dist(frame.geodetic_to_enu(fix), enu));
                }
            }
        }
        assert!(worst < 1e-3, "{origin:?}: {worst} m");
        // The axes point where they should.
        let north = frame.enu_to_geodetic([0.0, 100.0, 0.0]);
        let east = frame.enu_to_geodetic([100.0, 0.0, 0.0]);
        let up = frame.enu_to_geodetic([0.0, 0.0, 100.0]);
        assert!(
            north.latitude_deg > origin.latitude_deg && east.longitude_deg > origin.longitude_deg
        );
        assert!((up.altitude_m - origin.altitude_m - 100.0).abs() < 1e-6);
        assert!((up.latitude_deg - origin.latitude_deg).abs() < 1e-12);
        assert!(dist(frame.geodetic_to_enu(origin), [0.0; 3]) < 1e-6);
    }
}
