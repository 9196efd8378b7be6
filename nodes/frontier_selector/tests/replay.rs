//! `frontier_selector replay` as a field engineer runs it (the binary, no DDS) over bags written here: the
//! output opens in Python rosbags and holds the inputs plus exactly what the core computes; two runs are
//! byte-identical; remaps, `--topics` and parameters apply; a truncated bag ends in one error naming the file
//! after a complete output bag.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use farsight_bag::{BagReader, BagWriter};
use farsight_graph_tests::json_difference;
use farsight_msgs::HeadingScores;
use farsight_msgs::geometry_msgs::msg::PoseStamped;
use farsight_msgs::nav_msgs::msg::Odometry;
use frontier_selector::{FrontierSelector, SelectorParams};
use serde_json::{Value, json};

const VALUES: &str = "/frontier/values";
const WAYPOINT: &str = "/frontier/waypoint";

fn repo_root() -> PathBuf {
    farsight_testkit::repo_root()
}

fn replay(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_frontier_selector"))
        .arg("replay")
        .args(args)
        .output()
        .unwrap()
}

fn replay_ok(args: &[&str]) -> String {
    let out = replay(args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "replay {args:?} failed:\n{stderr}");
    stderr
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The core over the bag's messages on the fed topics (named as in the bag), in log-time order with the
/// log time as ROS time: the outputs as (topic, log time, JSON).
fn core_outputs(
    bag: &Path,
    params: &SelectorParams,
    [scores, odom, goal]: [&str; 3],
    [values, waypoint]: [&str; 2],
) -> Vec<(String, u64, Value)> {
    let mut core = FrontierSelector::new(params);
    let mut out = Vec::new();
    for msg in BagReader::open(bag).unwrap().messages() {
        let msg = msg.unwrap();
        let name = msg.topic.name.as_str();
        if name == scores {
            core.on_scores(&msg.decode::<HeadingScores>().unwrap())
                .unwrap();
        } else if name == goal {
            core.on_goal_pose(&msg.decode::<PoseStamped>().unwrap())
                .unwrap();
        } else if name == odom {
            let odometry = msg.decode::<Odometry>().unwrap();
            if let Some(o) = core.on_odometry(&odometry, msg.log_time as i64).unwrap() {
                out.push((
                    values.to_owned(),
                    msg.log_time,
                    serde_json::to_value(&o.values).unwrap(),
                ));
                out.push((
                    waypoint.to_owned(),
                    msg.log_time,
                    serde_json::to_value(&o.waypoint).unwrap(),
                ));
            }
        }
    }
    out
}

fn rosbags_read(bag: &Path, topics: &[&str]) -> Value {
    let out = farsight_testkit::run_ok(
        farsight_testkit::peer("frontier_replay_check.py")
            .arg(bag)
            .arg(repo_root().join("msgs"))
            .args(topics),
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn assert_same(got: &Value, expected: &[(String, u64, Value)]) {
    let got = got["messages"].as_array().unwrap();
    assert_eq!(got.len(), expected.len(), "output message count");
    for (g, (topic, t, json)) in got.iter().zip(expected) {
        assert_eq!((&g["topic"], &g["log_time"]), (&json!(topic), &json!(t)));
        assert_eq!(g["schemas_agree"], json!(true), "{topic} at {t}");
        if let Some(diff) = json_difference(json, &g["message"], topic) {
            panic!(
                "{topic} at {t}: rosbags decoded another message than the core computed: {diff}"
            );
        }
    }
}

/// Every file of a bag directory, by name, with its bytes.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let path = e.unwrap().path();
            let name = path.file_name().unwrap().to_str().unwrap().to_owned();
            (name, std::fs::read(&path).unwrap())
        })
        .collect();
    out.sort();
    out
}

#[test]
fn replay_output_opens_in_rosbags_and_equals_the_core() {
    let tmp = tempfile::tempdir().unwrap();
    let input = tmp.path().join("drive");
    let written = common::write_drive(&input, 30, 2);
    let params_file = repo_root().join("params/frontier_selector.yaml");
    std::fs::create_dir_all(tmp.path().join("first")).unwrap();
    let output = tmp.path().join("first/out");
    let stderr = replay_ok(&[
        s(&input),
        "-o",
        s(&output),
        "--rate",
        "max",
        "--ros-args",
        "--params-file",
        s(&params_file),
    ]);
    assert!(
        stderr.contains("no goal yet"),
        "one info before the goal: {stderr}"
    );

    let expected = core_outputs(
        &input,
        &SelectorParams::default(),
        ["/affordance/heading_scores", "/odom", "/goal_pose"],
        [VALUES, WAYPOINT],
    );
    // 28 s after the goal at 10 Hz, two outputs each.
    assert_eq!(expected.len(), 2 * 280);
    let read = rosbags_read(&output, &[VALUES, WAYPOINT]);
    assert_same(&read, &expected);
    // The inputs are all there, as written.
    let counts = &read["counts"];
    assert_eq!(counts["/odom"], json!(1500));
    assert_eq!(counts["/affordance/heading_scores"], json!(300));
    assert_eq!(counts["/goal_pose"], json!(1));
    assert_eq!(written, 1801);
    // The frontier is followed most of the way: the scores peak inside the view while the goal is ahead.
    let frontier = expected
        .iter()
        .filter(|(topic, _, v)| topic == VALUES && v["scores"].as_array().unwrap().len() == 128)
        .count();
    assert_eq!(frontier, 280, "every output used the fresh scores");

    // Same input, same parameters, an output of the same name elsewhere: the same bytes, file for file.
    std::fs::create_dir_all(tmp.path().join("second")).unwrap();
    let again = tmp.path().join("second/out");
    replay_ok(&[s(&input), "-o", s(&again)]);
    let (first, second) = (files(&output), files(&again));
    let names = |f: &[(String, Vec<u8>)]| f.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
    assert_eq!(names(&first), names(&second));
    for ((name, a), (_, b)) in first.iter().zip(&second) {
        assert!(a == b, "two replays differ in {name}");
    }
}

/// Remaps apply to the bag's names (odometry recorded as /viking/odom, the waypoint written as /wp),
/// `--topics` leaves the scores out of the selector (they are still copied), and `-p` sets parameters.
#[test]
fn remaps_topics_and_parameters_apply_as_they_do_live() {
    let tmp = tempfile::tempdir().unwrap();
    let input = tmp.path().join("drive");
    common::write_drive(&input, 10, 0);
    let renamed = tmp.path().join("renamed");
    {
        let mut writer = BagWriter::create(&renamed).unwrap();
        for msg in BagReader::open(&input).unwrap().messages() {
            let msg = msg.unwrap();
            let topic = if msg.topic.name == "/odom" {
                "/viking/odom"
            } else {
                &msg.topic.name
            };
            writer
                .write_raw(topic, &msg.topic.type_name, msg.log_time, &msg.data)
                .unwrap();
        }
        writer.finish().unwrap();
    }
    let output = tmp.path().join("out");
    replay_ok(&[
        s(&renamed),
        "-o",
        s(&output),
        "--topics",
        "/viking/odom",
        "/goal_pose",
        "--ros-args",
        "-r",
        "/odom:=/viking/odom",
        "-r",
        "/frontier/waypoint:=/wp",
        "-p",
        "horizon_m:=12.5",
    ]);
    let params = SelectorParams {
        horizon_m: 12.5,
        ..Default::default()
    };
    let expected = core_outputs(
        &renamed,
        &params,
        ["(not fed)", "/viking/odom", "/goal_pose"],
        [VALUES, "/wp"],
    );
    assert_eq!(expected.len(), 2 * 100);
    let read = rosbags_read(&output, &[VALUES, "/wp"]);
    assert_same(&read, &expected);
    assert_eq!(
        read["counts"]["/affordance/heading_scores"],
        json!(100),
        "copied"
    );
    assert_eq!(read["counts"]["/viking/odom"], json!(500));
    assert!(read["counts"].get(WAYPOINT).is_none(), "{}", read["counts"]);
    // Without scores V_k is D_k over the 72 fallback bins.
    assert!(
        expected
            .iter()
            .filter(|(t, _, _)| t == VALUES)
            .all(|(_, _, v)| v["scores"].as_array().unwrap().len() == 72)
    );
}

#[test]
fn a_truncated_bag_ends_in_one_error_naming_the_file_after_a_complete_output() {
    let tmp = tempfile::tempdir().unwrap();
    let input = tmp.path().join("drive");
    common::write_drive(&input, 120, 0);
    let mcap = input.join("drive_0.mcap");
    let bytes = std::fs::read(&mcap).unwrap();
    let cut = tmp.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 6 / 10]).unwrap();
    let output = tmp.path().join("out");
    let out = replay(&[s(&cut), "-o", s(&output)]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    let errors: Vec<&str> = stderr.lines().filter(|l| l.contains("error")).collect();
    assert_eq!(errors.len(), 1, "{stderr}");
    assert!(errors[0].contains(s(&cut)), "names the file: {}", errors[0]);

    // The output is a complete bag holding what could be read, outputs included.
    let reader = BagReader::open(&output).unwrap();
    let mut odometry = 0;
    let mut waypoints = 0;
    for msg in reader.messages() {
        match msg.unwrap().topic.name.as_str() {
            "/odom" => odometry += 1,
            WAYPOINT => waypoints += 1,
            _ => {}
        }
    }
    assert!(
        odometry > 1000 && odometry < 6000,
        "{odometry} of 6000 odometry messages"
    );
    assert_eq!(
        waypoints,
        (odometry + 4) / 5,
        "one waypoint per fifth odometry"
    );
}

#[test]
fn bad_command_lines_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let input = tmp.path().join("drive");
    common::write_drive(&input, 1, 0);
    let output = tmp.path().join("out");
    let o = s(&output);
    for (args, says) in [
        (vec![s(&input), "-o", o, "--rate", "fast"], "neither `max`"),
        // Once accepted, then a panic turning the pace into a Duration.
        (
            vec![s(&input), "-o", o, "--rate", "1e-300"],
            "neither `max`",
        ),
        (
            vec![s(&input), "-o", o, "--topics", "/camera/image_raw"],
            "not an input",
        ),
        (
            vec![s(&input), "-o", o, "--topics", "/goal_fix"],
            "no such topic",
        ),
        (
            vec![s(&input), "-o", o, "--ros-args", "-p", "horizon_m:=60.0"],
            "horizon_m",
        ),
        (vec!["/nonexistent/bag", "-o", o], "/nonexistent/bag"),
    ] {
        let out = replay(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
        assert!(!output.exists(), "{args:?} left an output behind");
    }
}

/// `--rate 4` replays a 2 s bag in no less than a quarter of its span (its last message is 1.987 s in).
#[test]
fn rate_paces_by_log_time() {
    let tmp = tempfile::tempdir().unwrap();
    let input = tmp.path().join("drive");
    common::write_drive(&input, 2, 0);
    let started = std::time::Instant::now();
    replay_ok(&[s(&input), "-o", s(&tmp.path().join("paced")), "--rate", "4"]);
    let paced = started.elapsed().as_secs_f64();
    assert!(paced >= 1.987 / 4.0, "{paced} s");
}

/// A bag recorded without a goal: `--goal X,Y` gives the one the bag would have held, and the outputs are the
/// same messages as from the bag that holds it from the start; `--goal-fix` at `enu_origin` puts it at the map's
/// origin, as `--goal 0,0` does.
#[test]
fn a_goal_from_the_command_line_drives_a_bag_without_one() {
    let tmp = tempfile::tempdir().unwrap();
    let with_goal = tmp.path().join("with_goal");
    let without_goal = tmp.path().join("without_goal");
    common::write_drive(&with_goal, 4, 0);
    // The goal would come after the bag's end: none.
    common::write_drive(&without_goal, 4, 10);
    let run = |input: &Path, name: &str, extra: &[&str]| {
        let out = tmp.path().join(name);
        let mut args = vec![s(input), "-o", s(&out)];
        args.extend_from_slice(extra);
        let stderr = replay_ok(&args);
        (rosbags_read(&out, &[VALUES, WAYPOINT]), stderr)
    };
    let (from_bag, _) = run(&with_goal, "a", &[]);
    let goal = common::goal(0).pose.position;
    let goal_arg = format!("{},{}", goal.x, goal.y);
    let (from_flag, stderr) = run(&without_goal, "b", &["--goal", &goal_arg]);
    assert!(!stderr.contains("no goal yet"), "{stderr}");
    let outputs = |read: &Value| read["messages"].as_array().unwrap().clone();
    // Both bags hold the same odometry and scores at the same log times.
    assert_eq!(outputs(&from_bag).len(), 2 * 4 * 10);
    assert_eq!(outputs(&from_flag), outputs(&from_bag));
    let (none, stderr) = run(&without_goal, "c", &[]);
    assert!(stderr.contains("no goal yet"), "{stderr}");
    assert!(outputs(&none).is_empty());

    let params = SelectorParams::default();
    let origin = format!(
        "{},{}",
        params.enu_origin.latitude_deg, params.enu_origin.longitude_deg
    );
    let (by_fix, _) = run(&without_goal, "d", &["--goal-fix", &origin]);
    let (by_pose, _) = run(&without_goal, "e", &["--goal", "0,0"]);
    let waypoints = |read: &Value| -> Vec<[f64; 2]> {
        outputs(read)
            .iter()
            .filter(|m| m["topic"] == WAYPOINT)
            .map(|m| {
                let p = &m["message"]["pose"]["position"];
                [p["x"].as_f64().unwrap(), p["y"].as_f64().unwrap()]
            })
            .collect()
    };
    let (fix, pose) = (waypoints(&by_fix), waypoints(&by_pose));
    assert_eq!(fix.len(), 40);
    for (a, b) in fix.iter().zip(&pose) {
        assert!(
            (a[0] - b[0]).abs() < 1e-6 && (a[1] - b[1]).abs() < 1e-6,
            "{a:?} vs {b:?}"
        );
    }

    for (args, says) in [
        (vec!["--goal", "1"], "not two finite numbers"),
        (vec!["--goal", "1,nan"], "not two finite numbers"),
        (
            vec!["--goal", "1,2", "--goal-fix", "40,-79"],
            "cannot be used with",
        ),
        (vec!["--goal-fix", "91,0"], "latitude"),
    ] {
        let out = tmp.path().join("refused");
        let mut all = vec![s(&without_goal), "-o", s(&out)];
        all.extend(args.iter().copied());
        let result = replay(&all);
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert_eq!(result.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
        assert!(!out.exists(), "{args:?} left an output behind");
    }
}
