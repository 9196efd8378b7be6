//! The thin ROS shell every farsight node shares.
//!
//! A node's `main` is `farsight_node::run::<Params, _, _>("name", |shell| async move { ... })`: the shell
//! parses the ROS command line (`--ros-args -p k:=v --params-file F -r from:=to -r __node:=n -r __ns:=/ns
//! --log-level L`), loads and validates the typed parameters, joins the DDS domain of `ROS_DOMAIN_ID`
//! (loopback only with `ROS_LOCALHOST_ONLY=1` or `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`), serves the
//! parameters to `ros2 param`, publishes `/diagnostics`, and stops cleanly on SIGINT and SIGTERM.

pub mod diagnostics;
pub mod params;
pub mod problems;
pub mod qos;

use std::future::Future;
use std::net::{IpAddr, Ipv4Addr};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicI64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use farsight_msgs::{
    RosMessage, diagnostic_msgs::msg::DiagnosticArray, rosgraph_msgs::msg::Clock,
    std_msgs::msg::Header,
};
use ros2_client::{
    Context, Name, Node, NodeName, NodeOptions, Publisher, QosProfile, Subscription,
};
use tokio::sync::watch;

pub use diagnostics::Diagnostics;
pub use params::{Invalid, NoParams, NodeParams, ParamError, ensure};
pub use problems::Problems;

/// Why a node could not start or had to stop.
#[derive(Debug, thiserror::Error)]
pub enum ShellError {
    #[error("command line: {0}")]
    Args(#[from] ros2args::Ros2ArgsError),
    #[error("{0}")]
    Params(#[from] ParamError),
    #[error("ROS_DOMAIN_ID={0:?} is not a domain id (0..=232)")]
    DomainId(String),
    #[error("invalid ROS name `{name}`: {reason}")]
    Name { name: String, reason: String },
    #[error("DDS: {0}")]
    Dds(String),
}

fn dds(e: impl std::fmt::Debug) -> ShellError {
    ShellError::Dds(format!("{e:?}"))
}

/// The ROS side of the command line, with the node's own arguments split off.
#[derive(Debug, Clone)]
pub struct RosArgs {
    pub ros: ros2args::Ros2Args,
    /// Everything outside `--ros-args ... --`, for the node's clap parser (argv[0] first).
    pub user_args: Vec<String>,
}

impl RosArgs {
    pub fn parse(argv: impl IntoIterator<Item = String>) -> Result<Self, ShellError> {
        let argv: Vec<String> = argv.into_iter().collect();
        let (ros, user_args) = ros2args::parse_ros2_args(&argv)?;
        Ok(Self { ros, user_args })
    }

    /// The value of the last `-r __node:=` (or `__name`) / `-r __ns:=` rule.
    fn special(&self, keys: &[&str]) -> Option<String> {
        self.ros
            .remap_rules
            .iter()
            .rev()
            .find(|r| keys.contains(&r.from.as_str()))
            .map(|r| r.to.clone())
    }

    pub fn node_name(&self, default: &str) -> String {
        self.special(&["__node", "__name"])
            .unwrap_or_else(|| default.to_owned())
    }

    pub fn namespace(&self) -> String {
        let ns = self.special(&["__ns"]).unwrap_or_else(|| "/".to_owned());
        if ns.starts_with('/') {
            ns
        } else {
            format!("/{ns}")
        }
    }

    /// Topic remaps for this node, as (from, to) fully-qualified names.
    fn remaps(&self, node: &str, namespace: &str) -> Vec<(String, String)> {
        self.ros
            .get_remap_rules_for_node(node)
            .into_iter()
            .filter(|r| !r.from.starts_with("__"))
            .map(|r| {
                (
                    qualify(&r.from, namespace, node),
                    qualify(&r.to, namespace, node),
                )
            })
            .collect()
    }

    /// The node's fully-qualified name (`/ns/name`) under `-r __node:=` / `-r __ns:=`.
    pub fn node_fqn(&self, default_name: &str) -> String {
        let name = self.node_name(default_name);
        qualify(&name, &self.namespace(), &name)
    }

    /// `topic` resolved as [`Shell::resolve`] resolves it for this node, for tools that apply a node's
    /// command line without joining the graph (bag replay).
    pub fn resolve(&self, default_name: &str, topic: &str) -> String {
        let (name, namespace) = (self.node_name(default_name), self.namespace());
        remapped(
            &self.remaps(&name, &namespace),
            qualify(topic, &namespace, &name),
        )
    }

    /// `--log-level L` (or `--log-level <this node>:=L`), as a tracing level.
    fn log_level(&self, node: &str) -> tracing::Level {
        use ros2args::LogLevel as L;
        let level = self
            .ros
            .log_levels
            .iter()
            .rev()
            .find(|a| a.logger_name.as_deref().is_none_or(|n| n == node))
            .map(|a| a.level);
        match level {
            Some(L::Debug) => tracing::Level::DEBUG,
            Some(L::Warn) => tracing::Level::WARN,
            Some(L::Error | L::Fatal) => tracing::Level::ERROR,
            Some(L::Info) | None => tracing::Level::INFO,
        }
    }
}

/// A name made absolute the way rcl expands it: `~/x` under the node, `x` under the namespace.
fn qualify(name: &str, namespace: &str, node: &str) -> String {
    let ns = namespace.trim_end_matches('/');
    if let Some(private) = name.strip_prefix("~/") {
        format!("{ns}/{node}/{private}")
    } else if name.starts_with('/') {
        name.to_owned()
    } else {
        format!("{ns}/{name}")
    }
}

/// `qualified` after the last `-r from:=to` rule that matches it.
fn remapped(remaps: &[(String, String)], qualified: String) -> String {
    remaps
        .iter()
        .rev()
        .find(|(from, _)| *from == qualified)
        .map(|(_, to)| to.clone())
        .unwrap_or(qualified)
}

/// A running node: its ros2-client `Node`, its parameters (updated when `ros2 param set` succeeds) and its
/// diagnostics.
pub struct Shell<P: NodeParams> {
    pub node: Node,
    /// The node's own command-line arguments (argv[0] first), for its clap parser.
    pub user_args: Vec<String>,
    pub params: watch::Receiver<P>,
    pub diagnostics: Arc<Mutex<Diagnostics>>,
    namespace: String,
    name: String,
    remaps: Vec<(String, String)>,
    context: Context,
    /// The newest `/clock` [ns] (0 before the first), which `now_ns` reads when `use_sim_time` is true.
    sim_time_ns: Arc<AtomicI64>,
    /// Since when the node's core has been busy with one piece of work, watched by the self-check.
    work: WorkWatch,
    /// Ends the self-check with the shell (a test process outlives its shells).
    _self_check: Option<SelfCheck>,
}

/// While it lives, the self-check thread watches the node's heartbeat.
struct SelfCheck(Arc<AtomicBool>);

impl Drop for SelfCheck {
    fn drop(&mut self) {
        self.0.store(false, Ordering::SeqCst);
    }
}

/// UDP socket buffers large enough for multi-MiB FeatureMaps (the kernel caps them at net.core.rmem_max).
const SOCKET_BUFFER_BYTES: usize = 64 * 1024 * 1024;

fn domain_id() -> Result<u16, ShellError> {
    match std::env::var("ROS_DOMAIN_ID") {
        Err(_) => Ok(0),
        Ok(s) if s.trim().is_empty() => Ok(0),
        Ok(s) => s
            .trim()
            .parse()
            .ok()
            .filter(|d| *d <= 232)
            .ok_or(ShellError::DomainId(s)),
    }
}

/// Loopback only, as ROS 2 spells it (Humble's `ROS_LOCALHOST_ONLY`, Jazzy's discovery range).
fn localhost_only() -> bool {
    std::env::var("ROS_LOCALHOST_ONLY").is_ok_and(|v| v == "1")
        || std::env::var("ROS_AUTOMATIC_DISCOVERY_RANGE")
            .is_ok_and(|v| v.eq_ignore_ascii_case("LOCALHOST"))
}

impl<P: NodeParams> Shell<P> {
    /// Parses arguments and parameters and joins the ROS graph. Must run inside a tokio runtime (it spawns
    /// the ros2-client spinner and the diagnostics publisher).
    pub fn start(default_name: &str, args: RosArgs) -> Result<Self, ShellError> {
        let name = args.node_name(default_name);
        let namespace = args.namespace();
        let fqn = qualify(&name, &namespace, &name);
        let (initial, table) = params::load::<P>(&fqn, &args.ros)?;

        let mut builder = rustdds::DomainParticipantBuilder::new(domain_id()?)
            .socket_receive_buffer_size(SOCKET_BUFFER_BYTES)
            .socket_send_buffer_size(SOCKET_BUFFER_BYTES);
        if localhost_only() {
            builder = builder.with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)]);
        }
        let context =
            Context::from_domain_participant(builder.build().map_err(dds)?).map_err(dds)?;

        let (params_tx, params) = watch::channel(initial);
        let table = Arc::new(Mutex::new(table));
        let mut options = NodeOptions::new()
            .enable_rosout(true)
            .start_parameter_services(true);
        for (key, value) in table.lock().expect("parameter table").iter() {
            options = options.declare_parameter(key, value.clone());
        }
        let node_fqn = fqn.clone();
        let validator_table = table.clone();
        // ros2-client validates the declared values once while it makes the node; only later requests can
        // be changes.
        let running = Arc::new(AtomicBool::new(false));
        let node_running = running.clone();
        options = options
            .parameter_validator(Box::new(move |key, value| {
                if running.load(Ordering::SeqCst) && !P::APPLIED_LIVE {
                    return Err(format!(
                        "parameter `{key}` is read when {node_fqn} starts and cannot change while it runs: \
                         relaunch the node with the new value"
                    ));
                }
                let mut candidate = validator_table.lock().expect("parameter table").clone();
                candidate
                    .set(&node_fqn, key, value.clone(), params::Source::Service)
                    .map_err(|e| e.to_string())?;
                candidate.build::<P>().map(drop).map_err(|e| e.to_string())
            }))
            .parameter_set_action(Box::new(move |key, value| {
                let mut table = table.lock().expect("parameter table");
                table
                    .set(&fqn, key, value.clone(), params::Source::Service)
                    .map_err(|e| e.to_string())?;
                let updated = table.build::<P>().map_err(|e| e.to_string())?;
                tracing::debug!("parameter {key} = {value:?}");
                params_tx.send_replace(updated);
                Ok(())
            }));
        let node_name = NodeName::new(&namespace, &name).map_err(|e| ShellError::Name {
            name: name.clone(),
            reason: format!("{e:?}"),
        })?;
        let mut node = context.new_node(node_name, options).map_err(dds)?;
        node_running.store(true, Ordering::SeqCst);
        tokio::spawn(node.spinner().map_err(dds)?.spin());

        let remaps = args.remaps(&name, &namespace);
        let diagnostics = Arc::new(Mutex::new(Diagnostics::new(&node.fully_qualified_name())));
        let mut shell = Self {
            node,
            user_args: args.user_args,
            params,
            diagnostics,
            namespace,
            name,
            remaps,
            context,
            sim_time_ns: Arc::new(AtomicI64::new(0)),
            work: WorkWatch(Arc::new(AtomicI64::new(0))),
            _self_check: None,
        };
        shell.spawn_clock()?;
        shell.spawn_diagnostics()?;
        shell._self_check = Some(shell.spawn_self_check()?);
        Ok(shell)
    }

    /// The fully-qualified topic name after the namespace and `-r from:=to` remaps.
    pub fn resolve(&self, topic: &str) -> String {
        remapped(&self.remaps, qualify(topic, &self.namespace, &self.name))
    }

    fn topic<T: RosMessage>(
        &self,
        topic: &str,
        qos: &QosProfile,
    ) -> Result<rustdds::Topic, ShellError> {
        let resolved = self.resolve(topic);
        let name = Name::parse(&resolved).map_err(|e| ShellError::Name {
            name: resolved.clone(),
            reason: format!("{e:?}"),
        })?;
        self.node
            .create_topic(&name, T::type_name(), qos)
            .map_err(dds)
    }

    pub fn publisher<T: RosMessage>(
        &mut self,
        topic: &str,
        qos: QosProfile,
    ) -> Result<Publisher<T>, ShellError> {
        let topic = self.topic::<T>(topic, &qos)?;
        self.node.create_publisher(&topic, Some(qos)).map_err(dds)
    }

    pub fn subscription<T: RosMessage>(
        &mut self,
        topic: &str,
        qos: QosProfile,
    ) -> Result<Subscription<T>, ShellError> {
        let topic = self.topic::<T>(topic, &qos)?;
        self.node
            .create_subscription(&topic, Some(qos))
            .map_err(dds)
    }

    /// ROS time in nanoseconds: the newest `/clock` when `use_sim_time` is true (0 before the first, as in
    /// rclcpp), else the system clock.
    pub fn now_ns(&self) -> i64 {
        let use_sim_time = matches!(
            self.node.get_parameter(params::USE_SIM_TIME),
            Some(ros2_client::ParameterValue::Boolean(true))
        );
        if use_sim_time {
            self.sim_time_ns.load(Ordering::SeqCst)
        } else {
            system_now_ns()
        }
    }

    /// The watch on the node's core: hold [`WorkWatch::busy`] while handling one input or one control step,
    /// so that a core that never returns (a deadlock, an endless loop) while the rest of the node lives ends
    /// the process after [`STUCK_WORK_DEADLINE`] and the launcher restarts it.
    pub fn work(&self) -> WorkWatch {
        self.work.clone()
    }

    /// A header stamped now.
    pub fn header(&self, frame_id: &str) -> Header {
        let ns = self.now_ns();
        Header {
            stamp: farsight_msgs::time_of_ns(ns),
            frame_id: frame_id.to_owned(),
        }
    }

    /// The node's DDS participant must keep hearing itself: a heartbeat on the hidden topic
    /// `<node>/_alive`, once a second, to its own reader. RustDDS's event loop ends for good when a poll
    /// fails — epoll_wait returns EINTR after SIGSTOP and SIGCONT (a debugger, a frozen container) — and
    /// leaves the process alive and deaf, which the launcher cannot see. A plain thread, so that a wedged
    /// runtime cannot stop it either, ends the process (respawned as after a panic) once nothing has been
    /// heard for [`SELF_CHECK_DEADLINE`], counted from the first heartbeat heard (a slow start is not a
    /// hang). The same thread ends a node whose core has been busy with one piece of work for longer than
    /// [`STUCK_WORK_DEADLINE`] (see [`Shell::work`]): then DDS and the heartbeat still work, but the node does not.
    fn spawn_self_check(&mut self) -> Result<SelfCheck, ShellError> {
        use farsight_msgs::std_msgs::msg::String as Text;
        let topic = format!("{}/_alive", self.node.fully_qualified_name());
        let beat: Publisher<Text> = self.publisher(&topic, qos::sensor_data())?;
        let echo: Subscription<Text> = self.subscription(&topic, qos::sensor_data())?;
        let heard = Arc::new(std::sync::atomic::AtomicI64::new(0));
        let heard_by_reader = heard.clone();
        tokio::spawn(async move {
            let mut tick = tokio::time::interval(Duration::from_secs(1));
            loop {
                tick.tick().await;
                let _ = beat.async_publish(Text::default()).await;
            }
        });
        tokio::spawn(async move {
            use futures::StreamExt;
            let stream = echo.async_stream();
            futures::pin_mut!(stream);
            while stream.next().await.is_some() {
                heard_by_reader.store(system_now_ns(), Ordering::SeqCst);
            }
        });
        let node = self.node.fully_qualified_name();
        let busy_since = self.work.0.clone();
        let watching = Arc::new(AtomicBool::new(true));
        let still_watching = watching.clone();
        let exit = move |why: String| {
            eprintln!("{node}: {why}; exiting with {PANIC_EXIT_CODE} so that it is restarted");
            if let Some(last_words) = LAST_WORDS.get() {
                last_words();
            }
            std::process::exit(PANIC_EXIT_CODE);
        };
        std::thread::Builder::new()
            .name("self-check".into())
            .spawn(move || {
                while still_watching.load(Ordering::SeqCst) {
                    std::thread::sleep(Duration::from_millis(500));
                    let now = system_now_ns();
                    let last = heard.load(Ordering::SeqCst);
                    if last > 0 && now - last > SELF_CHECK_DEADLINE.as_nanos() as i64 {
                        exit(format!(
                            "its DDS participant has not heard its own heartbeat for {:.1} s (its event loop \
                             died, or the node is wedged)",
                            (now - last) as f64 * 1e-9
                        ));
                    }
                    let since = busy_since.load(Ordering::SeqCst);
                    if since > 0 && now - since > STUCK_WORK_DEADLINE.as_nanos() as i64 {
                        exit(format!(
                            "its core has been busy with one input for {:.1} s (stuck: a deadlock or an \
                             endless loop)",
                            (now - since) as f64 * 1e-9
                        ));
                    }
                }
            })
            .map_err(|e| ShellError::Dds(format!("self-check thread: {e}")))?;
        Ok(SelfCheck(watching))
    }

    /// Follows `/clock` as ROS 2 publishes it, `rosgraph_msgs/msg/Clock` with rclcpp's clock QoS (best effort,
    /// keep last 1). ros2-client 0.12's spinner reads `/clock` as `builtin_interfaces/msg/Time`: the same
    /// bytes, so RustDDS writers reach it, but Fast DDS and Cyclone match readers by type name and never
    /// deliver `ros2 bag play --clock`'s or a simulator's clock to it.
    fn spawn_clock(&mut self) -> Result<(), ShellError> {
        let clock: Subscription<Clock> = self.subscription(
            "/clock",
            qos::sensor_data().history(ros2_client::qos::History::KeepLast { depth: 1 }),
        )?;
        let sim_time_ns = self.sim_time_ns.clone();
        let diagnostics = self.diagnostics.clone();
        tokio::spawn(async move {
            use futures::StreamExt;
            let stream = clock.async_stream();
            futures::pin_mut!(stream);
            while let Some(sample) = stream.next().await {
                match sample {
                    Ok((Clock { clock }, _)) => {
                        sim_time_ns.store(farsight_msgs::ns_of_time(&clock), Ordering::SeqCst)
                    }
                    Err(e) => report_undecodable(&diagnostics, "/clock", &e),
                }
            }
        });
        Ok(())
    }

    fn spawn_diagnostics(&mut self) -> Result<(), ShellError> {
        let publisher: Publisher<DiagnosticArray> =
            self.publisher("/diagnostics", qos::default())?;
        let diagnostics = self.diagnostics.clone();
        tokio::spawn(async move {
            let mut tick = tokio::time::interval(Duration::from_secs(1));
            loop {
                tick.tick().await;
                let now = system_now_ns();
                let status = diagnostics.lock().expect("diagnostics").statuses(now);
                let header = Header {
                    stamp: farsight_msgs::time_of_ns(now),
                    frame_id: String::new(),
                };
                if let Err(e) = publisher
                    .async_publish(DiagnosticArray { header, status })
                    .await
                {
                    tracing::debug!("diagnostics not published: {e:?}");
                }
            }
        });
        Ok(())
    }
}

/// A message on `topic` that could not be decoded (rustdds' error): counted on `/diagnostics` as the input's
/// `undecodable`, and logged as a warning when its problem is new for the topic (a stream of the same
/// garbage is one warning, then debug lines). It is not a message received.
pub fn report_undecodable(
    diagnostics: &Mutex<Diagnostics>,
    topic: &str,
    error: &impl std::fmt::Debug,
) {
    let problem = format!("{error:?}");
    let new =
        diagnostics
            .lock()
            .expect("diagnostics")
            .on_undecodable(topic, &problem, system_now_ns());
    if new {
        tracing::warn!("undecodable message on {topic}: {problem}");
    } else {
        tracing::debug!("undecodable message on {topic}: {problem}");
    }
}

/// The message of one sample taken from a subscription, recorded on `/diagnostics` as an input of `topic`
/// received now; a sample that did not decode is reported ([`report_undecodable`]) and gives `None`.
pub fn received<T, Info, E: std::fmt::Debug>(
    diagnostics: &Mutex<Diagnostics>,
    topic: &str,
    sample: Result<(T, Info), E>,
) -> Option<T> {
    match sample {
        Ok((msg, _)) => {
            diagnostics
                .lock()
                .expect("diagnostics")
                .on_input(topic, system_now_ns());
            Some(msg)
        }
        Err(e) => {
            report_undecodable(diagnostics, topic, &e);
            None
        }
    }
}

/// Wall-clock time in nanoseconds. Input ages in `/diagnostics` are measured on it (time since a message
/// was received), so they stay meaningful when the node runs on simulated time.
pub fn system_now_ns() -> i64 {
    ros2_client::ros_time::SystemTime::now().to_nanos()
}

fn init_logging(level: tracing::Level) {
    // RustDDS warns on every datagram over 1500 B (normal for large messages); ros2-client logs each topic
    // it creates at info. Neither is news to the operator.
    let filter = tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| {
        tracing_subscriber::EnvFilter::new(format!(
            "{level},ros2_client=warn,rustdds=warn,rustdds::network::udp_sender=error"
        ))
    });
    // No colour codes when stderr is a pipe (the launcher prefixes and forwards each line).
    let ansi = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(ansi)
        .with_writer(std::io::stderr)
        .try_init();
}

/// SIGINT or SIGTERM as a future, its handlers installed now (before the first poll), so that a signal that
/// arrives early is not the default action (death without a word).
fn shutdown_now() -> Shutdown {
    use tokio::signal::unix::{SignalKind, signal};
    let mut term = signal(SignalKind::terminate()).expect("SIGTERM handler");
    let mut int = signal(SignalKind::interrupt()).expect("SIGINT handler");
    Box::pin(async move {
        tokio::select! {
            _ = term.recv() => tracing::info!("SIGTERM: shutting down"),
            _ = int.recv() => tracing::info!("SIGINT: shutting down"),
        }
    })
}

/// Resolves on SIGINT or SIGTERM (see [`run_with_shutdown`]).
pub type Shutdown = std::pin::Pin<Box<dyn Future<Output = ()> + Send>>;

type BodyResult = Result<(), Box<dyn std::error::Error + Send + Sync>>;

/// The whole life of a node process: arguments, logging, parameters, the graph, then `body` until it ends
/// or SIGINT/SIGTERM. Any error is printed as one line and the process exits with status 2.
pub fn run<P, F, Fut>(default_name: &str, body: F) -> ExitCode
where
    P: NodeParams,
    F: FnOnce(Shell<P>) -> Fut,
    Fut: Future<Output = BodyResult>,
{
    run_with_shutdown(default_name, |shell, shutdown| async move {
        tokio::select! {
            result = body(shell) => result,
            _ = shutdown => Ok(()),
        }
    })
}

/// How long a node may go without hearing its own heartbeat before it ends itself (see
/// `Shell::spawn_self_check`). Not a stop deadline — mppi_controller's input deadlines (≤ 2 s) stop the
/// vehicle first — but the time until a deaf node is restarted.
pub const SELF_CHECK_DEADLINE: Duration = Duration::from_secs(10);

/// How long a node's core may be busy with one piece of work (see `Shell::work`) before the node ends itself to
/// be restarted. Far above any real one (radio_features' VFM in a debug build: ~1 s a frame); like the
/// self-check, not a stop deadline: the inputs' deadlines downstream stop the vehicle first.
pub const STUCK_WORK_DEADLINE: Duration = Duration::from_secs(10);

/// Watches a node's core (see `Shell::work`); clones watch the same core.
#[derive(Clone)]
pub struct WorkWatch(Arc<AtomicI64>);

impl WorkWatch {
    /// The core is busy until the guard drops. Not nested: one piece of work at a time.
    pub fn busy(&self) -> Busy {
        self.0.store(system_now_ns(), Ordering::SeqCst);
        Busy(self.0.clone())
    }

    /// Runs one piece of the core's work, watched, on this worker thread (`block_in_place`: the runtime's other
    /// tasks — DDS readers, /diagnostics — move to the other workers meanwhile).
    pub fn blocking<R>(&self, work: impl FnOnce() -> R) -> R {
        let _busy = self.busy();
        tokio::task::block_in_place(work)
    }
}

/// While it lives, the core counts as busy with one piece of work.
pub struct Busy(Arc<AtomicI64>);

impl Drop for Busy {
    fn drop(&mut self) {
        self.0.store(0, Ordering::SeqCst);
    }
}

/// Exit code of a node that panicked (Rust's own): the launcher respawns it, as it does not a node that
/// refused its configuration (2).
pub const PANIC_EXIT_CODE: i32 = 101;

/// A panic anywhere ends the process. tokio would catch one in a spawned task (an input's reader) and leave
/// the node alive with that input dead, and a panic while a lock is held poisons it for every other task
/// (mppi_controller's control loop): exiting lets the launcher respawn the node, and a dead mppi_controller
/// trips the bridge's command watchdog.
fn end_process_on_panic(node: &str) {
    let node = node.to_owned();
    let report = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        report(info);
        if let Some(last_words) = LAST_WORDS.get() {
            last_words();
        }
        eprintln!("{node}: panicked; exiting with {PANIC_EXIT_CODE} so that it is restarted");
        std::process::exit(PANIC_EXIT_CODE);
    }));
}

static LAST_WORDS: std::sync::OnceLock<Box<dyn Fn() + Send + Sync>> = std::sync::OnceLock::new();

/// What the node still does when it panics, before the process ends (mppi_controller commands a stop). Set
/// once; it runs on the panicking thread while other threads may hold locks, so it must take none that
/// the node's tasks hold.
pub fn on_panic(last_words: impl Fn() + Send + Sync + 'static) {
    if LAST_WORDS.set(Box::new(last_words)).is_err() {
        tracing::warn!("on_panic called twice: the first last words stay");
    }
}

/// As [`run`], for a node that must act before it exits (mppi_controller's last command is a stop): `body`
/// gets the SIGINT/SIGTERM future and must return soon after it resolves.
pub fn run_with_shutdown<P, F, Fut>(default_name: &str, body: F) -> ExitCode
where
    P: NodeParams,
    F: FnOnce(Shell<P>, Shutdown) -> Fut,
    Fut: Future<Output = BodyResult>,
{
    end_process_on_panic(default_name);
    let outcome = (|| {
        let args = RosArgs::parse(std::env::args())?;
        init_logging(args.log_level(&args.node_name(default_name)));
        // The DDS participant must outlive the spawned tasks (spinner, diagnostics) that hold its readers
        // and writers; they are dropped with the runtime, so this clone is declared before it.
        let mut participant: Option<Context> = None;
        let runtime = tokio::runtime::Runtime::new()?;
        runtime.block_on(async {
            let shutdown = shutdown_now();
            let shell = Shell::<P>::start(default_name, args)?;
            participant = Some(shell.context.clone());
            body(shell, shutdown).await
        })
    })();
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{default_name}: error: {e}");
            ExitCode::from(2)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(list: &[&str]) -> RosArgs {
        RosArgs::parse(["node"].iter().chain(list).map(|s| s.to_string())).unwrap()
    }

    #[test]
    fn node_name_namespace_and_remaps() {
        let a = args(&[
            "--rate",
            "5",
            "--ros-args",
            "-r",
            "__node:=talker",
            "-r",
            "__ns:=/demo",
            "-r",
            "features:=/radio/features",
            "-r",
            "~/out:=/x",
            "--log-level",
            "debug",
        ]);
        assert_eq!(a.user_args, ["node", "--rate", "5"]);
        assert_eq!(
            (a.node_name("default"), a.namespace()),
            ("talker".to_owned(), "/demo".to_owned())
        );
        let remaps = a.remaps("talker", "/demo");
        assert_eq!(
            remaps,
            [
                ("/demo/features".to_owned(), "/radio/features".to_owned()),
                ("/demo/talker/out".to_owned(), "/x".to_owned())
            ]
        );
        assert_eq!(a.log_level("talker"), tracing::Level::DEBUG);
        assert_eq!(a.node_fqn("default"), "/demo/talker");
        assert_eq!(a.resolve("default", "features"), "/radio/features");
        assert_eq!(a.resolve("default", "~/out"), "/x");
        assert_eq!(a.resolve("default", "other"), "/demo/other");
    }

    #[test]
    fn qualify_like_rcl() {
        assert_eq!(qualify("chatter", "/", "n"), "/chatter");
        assert_eq!(qualify("chatter", "/ns", "n"), "/ns/chatter");
        assert_eq!(qualify("~/state", "/ns", "n"), "/ns/n/state");
        assert_eq!(qualify("/abs", "/ns", "n"), "/abs");
    }
}
