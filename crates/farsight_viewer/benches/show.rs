//! Cost of showing one message (conversion + Rerun logging into an in-memory sink, flushed), per kind, at
//! the graph's sizes: a 512×272 rgb8 frame, a 200×200 costmap, 128 heading bins, odometry.
//! `cargo bench -p farsight_viewer`.

use std::time::Instant;

use farsight_msgs::{
    CostMap, HeadingScores, builtin_interfaces::msg::Time, nav_msgs::msg::Odometry,
    sensor_msgs::msg::Image, std_msgs::msg::Header,
};
use farsight_viewer::{Input, Viewer, ViewerConfig};

fn header(i: u32) -> Header {
    Header {
        stamp: Time {
            sec: 1 + i as i32 / 10,
            nanosec: (i % 10) * 100_000_000,
        },
        frame_id: String::new(),
    }
}

/// Builds the i-th message of a kind.
type Make = Box<dyn Fn(u32) -> Input>;

fn main() {
    let (rec, storage) = rerun::RecordingStreamBuilder::new("bench")
        .memory()
        .unwrap();
    let mut viewer = Viewer::new(rec, ViewerConfig::default());
    let kinds: [(&str, u32, Make); 4] = [
        (
            "camera 512x272 rgb8",
            100,
            Box::new(|i| {
                Input::Image(Image {
                    header: header(i),
                    height: 272,
                    width: 512,
                    encoding: "rgb8".into(),
                    step: 512 * 3,
                    data: vec![i as u8; 512 * 272 * 3],
                    ..Default::default()
                })
            }),
        ),
        (
            "costmap 200x200",
            100,
            Box::new(|i| {
                let mut map = CostMap {
                    header: header(i),
                    cost: (0..40_000).map(|c| (c % 101) as f32 / 100.0).collect(),
                    ..Default::default()
                };
                map.info.width = 200;
                map.info.height = 200;
                map.info.resolution = 0.2;
                map.info.origin.orientation.w = 1.0;
                Input::CostMap(map)
            }),
        ),
        (
            "heading scores 128 bins",
            1000,
            Box::new(|i| {
                Input::HeadingScores(HeadingScores {
                    header: header(i),
                    angle_min: -1.56,
                    angle_increment: 0.0245,
                    scores: (0..128).map(|k| ((k + i) % 50) as f32 / 50.0).collect(),
                })
            }),
        ),
        (
            "odometry (trail of up to 2000 points)",
            5000,
            Box::new(|i| {
                let mut odom = Odometry {
                    header: header(i),
                    ..Default::default()
                };
                odom.pose.pose.position.x = f64::from(i) * 0.5;
                odom.pose.pose.orientation.w = 1.0;
                Input::Odom(Box::new(odom))
            }),
        ),
    ];
    for (name, count, make) in kinds {
        let inputs: Vec<Input> = (0..count).map(make).collect();
        let start = Instant::now();
        for input in inputs {
            assert!(viewer.show("/bench", Ok(input), 0));
        }
        viewer.flush().unwrap();
        let us = start.elapsed().as_secs_f64() * 1e6 / f64::from(count);
        println!("{name:<40} {us:>9.1} µs per message");
        storage.take();
    }
}
