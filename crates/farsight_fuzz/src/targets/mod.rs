//! The targets: one per node and subscribed topic, `node:topic`, plus the bag reader's.
//!
//! A node target replays the recording through the node's core the way its shell dispatches messages,
//! with every message of one topic replaced by an input: the other topics arrive unchanged, in stamp order,
//! so a mutated message meets a core in the state a live graph leaves it in. Each input is decoded as the
//! topic's type (`farsight_msgs::from_cdr`, as the subscription does) and handed to the very core method the
//! shell calls, at the ROS time of the message it replaces. What the shell does on its timers (a control
//! step, a published map) runs every [`STEP_EVERY`] inputs, so kept inputs reach it too.

pub mod affordance;
pub mod bag;
pub mod frontier;
pub mod mppi;
pub mod oracle;
pub mod radio;
pub mod salon;
pub mod viking;

use std::sync::Arc;

use crate::harness::{Outcome, Target};
use crate::recording::Recording;
use crate::topics::{Msg, Topic};

/// Inputs between two timer steps.
pub const STEP_EVERY: u64 = 256;

/// A node's core behind its shell's dispatch.
pub trait Node {
    const NAME: &'static str;

    /// One decoded message into the core, as the shell passes it, at ROS time `now_ns`: whether the core
    /// took it; `None` for a topic the node does not subscribe.
    fn feed(&mut self, msg: &Msg, now_ns: i64) -> Option<bool>;

    /// What the shell does on its timer.
    fn step(&mut self, _now_ns: i64) {}
}

/// `node:topic`.
pub fn name(node: &str, topic: Topic) -> String {
    format!("{node}:{}", topic.name())
}

/// A node's core fed the recording, one topic's messages replaced by the inputs.
pub struct NodeTarget<N> {
    name: String,
    topic: Topic,
    recording: Arc<Recording>,
    make: Box<dyn Fn() -> N>,
    node: N,
    /// The event the next input replaces.
    next: usize,
    inputs: u64,
}

impl<N: Node> NodeTarget<N> {
    pub fn new(topic: Topic, recording: &Arc<Recording>, make: impl Fn() -> N + 'static) -> Self {
        assert!(
            recording.of(topic).next().is_some(),
            "the recording has no {} message",
            topic.name()
        );
        let mut target = Self {
            name: name(N::NAME, topic),
            topic,
            recording: recording.clone(),
            node: make(),
            make: Box::new(make),
            next: 0,
            inputs: 0,
        };
        target.advance();
        target
    }

    /// Feeds the other topics' messages up to the next one of the fuzzed topic (a recording played in a
    /// loop: time jumps back at its end, as with a looped bag).
    fn advance(&mut self) {
        let events = &self.recording.events;
        while events[self.next].msg.topic() != self.topic {
            let event = &events[self.next];
            self.node.feed(&event.msg, event.stamp_ns);
            self.next = (self.next + 1) % events.len();
        }
    }
}

impl<N: Node> Target for NodeTarget<N> {
    fn name(&self) -> &str {
        &self.name
    }

    fn seed(&self) -> &[u8] {
        &self.recording.events[self.next].cdr
    }

    fn run(&mut self, input: &[u8]) -> Outcome {
        let now_ns = self.recording.events[self.next].stamp_ns;
        let outcome = match self.topic.decode(input) {
            Err(_) => Outcome::Undecodable,
            Ok(msg) => match self.node.feed(&msg, now_ns) {
                Some(true) => Outcome::Accepted,
                Some(false) => Outcome::Refused,
                None => panic!("{} does not subscribe {}", N::NAME, self.topic.name()),
            },
        };
        self.inputs += 1;
        if self.inputs.is_multiple_of(STEP_EVERY) {
            self.node.step(now_ns);
        }
        self.next = (self.next + 1) % self.recording.events.len();
        self.advance();
        outcome
    }

    fn reset(&mut self) {
        self.node = (self.make)();
        self.advance();
    }
}

/// Every target whose name `wanted` accepts, over `recording`. The perception targets need ONNX Runtime
/// (`$ORT_DYLIB_PATH`, else the checkout's `.cache/onnxruntime/`).
pub fn targets(
    recording: &Arc<Recording>,
    wanted: impl Fn(&str) -> bool,
) -> Result<Vec<Box<dyn Target>>, String> {
    let mut out: Vec<Box<dyn Target>> = Vec::new();
    let wanted_of = |node: &str, topics: &[Topic]| -> Vec<Topic> {
        topics
            .iter()
            .copied()
            .filter(|t| wanted(&name(node, *t)))
            .collect()
    };
    for topic in wanted_of(radio::Radio::NAME, &radio::TOPICS) {
        out.push(radio::target(topic, recording)?);
    }
    for topic in wanted_of(affordance::Affordance::NAME, &affordance::TOPICS) {
        out.push(affordance::target(topic, recording)?);
    }
    for topic in wanted_of(salon::Salon::NAME, &salon::TOPICS) {
        out.push(salon::target(topic, recording));
    }
    for topic in wanted_of(frontier::Frontier::NAME, &frontier::TOPICS) {
        out.push(frontier::target(topic, recording));
    }
    for topic in wanted_of(mppi::Mppi::NAME, &mppi::TOPICS) {
        out.push(mppi::target(topic, recording));
    }
    let oracle = wanted_of(oracle::Oracle::NAME, &oracle::TOPICS);
    if !oracle.is_empty() {
        let truth = oracle::truth(recording);
        for topic in oracle {
            out.push(oracle::target(topic, recording, &truth));
        }
    }
    for topic in wanted_of(viking::Viking::NAME, &viking::TOPICS) {
        out.push(viking::target(topic, recording));
    }
    for kind in bag::Kind::ALL {
        if wanted(kind.name()) {
            out.push(bag::target(kind, recording)?);
        }
    }
    Ok(out)
}

/// The process's ONNX Runtime, loaded once from `$ORT_DYLIB_PATH` or the checkout's copy; its path.
fn onnxruntime() -> Result<String, String> {
    let library = farsight_testkit::onnxruntime_library()
        .display()
        .to_string();
    farsight_vision::environment(&library)
        .map(|_| library)
        .map_err(|e| format!("{e} (`cargo xtask setup` unpacks libonnxruntime)"))
}
