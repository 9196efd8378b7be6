//! Raw malformed CDR on every topic the driving graph subscribes to, written straight by a rustdds
//! participant (no ROS layer that would re-encode it) while the whole graph drives course 1 in lockstep:
//! every node counts each bad sample on `/diagnostics` under the topic it came on (the input's
//! `undecodable`, WARN), no node dies or is respawned, and every input goes on taking the graph's good
//! messages afterwards.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use farsight_graph_tests::{LaunchedGraph, Sample, all_samples};
use farsight_msgs::diagnostic_msgs::msg::{DiagnosticArray, DiagnosticStatus};
use farsight_node::{NoParams, RosArgs, Shell, qos};
use futures::StreamExt;
use rustdds::no_key::{DataWriter, SerializerAdapter};
use rustdds::policy::{Durability, History, Reliability};
use rustdds::{DomainParticipant, QosPolicyBuilder, RepresentationIdentifier, TopicKind};

/// Each subscribed topic, its type, the nodes that read it, and whether the graph itself publishes it (so
/// that its `received` must keep growing after the garbage).
const INPUTS: [(&str, &str, &[&str], bool); 13] = [
    (
        "/camera/image_raw",
        "sensor_msgs/msg/Image",
        &["radio_features"],
        true,
    ),
    (
        "/camera/image_raw/compressed",
        "sensor_msgs/msg/CompressedImage",
        &["radio_features"],
        false,
    ),
    (
        "/camera/camera_info",
        "sensor_msgs/msg/CameraInfo",
        &["radio_features"],
        true,
    ),
    (
        "/radio/features",
        "farsight_msgs/msg/FeatureMap",
        &["salon_costmap", "affordance_head"],
        true,
    ),
    (
        "/lidar/points",
        "sensor_msgs/msg/PointCloud2",
        &["salon_costmap"],
        true,
    ),
    ("/imu/data", "sensor_msgs/msg/Imu", &["salon_costmap"], true),
    (
        "/odom",
        "nav_msgs/msg/Odometry",
        &["salon_costmap", "frontier_selector", "mppi_controller"],
        true,
    ),
    (
        "/affordance/heading_scores",
        "farsight_msgs/msg/HeadingScores",
        &["frontier_selector"],
        true,
    ),
    (
        "/goal_pose",
        "geometry_msgs/msg/PoseStamped",
        &["frontier_selector"],
        true,
    ),
    (
        "/goal_fix",
        "sensor_msgs/msg/NavSatFix",
        &["frontier_selector"],
        false,
    ),
    (
        "/salon/costmap",
        "farsight_msgs/msg/CostMap",
        &["mppi_controller", "viking_sim"],
        true,
    ),
    (
        "/frontier/waypoint",
        "geometry_msgs/msg/PoseStamped",
        &["mppi_controller"],
        true,
    ),
    (
        "/viking/cmd",
        "ackermann_msgs/msg/AckermannDriveStamped",
        &["viking_sim"],
        true,
    ),
];

/// Bytes sent as they are, after an encapsulation header of `ENCAPSULATION` (which rustdds writes).
struct Raw<const ENCAPSULATION: u16>;

#[derive(Debug)]
struct Payload(Vec<u8>);

impl<const ENCAPSULATION: u16> SerializerAdapter<Payload> for Raw<ENCAPSULATION> {
    type Error = std::io::Error;

    fn output_encoding() -> RepresentationIdentifier {
        RepresentationIdentifier::from_bytes(&ENCAPSULATION.to_be_bytes()).expect("two bytes")
    }

    fn to_bytes(value: &Payload) -> Result<rustdds::bytes::Bytes, std::io::Error> {
        Ok(rustdds::bytes::Bytes::copy_from_slice(&value.0))
    }
}

const CDR_LE: u16 = 0x0001;
/// XML: a representation no ROS 2 reader decodes.
const XML: u16 = 0x0004;

/// The bad samples, in the order sent: nothing after the header, a good message cut in half, all ones
/// (every length field 2³²−1), and a good message under a foreign encapsulation.
const KINDS: usize = 4;

/// Writers for one topic: CDR-LE raw bytes and XML-encapsulated bytes.
struct Writers {
    cdr: DataWriter<Payload, Raw<CDR_LE>>,
    xml: DataWriter<Payload, Raw<XML>>,
    /// A good sample of the topic's type, CDR without its 4-byte header.
    good: Vec<u8>,
}

impl Writers {
    fn send(&self, kind: usize) {
        let half = self.good[..self.good.len() / 2].to_vec();
        let result = match kind {
            0 => self.cdr.write(Payload(Vec::new()), None),
            1 => self.cdr.write(Payload(half), None),
            2 => self.cdr.write(Payload(vec![0xFF; 64]), None),
            _ => self.xml.write(Payload(self.good.clone()), None),
        };
        result.map_err(|e| format!("{e:?}")).expect("written");
    }
}

fn value<'a>(status: &'a DiagnosticStatus, key: &str) -> Option<&'a str> {
    status
        .values
        .iter()
        .find(|kv| kv.key == key)
        .map(|kv| kv.value.as_str())
}

fn count(status: &DiagnosticStatus, key: &str) -> u64 {
    value(status, key).and_then(|v| v.parse().ok()).unwrap_or(0)
}

#[tokio::test(flavor = "multi_thread")]
async fn raw_malformed_cdr_on_every_input_is_reported_and_no_node_dies() {
    farsight_testkit::isolated_dds_domain();
    let graph = LaunchedGraph::start("courses/course_1.yaml", &[]);

    // The newest status of every "<node>: input <topic>".
    let latest: Arc<Mutex<HashMap<String, DiagnosticStatus>>> = Arc::default();
    let mut probe =
        Shell::<NoParams>::start("malformed_cdr_probe", RosArgs::parse(["p".into()]).unwrap())
            .unwrap();
    let diagnostics = probe
        .subscription::<DiagnosticArray>("/diagnostics", qos::default())
        .unwrap();
    let sink = latest.clone();
    tokio::spawn(async move {
        let stream = diagnostics.async_stream();
        futures::pin_mut!(stream);
        while let Some(Ok((array, _))) = stream.next().await {
            let mut latest = sink.lock().unwrap();
            for status in array.status {
                latest.insert(status.name.clone(), status);
            }
        }
    });
    let pairs: Vec<(String, String, bool)> = INPUTS
        .iter()
        .flat_map(|(topic, _, nodes, published)| {
            nodes.iter().map(move |n| {
                (
                    format!("/{n}: input {topic}"),
                    topic.to_string(),
                    *published,
                )
            })
        })
        .collect();
    let status_of = |name: &str| latest.lock().unwrap().get(name).cloned();
    let wait_until = async |what: &str, limit: Duration, done: &dyn Fn() -> bool| {
        let start = Instant::now();
        while !done() {
            assert!(start.elapsed() < limit, "waited {limit:?} for {what}");
            tokio::time::sleep(Duration::from_millis(200)).await;
        }
    };
    wait_until(
        "the graph to drive with every published input received",
        Duration::from_secs(240),
        &|| {
            graph.seen(|l| l.contains("mppi_controller: driving"))
                && pairs
                    .iter()
                    .filter(|(_, _, p)| *p)
                    .all(|(name, _, _)| status_of(name).is_some_and(|s| count(&s, "received") > 0))
        },
    )
    .await;
    let nodes = ["viking_sim"]
        .into_iter()
        .chain(
            INPUTS
                .iter()
                .flat_map(|(_, _, nodes, _)| nodes.iter().copied()),
        )
        .collect::<std::collections::BTreeSet<_>>();
    let pids: Vec<_> = nodes.iter().map(|n| (*n, graph.pids(n))).collect();

    let domain: u16 = std::env::var("ROS_DOMAIN_ID").unwrap().parse().unwrap();
    let participant = DomainParticipant::new(domain).unwrap();
    // Reliable and transient-local: matches every reader, best-effort or reliable, volatile or latched.
    let dds_qos = QosPolicyBuilder::new()
        .reliability(Reliability::Reliable {
            max_blocking_time: rustdds::Duration::from_millis(100),
        })
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
        .build();
    let publisher = participant.create_publisher(&dds_qos).unwrap();
    let samples: HashMap<String, Sample> = all_samples()
        .into_iter()
        .map(|s| (s.type_name.clone(), s))
        .collect();
    let writers: Vec<Writers> = INPUTS
        .iter()
        .map(|(topic, type_name, _, _)| {
            let (pkg, name) = type_name.split_once("/msg/").unwrap();
            let topic = participant
                .create_topic(
                    format!("rt{topic}"),
                    format!("{pkg}::msg::dds_::{name}_"),
                    &dds_qos,
                    TopicKind::NoKey,
                )
                .unwrap();
            let good = samples
                .get(*type_name)
                .unwrap_or_else(|| panic!("no sample of {type_name}"))
                .cdr[4..]
                .to_vec();
            Writers {
                cdr: publisher.create_datawriter_no_key(&topic, None).unwrap(),
                xml: publisher.create_datawriter_no_key(&topic, None).unwrap(),
                good,
            }
        })
        .collect();

    // Rounds of every kind on every topic until each reader has counted at least one round's worth: a
    // best-effort reader may lose a sample, so a round is sent again rather than assumed delivered.
    let reported = || {
        pairs.iter().all(|(name, _, _)| {
            status_of(name).is_some_and(|s| count(&s, "undecodable") >= KINDS as u64)
        })
    };
    let start = Instant::now();
    while !reported() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "after 60 s of malformed samples, these inputs reported fewer than {KINDS}: {:?}",
            pairs
                .iter()
                .map(|(name, _, _)| (name, status_of(name).map(|s| count(&s, "undecodable"))))
                .filter(|(_, n)| n.is_none_or(|n| n < KINDS as u64))
                .collect::<Vec<_>>()
        );
        for kind in 0..KINDS {
            for w in &writers {
                w.send(kind);
            }
            tokio::time::sleep(Duration::from_millis(150)).await;
        }
        tokio::time::sleep(Duration::from_millis(1500)).await;
    }
    let during: HashMap<String, DiagnosticStatus> = latest.lock().unwrap().clone();
    for (name, topic, _) in &pairs {
        let s = &during[name];
        assert!(
            s.level >= 1 && s.message.contains("undecodable"),
            "{name} does not warn of its undecodable samples: {} {:?}",
            s.level,
            s.message
        );
        assert!(
            graph.seen(|l| l.contains(&format!("undecodable message on {topic}"))),
            "no log line names {topic}"
        );
    }

    // The garbage stops; the graph's own messages keep coming and are taken.
    drop(writers);
    wait_until(
        "every published input to take good messages again",
        Duration::from_secs(60),
        &|| {
            pairs.iter().filter(|(_, _, p)| *p).all(|(name, _, _)| {
                status_of(name)
                    .is_some_and(|s| count(&s, "received") > count(&during[name], "received"))
            })
        },
    )
    .await;
    for (node, before) in pids {
        assert_eq!(
            graph.pids(node),
            before,
            "{node} was restarted: it died on malformed input"
        );
    }
    assert!(
        !graph.seen(|l| l.contains("panicked")),
        "a node panicked on malformed input"
    );
}
