//! Runs a [`LaunchPlan`]: one child process per node, each in its own process group, output forwarded line by
//! line with a `[name] ` prefix, respawn with back-off, and a shutdown that escalates SIGINT → SIGTERM →
//! SIGKILL and reaps everything.
//!
//! Like ros2 launch, a node that dies without `respawn` is logged and the others keep running; the launch ends
//! when every node has ended for good, or on SIGINT, SIGTERM or SIGHUP.
//!
//! Orphans: every signal goes to the node's whole process group, and the group is SIGKILLed once its leader
//! is gone, so helpers a node forked do not outlive it. Children are also spawned with `kill_on_drop` and a
//! parent-death signal of SIGKILL, so even a launcher that is itself SIGKILLed or panics takes its nodes with
//! it (only the nodes: what they forked is beyond reach once the launcher is gone). Linux sends the
//! parent-death signal when the spawning *thread* exits; tokio's worker threads live as long as the runtime,
//! which outlives every child, and `farsight launch` runs on the main thread.

use std::future::Future;
use std::io::{self, Write};
use std::os::unix::process::ExitStatusExt;
use std::pin::pin;
use std::process::{ExitStatus, Stdio};
use std::time::{Duration, Instant};

use rustix::process::{Pid, Signal};
use tokio::io::{AsyncBufReadExt, AsyncRead, AsyncReadExt, BufReader};
use tokio::process::{Child, Command};
use tokio::signal::unix::{SignalKind, signal};
use tokio::sync::watch;
use tokio::task::{JoinHandle, JoinSet};
use tracing::{error, info, warn};

use crate::backoff::Backoff;
use crate::error::LaunchError;
use crate::plan::{LaunchPlan, NodeSpec};

/// How to run a plan.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// How long a node gets to exit after SIGINT before it gets SIGTERM, and again after SIGTERM before
    /// SIGKILL (ros2 launch's sigint_timeout and sigterm_timeout, both 5 s by default).
    pub grace_period: Duration,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            grace_period: Duration::from_secs(5),
        }
    }
}

/// How a launch ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Outcome {
    /// True when a shutdown was asked for (a signal, or a node with `on_exit: shutdown` ended); false when
    /// every node ended on its own.
    pub stop_requested: bool,
    /// Nodes that did not exit on SIGINT within the grace period and had to get SIGTERM or SIGKILL.
    pub escalated: Vec<String>,
}

impl Outcome {
    /// A clean shutdown: every node that was still running stopped on SIGINT within the grace period.
    pub fn is_clean(&self) -> bool {
        self.escalated.is_empty()
    }
}

/// Runs the plan until SIGINT, SIGTERM or SIGHUP, or until every node has ended for good. The handlers are
/// installed before the first child starts, so no signal can kill the launcher and leave its nodes behind.
pub async fn run(plan: &LaunchPlan, options: &RunOptions) -> Result<Outcome, LaunchError> {
    let handler = |kind| signal(kind).map_err(LaunchError::Signals);
    let mut sigint = handler(SignalKind::interrupt())?;
    let mut sigterm = handler(SignalKind::terminate())?;
    let mut sighup = handler(SignalKind::hangup())?;
    let shutdown = async move {
        let received = tokio::select! {
            _ = sigint.recv() => "SIGINT",
            _ = sigterm.recv() => "SIGTERM",
            _ = sighup.recv() => "SIGHUP",
        };
        info!("received {received}, stopping all nodes");
    };
    Ok(run_until(plan, options, shutdown).await)
}

/// Runs the plan until `shutdown` completes or every node has ended for good; for callers that decide
/// themselves when to stop (tests, tools that embed a launch).
pub async fn run_until(
    plan: &LaunchPlan,
    options: &RunOptions,
    shutdown: impl Future<Output = ()>,
) -> Outcome {
    let (stop_tx, stop_rx) = watch::channel(false);
    let mut supervisors = JoinSet::new();
    for node in &plan.nodes {
        supervisors.spawn(supervise(
            node.clone(),
            stop_rx.clone(),
            options.grace_period,
        ));
    }
    let mut shutdown = pin!(shutdown);
    let mut outcome = Outcome {
        stop_requested: false,
        escalated: Vec::new(),
    };
    loop {
        tokio::select! {
            () = &mut shutdown, if !outcome.stop_requested => {
                outcome.stop_requested = true;
                // Receivers outlive this send: every supervisor holds one until it returns.
                let _ = stop_tx.send(true);
            }
            joined = supervisors.join_next() => match joined {
                None => break,
                Some(Ok(End::Stopped { escalated: true, name })) => outcome.escalated.push(name),
                Some(Ok(End::Exited { shutdown: true, name })) if !outcome.stop_requested => {
                    info!("{name} ended and has on_exit: shutdown; stopping all nodes");
                    outcome.stop_requested = true;
                    let _ = stop_tx.send(true);
                }
                Some(Ok(_)) => {}
                // A panicking supervisor dropped its child, and kill_on_drop has killed it.
                Some(Err(e)) => error!("a node supervisor failed: {e}"),
            }
        }
    }
    if !outcome.stop_requested {
        info!("all nodes have ended");
    }
    outcome.escalated.sort();
    outcome
}

enum End {
    /// Ended on its own and will not be restarted; `shutdown` when that ends the launch.
    Exited { name: String, shutdown: bool },
    /// Stopped by the shutdown; `escalated` when SIGINT was not enough.
    Stopped { name: String, escalated: bool },
}

async fn stop_requested(stop: &mut watch::Receiver<bool>) {
    // An error means the launcher is gone, which is a stop as well.
    let _ = stop.wait_for(|stop| *stop).await;
}

/// The exit code of a farsight node that could not start with what it was given (`farsight_node::run`: bad
/// parameters, a missing model or course file); a respawn would fail the same way.
const REFUSED_CONFIGURATION: i32 = 2;

async fn supervise(node: NodeSpec, mut stop: watch::Receiver<bool>, grace: Duration) -> End {
    let name = node.name.as_str();
    let mut backoff = Backoff::new(node.respawn_delay);
    loop {
        let started = Instant::now();
        let mut refused = false;
        match spawn(&node) {
            Err(e) => error!(
                node = name,
                "cannot start {}: {e}",
                node.executable.display()
            ),
            Ok(mut child) => {
                let pid = child.id().and_then(|id| Pid::from_raw(id as i32));
                info!(
                    node = name,
                    pid = child.id(),
                    "started {}",
                    node.executable.display()
                );
                let forwarders = [
                    child
                        .stdout
                        .take()
                        .map(|out| forward(out, name, io::stdout)),
                    child
                        .stderr
                        .take()
                        .map(|err| forward(err, name, io::stderr)),
                ];
                let end = tokio::select! {
                    status = child.wait() => {
                        match status {
                            Ok(status) if status.code() == Some(REFUSED_CONFIGURATION) => {
                                // Starting it again would only fail again, forever.
                                error!(
                                    node = name,
                                    "exited with code {REFUSED_CONFIGURATION}: it refused its configuration \
                                     (parameters, arguments or files; its last lines above say which); \
                                     not restarting"
                                );
                                refused = true;
                            }
                            Ok(status) => log_exit(name, status, node.respawn),
                            Err(e) => error!(node = name, "cannot wait for the process: {e}"),
                        }
                        None
                    }
                    () = stop_requested(&mut stop) => Some(stop_child(name, &mut child, pid, grace).await),
                };
                // Helpers the node forked go with it.
                signal_group(pid, Signal::KILL);
                drain(forwarders).await;
                if let Some(escalated) = end {
                    return End::Stopped {
                        name: node.name.clone(),
                        escalated,
                    };
                }
            }
        }
        if !node.respawn || refused {
            return End::Exited {
                name: node.name.clone(),
                shutdown: node.shutdown_on_exit,
            };
        }
        let delay = backoff.next_delay(started.elapsed());
        info!(node = name, "restarting in {:.3} s", delay.as_secs_f64());
        tokio::select! {
            () = tokio::time::sleep(delay) => {}
            () = stop_requested(&mut stop) => return End::Stopped { name: node.name.clone(), escalated: false },
        }
    }
}

fn spawn(node: &NodeSpec) -> io::Result<Child> {
    let mut command = Command::new(&node.executable);
    command
        .args(&node.arguments)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        // Its own group: a terminal's Ctrl-C reaches only the launcher, which then stops nodes in order, and
        // one signal reaches the node together with anything it forked.
        .process_group(0)
        .kill_on_drop(true);
    let launcher = rustix::process::getpid();
    // SAFETY: the closure runs between fork and exec and makes only async-signal-safe system calls (prctl,
    // getppid); it allocates nothing and takes no locks.
    unsafe {
        command.pre_exec(move || {
            rustix::process::set_parent_process_death_signal(Some(Signal::KILL))?;
            // The launcher may have died before prctl took effect; then no one would ever send the signal.
            if rustix::process::getppid() != Some(launcher) {
                return Err(io::Error::other(
                    "the launcher exited while the node was starting",
                ));
            }
            Ok(())
        });
    }
    command.spawn()
}

/// SIGINT, then SIGTERM, each followed by up to `grace` for the node to exit, then SIGKILL. Returns whether
/// SIGINT was not enough.
async fn stop_child(name: &str, child: &mut Child, pid: Option<Pid>, grace: Duration) -> bool {
    for (sig, sig_name, escalated) in [
        (Signal::INT, "SIGINT", false),
        (Signal::TERM, "SIGTERM", true),
    ] {
        signal_group(pid, sig);
        match tokio::time::timeout(grace, child.wait()).await {
            Ok(Ok(status)) => {
                info!(
                    node = name,
                    "stopped after {sig_name}: {}",
                    describe(status)
                );
                return escalated;
            }
            Ok(Err(e)) => {
                error!(node = name, "cannot wait for the process: {e}");
                break;
            }
            Err(_) => warn!(
                node = name,
                "still running {:.1} s after {sig_name}",
                grace.as_secs_f64()
            ),
        }
    }
    signal_group(pid, Signal::KILL);
    match child.wait().await {
        Ok(status) => warn!(node = name, "killed: {}", describe(status)),
        Err(e) => error!(node = name, "cannot reap the killed process: {e}"),
    }
    true
}

/// Sends `sig` to the node's process group (its id is the node's pid). A group that is already empty is fine.
fn signal_group(pid: Option<Pid>, sig: Signal) {
    if let Some(pid) = pid {
        match rustix::process::kill_process_group(pid, sig) {
            Ok(()) | Err(rustix::io::Errno::SRCH) => {}
            Err(e) => warn!(
                pgid = Pid::as_raw(Some(pid)),
                "cannot signal process group: {e}"
            ),
        }
    }
}

fn log_exit(name: &str, status: ExitStatus, respawn: bool) {
    let what = describe(status);
    match (status.success(), respawn) {
        (true, false) => info!(node = name, "{what}"),
        (false, false) => warn!(
            node = name,
            "{what}; not restarting (respawn is false), the other nodes keep running"
        ),
        (_, true) => warn!(node = name, "{what}"),
    }
}

fn describe(status: ExitStatus) -> String {
    match (status.code(), status.signal()) {
        (Some(code), _) => format!("exited with code {code}"),
        (None, Some(sig)) => format!("killed by {} (signal {sig})", signal_name(sig)),
        (None, None) => format!("ended: {status}"),
    }
}

fn signal_name(sig: i32) -> &'static str {
    match sig {
        1 => "SIGHUP",
        2 => "SIGINT",
        3 => "SIGQUIT",
        4 => "SIGILL",
        6 => "SIGABRT",
        7 => "SIGBUS",
        8 => "SIGFPE",
        9 => "SIGKILL",
        11 => "SIGSEGV",
        13 => "SIGPIPE",
        15 => "SIGTERM",
        _ => "a signal",
    }
}

/// Longer lines are forwarded in pieces of this size, each with the prefix.
const MAX_LINE: u64 = 64 * 1024;

/// Copies one pipe of a node to the launcher's stdout or stderr, one whole line per write under the stream's
/// lock, so lines of different nodes (and the launcher's own log lines) never interleave mid-line.
fn forward<R, W>(pipe: R, name: &str, stream: fn() -> W) -> JoinHandle<()>
where
    R: AsyncRead + Unpin + Send + 'static,
    W: Write + 'static,
{
    let prefix = format!("[{name}] ");
    tokio::spawn(async move {
        let mut reader = BufReader::new(pipe);
        let mut line = Vec::new();
        loop {
            line.clear();
            // Bounded, so a node that writes without newlines cannot make the launcher buffer without end.
            match (&mut reader)
                .take(MAX_LINE)
                .read_until(b'\n', &mut line)
                .await
            {
                Ok(0) | Err(_) => break,
                Ok(_) => {
                    let mut out = Vec::with_capacity(prefix.len() + line.len() + 1);
                    out.extend_from_slice(prefix.as_bytes());
                    out.extend_from_slice(&line);
                    if !out.ends_with(b"\n") {
                        out.push(b'\n');
                    }
                    let mut stream = stream();
                    // A closed launcher stdout must not stop the node; the line is dropped.
                    let _ = stream.write_all(&out).and_then(|()| stream.flush());
                }
            }
        }
    })
}

/// Waits for the last lines of a node that has ended. Its group has been killed, so the pipes close at once;
/// the bound only guards against a process that left the group but kept the pipe.
async fn drain(forwarders: [Option<JoinHandle<()>>; 2]) {
    for handle in forwarders.into_iter().flatten() {
        let _ = tokio::time::timeout(Duration::from_secs(1), handle).await;
    }
}
