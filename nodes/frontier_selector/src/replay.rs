//! `frontier_selector replay BAG -o OUT [--rate max|F] [--topics T ...] [--goal X,Y | --goal-fix LAT,LON]
//! --ros-args ...`: the node's core over
//! a rosbag2 bag, without DDS. Messages go in log-time order and ROS time is the bag's log time. The output
//! bag holds every input message (copied as recorded) plus `/frontier/values` and `/frontier/waypoint`, each
//! logged at the log time of the odometry message that produced it. Parameters (`--params-file`, `-p`) and
//! remaps (`-r from:=to`, applied to the bag's topic names) work as they do live.
//!
//! `--topics` names the input topics (as the bag names them) fed to the selector; every other topic is still
//! copied to the output, so the output is always the whole input plus the outputs. Messages that the bag
//! already holds on the output topics (a recorded live run) are left out, so the outputs are this run's only.
//!
//! `--goal` / `--goal-fix` give the selector a goal before the bag's first message, for bags recorded without
//! one (a goal message in the bag replaces it when it comes, as live).

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::Parser;
use farsight_bag::{BagMessage, BagReader, BagWriter, Qos};
use farsight_msgs::HeadingScores;
use farsight_msgs::geometry_msgs::msg::PoseStamped;
use farsight_msgs::nav_msgs::msg::Odometry;
use farsight_msgs::sensor_msgs::msg::NavSatFix;
use farsight_node::RosArgs;
use frontier_selector::{FrontierSelector, SelectorParams};

use crate::{GOAL_FIX, GOAL_POSE, NAME, ODOM, SCORES, VALUES, WAYPOINT};
use farsight_node::Problems;

#[derive(Debug, Parser)]
#[command(
    name = "frontier_selector replay",
    bin_name = "frontier_selector replay",
    about = "Runs frontier_selector over a rosbag2 bag (no DDS) and writes a bag with its outputs"
)]
struct Args {
    /// The input bag: a rosbag2 directory or a single .mcap file.
    bag: PathBuf,
    /// The output bag directory (must not exist).
    #[arg(short, long)]
    output: PathBuf,
    /// `max`: as fast as possible; a number: that many times the recorded pace (1.0 = as recorded).
    #[arg(long, default_value = "max", value_parser = parse_rate)]
    rate: Rate,
    /// Input topics fed to the selector, as the bag names them (default: all four inputs); the others are
    /// still copied to the output.
    #[arg(long, num_args = 1..)]
    topics: Vec<String>,
    /// A goal at X,Y [m] in the map frame (`map_frame`), as from /goal_pose.
    #[arg(long, value_name = "X,Y", value_parser = parse_pair, allow_hyphen_values = true)]
    goal: Option<[f64; 2]>,
    /// A GPS goal at LAT,LON [degrees], as from /goal_fix (placed through `enu_origin`).
    #[arg(long, value_name = "LAT,LON", value_parser = parse_pair, allow_hyphen_values = true,
          conflicts_with = "goal")]
    goal_fix: Option<[f64; 2]>,
}

fn parse_pair(text: &str) -> Result<[f64; 2], String> {
    let pair = text
        .split_once(',')
        .and_then(|(a, b)| Some([a.trim().parse::<f64>().ok()?, b.trim().parse::<f64>().ok()?]));
    match pair {
        Some(p) if p.iter().all(|v| v.is_finite()) => Ok(p),
        _ => Err(format!("`{text}` is not two finite numbers A,B")),
    }
}

/// The core, with the command line's goal if it gives one.
fn selector(params: &SelectorParams, args: &Args) -> Result<FrontierSelector, String> {
    let mut core = FrontierSelector::new(params);
    if let Some([x, y]) = args.goal {
        let mut goal = PoseStamped::default();
        goal.header.frame_id = params.map_frame.clone();
        goal.pose.position.x = x;
        goal.pose.position.y = y;
        goal.pose.orientation.w = 1.0;
        core.on_goal_pose(&goal)
            .map_err(|e| format!("--goal: {e}"))?;
    }
    if let Some([latitude, longitude]) = args.goal_fix {
        let fix = NavSatFix {
            latitude,
            longitude,
            // Unknown: the goal is placed at the ENU origin's altitude.
            altitude: f64::NAN,
            ..Default::default()
        };
        core.on_goal_fix(&fix)
            .map_err(|e| format!("--goal-fix: {e}"))?;
    }
    Ok(core)
}

#[derive(Debug, Clone, Copy)]
enum Rate {
    Max,
    Factor(f64),
}

fn parse_rate(text: &str) -> Result<Rate, String> {
    if text == "max" {
        return Ok(Rate::Max);
    }
    // Bounded so that a message's wall-clock offset (log time / factor) is a representable Duration.
    match text.parse::<f64>() {
        Ok(f) if (1e-3..=1e6).contains(&f) => Ok(Rate::Factor(f)),
        _ => Err(format!(
            "`{text}` is neither `max` nor a factor in 1e-3..=1e6"
        )),
    }
}

/// The selector's topics as this command line resolves them.
struct Topics {
    scores: String,
    odom: String,
    goal_pose: String,
    goal_fix: String,
    values: String,
    waypoint: String,
}

impl Topics {
    fn inputs(&self) -> [&str; 4] {
        [&self.scores, &self.odom, &self.goal_pose, &self.goal_fix]
    }
}

/// What a replay did, for the closing line.
#[derive(Default)]
struct Counts {
    read: u64,
    fed: u64,
    outputs: u64,
    dropped_recorded_outputs: u64,
}

pub fn main(ros: &RosArgs) -> ExitCode {
    // Usage errors and --help as clap prints them (status 2 and 0).
    let args = Args::try_parse_from(&ros.user_args[1..]).unwrap_or_else(|e| e.exit());
    init_logging();
    let started = Instant::now();
    match replay(ros, args) {
        Ok((counts, output)) => {
            let s = started.elapsed().as_secs_f64();
            eprintln!(
                "{NAME} replay: {} messages in {s:.2} s ({:.0} messages/s), {} fed to the selector, {} outputs; \
                 wrote {}",
                counts.read,
                counts.read as f64 / s,
                counts.fed,
                counts.outputs,
                output.display()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{NAME} replay: error: {e}");
            ExitCode::from(2)
        }
    }
}

fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(std::io::stderr().is_terminal())
        .with_writer(std::io::stderr)
        .try_init();
}

fn replay(ros: &RosArgs, args: Args) -> Result<(Counts, PathBuf), String> {
    let (params, _) = farsight_node::params::load::<SelectorParams>(&ros.node_fqn(NAME), &ros.ros)
        .map_err(|e| e.to_string())?;
    let resolve = |t: &str| ros.resolve(NAME, t);
    let topics = Topics {
        scores: resolve(SCORES),
        odom: resolve(ODOM),
        goal_pose: resolve(GOAL_POSE),
        goal_fix: resolve(GOAL_FIX),
        values: resolve(VALUES),
        waypoint: resolve(WAYPOINT),
    };
    let reader = BagReader::open(&args.bag).map_err(|e| e.to_string())?;
    for t in &args.topics {
        if !topics.inputs().contains(&t.as_str()) {
            return Err(format!(
                "--topics {t} is not an input of {NAME} (its inputs here: {:?})",
                topics.inputs()
            ));
        }
        if !reader.topics().iter().any(|c| c.topic.name == *t) {
            return Err(format!(
                "--topics {t}: {} has no such topic",
                args.bag.display()
            ));
        }
    }
    let fed: Vec<&str> = if args.topics.is_empty() {
        topics.inputs().to_vec()
    } else {
        args.topics.iter().map(String::as_str).collect()
    };

    let core = selector(&params, &args)?;
    let mut writer = BagWriter::create(&args.output).map_err(|e| e.to_string())?;
    // As published live: qos::commands(), reliable and keep last 1.
    let commands = Qos {
        depth: 1,
        ..Qos::default()
    };
    writer
        .add_topic::<HeadingScores>(&topics.values, &[commands])
        .and_then(|()| writer.add_topic::<PoseStamped>(&topics.waypoint, &[commands]))
        .map_err(|e| e.to_string())?;

    let progress = if std::io::stderr().is_terminal() {
        indicatif::ProgressBar::new(reader.message_count())
    } else {
        indicatif::ProgressBar::hidden()
    };
    let mut replayer = Replayer {
        core,
        topics: &topics,
        fed: &fed,
        problems: Problems::default(),
        told_no_goal: false,
        counts: Counts::default(),
    };
    let mut read_errors = Vec::new();
    let mut write_error = None;
    let pace = Instant::now();
    let mut first_log_time = None;
    for item in reader.messages() {
        let msg = match item {
            Ok(msg) => msg,
            // The reader goes on with the bag's other files; everything readable is replayed.
            Err(e) => {
                read_errors.push(e.to_string());
                continue;
            }
        };
        progress.inc(1);
        if let Rate::Factor(factor) = args.rate {
            let first = *first_log_time.get_or_insert(msg.log_time);
            let due =
                Duration::from_secs_f64(msg.log_time.saturating_sub(first) as f64 * 1e-9 / factor);
            if let Some(wait) = due.checked_sub(pace.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        if let Err(e) = replayer.message(&msg, &mut writer) {
            write_error = Some(e);
            break;
        }
    }
    progress.finish_and_clear();
    if replayer.counts.dropped_recorded_outputs > 0 {
        tracing::info!(
            "left out {} messages the bag already held on {} and {}",
            replayer.counts.dropped_recorded_outputs,
            topics.values,
            topics.waypoint
        );
    }
    // The output is closed properly whatever went wrong; then the first problem is the error.
    let finished = writer.finish().map_err(|e| e.to_string());
    if let Some(e) = write_error {
        return Err(e);
    }
    finished?;
    if !read_errors.is_empty() {
        return Err(format!(
            "{} (the output {} holds everything before it)",
            read_errors.join("; "),
            args.output.display()
        ));
    }
    Ok((replayer.counts, args.output))
}

struct Replayer<'a> {
    core: FrontierSelector,
    topics: &'a Topics,
    fed: &'a [&'a str],
    problems: Problems,
    told_no_goal: bool,
    counts: Counts,
}

impl Replayer<'_> {
    /// Copies one bag message to the output and, on a fed input topic, hands it to the core; outputs are
    /// written right after the odometry that produced them, at its log time.
    fn message(&mut self, msg: &BagMessage, writer: &mut BagWriter) -> Result<(), String> {
        let t = self.topics;
        let name = msg.topic.name.as_str();
        self.counts.read += 1;
        if name == t.values || name == t.waypoint {
            self.counts.dropped_recorded_outputs += 1;
            return Ok(());
        }
        writer.copy(msg).map_err(|e| e.to_string())?;
        if !self.fed.contains(&name) {
            return Ok(());
        }
        self.counts.fed += 1;
        let now = msg.log_time as i64;
        let core = &mut self.core;
        let outputs = if name == t.scores {
            let result = msg.decode::<HeadingScores>().map_err(|e| e.to_string());
            self.problems.outcome(
                name,
                result.and_then(|m| core.on_scores(&m).map_err(|e| e.to_string())),
            );
            None
        } else if name == t.goal_pose {
            let result = msg.decode::<PoseStamped>().map_err(|e| e.to_string());
            self.problems.outcome(
                name,
                result.and_then(|m| core.on_goal_pose(&m).map_err(|e| e.to_string())),
            );
            None
        } else if name == t.goal_fix {
            let result = msg.decode::<NavSatFix>().map_err(|e| e.to_string());
            self.problems.outcome(
                name,
                result.and_then(|m| core.on_goal_fix(&m).map_err(|e| e.to_string())),
            );
            None
        } else {
            let result = msg.decode::<Odometry>().map_err(|e| e.to_string());
            let result = result.and_then(|m| core.on_odometry(&m, now).map_err(|e| e.to_string()));
            self.problems.outcome(name, result).flatten()
        };
        if let Some(out) = outputs {
            writer
                .write(&t.values, msg.log_time, &out.values)
                .and_then(|()| writer.write(&t.waypoint, msg.log_time, &out.waypoint))
                .map_err(|e| e.to_string())?;
            self.counts.outputs += 2;
        } else if name == t.odom && !self.core.has_goal() && !self.told_no_goal {
            self.told_no_goal = true;
            tracing::info!(
                "no goal yet on {} or {} at log time {} ns: nothing is written until one arrives",
                t.goal_pose,
                t.goal_fix,
                msg.log_time
            );
        }
        Ok(())
    }
}
