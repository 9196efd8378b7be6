//! The bench run (`cargo xtask fuzz`): every target, or those named, `--inputs` inputs each from `--seed`,
//! with a progress bar; a table of what each handler made of them, and every finding with what replays it.
//! Exits 1 when an input panicked.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;

use clap::Parser;
use farsight_fuzz::{Recording, Stats, harness, targets};
use indicatif::{ProgressBar, ProgressStyle};

#[global_allocator]
static ALLOCATOR: farsight_fuzz::guard::CappedAlloc = farsight_fuzz::guard::CappedAlloc;

#[derive(Parser)]
#[command(about = "Fuzz every farsight node's input handling and the bag reader")]
struct Args {
    /// Inputs per target.
    #[arg(long, default_value_t = 1_000_000)]
    inputs: u64,
    /// The same seed gives the same inputs.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Only the targets whose name contains this (`salon_costmap`, `:/odom`, `farsight_bag`); repeatable.
    #[arg(long = "target")]
    targets: Vec<String>,
    /// Where a panicking input is saved.
    #[arg(long, default_value = "target/fuzz-findings")]
    findings: PathBuf,
    /// Print the target names and exit.
    #[arg(long)]
    list: bool,
}

fn main() -> ExitCode {
    let args = Args::parse();
    eprintln!("farsight_fuzz: recording the seed drive");
    let recording = Arc::new(Recording::drive());
    let wanted =
        |name: &str| args.targets.is_empty() || args.targets.iter().any(|t| name.contains(t));
    let targets = match targets::targets(&recording, wanted) {
        Ok(targets) if !targets.is_empty() => targets,
        Ok(_) => {
            eprintln!(
                "farsight_fuzz: no target matches {:?} (--list names them)",
                args.targets
            );
            return ExitCode::from(2);
        }
        Err(e) => {
            eprintln!("farsight_fuzz: {e}");
            return ExitCode::from(2);
        }
    };
    if args.list {
        targets.iter().for_each(|t| println!("{}", t.name()));
        return ExitCode::SUCCESS;
    }
    let bar = ProgressBar::new(args.inputs * targets.len() as u64).with_style(
        ProgressStyle::with_template(
            "{msg:36} [{bar:30}] {human_pos}/{human_len} {per_sec} eta {eta}",
        )
        .expect("a valid template"),
    );
    // Rows as targets finish, so that a run cut short keeps what it measured.
    println!("seed {}, {} inputs per target", args.seed, args.inputs);
    println!(
        "| target | inputs | decoded | accepted | refused | panics | inputs/s | slowest input |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|");
    let mut panics = 0;
    for mut target in targets {
        bar.set_message(target.name().to_owned());
        let (stats, found) = harness::run(
            target.as_mut(),
            args.seed,
            args.inputs,
            &args.findings,
            &mut |n| bar.inc(n),
        );
        bar.suspend(|| {
            found.iter().for_each(|f| eprintln!("FINDING {f}"));
            println!("{}", row(target.name(), &stats));
        });
        panics += found.len();
    }
    bar.finish_and_clear();
    if panics > 0 {
        println!(
            "{panics} panicking inputs, saved under {}",
            args.findings.display()
        );
        return ExitCode::FAILURE;
    }
    ExitCode::SUCCESS
}

/// A row of the Markdown table the README's Benchmarks section shows.
fn row(name: &str, s: &Stats) -> String {
    format!(
        "| `{name}` | {} | {} | {} | {} | {} | {:.0} | {:.1} ms (#{}) |",
        s.inputs,
        s.decoded(),
        s.accepted,
        s.refused,
        s.panics,
        s.per_second(),
        s.slowest.0.as_secs_f64() * 1e3,
        s.slowest.1
    )
}
