//! `ros2 param get/set` against a real node process: the node serves its typed parameters over the
//! rcl_interfaces services, applies a valid change (the talker's rate follows), and refuses an invalid or
//! unknown one with the same message a bad parameter file gets; a node that reads its parameters only at
//! start refuses every change.

use farsight_graph_tests::StopOnDrop;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use farsight_msgs::FeatureMap;
use ros2_client::rcl_interfaces::{
    GetParametersRequest, GetParametersResponse, SetParametersRequest, SetParametersResponse,
};
use ros2_client::{
    Context, Message, Name, Node, NodeName, NodeOptions, Parameter, ParameterValue, ServiceMapping,
    ServiceTypeName, service::Client,
};

async fn call<Req: Message + 'static, Resp: Message + 'static>(
    node: &Node,
    client: &Client<Req, Resp>,
    request: Req,
) -> Resp {
    tokio::time::timeout(Duration::from_secs(20), async {
        client.wait_for_service(node).await;
        let id = client
            .async_send_request(request)
            .await
            .expect("request sent");
        client.async_receive_response(id).await.expect("response")
    })
    .await
    .expect("parameter service answers within 20 s")
}

type GetClient = Client<GetParametersRequest, GetParametersResponse>;
type SetClient = Client<SetParametersRequest, SetParametersResponse>;

/// A client node with `get_parameters` and `set_parameters` clients of the node `fqn`.
fn param_clients(domain: u16, fqn: &str) -> (Node, GetClient, SetClient) {
    let context =
        Context::with_options(ros2_client::dds::ContextOptions::new().domain_id(domain)).unwrap();
    let mut node = context
        .new_node(
            NodeName::new("/test", "param_client").unwrap(),
            NodeOptions::new(),
        )
        .unwrap();
    tokio::spawn(node.spinner().unwrap().spin());
    let qos = farsight_node::qos::default();
    let get = node
        .create_client(
            ServiceMapping::Enhanced,
            &Name::new(fqn, "get_parameters").unwrap(),
            &ServiceTypeName::new("rcl_interfaces", "GetParameters"),
            qos.clone(),
            qos.clone(),
        )
        .unwrap();
    let set = node
        .create_client(
            ServiceMapping::Enhanced,
            &Name::new(fqn, "set_parameters").unwrap(),
            &ServiceTypeName::new("rcl_interfaces", "SetParameters"),
            qos.clone(),
            qos,
        )
        .unwrap();
    (node, get, set)
}

/// FeatureMaps received on /demo/features during `window`.
async fn count_frames(
    subscription: &ros2_client::Subscription<FeatureMap>,
    window: Duration,
) -> usize {
    let end = Instant::now() + window;
    let mut count = 0;
    while let Ok(Ok(_)) = tokio::time::timeout(
        end.saturating_duration_since(Instant::now()),
        subscription.async_take(),
    )
    .await
    {
        count += 1;
    }
    count
}

#[tokio::test(flavor = "multi_thread")]
async fn get_and_set_parameters_over_dds() {
    let domain = farsight_testkit::isolated_dds_domain();
    let exe = std::env::current_exe().unwrap();
    let talker = exe
        .parent()
        .unwrap()
        .parent()
        .unwrap()
        .join("featuremap_talker");
    assert!(
        talker.exists(),
        "{} is not built: run `cargo xtask test`",
        talker.display()
    );
    let _talker = StopOnDrop(
        Command::new(talker)
            .args([
                "--ros-args",
                "-r",
                "__node:=talker",
                "-r",
                "__ns:=/demo",
                "-p",
                "rate_hz:=5.0",
                "-p",
                "channels:=8",
            ])
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );

    let (mut node, get, set) = param_clients(domain, "/demo/talker");
    let features_topic = node
        .create_topic(
            &Name::parse("/demo/features").unwrap(),
            ros2_client::MessageTypeName::new("farsight_msgs", "FeatureMap"),
            &farsight_node::qos::sensor_data(),
        )
        .unwrap();
    let features = node
        .create_subscription::<FeatureMap>(&features_topic, None)
        .unwrap();

    let values = |names: &[&str]| GetParametersRequest {
        names: names.iter().map(|s| s.to_string()).collect(),
    };
    let got = call(
        &node,
        &get,
        values(&["rate_hz", "channels", "use_sim_time"]),
    )
    .await;
    let got: Vec<ParameterValue> = got.values.into_iter().map(ParameterValue::from).collect();
    assert_eq!(
        got,
        [
            ParameterValue::Double(5.0),
            ParameterValue::Integer(8),
            ParameterValue::Boolean(false)
        ]
    );

    let slow = count_frames(&features, Duration::from_secs(2)).await;
    let set_one = |name: &str, value| SetParametersRequest {
        parameter: vec![
            Parameter {
                name: name.into(),
                value,
            }
            .into(),
        ],
    };
    let bad = call(
        &node,
        &set,
        set_one("rate_hz", ParameterValue::Double(-3.0)),
    )
    .await;
    assert!(!bad.results[0].successful);
    assert_eq!(
        bad.results[0].reason,
        "parameter `rate_hz` = -3.0 (from a set_parameters request): allowed is (0, 100] Hz"
    );
    let unknown = call(&node, &set, set_one("rat_hz", ParameterValue::Double(3.0))).await;
    // ros2-client refuses undeclared names itself, as rclcpp does.
    assert!(
        !unknown.results[0].successful
            && unknown.results[0]
                .reason
                .contains("undeclared parameter 'rat_hz'"),
        "{:?}",
        unknown.results[0].reason
    );

    let ok = call(
        &node,
        &set,
        set_one("rate_hz", ParameterValue::Double(40.0)),
    )
    .await;
    assert!(ok.results[0].successful, "{}", ok.results[0].reason);
    let got = call(&node, &get, values(&["rate_hz"])).await;
    assert_eq!(
        ParameterValue::from(got.values[0].clone()),
        ParameterValue::Double(40.0)
    );
    tokio::time::sleep(Duration::from_millis(300)).await;
    let fast = count_frames(&features, Duration::from_secs(2)).await;
    println!("frames in 2 s: {slow} at 5 Hz, {fast} after set rate_hz 40");
    assert!((6..=14).contains(&slow), "5 Hz gave {slow} frames in 2 s");
    assert!(
        fast >= 40,
        "the talker did not speed up: {fast} frames in 2 s at 40 Hz"
    );
}

/// A node that reads its parameters once at start (mppi_controller) refuses a change over the service with
/// a reason that says so, and keeps its value: a change acknowledged and then ignored would mislead.
#[tokio::test(flavor = "multi_thread")]
async fn a_node_that_reads_parameters_at_start_refuses_a_change() {
    let domain = farsight_testkit::isolated_dds_domain();
    let _controller = StopOnDrop(
        Command::new(farsight_graph_tests::bin("mppi_controller"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let (node, get, set) = param_clients(domain, "/mppi_controller");
    let speed = || GetParametersRequest {
        names: vec!["vehicle.max_speed_m_s".into()],
    };
    let before = ParameterValue::from(call(&node, &get, speed()).await.values[0].clone());
    assert!(
        matches!(before, ParameterValue::Double(v) if v > 1.0),
        "{before:?}"
    );

    let answer = call(
        &node,
        &set,
        SetParametersRequest {
            parameter: vec![
                Parameter {
                    name: "vehicle.max_speed_m_s".into(),
                    value: ParameterValue::Double(1.0),
                }
                .into(),
            ],
        },
    )
    .await;
    assert!(!answer.results[0].successful);
    assert_eq!(
        answer.results[0].reason,
        "parameter `vehicle.max_speed_m_s` is read when /mppi_controller starts and cannot change while it runs: \
         relaunch the node with the new value"
    );
    let after = ParameterValue::from(call(&node, &get, speed()).await.values[0].clone());
    assert_eq!(after, before);
}
