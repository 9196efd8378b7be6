//! Bag throughput for small messages, against the `rosbags` Python reader on the same bag in the same run.
//! `cargo bench -p farsight_bag` (after `cargo xtask setup`, for the venv).

use std::process::Command;
use std::time::Instant;

use farsight_bag::{BagReader, BagWriter};
use farsight_msgs::sensor_msgs::msg::Imu;

const READ_WITH_ROSBAGS: &str = r#"
import sys, time
from pathlib import Path
from rosbags.highlevel import AnyReader
start = time.perf_counter()
n = 0
with AnyReader([Path(sys.argv[1])]) as reader:
    for connection, _, raw in reader.messages():
        reader.deserialize(raw, connection.msgtype)
        n += 1
print(n, time.perf_counter() - start)
"#;

fn main() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("speed");
    let n = 200_000u64;
    let imu = Imu {
        header: farsight_msgs::std_msgs::msg::Header {
            frame_id: "imu_link".into(),
            ..Default::default()
        },
        ..Default::default()
    };

    let start = Instant::now();
    let mut writer = BagWriter::create(&dir).unwrap();
    for i in 0..n {
        writer.write("/imu/data", i * 1000, &imu).unwrap();
    }
    writer.finish().unwrap();
    let write_s = start.elapsed().as_secs_f64();

    let start = Instant::now();
    let mut read = 0u64;
    for msg in BagReader::open(&dir).unwrap().messages() {
        let imu: Imu = msg.unwrap().decode().unwrap();
        read += u64::from(imu.header.frame_id == "imu_link");
    }
    let read_s = start.elapsed().as_secs_f64();
    assert_eq!(read, n);

    let size = std::fs::metadata(dir.join("speed_0.mcap")).unwrap().len();
    println!("{n} sensor_msgs/Imu ({size} B on disk)");
    println!(
        "farsight_bag write+encode: {:>10.0} msg/s",
        n as f64 / write_s
    );
    println!(
        "farsight_bag read+decode:  {:>10.0} msg/s",
        n as f64 / read_s
    );
    let python = std::env::var("FARSIGHT_PYTHON").unwrap_or_else(|_| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../.venv/bin/python").to_owned()
    });
    match Command::new(&python)
        .arg("-c")
        .arg(READ_WITH_ROSBAGS)
        .arg(&dir)
        .output()
    {
        Ok(out) if out.status.success() => {
            let text = String::from_utf8_lossy(&out.stdout);
            let mut fields = text.split_whitespace();
            let count: u64 = fields.next().unwrap().parse().unwrap();
            let seconds: f64 = fields.next().unwrap().parse().unwrap();
            assert_eq!(count, n);
            println!(
                "rosbags read+decode:       {:>10.0} msg/s  (farsight_bag is {:.1}x faster)",
                n as f64 / seconds,
                seconds / read_s
            );
        }
        _ => println!("rosbags reference skipped: no venv at {python} (run `cargo xtask setup`)"),
    }
}
