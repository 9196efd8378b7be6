//! `farsight_viewer [--bag BAG] (--save FILE | --connect [URL] | --spawn) [--ros-args ...]`: the graph's
//! topics, live over DDS (ROS arguments, remaps and `use_sim_time` as in every node) or from a bag (no
//! DDS), drawn in Rerun.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser};
use farsight_bag::BagReader;
use farsight_msgs::{
    CostMap, HeadingScores, RosMessage,
    ackermann_msgs::msg::AckermannDriveStamped,
    geometry_msgs::msg::PoseStamped,
    nav_msgs::msg::Odometry,
    sensor_msgs::msg::{CameraInfo, Image},
};
use farsight_node::{NoParams, RosArgs, Shell, qos, system_now_ns};
use farsight_viewer::input::{self, Input};
use farsight_viewer::{Viewer, ViewerConfig, bag};
use futures::StreamExt;
use tokio::sync::mpsc;

#[derive(Debug, Parser)]
#[command(name = "farsight_viewer", about = "Draws the farsight graph in Rerun")]
struct Cli {
    /// Read this rosbag2 bag (directory or .mcap) instead of subscribing over DDS.
    #[arg(long)]
    bag: Option<PathBuf>,
    #[command(flatten)]
    sink: SinkArgs,
    /// camera_link position in base_link [m], x,y,z.
    #[arg(long, value_parser = triple, default_value = "1.5,0,1.6", allow_hyphen_values = true)]
    camera_xyz: [f64; 3],
    /// camera_link orientation in base_link [rad], roll,pitch,yaw.
    #[arg(long, value_parser = triple, default_value = "0,0.1,0", allow_hyphen_values = true)]
    camera_rpy: [f64; 3],
    /// Length of a heading ray of score 1 [m].
    #[arg(long, value_parser = ray_length, default_value = "10")]
    ray_length: f32,
}

/// Where the recording goes: exactly one.
#[derive(Debug, Args)]
#[group(required = true, multiple = false)]
struct SinkArgs {
    /// Write the recording to this .rrd file.
    #[arg(long)]
    save: Option<PathBuf>,
    /// Stream to a running Rerun viewer.
    #[arg(long, num_args = 0..=1, default_missing_value = rerun::DEFAULT_CONNECT_URL, value_name = "URL")]
    connect: Option<String>,
    /// Start a Rerun viewer (`rerun` on the PATH) and stream to it.
    #[arg(long)]
    spawn: bool,
}

fn triple(s: &str) -> Result<[f64; 3], String> {
    let values: Vec<f64> = s
        .split(',')
        .map(|v| v.trim().parse::<f64>().map_err(|e| format!("`{v}`: {e}")))
        .collect::<Result<_, _>>()?;
    match values[..] {
        [a, b, c] if values.iter().all(|v| v.is_finite()) => Ok([a, b, c]),
        _ => Err(format!("`{s}`: three finite numbers, comma-separated")),
    }
}

fn ray_length(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(l) if l.is_finite() && l > 0.0 => Ok(l),
        _ => Err(format!("`{s}`: a length > 0 m")),
    }
}

fn open(sink: &SinkArgs) -> Result<rerun::RecordingStream, rerun::RecordingStreamError> {
    let builder = rerun::RecordingStreamBuilder::new("farsight");
    match (&sink.save, &sink.connect) {
        (Some(path), _) => builder.save(path),
        (None, Some(url)) => builder.connect_grpc_opts(url.clone()),
        (None, None) => builder.spawn(),
    }
}

fn main() -> ExitCode {
    let args = match RosArgs::parse(std::env::args()) {
        Ok(args) => args,
        Err(e) => {
            eprintln!("farsight_viewer: error: {e}");
            return ExitCode::from(2);
        }
    };
    let cli = Cli::parse_from(&args.user_args);
    let config = ViewerConfig {
        camera_xyz: cli.camera_xyz,
        camera_rpy: cli.camera_rpy,
        ray_length_m: cli.ray_length,
    };
    // A bag that cannot be read leaves no recording behind.
    let bag = match cli.bag {
        Some(path) => match BagReader::open(&path) {
            Ok(reader) => Some((path, reader)),
            Err(e) => {
                eprintln!("farsight_viewer: error: {e}");
                return ExitCode::from(2);
            }
        },
        None => None,
    };
    let rec = match open(&cli.sink) {
        Ok(rec) => rec,
        Err(e) => {
            eprintln!("farsight_viewer: error: cannot open the recording: {e}");
            return ExitCode::from(2);
        }
    };
    match bag {
        Some((path, reader)) => replay(&path, &reader, Viewer::new(rec, config)),
        None => live(rec, config),
    }
}

fn replay(path: &Path, reader: &BagReader, mut viewer: Viewer) -> ExitCode {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_writer(std::io::stderr)
        .init();
    let r = bag::replay(reader, &mut viewer);
    tracing::info!(
        "{}: {} messages shown, {} skipped, {} on other topics",
        path.display(),
        r.shown,
        r.skipped,
        r.ignored
    );
    match viewer.flush() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("farsight_viewer: error: the recording was not delivered: {e}");
            ExitCode::from(2)
        }
    }
}

/// One message (or why it did not decode) and the resolved topic it came on.
type Arrival = (String, Result<Input, String>);

fn live(rec: rerun::RecordingStream, config: ViewerConfig) -> ExitCode {
    farsight_node::run(
        "farsight_viewer",
        move |mut shell: Shell<NoParams>| async move {
            let (tx, mut rx) = mpsc::channel::<Arrival>(256);
            let odom = |o| Input::Odom(Box::new(o));
            forward::<Odometry>(&mut shell, input::ODOM, odom, &tx)?;
            forward::<Image>(&mut shell, input::IMAGE, Input::Image, &tx)?;
            let info = |c| Input::CameraInfo(Box::new(c));
            forward::<CameraInfo>(&mut shell, input::CAMERA_INFO, info, &tx)?;
            forward::<Image>(&mut shell, input::HEATMAP, Input::Heatmap, &tx)?;
            forward::<CostMap>(&mut shell, input::COSTMAP, Input::CostMap, &tx)?;
            let scores = Input::HeadingScores;
            forward::<HeadingScores>(&mut shell, input::HEADING_SCORES, scores, &tx)?;
            let values = Input::FrontierValues;
            forward::<HeadingScores>(&mut shell, input::FRONTIER_VALUES, values, &tx)?;
            forward::<PoseStamped>(&mut shell, input::WAYPOINT, Input::Waypoint, &tx)?;
            forward(&mut shell, input::MPPI_PATH, Input::Path, &tx)?;
            let cmd = Input::Cmd;
            forward::<AckermannDriveStamped>(&mut shell, input::CMD, cmd, &tx)?;
            drop(tx);
            // Setting the time and logging happen in one poll, so they share the thread whose time Rerun uses.
            let mut viewer = Viewer::new(rec, config);
            while let Some((topic, input)) = rx.recv().await {
                viewer.show(&topic, input, shell.now_ns());
            }
            Ok(())
        },
    )
}

/// Subscribes to `topic` (best effort, which matches reliable publishers too) and forwards each message.
fn forward<T: RosMessage>(
    shell: &mut Shell<NoParams>,
    topic: &str,
    wrap: fn(T) -> Input,
    tx: &mpsc::Sender<Arrival>,
) -> Result<(), farsight_node::ShellError> {
    let subscription = shell.subscription::<T>(topic, qos::sensor_data())?;
    let resolved = shell.resolve(topic);
    let diagnostics = shell.diagnostics.clone();
    let tx = tx.clone();
    tokio::spawn(async move {
        let stream = subscription.async_stream();
        futures::pin_mut!(stream);
        while let Some(received) = stream.next().await {
            diagnostics
                .lock()
                .expect("diagnostics")
                .on_input(&resolved, system_now_ns());
            let input = received
                .map(|(msg, _)| wrap(msg))
                .map_err(|e| format!("undecodable: {e:?}"));
            if tx.send((resolved.clone(), input)).await.is_err() {
                break;
            }
        }
    });
    Ok(())
}
