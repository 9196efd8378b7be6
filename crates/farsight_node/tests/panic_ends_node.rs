//! A panic in a task a node spawned (an input's reader) ends the node with exit code 101, so that the launcher
//! respawns it: tokio alone would catch the panic and leave the node running with that input dead. The
//! node's last words (`on_panic`: mppi_controller's stop) are said first.
//!
//! The node is this test binary itself, started again with `FARSIGHT_PANIC_NODE` set (it joins DDS, so the
//! test runs inside tests/netns-run's namespace like every DDS test).

use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use farsight_node::{NoParams, PANIC_EXIT_CODE, Shell};

const AS_NODE: &str = "FARSIGHT_PANIC_NODE";
const LAST_WORDS: &str = "last words: stop";

/// As the node: a spawned task panics, the body waits forever.
#[test]
fn node_whose_spawned_task_panics() {
    if std::env::var_os(AS_NODE).is_none() {
        return;
    }
    let _ = farsight_node::run("panicking", |_shell: Shell<NoParams>| async {
        farsight_node::on_panic(|| println!("{LAST_WORDS}"));
        tokio::spawn(async {
            tokio::time::sleep(Duration::from_millis(200)).await;
            panic!("an input handler failed");
        });
        std::future::pending::<()>().await;
        Ok(())
    });
    // Reached only if the panic did not end the process.
    std::process::exit(0);
}

#[test]
fn a_panic_in_a_spawned_task_ends_the_node_with_101() {
    farsight_testkit::isolated_dds_domain();
    let mut node = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "node_whose_spawned_task_panics", "--nocapture"])
        .env(AS_NODE, "1")
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let status = loop {
        if let Some(status) = node.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > Duration::from_secs(20) {
            node.kill().unwrap();
            panic!("the node lives on 20 s after its task panicked");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    assert_eq!(status.code(), Some(PANIC_EXIT_CODE), "{status}");
    let mut said = String::new();
    node.stdout
        .take()
        .unwrap()
        .read_to_string(&mut said)
        .unwrap();
    assert!(
        said.contains(LAST_WORDS),
        "no last words before the exit: {said:?}"
    );
}
