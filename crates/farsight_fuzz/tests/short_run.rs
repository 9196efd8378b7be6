//! CI's short run of the fuzz targets (the bench run is `cargo xtask fuzz`, 10⁶ inputs each): every target
//! a few thousand inputs from a fixed seed. No input may panic or allocate without bound, and each target's
//! inputs must really reach its handler: one whose inputs never decode, or are never taken, tests nothing.

use std::sync::Arc;

use farsight_fuzz::guard::CappedAlloc;
use farsight_fuzz::targets::{mppi, oracle, radio, salon, viking};
use farsight_fuzz::{Recording, harness, targets};
use farsight_node::NodeParams;

#[global_allocator]
static ALLOCATOR: CappedAlloc = CappedAlloc;

const SEED: u64 = 1;

/// Inputs per target: 2000, and 1000 for the targets that decode images or bags, whose dependencies (png,
/// jpeg, resizing, zstd, YAML) are unoptimised in debug builds and take milliseconds an input.
fn inputs(target: &str) -> u64 {
    if target.starts_with("radio_features") || target.starts_with("farsight_bag") {
        1000
    } else {
        2000
    }
}

#[test]
fn no_target_panics_and_every_handler_is_reached() {
    let recording = Arc::new(Recording::drive());
    let targets = targets::targets(&recording, |_| true).expect("every target can be built");
    let findings = tempfile::tempdir().unwrap();
    let mut problems = Vec::new();
    let mut names = Vec::new();
    for mut target in targets {
        let name = target.name().to_owned();
        let n = inputs(&name);
        let (stats, found) = harness::run(target.as_mut(), SEED, n, findings.path(), &mut |_| {});
        eprintln!(
            "{name}: {} of {n} decoded, {} accepted, {} refused, {} panics, {:.1} s",
            stats.decoded(),
            stats.accepted,
            stats.refused,
            stats.panics,
            stats.elapsed.as_secs_f64()
        );
        problems.extend(found.iter().map(ToString::to_string));
        if stats.decoded() < n / 16 {
            problems.push(format!(
                "{name}: only {} of {n} inputs decoded",
                stats.decoded()
            ));
        }
        if stats.accepted < n / 50 {
            problems.push(format!(
                "{name}: only {} of {n} inputs taken",
                stats.accepted
            ));
        }
        names.push(name);
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    // A target per node and subscribed topic, and the bag reader's two.
    assert_eq!(names.len(), 21, "{names:?}");
}

/// The fuzzed cores run with smaller maps, buffers and models than their defaults: still parameters the
/// nodes accept.
#[test]
fn the_fuzzed_cores_parameters_are_valid() {
    salon::params().validate().unwrap();
    mppi::params().validate().unwrap();
    oracle::params().validate().unwrap();
    viking::params().validate().unwrap();
    radio::params("model.onnx".into()).validate().unwrap();
}
