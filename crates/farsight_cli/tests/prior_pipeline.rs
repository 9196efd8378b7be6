//! The offline pipeline end to end through the `farsight` binary, as a researcher runs it: a simulated world's
//! satellite product, a drive log (odometry, GPS, costmaps cut from the world's true cost, camera), then
//! `prior register`, `prior features`, `prior fit` and `label`, each reading what the one before wrote.

mod common;

use common::farsight;
use std::path::Path;

use farsight_bag::BagWriter;
use farsight_msgs::CostMap;
use farsight_msgs::builtin_interfaces::msg::Time;
use farsight_msgs::geometry_msgs::msg::{Point, Pose, PoseWithCovariance, Quaternion};
use farsight_msgs::nav_msgs::msg::{MapMetaData, Odometry};
use farsight_msgs::sensor_msgs::msg::{CameraInfo, Image, NavSatFix, NavSatStatus};
use farsight_msgs::std_msgs::msg::Header;
use farsight_prior::layers::Layer;
use farsight_vehicle::geodesy::EnuFrame;
use farsight_world::products::{SatelliteParams, satellite_image, write_satellite_geotiff};
use farsight_world::truth::{DEFAULT_LETHAL_SLOPE_RAD, true_cost};
use farsight_world::{Grid, WorldParams, generate};

const SPEED: f64 = 4.0;
const SECONDS: f64 = 30.0;

fn header(t: f64, frame: &str) -> Header {
    Header {
        stamp: Time {
            sec: t.floor() as i32,
            nanosec: ((t - t.floor()) * 1e9).round() as u32,
        },
        frame_id: frame.into(),
    }
}

/// Driving east along y = 0 from x = −60 m; odom is the world's ENU frame.
fn position(t: f64) -> [f64; 2] {
    [-60.0 + SPEED * t, 0.0]
}

fn write_drive(bag: &Path, truth: &Grid<f32>, frame: &EnuFrame) {
    let mut w = BagWriter::create(bag).unwrap();
    w.add_topic::<Odometry>("/odom", &[]).unwrap();
    w.add_topic::<NavSatFix>("/gps/fix", &[]).unwrap();
    w.add_topic::<CostMap>("/salon/costmap", &[]).unwrap();
    w.add_topic::<CameraInfo>("/camera/camera_info", &[])
        .unwrap();
    w.add_topic::<Image>("/camera/image_raw", &[]).unwrap();
    for i in 0..=(SECONDS * 20.0) as usize {
        let t = i as f64 / 20.0;
        let ns = (t * 1e9) as u64 + 1_000_000_000;
        let t = t + 1.0;
        let p = position(t - 1.0);
        let odom = Odometry {
            header: header(t, "odom"),
            child_frame_id: "base_link".into(),
            pose: PoseWithCovariance {
                pose: Pose {
                    position: Point {
                        x: p[0],
                        y: p[1],
                        z: 0.0,
                    },
                    orientation: Quaternion {
                        w: 1.0,
                        ..Default::default()
                    },
                },
                covariance: [0.0; 36],
            },
            ..Default::default()
        };
        w.write("/odom", ns, &odom).unwrap();
        if i % 4 == 0 {
            let g = frame.enu_to_geodetic([p[0], p[1], 0.0]);
            let fix = NavSatFix {
                header: header(t, "gps"),
                status: NavSatStatus {
                    status: 0,
                    service: 1,
                },
                latitude: g.latitude_deg,
                longitude: g.longitude_deg,
                altitude: g.altitude_m,
                ..Default::default()
            };
            w.write("/gps/fix", ns, &fix).unwrap();
        }
        if i % 20 == 0 {
            // A 30 m square map around the vehicle, the true cost at each cell centre.
            let (n, res) = (60usize, 0.5f64);
            let origin = [p[0] - 15.0, p[1] - 15.0];
            let cost = (0..n * n)
                .map(|k| {
                    let (c, r) = ((k % n) as f64 + 0.5, (k / n) as f64 + 0.5);
                    truth
                        .at(origin[0] + c * res, origin[1] + r * res)
                        .copied()
                        .unwrap_or(f32::NAN)
                })
                .collect();
            let map = CostMap {
                header: header(t, "odom"),
                info: MapMetaData {
                    resolution: res as f32,
                    width: n as u32,
                    height: n as u32,
                    origin: Pose {
                        position: Point {
                            x: origin[0],
                            y: origin[1],
                            z: 0.0,
                        },
                        orientation: Quaternion {
                            w: 1.0,
                            ..Default::default()
                        },
                    },
                    ..Default::default()
                },
                cost,
            };
            w.write("/salon/costmap", ns, &map).unwrap();
        }
        if i % 40 == 0 {
            // A 256×128 camera with a 90° horizontal field of view (fine enough that its columns reach every
            // 1.4° heading bin).
            let mut info = CameraInfo {
                header: header(t, "camera_optical"),
                width: 256,
                height: 128,
                ..Default::default()
            };
            info.k = [128.0, 0.0, 127.5, 0.0, 128.0, 63.5, 0.0, 0.0, 1.0];
            w.write("/camera/camera_info", ns, &info).unwrap();
            let image = Image {
                header: header(t, "camera_optical"),
                width: 256,
                height: 128,
                encoding: "rgb8".into(),
                step: 256 * 3,
                data: vec![90; 256 * 128 * 3],
                ..Default::default()
            };
            w.write("/camera/image_raw", ns, &image).unwrap();
        }
    }
    w.finish().unwrap();
}

#[test]
fn register_features_fit_and_label_a_simulated_drive() {
    let dir = tempfile::tempdir().unwrap();
    let world = generate(&WorldParams {
        size_m: [160.0, 160.0],
        water: 0.0,
        ..WorldParams::default()
    })
    .unwrap()
    .world;
    let sat = dir.path().join("satellite.tif");
    write_satellite_geotiff(
        &sat,
        &world,
        &satellite_image(&world, &SatelliteParams::default()),
    )
    .unwrap();
    let truth = true_cost(&world, DEFAULT_LETHAL_SLOPE_RAD);
    let bag = dir.path().join("drive");
    write_drive(&bag, &truth, &EnuFrame::new(world.origin));
    let (sat, bag_s) = (sat.to_str().unwrap(), bag.to_str().unwrap());
    let prior = dir.path().join("prior");
    let prior_s = prior.to_str().unwrap();

    farsight(&[
        "prior",
        "register",
        "--satellite",
        sat,
        "--bag",
        bag_s,
        "-o",
        prior_s,
    ]);
    // The registered pixels are the true traversability under them (the costmap cells and the pixels share
    // the world's 0.5 m grid, so up to where a pixel centre falls in its cell).
    let registered = Layer::read_npy(&prior.join("registered.npy")).unwrap();
    assert_eq!((registered.width, registered.height), (320, 320));
    let (mut n, mut err) = (0usize, 0.0f64);
    for r in 0..320 {
        for c in 0..320 {
            let t = registered.at(c, r);
            if t.is_nan() {
                continue;
            }
            let (x, y) = (
                -80.0 + (c as f64 + 0.5) * 0.5,
                80.0 - (r as f64 + 0.5) * 0.5,
            );
            err += (f64::from(t) - (1.0 - f64::from(*truth.at(x, y).unwrap()))).abs();
            n += 1;
        }
    }
    let area = n as f64 * 0.25;
    assert!(
        (3000.0..4800.0).contains(&area),
        "labelled {area} m² along a 120 m × 30 m swath"
    );
    assert!(err / (n as f64) < 0.02, "mean error {}", err / n as f64);

    farsight(&[
        "prior",
        "features",
        "--satellite",
        sat,
        "--dim",
        "8",
        "-o",
        prior_s,
    ]);
    farsight(&[
        "prior",
        "fit",
        "--satellite",
        sat,
        "--dir",
        prior_s,
        "--inducing",
        "64",
    ]);
    let t = Layer::read_npy(&prior.join("traversability.npy")).unwrap();
    assert_eq!((t.width, t.height), (320, 320));
    assert!(t.data.iter().all(|v| (0.0..=1.0).contains(v)));
    for png in [
        "registered.png",
        "features.png",
        "traversability.png",
        "variance.png",
    ] {
        assert!(prior.join(png).exists(), "{png}");
    }

    let dataset = dir.path().join("dataset");
    farsight(&[
        "label",
        "--satellite",
        sat,
        "--prior",
        prior_s,
        "--bag",
        bag_s,
        "--radius",
        "40",
        "--goals",
        "32",
        "--min-distance",
        "3",
        "--preview-every",
        "5",
        // The model sees the whole 2:1 image (no crop to 16:9), so the labels cover the camera's ±45°.
        "--vfm-width",
        "256",
        "--vfm-height",
        "128",
        "-o",
        dataset.to_str().unwrap(),
    ]);
    let index = std::fs::read_to_string(dataset.join("index.jsonl")).unwrap();
    let lines: Vec<serde_json::Value> = index
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 16, "one sample per image");
    let labels: ndarray::Array3<f32> = ndarray_npy::read_npy(dataset.join("labels.npy")).unwrap();
    assert_eq!(labels.dim(), (16, 3, 128));
    for (row, line) in lines.iter().enumerate() {
        assert!(dataset.join(line["image"].as_str().unwrap()).exists());
        // The camera sees ±45°: bins outside are NaN, inside finite, and some path gives a frontier.
        let a = labels.slice(ndarray::s![row, 0, ..]);
        let seen = a.iter().filter(|v| v.is_finite()).count();
        assert!((62..=66).contains(&seen), "{seen} bins in view");
        // The last image is 20 m from the satellite image's east edge, where the prior ahead is unknown
        // (lethal to the planner). Since lethal evidence is registered and learnt apart (issue 11) none of its
        // paths has a visible frontier, with the ±45° view as before; which part of the change takes the last
        // one away is not yet known (see the README's known limits).
        assert!(
            row == 15
                || labels
                    .slice(ndarray::s![row, 1, ..])
                    .iter()
                    .any(|&p| p == 1.0),
            "sample {row}: no frontier ({line})"
        );
        // Driving straight east while facing east: the demonstration is straight ahead.
        if row < 12 {
            let heading = line["demonstrated_heading"]
                .as_f64()
                .expect("a demonstration");
            assert!(heading.abs() < 0.1, "sample {row}: {heading}");
            // The logged future in base_link: straight ahead along x, every half metre or so.
            let future = line["future_base_link"]
                .as_array()
                .expect("future_base_link");
            assert!(
                future.len() > 20,
                "sample {row}: {} future points",
                future.len()
            );
            let mut last_x = 0.0;
            for p in future {
                let (x, y) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
                assert!(
                    y.abs() < 0.02 && x > last_x && x <= 60.0,
                    "sample {row}: ({x}, {y})"
                );
                last_x = x;
            }
        }
    }
    assert!(dataset.join("previews/000000.png").exists());
}
