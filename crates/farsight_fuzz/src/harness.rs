//! Runs a target's inputs, each under `catch_unwind`: a panic is a finding (the input saved, with target,
//! seed and index to replay it), a refusal is counted.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::guard::{self, Running};
use crate::mutate::{Layout, Mutator};

/// What the handler made of one input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Not a message of the topic's type (the subscription drops it before the core sees it).
    Undecodable,
    /// Decoded, and the core took it.
    Accepted,
    /// Decoded, and the core refused it with an error.
    Refused,
}

/// One fuzz target: a core behind one topic, or the bag reader.
pub trait Target {
    fn name(&self) -> &str;
    fn layout(&self) -> Layout {
        Layout::Cdr
    }
    /// The largest single allocation an input may ask for.
    fn allocation_limit(&self) -> usize {
        guard::ALLOCATION_LIMIT
    }
    /// The valid input the next one replaces (mutated).
    fn seed(&self) -> &[u8];
    /// Runs one input, then moves on to the next seed.
    fn run(&mut self, input: &[u8]) -> Outcome;
    /// Starts over with a fresh core: after a panic it may be half-updated.
    fn reset(&mut self);
}

/// Counts of one target's run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Stats {
    pub inputs: u64,
    pub accepted: u64,
    pub refused: u64,
    pub panics: u64,
    pub elapsed: Duration,
    /// The slowest input and its index: a hang shows here long before it ends.
    pub slowest: (Duration, u64),
}

impl Stats {
    /// Inputs that decoded as the topic's type and reached the handler.
    pub fn decoded(&self) -> u64 {
        self.accepted + self.refused
    }

    pub fn per_second(&self) -> f64 {
        self.inputs as f64 / self.elapsed.as_secs_f64().max(1e-9)
    }
}

/// A panic: what to replay and where the input is.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    pub target: String,
    pub seed: u64,
    pub index: u64,
    pub message: String,
    pub file: PathBuf,
}

impl std::fmt::Display for Finding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} input {} (seed {}, replay with --target {} --seed {} --inputs {}): {}; input saved to {}",
            self.target,
            self.index,
            self.seed,
            self.target,
            self.seed,
            self.index + 1,
            self.message,
            self.file.display()
        )
    }
}

/// Writes the input to `<findings>/<target>-seed<seed>-input<index>.bin`.
pub fn save(running: &Running<'_>) -> PathBuf {
    let name: String = running
        .target
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    let file = running.findings.join(format!(
        "{name}-seed{}-input{}.bin",
        running.seed, running.index
    ));
    if let Err(e) = std::fs::create_dir_all(running.findings)
        .and_then(|()| std::fs::write(&file, running.input))
    {
        eprintln!("farsight_fuzz: cannot save {}: {e}", file.display());
    }
    file
}

/// Runs `inputs` inputs of `target` from `seed`; `progress` hears how many ran, every 1024.
pub fn run(
    target: &mut dyn Target,
    seed: u64,
    inputs: u64,
    findings: &Path,
    progress: &mut dyn FnMut(u64),
) -> (Stats, Vec<Finding>) {
    let mut mutator = Mutator::new(seed, target.name(), target.layout());
    let name = target.name().to_owned();
    let mut stats = Stats::default();
    let mut found = Vec::new();
    let started = Instant::now();
    for index in 0..inputs {
        let input = mutator.input(target.seed());
        let running = Running {
            target: &name,
            seed,
            index,
            input: &input,
            findings,
            limit: target.allocation_limit(),
        };
        let began = Instant::now();
        let outcome = guard::with_input(&running, || {
            catch_unwind(AssertUnwindSafe(|| target.run(&input)))
        });
        let took = began.elapsed();
        if took > stats.slowest.0 {
            stats.slowest = (took, index);
        }
        stats.inputs += 1;
        match outcome {
            Ok(Outcome::Undecodable) => {}
            Ok(Outcome::Accepted) => stats.accepted += 1,
            Ok(Outcome::Refused) => stats.refused += 1,
            Err(_) => {
                stats.panics += 1;
                found.push(Finding {
                    target: name.clone(),
                    seed,
                    index,
                    message: guard::take_panic().unwrap_or_else(|| "a panic".into()),
                    file: save(&running),
                });
                target.reset();
            }
        }
        if (index + 1) % 1024 == 0 {
            progress(1024);
        }
    }
    progress(inputs % 1024);
    stats.elapsed = started.elapsed();
    (stats, found)
}
