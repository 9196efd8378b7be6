//! farsight's launcher for `launch_specs/*.launch.yaml`, files in the ros2 launch YAML format so that
//! `ros2 launch` can load the same files on a machine with ROS installed.
//!
//! Two steps, so that a bad file never starts half a system:
//! 1. [`load`] parses the file and checks everything that can be checked without running anything (keys,
//!    types, substitutions, launch arguments, parameter files, executables, duplicate node names) and returns
//!    a [`LaunchPlan`], or one [`LaunchError`] that names the file, line and column.
//! 2. [`run`] starts one process per node, each in its own process group, forwards its output with a
//!    `[name] ` prefix, respawns it with back-off, and on SIGINT/SIGTERM stops every node (SIGINT, then
//!    SIGTERM, then SIGKILL) and reaps them all. As in ros2 launch, a node that dies without `respawn` is
//!    logged and the others keep running, unless it has `on_exit: shutdown`; the launch ends when no node is
//!    left, on a signal, or when an `on_exit: shutdown` node ends.
//!    Respawn waits `respawn_delay`, doubling (up to 30 s) while the node keeps dying within 30 s of its start.
//!
//! Supported: `arg` (`name`, `default`, `description`; an arg without default must be given as `name:=value`),
//! `node` (`pkg`, `exec`, `name`, `namespace`, `param` with `from` or `name`/`value`, `remap`, `respawn`,
//! `respawn_delay`, `on_exit` (`shutdown` only), `output`), and the substitutions `$(var n)`, `$(env N)`, `$(env N default)`,
//! `$(find-pkg-share pkg)`. `include`, `group`, `let` and other entities are rejected. farsight requires
//! `pkg` and `name` on every node, which ros2 launch accepts too: `name` is the log prefix and the identity
//! for respawn and duplicate checks.

mod backoff;
mod error;
mod plan;
mod schema;
mod subst;
mod supervise;

pub use error::{LaunchError, Position};
pub use plan::{LaunchArg, LaunchPlan, LoadOptions, NodeSpec, load};
pub use supervise::{Outcome, RunOptions, run, run_until};
