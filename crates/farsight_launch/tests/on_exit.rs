//! `on_exit: shutdown`: when such a node ends, the launcher stops every other node, as ros2 launch does.

use std::os::unix::fs::PermissionsExt;
use std::time::{Duration, Instant};

use farsight_launch::{LoadOptions, RunOptions, load, run_until};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_node_with_on_exit_shutdown_ends_the_launch() {
    let dir = tempfile::tempdir().unwrap();
    let bin = dir.path().join("bin");
    std::fs::create_dir(&bin).unwrap();
    for (name, script) in [("worker", "sleep 60"), ("episode", "sleep 0.5")] {
        let exe = bin.join(name);
        std::fs::write(&exe, format!("#!/bin/sh\nexec {script}\n")).unwrap();
        std::fs::set_permissions(&exe, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    let file = dir.path().join("test.launch.yaml");
    std::fs::write(
        &file,
        "launch:\n\
         - node: {pkg: p, exec: worker, name: worker, respawn: true}\n\
         - node: {pkg: p, exec: episode, name: episode, on_exit: shutdown}\n",
    )
    .unwrap();
    let options = LoadOptions {
        args: Vec::new(),
        bin_dir: Some(bin),
        share_root: None,
    };
    let plan = load(&file, &options).unwrap();
    assert!(plan.nodes[1].shutdown_on_exit && !plan.nodes[0].shutdown_on_exit);

    let started = Instant::now();
    let run = RunOptions {
        grace_period: Duration::from_secs(2),
    };
    let outcome = tokio::time::timeout(
        Duration::from_secs(20),
        run_until(&plan, &run, std::future::pending()),
    )
    .await
    .expect("the launch ends when `episode` exits, without a signal");
    assert!(outcome.stop_requested);
    // `sleep` stops on SIGINT at once, so the worker needed no escalation.
    assert!(outcome.is_clean(), "{outcome:?}");
    assert!(started.elapsed() < Duration::from_secs(10));

    let bad = dir.path().join("bad.launch.yaml");
    std::fs::write(
        &bad,
        "launch:\n- node: {pkg: p, exec: worker, name: worker, on_exit: restart}\n",
    )
    .unwrap();
    let err = load(&bad, &options).unwrap_err().to_string();
    assert!(
        err.contains("on_exit must be `shutdown`, not `restart`"),
        "{err}"
    );
}
