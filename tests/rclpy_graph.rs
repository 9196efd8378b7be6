//! A ROS 2 user's tool against the whole graph: rclpy on rmw_fastrtps_cpp (`tests/peers/rclpy_graph.py`)
//! hears every standard-typed topic the graph publishes with the QoS the README documents, and reads every
//! node's parameters through rclpy's own parameter client — each value as `params/<node>.yaml` gives it where the
//! launch does not override it, each with its type — and a change to a node that reads its parameters at start
//! is refused with the reason.

use std::collections::BTreeSet;
use std::path::Path;

use farsight_graph_tests::LaunchedGraph;
use farsight_node::params::read_param_file;
use ros2_client::ParameterValue;
use serde_json::{Value, json};

const COURSE: &str = "courses/course_1.yaml";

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
fn rclpy_hears_every_standard_topic_and_reads_every_nodes_parameters() {
    farsight_testkit::isolated_dds_domain();
    let nodes = launched_parameters();
    let names: Vec<&str> = nodes.iter().map(|n| n.fqn.as_str()).collect();
    assert!(names.contains(&"/mppi_controller"), "{names:?}");
    let _graph = LaunchedGraph::start(COURSE, &[]);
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
