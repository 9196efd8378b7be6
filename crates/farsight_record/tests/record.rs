//! A short demonstration recorded end to end: the expert reaches its goal near the optimal path, and the bag
//! holds every stream at its rate, with the features and cost maps the live graph would have logged.

use std::sync::Arc;

use farsight_bag::BagReader;
use farsight_courses::planner::inflate_lethal;
use farsight_msgs::nav_msgs::msg::Odometry;
use farsight_msgs::sensor_msgs::msg::Image;
use farsight_msgs::{CostMap, FeatureMap};
use farsight_record::{Perception, RecordParams, pick_drives, record, record_drive};
use farsight_testkit::repo_root;
use farsight_world::truth::true_cost;
use farsight_world::{WorldParams, generate};
use radio_features::{RadioFeatures, RadioParams};
use salon_costmap::{SalonCostmap, SalonParams};

#[test]
fn a_drive_is_logged_with_every_stream() {
    let params = WorldParams {
        seed: 3,
        size_m: [256.0, 256.0],
        ..WorldParams::default()
    };
    let generated = generate(&params).unwrap();
    let truth = true_cost(&generated.world, params.lethal_slope_rad);
    let cost = inflate_lethal(&truth, 0.8);
    let drives = pick_drives(&generated, &cost, 1, 40.0, 60.0, 5).unwrap();
    let (drive, field) = &drives[0];
    let straight = (drive.goal[0] - drive.start.x).hypot(drive.goal[1] - drive.start.y);
    assert!((40.0..=60.0).contains(&straight), "goal {straight} m away");

    let radio = RadioParams {
        model_path: repo_root()
            .join(".cache/models/dinov2_vits14_backbone.onnx")
            .display()
            .to_string(),
        input_width: 224,
        input_height: 126,
        half: true,
        ..RadioParams::default()
    };
    let mut perception = Perception {
        radio: RadioFeatures::new(radio).unwrap(),
        salon: SalonCostmap::new(SalonParams::default()),
    };
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("drive");
    let summary = record_drive(
        Arc::new(generated.world.clone()),
        field,
        drive,
        &RecordParams {
            time_limit_s: 60.0,
            ..RecordParams::default()
        },
        &mut perception,
        &bag,
        &mut |_| {},
    )
    .unwrap();
    assert!(summary.reached_goal, "{summary:?}");
    assert!(
        summary.driven_m < 1.3 * drive.optimal_length_m + 5.0,
        "{} m driven for an optimal {} m",
        summary.driven_m,
        drive.optimal_length_m
    );

    let reader = BagReader::open(&bag).unwrap();
    let count = |topic: &str| {
        reader
            .topics()
            .iter()
            .find(|t| t.topic.name == topic)
            .map_or(0, |t| t.message_count)
    };
    let seconds = summary.duration_s;
    for (topic, hz) in [
        (record::IMU, 100.0),
        (record::ODOM, 50.0),
        (record::GPS, 10.0),
        (record::IMAGE, 2.0),
        (record::CAMERA_INFO, 2.0),
        (record::LIDAR, 2.0),
        (record::FEATURES, 2.0),
        (record::COMMAND, 10.0),
        (record::COSTMAP, 1.0),
    ] {
        let n = count(topic) as f64;
        assert!(
            (n - hz * seconds).abs() <= 2.0,
            "{topic}: {n} messages in {seconds} s, expected {hz} Hz"
        );
    }
    let mut last_odom: Option<Odometry> = None;
    let (mut images, mut maps, mut finite_cells) = (0, 0, 0usize);
    for msg in reader
        .messages_on(&[
            record::ODOM,
            record::IMAGE,
            record::FEATURES,
            record::COSTMAP,
        ])
        .unwrap()
    {
        let msg = msg.unwrap();
        match msg.topic.name.as_str() {
            record::ODOM => last_odom = Some(msg.decode().unwrap()),
            record::IMAGE => {
                let image: Image = msg.decode().unwrap();
                assert_eq!(
                    (image.width, image.height, image.encoding.as_str()),
                    (512, 272, "rgb8")
                );
                images += 1;
            }
            record::FEATURES => {
                let map: FeatureMap = msg.decode().unwrap();
                map.validate().unwrap();
                assert_eq!((map.channels, map.height, map.width), (384, 9, 16));
                assert_eq!(map.camera_info.width, 224, "the CameraInfo the model saw");
            }
            record::COSTMAP => {
                let map: CostMap = msg.decode().unwrap();
                finite_cells = finite_cells.max(map.cost.iter().filter(|c| c.is_finite()).count());
                maps += 1;
            }
            _ => unreachable!(),
        }
    }
    assert_eq!(images as u64, count(record::IMAGE));
    assert!(maps > 0);
    // SALON priced ground the LiDAR painted with features once its GP had samples: over a 40–60 m drive,
    // a few hundred square metres at least (0.25 m² cells).
    assert!(finite_cells > 500, "{finite_cells} cells with a cost");
    let end = last_odom.unwrap().pose.pose.position;
    assert!((end.x - drive.goal[0]).hypot(end.y - drive.goal[1]) < 5.5);
}
