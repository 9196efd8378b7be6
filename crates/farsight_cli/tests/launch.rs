//! `farsight launch` as a user runs it: the real binary, stand-in node executables (shell scripts, no DDS),
//! signals from outside, and a check of every pid afterwards.

use std::io::{BufRead, BufReader};
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc::{Receiver, RecvTimeoutError, channel};
use std::time::{Duration, Instant};

use rustix::process::{Pid, Signal, kill_process};
use tempfile::TempDir;

/// A temporary repository with `launch_specs/` and a `bin/` of stand-in nodes.
struct Repo {
    dir: TempDir,
}

impl Repo {
    fn new() -> Repo {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("launch_specs")).unwrap();
        std::fs::create_dir(dir.path().join("bin")).unwrap();
        Repo { dir }
    }

    fn node(&self, name: &str, script: &str) {
        let path = self.dir.path().join("bin").join(name);
        std::fs::write(&path, format!("#!/bin/sh\n{script}\n")).unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    }

    fn launch_file(&self, yaml: &str) -> PathBuf {
        let path = self.dir.path().join("launch_specs/test.launch.yaml");
        std::fs::write(&path, yaml).unwrap();
        path
    }

    fn launch(&self, yaml: &str, grace_s: f64) -> Launcher {
        let mut child = Command::new(env!("CARGO_BIN_EXE_farsight"))
            .arg("launch")
            .arg(self.launch_file(yaml))
            .arg("--bin-dir")
            .arg(self.dir.path().join("bin"))
            .arg("--grace-period")
            .arg(grace_s.to_string())
            .env("RUST_LOG", "info")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let stdout = lines(child.stdout.take().unwrap());
        let stderr = lines(child.stderr.take().unwrap());
        Launcher {
            child,
            stdout: Stream::new(stdout),
            stderr: Stream::new(stderr),
        }
    }
}

/// Lines of a pipe as they arrive, with the time they arrived.
fn lines(pipe: impl std::io::Read + Send + 'static) -> Receiver<(Instant, String)> {
    let (tx, rx) = channel();
    std::thread::spawn(move || {
        for line in BufReader::new(pipe).lines() {
            let Ok(line) = line else { break };
            if tx.send((Instant::now(), line)).is_err() {
                break;
            }
        }
    });
    rx
}

struct Launcher {
    child: Child,
    stdout: Stream,
    stderr: Stream,
}

/// One output stream of the launcher: lines not yet taken by a test, and every line for diagnostics.
struct Stream {
    rx: Receiver<(Instant, String)>,
    pending: Vec<(Instant, String)>,
    all: Vec<String>,
}

impl Stream {
    fn new(rx: Receiver<(Instant, String)>) -> Stream {
        Stream {
            rx,
            pending: Vec::new(),
            all: Vec::new(),
        }
    }

    /// The first line not yet taken that matches, waiting for it if need be. Lines of different nodes may
    /// arrive in any order, so lines that do not match stay for later calls.
    fn take(&mut self, wanted: impl Fn(&str) -> bool) -> (Instant, String) {
        if let Some(i) = self.pending.iter().position(|(_, l)| wanted(l)) {
            return self.pending.remove(i);
        }
        let deadline = Instant::now() + TIMEOUT;
        loop {
            match self
                .rx
                .recv_timeout(deadline.saturating_duration_since(Instant::now()))
            {
                Ok(item) => {
                    self.all.push(item.1.clone());
                    if wanted(&item.1) {
                        return item;
                    }
                    self.pending.push(item);
                }
                Err(RecvTimeoutError::Timeout | RecvTimeoutError::Disconnected) => {
                    panic!("line not seen; so far:\n{:#?}", self.all)
                }
            }
        }
    }

    /// Every line, once the launcher has exited and the stream is closed.
    fn everything(&mut self) -> String {
        self.all.extend(self.rx.iter().map(|(_, l)| l));
        self.all.join("\n")
    }
}

const TIMEOUT: Duration = Duration::from_secs(10);

impl Launcher {
    fn pid(&self) -> Pid {
        Pid::from_raw(self.child.id() as i32).unwrap()
    }

    /// The next stdout line that matches, after the ones already taken.
    fn next_out(&mut self, wanted: impl Fn(&str) -> bool) -> (Instant, String) {
        self.stdout.take(wanted)
    }

    fn next_err(&mut self, wanted: impl Fn(&str) -> bool) -> (Instant, String) {
        self.stderr.take(wanted)
    }

    /// `pid N` printed by a stand-in node, with the `[name] ` prefix.
    fn node_pid(&mut self, name: &str) -> Pid {
        let prefix = format!("[{name}] pid ");
        let (_, line) = self.next_out(|l| l.starts_with(&prefix));
        Pid::from_raw(line[prefix.len()..].trim().parse().unwrap()).unwrap()
    }

    fn signal(&self, sig: Signal) {
        kill_process(self.pid(), sig).unwrap();
    }

    fn wait(&mut self, within: Duration) -> ExitStatus {
        let deadline = Instant::now() + within;
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                return status;
            }
            assert!(
                Instant::now() < deadline,
                "the launcher did not exit within {within:?}"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Everything the launcher wrote to stderr, after it has exited.
    fn all_err(&mut self) -> String {
        self.stderr.everything()
    }
}

impl Drop for Launcher {
    fn drop(&mut self) {
        // A failed test must not leave a launcher, its nodes or their helpers running: ask for the orderly
        // shutdown first (a SIGKILLed launcher takes only its direct children with it).
        if self.child.try_wait().ok().flatten().is_none() {
            let _ = kill_process(self.pid(), Signal::TERM);
            let deadline = Instant::now() + Duration::from_secs(10);
            while self.child.try_wait().ok().flatten().is_none() && Instant::now() < deadline {
                std::thread::sleep(Duration::from_millis(20));
            }
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Alive means it exists and is not a zombie waiting for a reaper that is not the launcher.
fn alive(pid: Pid) -> bool {
    match std::fs::read_to_string(format!("/proc/{}/stat", pid.as_raw_nonzero())) {
        Err(_) => false,
        Ok(stat) => {
            let state = stat.rsplit_once(") ").map(|(_, rest)| rest.chars().next());
            !matches!(state, Some(Some('Z' | 'X')))
        }
    }
}

fn assert_gone(pids: &[Pid]) {
    // The launcher has reaped its children before exiting; helpers they forked were SIGKILLed, allow the
    // kernel a moment to finish them.
    let deadline = Instant::now() + Duration::from_secs(1);
    while pids.iter().any(|&p| alive(p)) && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(10));
    }
    let left: Vec<_> = pids.iter().filter(|&&p| alive(p)).collect();
    assert!(left.is_empty(), "processes left behind: {left:?}");
}

fn node_yaml(name: &str, extra: &str) -> String {
    format!("- node:\n    pkg: farsight_test\n    exec: {name}\n    name: {name}\n{extra}")
}

/// Prints its pid and then is that pid, sleeping.
const SLEEPER: &str = "echo \"pid $$\"\nexec sleep 1000";

#[test]
fn a_node_killed_with_sigkill_is_respawned_with_its_output_prefixed() {
    let repo = Repo::new();
    repo.node(
        "talker",
        "echo \"pid $$\"\necho \"hello from stderr\" >&2\nexec sleep 1000",
    );
    let yaml = format!(
        "launch:\n{}",
        node_yaml("talker", "    respawn: true\n    respawn_delay: 0.2\n")
    );
    let mut launcher = repo.launch(&yaml, 2.0);

    let first = launcher.node_pid("talker");
    launcher.next_err(|l| l == "[talker] hello from stderr");
    kill_process(first, Signal::KILL).unwrap();
    launcher.next_err(|l| l.contains("killed by SIGKILL (signal 9)") && l.contains("talker"));
    launcher.next_err(|l| l.contains("restarting in 0.200 s"));
    let second = launcher.node_pid("talker");
    assert_ne!(first, second);
    assert!(alive(second));

    launcher.signal(Signal::INT);
    let status = launcher.wait(Duration::from_secs(5));
    assert_eq!(status.code(), Some(0), "{}", launcher.all_err());
    assert_gone(&[first, second]);
}

#[test]
fn a_node_that_keeps_crashing_is_restarted_with_growing_delays() {
    let repo = Repo::new();
    repo.node("crasher", "echo started\nexit 3");
    let yaml = format!(
        "launch:\n{}",
        node_yaml("crasher", "    respawn: true\n    respawn_delay: 0.1\n")
    );
    let mut launcher = repo.launch(&yaml, 2.0);

    let mut starts = Vec::new();
    let mut delays = Vec::new();
    for _ in 0..5 {
        starts.push(launcher.next_out(|l| l == "[crasher] started").0);
        launcher.next_err(|l| l.contains("exited with code 3"));
        let (_, line) = launcher.next_err(|l| l.contains("restarting in "));
        let secs = line
            .split("restarting in ")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap();
        delays.push(secs.parse::<f64>().unwrap());
    }
    assert_eq!(delays, [0.1, 0.2, 0.4, 0.8, 1.6]);
    // And the launcher really waits: each gap between starts is at least the announced delay.
    for (gap, delay) in starts.windows(2).map(|w| w[1] - w[0]).zip(&delays) {
        assert!(
            gap.as_secs_f64() >= delay - 0.05,
            "gap {gap:?} shorter than the delay {delay} s"
        );
    }
    launcher.signal(Signal::INT);
    assert_eq!(launcher.wait(Duration::from_secs(5)).code(), Some(0));
}

/// Exit code 2 is a farsight node refusing its configuration: respawning it would fail forever.
#[test]
fn a_node_that_refuses_its_configuration_is_not_respawned() {
    let repo = Repo::new();
    repo.node("misconfigured", "echo started\nexit 2");
    repo.node("long", SLEEPER);
    let yaml = format!(
        "launch:\n{}{}",
        node_yaml(
            "misconfigured",
            "    respawn: true\n    respawn_delay: 0.1\n"
        ),
        node_yaml("long", "")
    );
    let mut launcher = repo.launch(&yaml, 3.0);
    let long = launcher.node_pid("long");
    launcher.next_err(|l| l.contains("refused its configuration") && l.contains("not restarting"));
    // Ten respawn delays later it has still started only once, and the others run on.
    std::thread::sleep(Duration::from_millis(1000));
    assert!(alive(long));
    launcher.signal(Signal::INT);
    assert_eq!(launcher.wait(Duration::from_secs(5)).code(), Some(0));
    let out = launcher.stdout.everything();
    assert_eq!(out.matches("[misconfigured] started").count(), 1, "{out}");
}

#[test]
fn sigint_stops_every_node_within_the_grace_period_and_leaves_nothing_behind() {
    let repo = Repo::new();
    repo.node("a", SLEEPER);
    repo.node("b", SLEEPER);
    // A node with a helper process of its own that ignores SIGINT; it says so only once it does.
    repo.node(
        "forker",
        "sh -c 'trap \"\" INT; echo \"helper $$\"; exec sleep 1000' &\necho \"pid $$\"\nexec sleep 1000",
    );
    let yaml = format!(
        "launch:\n{}{}{}",
        node_yaml("a", "    respawn: true\n"),
        node_yaml("b", ""),
        node_yaml("forker", "    namespace: tools\n")
    );
    let grace = 3.0;
    let mut launcher = repo.launch(&yaml, grace);
    let mut pids = vec![
        launcher.node_pid("a"),
        launcher.node_pid("b"),
        launcher.node_pid("forker"),
    ];
    let (_, helper) = launcher.next_out(|l| l.starts_with("[forker] helper "));
    pids.push(Pid::from_raw(helper.rsplit(' ').next().unwrap().parse().unwrap()).unwrap());
    assert!(pids.iter().all(|&p| alive(p)));

    let asked = Instant::now();
    launcher.signal(Signal::INT);
    let status = launcher.wait(Duration::from_secs_f64(grace + 2.0));
    let took = asked.elapsed();
    let log = launcher.all_err();
    assert_eq!(status.code(), Some(0), "{log}");
    assert!(
        took < Duration::from_secs_f64(grace),
        "shutdown took {took:?}"
    );
    for node in ["a", "b", "forker"] {
        assert!(
            log.lines()
                .any(|l| l.contains("stopped after SIGINT") && l.contains(&format!("\"{node}\""))),
            "{log}"
        );
    }
    assert!(
        !log.contains("restarting"),
        "a stopping node must not be respawned: {log}"
    );
    assert_gone(&pids);
}

#[test]
fn sigterm_to_the_launcher_stops_everything_too() {
    let repo = Repo::new();
    repo.node("a", SLEEPER);
    let mut launcher = repo.launch(&format!("launch:\n{}", node_yaml("a", "")), 3.0);
    let pid = launcher.node_pid("a");
    launcher.signal(Signal::TERM);
    assert_eq!(launcher.wait(Duration::from_secs(5)).code(), Some(0));
    assert!(launcher.all_err().contains("received SIGTERM"));
    assert_gone(&[pid]);
}

#[test]
fn nodes_that_ignore_sigint_get_sigterm_then_sigkill() {
    let repo = Repo::new();
    repo.node("polite", SLEEPER);
    repo.node("stubborn", "trap '' INT\necho \"pid $$\"\nexec sleep 1000");
    repo.node("deaf", "trap '' INT TERM\necho \"pid $$\"\nexec sleep 1000");
    let yaml = format!(
        "launch:\n{}{}{}",
        node_yaml("polite", ""),
        node_yaml("stubborn", ""),
        node_yaml("deaf", "")
    );
    let grace = 0.5;
    let mut launcher = repo.launch(&yaml, grace);
    let pids = [
        launcher.node_pid("polite"),
        launcher.node_pid("stubborn"),
        launcher.node_pid("deaf"),
    ];

    let asked = Instant::now();
    launcher.signal(Signal::INT);
    let status = launcher.wait(Duration::from_secs(5));
    let took = asked.elapsed().as_secs_f64();
    let log = launcher.all_err();
    // SIGINT, a grace period, SIGTERM, another grace period, SIGKILL.
    assert!(
        (2.0 * grace..2.0 * grace + 1.0).contains(&took),
        "took {took} s:\n{log}"
    );
    assert_eq!(status.code(), Some(1), "{log}");
    let line = |node: &str, what: &str| {
        log.lines()
            .any(|l| l.contains(what) && l.contains(&format!("\"{node}\"")))
    };
    assert!(line("polite", "stopped after SIGINT"), "{log}");
    assert!(
        line("stubborn", "stopped after SIGTERM: killed by SIGTERM"),
        "{log}"
    );
    assert!(line("deaf", "killed: killed by SIGKILL"), "{log}");
    let last = log.lines().last().unwrap();
    assert_eq!(
        last,
        "error: shutdown was not clean: deaf, stubborn did not stop within 0.5 s of SIGINT"
    );
    assert_gone(&pids);
}

#[test]
fn a_launcher_killed_with_sigkill_takes_its_nodes_with_it() {
    let repo = Repo::new();
    repo.node("a", SLEEPER);
    let mut launcher = repo.launch(&format!("launch:\n{}", node_yaml("a", "")), 3.0);
    let pid = launcher.node_pid("a");
    launcher.signal(Signal::KILL);
    launcher.wait(Duration::from_secs(5));
    assert_gone(&[pid]);
}

#[test]
fn a_node_without_respawn_that_dies_is_logged_and_the_others_keep_running() {
    let repo = Repo::new();
    repo.node("short", "echo \"pid $$\"\nexit 7");
    repo.node("long", SLEEPER);
    let yaml = format!(
        "launch:\n{}{}",
        node_yaml("short", ""),
        node_yaml("long", "")
    );
    let mut launcher = repo.launch(&yaml, 3.0);
    let long = launcher.node_pid("long");
    launcher
        .next_err(|l| l.contains("exited with code 7; not restarting") && l.contains("\"short\""));
    std::thread::sleep(Duration::from_millis(200));
    assert!(alive(long));
    launcher.signal(Signal::INT);
    assert_eq!(launcher.wait(Duration::from_secs(5)).code(), Some(0));
    assert_gone(&[long]);
}

#[test]
fn the_launch_ends_when_every_node_has_ended() {
    let repo = Repo::new();
    repo.node("once", "echo done");
    let mut launcher = repo.launch(&format!("launch:\n{}", node_yaml("once", "")), 3.0);
    launcher.next_out(|l| l == "[once] done");
    assert_eq!(launcher.wait(Duration::from_secs(5)).code(), Some(0));
    assert!(launcher.all_err().contains("all nodes have ended"));
}

#[test]
fn an_invalid_file_fails_with_one_line_before_any_node_starts() {
    let repo = Repo::new();
    let marker = repo.dir.path().join("started");
    repo.node(
        "good",
        &format!("touch {}\nexec sleep 1000", marker.display()),
    );
    let yaml = format!(
        "launch:\n{}- node:\n    pkg: farsight_test\n    exec: missing_node\n    name: bad\n",
        node_yaml("good", "")
    );
    let file = repo.launch_file(&yaml);
    let output = Command::new(env!("CARGO_BIN_EXE_farsight"))
        .args([
            "launch".as_ref(),
            file.as_os_str(),
            "--bin-dir".as_ref(),
            repo.dir.path().join("bin").as_os_str(),
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8(output.stderr).unwrap();
    assert_eq!(output.status.code(), Some(1));
    assert_eq!(
        stderr,
        format!(
            "error: {}:8:11: executable `missing_node` not found in {} or PATH\n",
            file.display(),
            repo.dir.path().join("bin").display()
        )
    );
    assert!(output.stdout.is_empty());
    std::thread::sleep(Duration::from_millis(200));
    assert!(!Path::new(&marker).exists(), "a node was started");
}
