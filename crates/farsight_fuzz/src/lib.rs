//! Fuzzing every node's input handling and the bag reader (issue 13).
//!
//! Each target takes inputs made from valid messages ([`recording`]: a short simulated drive through the
//! nodes' own cores) by seeded mutations ([`mutate`]), decodes them as DDS does (`farsight_msgs::from_cdr`)
//! and hands them to the node core's own handler ([`targets`]); [`harness`] runs each under `catch_unwind`,
//! saves a panicking input with what replays it, and counts the rest. [`guard`] makes an unbounded
//! allocation a finding too. `cargo xtask fuzz` runs the bench (`src/main.rs`); `tests/short_run.rs` is
//! CI's short run.

pub mod guard;
pub mod harness;
pub mod mutate;
pub mod recording;
pub mod targets;
pub mod tiny_vfm;
pub mod topics;

pub use harness::{Finding, Outcome, Stats, Target};
pub use recording::Recording;
