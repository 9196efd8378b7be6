//! A ROS 2 user's tool against the whole graph: rclpy on rmw_fastrtps_cpp (`tests/peers/rclpy_graph.py`)
//! hears every standard-typed topic the graph publishes with the QoS the README documents, and reads every
//! node's parameters through rclpy's own parameter client — each value as `params/<node>.yaml` gives it where the
//! launch does not override it, each with its type — and a change to a node that reads its parameters at start
//! is refused with the reason. And the other way: rclpy's odometry, goal and camera frames drive
//! frontier_selector and radio_features.

use std::collections::BTreeSet;
use std::path::Path;

use std::process::{Command, Stdio};

use farsight_graph_tests::{LaunchedGraph, StopOnDrop, bin};
use farsight_node::params::read_param_file;
use ros2_client::ParameterValue;
use serde_json::{Value, json};

const COURSE: &str = "courses/course_1.yaml";

/// The README's rclpy snippet ("For rclpy users"), started as a user would paste it; its output is unbuffered so
/// that what it printed before it is stopped is there.
fn start_readme_snippet() -> std::process::Child {
    let readme = std::fs::read_to_string(farsight_testkit::repo_root().join("README.md")).unwrap();
    let section = &readme[readme
        .find("### For rclpy users")
        .expect("the README's rclpy section")..];
    let code = &section[section.find("```python\n").expect("its python block") + 10..];
    let code = &code[..code.find("```").expect("the block's end")];
    farsight_testkit::python_with_ros()
        .arg("-c")
        .arg(code)
        .env("PYTHONUNBUFFERED", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Stops the snippet and checks that it printed the model id and a finite mean for some FeatureMaps.
fn readme_snippet_printed_features(mut snippet: std::process::Child) {
    snippet.kill().unwrap();
    let output = snippet.wait_with_output().unwrap();
    let printed = String::from_utf8_lossy(&output.stdout);
    let lines: Vec<&str> = printed.lines().collect();
    assert!(
        !lines.is_empty(),
        "the README's rclpy snippet printed nothing; it said:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    for line in lines {
        let (model, mean) = line.split_once(' ').unwrap_or_else(|| panic!("{line:?}"));
        assert_eq!(model, "dinov2_vits14", "{line:?}");
        assert!(mean.parse::<f32>().unwrap().is_finite(), "{line:?}");
    }
}

/// A parameter value as rclpy's JSON shows it.
fn as_json(value: &ParameterValue) -> Value {
    match value {
        ParameterValue::NotSet => Value::Null,
        ParameterValue::Boolean(b) => json!(b),
        ParameterValue::Integer(i) => json!(i),
        ParameterValue::Double(d) => json!(d),
        ParameterValue::String(s) => json!(s),
        ParameterValue::ByteArray(a) => json!(a),
        ParameterValue::BooleanArray(a) => json!(a),
        ParameterValue::IntegerArray(a) => json!(a),
        ParameterValue::DoubleArray(a) => json!(a),
        ParameterValue::StringArray(a) => json!(a),
    }
}

fn type_name(value: &ParameterValue) -> &'static str {
    match value {
        ParameterValue::NotSet => "not_set",
        ParameterValue::Boolean(_) => "bool",
        ParameterValue::Integer(_) => "integer",
        ParameterValue::Double(_) => "double",
        ParameterValue::String(_) => "string",
        ParameterValue::ByteArray(_) => "byte_array",
        ParameterValue::BooleanArray(_) => "bool_array",
        ParameterValue::IntegerArray(_) => "integer_array",
        ParameterValue::DoubleArray(_) => "double_array",
        ParameterValue::StringArray(_) => "string_array",
    }
}

/// One node of the launch: its fully qualified name, the parameters of its files, and the names the launch sets
/// with `-p` (whose values are the launch's, not the file's).
struct Launched {
    fqn: String,
    from_files: Vec<(String, ParameterValue)>,
    overridden: BTreeSet<String>,
}

fn launched_parameters() -> Vec<Launched> {
    let root = farsight_testkit::repo_root();
    let plan = farsight_launch::load(
        &root.join("launch_specs/sim.launch.yaml"),
        &farsight_launch::LoadOptions {
            args: vec![format!("course:={COURSE}").parse().unwrap()],
            bin_dir: farsight_graph_tests::bin("farsight")
                .parent()
                .map(Path::to_owned),
            share_root: Some(root.clone()),
        },
    )
    .unwrap();
    plan.nodes
        .iter()
        .map(|node| {
            let fqn = node.fully_qualified_name();
            let mut from_files = Vec::new();
            let mut overridden = BTreeSet::new();
            let mut args = node.arguments.iter();
            while let Some(arg) = args.next() {
                match arg.as_str() {
                    "--params-file" => {
                        let file = Path::new(args.next().expect("a file after --params-file"));
                        from_files.extend(read_param_file(&root.join(file), &fqn).unwrap());
                    }
                    "-p" => {
                        let assignment = args.next().expect("name:=value after -p");
                        let (name, _) = assignment.split_once(":=").expect("name:=value");
                        overridden.insert(name.to_owned());
                    }
                    _ => {}
                }
            }
            Launched {
                fqn,
                from_files,
                overridden,
            }
        })
        .collect()
}

#[test]
fn rclpy_hears_every_topic_runs_the_readme_snippet_and_reads_every_nodes_parameters() {
    farsight_testkit::isolated_dds_domain();
    let nodes = launched_parameters();
    let names: Vec<&str> = nodes.iter().map(|n| n.fqn.as_str()).collect();
    assert!(names.contains(&"/mppi_controller"), "{names:?}");
    let _graph = LaunchedGraph::start(COURSE, &[]);
    let snippet = start_readme_snippet();
    let mut peer = farsight_testkit::peer("rclpy_graph.py");
    peer.args([
        "--seconds",
        "30",
        "--refuse",
        "/mppi_controller:temperature=2.5",
    ])
    .arg("--nodes")
    .args(&names);
    let out: Value = serde_json::from_slice(&farsight_testkit::run_ok(&mut peer).stdout).unwrap();
    readme_snippet_printed_features(snippet);

    let topics = &out["topics"];
    eprintln!("rclpy heard: {topics}");
    for (topic, heard) in topics.as_object().unwrap() {
        assert!(
            heard["count"].as_u64().unwrap() >= 1,
            "rclpy heard nothing on {topic}: {topics}"
        );
    }
    // Images (0.4 MB) and clouds (~1 MB) arrive as bursts of fragments: with the kernel's default socket
    // buffer Fast DDS got 7 of 39 images and no cloud here; with tests/peers/fastdds_large_messages.xml all but
    // one or two. Both sensors run at the camera's 10 Hz.
    let count = |topic: &str| topics[topic]["count"].as_u64().unwrap();
    for big in ["/camera/image_raw", "/lidar/points"] {
        assert!(
            2 * count(big) >= count("/camera/camera_info"),
            "rclpy heard {} messages on {big} against {} camera infos",
            count(big),
            count("/camera/camera_info")
        );
    }
    let newest = |topic: &str| &topics[topic]["newest"];
    assert_eq!(newest("/odom")["frame_id"], "odom");
    assert_eq!(newest("/odom")["child_frame_id"], "base_link");
    assert_eq!(newest("/camera/image_raw")["encoding"], "rgb8");
    assert_eq!(
        newest("/camera/image_raw")["bytes"],
        json!(512 * 272 * 3),
        "{}",
        newest("/camera/image_raw")
    );
    assert_eq!(newest("/camera/camera_info")["width"], 512);
    assert!(newest("/camera/camera_info")["fx"].as_f64().unwrap() > 0.0);
    let fields = newest("/lidar/points")["fields"].as_array().unwrap();
    for field in ["x", "y", "z", "intensity", "ring"] {
        assert!(fields.contains(&json!(field)), "{fields:?}");
    }
    let occupancy = newest("/salon/occupancy");
    assert_eq!(occupancy["frame_id"], "odom");
    assert_eq!(
        (&occupancy["width"], &occupancy["height"]),
        (&json!(200), &json!(200))
    );
    assert!(occupancy["min"].as_i64().unwrap() >= -1 && occupancy["max"].as_i64().unwrap() <= 100);
    assert_eq!(newest("/affordance/heatmap")["encoding"], "32FC1");
    assert_eq!(newest("/frontier/waypoint")["frame_id"], "odom");
    assert_eq!(newest("/mppi/path")["frame_id"], "odom");
    assert!(newest("/gps/fix")["latitude"].as_f64().unwrap().is_finite());
    // farsight_msgs, built for rclpy from msgs/ by `cargo xtask setup`. The launch's VFM input is 224×126.
    let features = newest("/radio/features");
    assert_eq!(features["model_id"], "dinov2_vits14");
    assert_eq!(features["shape"], json!([384, 9, 16]), "{features}");
    assert_eq!(features["finite"], true);
    assert!(features["std"].as_f64().unwrap() > 0.0, "{features}");
    for topic in ["/affordance/heading_scores", "/frontier/values"] {
        let scores = newest(topic);
        assert_eq!(scores["frame_id"], "base_link", "{topic}: {scores}");
        assert!(scores["in_view"].as_u64().unwrap() > 0, "{topic}: {scores}");
        assert!(scores["bins"].as_u64().unwrap() >= scores["in_view"].as_u64().unwrap());
    }
    let costmap = newest("/salon/costmap");
    assert_eq!(costmap["frame_id"], "odom");
    assert_eq!(costmap["cells"], json!(200 * 200), "{costmap}");
    assert!(costmap["known"].as_u64().unwrap() > 0, "{costmap}");
    let (lo, hi) = (
        costmap["min"].as_f64().unwrap(),
        costmap["max"].as_f64().unwrap(),
    );
    assert!((0.0..=hi).contains(&lo) && hi <= 1.0, "{costmap}");

    for Launched {
        fqn,
        from_files,
        overridden,
    } in &nodes
    {
        let served = out["parameters"][fqn.as_str()]
            .as_object()
            .unwrap_or_else(|| panic!("{fqn}: {out}"));
        assert!(served.contains_key("use_sim_time"), "{fqn}: {served:?}");
        for (name, value) in from_files {
            let got = served
                .get(name)
                .unwrap_or_else(|| panic!("{fqn} does not list `{name}` of its parameter file"));
            assert_eq!(got["type"], type_name(value), "{fqn} `{name}`: {got}");
            assert_eq!(
                got["described_type"],
                type_name(value),
                "{fqn} `{name}`: {got}"
            );
            assert_eq!(got["described_name"], json!(name), "{fqn} `{name}`: {got}");
            if !overridden.contains(name) {
                assert_eq!(got["value"], as_json(value), "{fqn} `{name}`");
            }
        }
    }

    let refused = &out["refused"];
    assert_eq!(refused["successful"], false, "{refused}");
    assert!(
        refused["reason"]
            .as_str()
            .unwrap()
            .contains("cannot change while it runs"),
        "{refused}"
    );
    assert_eq!(refused["value_after"], json!(1.0), "{refused}");
}

#[test]
fn rclpy_odometry_goal_and_camera_frames_drive_the_nodes() {
    farsight_testkit::isolated_dds_domain();
    let root = farsight_testkit::repo_root();
    let start = |node: &str, args: &[&str]| {
        StopOnDrop(
            Command::new(bin(node))
                .current_dir(&root)
                .args([
                    "--ros-args",
                    "--params-file",
                    &format!("params/{node}.yaml"),
                ])
                .args(args)
                .env("ORT_DYLIB_PATH", farsight_testkit::onnxruntime_library())
                .stdout(Stdio::null())
                .spawn()
                .unwrap(),
        )
    };
    let _selector = start("frontier_selector", &[]);
    // Half-precision features (`data_f16`), the other branch of the README's snippet.
    let _features = start("radio_features", &["-p", "half:=true"]);
    let snippet = start_readme_snippet();
    let (x, y, yaw) = (10.0_f64, 5.0_f64, 0.7_f64);
    let goal = (60.0_f64, 40.0_f64);
    let mut peer = farsight_testkit::peer("rclpy_inputs.py");
    peer.args(["--seconds", "15", "--pose"])
        .args([x, y, yaw].map(|v| v.to_string()))
        .arg("--goal")
        .args([goal.0, goal.1].map(|v| v.to_string()));
    let out: Value = serde_json::from_slice(&farsight_testkit::run_ok(&mut peer).stdout).unwrap();
    eprintln!("rclpy got: {out}");
    readme_snippet_printed_features(snippet);
    let features = &out["features"];
    assert_eq!(features["encoding"], 1, "FLOAT16: {features}");
    // params/radio_features.yaml: 448×252 input, 14 px patches.
    assert_eq!(features["shape"], json!([384, 18, 32]), "{features}");
    assert_eq!(features["finite"], true);
    assert!(features["std"].as_f64().unwrap() > 0.0, "{features}");
    assert_eq!(features["camera_info_width"], 448, "{features}");

    // No heading scores: the waypoint lies along the goal heading from the pose rclpy published.
    let waypoint = &out["waypoint"];
    assert_eq!(waypoint["frame_id"], "odom", "{out}");
    let (wx, wy) = (
        waypoint["x"].as_f64().unwrap(),
        waypoint["y"].as_f64().unwrap(),
    );
    let bearing = (wy - y).atan2(wx - x);
    let to_goal = (goal.1 - y).atan2(goal.0 - x);
    assert!(
        (bearing - to_goal).abs() < 0.02,
        "waypoint ({wx:.2}, {wy:.2}) from ({x}, {y}) at {bearing:.3} rad, the goal at {to_goal:.3} rad"
    );

    let status = |name: &str| {
        out["diagnostics"]
            .get(name)
            .unwrap_or_else(|| panic!("no /diagnostics status `{name}`: {out}"))
    };
    let count = |name: &str, key: &str| -> u64 {
        status(name)["values"][key]
            .as_str()
            .unwrap()
            .parse()
            .unwrap()
    };
    // 5 frames a second for 15 s, less the model's start; a debug build beside other tests makes a FeatureMap
    // in about a second and drops the frames that wait meanwhile (`dropped_stale`).
    assert!(
        count("/radio_features: input /camera/image_raw", "received") >= 20,
        "{out}"
    );
    assert!(
        count("/radio_features: output /radio/features", "sent") >= 3,
        "{out}"
    );
    assert_eq!(
        count("/radio_features: input /camera/image_raw", "undecodable"),
        0
    );
    assert!(
        count("/frontier_selector: input /odom", "received") >= 100,
        "{out}"
    );
}
