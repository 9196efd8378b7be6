//! `farsight launch`: validate a launch file, then run it until SIGINT/SIGTERM.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, bail};
use clap::Args;
use farsight_launch::{LaunchArg, LoadOptions, RunOptions};

/// Run a launch file (ros2 launch YAML format): every node a supervised child process
#[derive(Debug, Args)]
pub struct LaunchCommand {
    /// The launch file, e.g. launch_specs/demo.launch.yaml
    file: PathBuf,
    /// Launch arguments as name:=value, overriding the file's defaults
    #[arg(value_name = "NAME:=VALUE")]
    args: Vec<LaunchArg>,
    /// Where node executables are looked for before PATH [default: the directory of this executable]
    #[arg(long, value_name = "DIR")]
    bin_dir: Option<PathBuf>,
    /// Seconds a node gets to exit after SIGINT before SIGTERM, and after SIGTERM before SIGKILL
    #[arg(long, value_name = "S", default_value = "5", value_parser = parse_seconds)]
    grace_period: Duration,
}

fn parse_seconds(s: &str) -> Result<Duration, String> {
    match s.parse::<f64>() {
        Ok(secs) if secs.is_finite() && secs >= 0.0 => Ok(Duration::from_secs_f64(secs)),
        _ => Err(format!("`{s}` is not a number of seconds >= 0")),
    }
}

impl LaunchCommand {
    pub fn run(self) -> anyhow::Result<()> {
        let options = LoadOptions {
            args: self.args,
            bin_dir: self.bin_dir,
            share_root: None,
        };
        let plan = farsight_launch::load(&self.file, &options)?;
        let run_options = RunOptions {
            grace_period: self.grace_period,
        };
        // One thread: the launcher only waits on pipes, timers and children, and every child's parent-death
        // signal is then tied to the main thread, which lives until the process exits.
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .context("cannot start the tokio runtime")?;
        let outcome = runtime.block_on(farsight_launch::run(&plan, &run_options))?;
        if !outcome.is_clean() {
            bail!(
                "shutdown was not clean: {} did not stop within {:.1} s of SIGINT",
                outcome.escalated.join(", "),
                self.grace_period.as_secs_f64()
            );
        }
        Ok(())
    }
}
