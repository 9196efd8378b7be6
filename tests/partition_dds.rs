//! Two hosts on one link, as on the ATV: the vehicle (viking_sim: its sensors and its drive-by-wire bridge) in
//! this test's network namespace, the driving graph (`sim.launch.yaml vehicle:=false`, real time) in a second
//! namespace made by the test, joined by a veth pair. nftables on both ends first cuts the link, then loses
//! 30 % of its packets. Cut: the bridge's watchdog stops the vehicle (no command for 0.25 s) and
//! mppi_controller, on the far side, stops on its stale inputs; the link back, the graph drives again.
//! Lossy: nothing dies, and the graph drives again once the loss ends. No packet leaves the namespaces.

use std::process::{Child, Command};
use std::time::{Duration, Instant};

use farsight_graph_tests::{LaunchedGraph, OdometryTrack, StopOnDrop, at_rest, bin, moving};

const HERE: &str = "10.77.0.1";
const THERE: &str = "10.77.0.2";

fn sh(script: &str) {
    let status = Command::new("sh").args(["-ec", script]).status().unwrap();
    assert!(status.success(), "`{script}` failed: {status}");
}

/// A network namespace of its own, held by a sleeping process; `enter` runs a command inside it.
struct Namespace {
    holder: Child,
}

impl Namespace {
    fn new() -> Self {
        let holder = Command::new("unshare")
            .args(["--net", "sleep", "3600"])
            .spawn()
            .expect("unshare");
        let own = std::fs::read_link("/proc/self/ns/net").unwrap();
        let path = format!("/proc/{}/ns/net", holder.id());
        let start = Instant::now();
        while std::fs::read_link(&path).ok().is_none_or(|ns| ns == own) {
            assert!(start.elapsed() < Duration::from_secs(10), "no namespace");
            std::thread::sleep(Duration::from_millis(10));
        }
        Self { holder }
    }

    fn enter(&self) -> Command {
        let mut c = Command::new("nsenter");
        c.args(["-t", &self.holder.id().to_string(), "-n", "--"]);
        c
    }

    fn sh(&self, script: &str) {
        let status = self.enter().args(["sh", "-ec", script]).status().unwrap();
        assert!(status.success(), "`{script}` there failed: {status}");
    }
}

impl Drop for Namespace {
    fn drop(&mut self) {
        let _ = self.holder.kill();
        let _ = self.holder.wait();
    }
}

/// Drops `percent` of the packets that arrive from the other end, on both ends (100: the link is cut; 0:
/// whole again).
fn link_loss(there: &Namespace, percent: u32) {
    let rules = |from: &str| {
        let drop = if percent >= 100 {
            format!("ip saddr {from} drop")
        } else {
            format!("ip saddr {from} numgen random mod 100 lt {percent} drop")
        };
        format!(
            "nft delete table inet link 2>/dev/null || true
             if [ {percent} -gt 0 ]; then
               nft add table inet link
               nft add chain inet link input '{{ type filter hook input priority 0; policy accept; }}'
               nft add rule inet link input {drop}
             fi"
        )
    };
    sh(&rules(THERE));
    there.sh(&rules(HERE));
}

#[tokio::test(flavor = "multi_thread")]
async fn a_cut_link_stops_the_vehicle_and_the_graph_drives_again_when_it_returns() {
    farsight_testkit::isolated_dds_domain();
    let nft = Command::new("nft").arg("--version").output();
    assert!(
        nft.is_ok_and(|o| o.status.success()),
        "nft (nftables) is missing: `cargo xtask setup` installs it"
    );
    let there = Namespace::new();
    sh(&format!(
        "ip link add fs_here type veth peer name fs_there netns {}
         ip addr add {HERE}/24 dev fs_here
         ip link set fs_here multicast on up",
        there.holder.id()
    ));
    there.sh(&format!(
        "ip link set lo up
         ip addr add {THERE}/24 dev fs_there
         ip link set fs_there multicast on up
         ip route add 224.0.0.0/4 dev fs_there"
    ));

    let reports = tempfile::tempdir().unwrap();
    let vehicle_log = reports.path().join("viking_sim.log");
    // The bridge's watchdog trips so far, from viking_sim's log.
    let trips = || {
        std::fs::read_to_string(&vehicle_log)
            .unwrap_or_default()
            .matches("no command for 0.25 s")
            .count()
    };
    let _vehicle = StopOnDrop(
        Command::new(bin("viking_sim"))
            .current_dir(farsight_testkit::repo_root())
            .args(["--ros-args", "--params-file", "params/viking_sim.yaml"])
            .args([
                "-p",
                "course:=courses/course_1.yaml",
                "-p",
                "time_mode:=realtime",
            ])
            .arg("-p")
            .arg(format!("report_dir:={}", reports.path().display()))
            .stderr(std::fs::File::create(&vehicle_log).unwrap())
            .spawn()
            .unwrap(),
    );
    let mut farsight = there.enter();
    farsight.arg(bin("farsight"));
    let graph = LaunchedGraph::start_via(
        farsight,
        "courses/course_1.yaml",
        &["vehicle:=false", "lockstep:=false"],
    );

    let track = OdometryTrack::start("partition_probe");
    track
        .wait_for(
            "the graph on the far side to drive the vehicle",
            Duration::from_secs(240),
            moving,
        )
        .await;
    tokio::time::sleep(Duration::from_secs(3)).await;

    // The link is cut.
    let stops_before = graph.count(|l| l.contains("mppi_controller: stopped"));
    let trips_before = trips();
    link_loss(&there, 100);
    let (cut_at, speed_at_cut, cut_pos) = track.newest().unwrap();
    let rest_at = track
        .wait_for(
            "the vehicle to stop after the cut",
            Duration::from_secs(20),
            at_rest,
        )
        .await;
    let stop_s = (rest_at - cut_at) as f64 * 1e-9;
    tokio::time::sleep(Duration::from_secs(3)).await;
    let (_, speed_later, pos_later) = track.newest().unwrap();
    let rolled_m = (pos_later[0] - cut_pos[0]).hypot(pos_later[1] - cut_pos[1]);
    println!(
        "cut at {speed_at_cut:.2} m/s: at rest {stop_s:.2} s later (sim time), {rolled_m:.2} m from the cut"
    );
    // 0.25 s of watchdog, then braking from at most ~5 m/s, and one odometry period.
    assert!(
        stop_s < 2.5,
        "the vehicle took {stop_s:.2} s to stop after the cut"
    );
    assert!(
        at_rest(speed_later),
        "the vehicle moved again with the link cut: {speed_later} m/s"
    );
    assert_eq!(
        trips(),
        trips_before + 1,
        "the bridge's watchdog did not trip (once) on the cut"
    );
    assert!(
        graph.count(|l| l.contains("mppi_controller: stopped")) > stops_before,
        "mppi_controller on the far side did not stop on its stale inputs"
    );

    // The link returns.
    link_loss(&there, 0);
    let back = Instant::now();
    track
        .wait_for(
            "the graph to drive again after the cut",
            Duration::from_secs(60),
            moving,
        )
        .await;
    println!(
        "driving again {:.1} s (wall) after the link returned",
        back.elapsed().as_secs_f64()
    );

    // 30 % loss both ways for 15 s.
    link_loss(&there, 30);
    let trips_before = trips();
    let lossy = Instant::now();
    let (lossy_from, _, _) = track.newest().unwrap();
    while lossy.elapsed() < Duration::from_secs(15) {
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
    let during = track.since(lossy_from);
    let moving_share =
        during.iter().filter(|(_, v, _)| moving(*v)).count() as f64 / during.len().max(1) as f64;
    println!(
        "30 % loss for 15 s: {} odometry messages here, moving in {:.0} % of them; the watchdog tripped {} times",
        during.len(),
        moving_share * 100.0,
        trips() - trips_before
    );
    link_loss(&there, 0);
    track
        .wait_for(
            "the graph to drive again after the loss",
            Duration::from_secs(60),
            moving,
        )
        .await;

    for node in [
        "radio_features",
        "salon_costmap",
        "affordance_head",
        "frontier_selector",
        "mppi_controller",
    ] {
        assert_eq!(graph.pids(node).len(), 1, "{node} died and was restarted");
    }
}
