//! frontier_selector: heading scores, odometry (at ROS time now) and both goals into the core, as the
//! shell's select loop passes them, with what the shell does next (the lockstep output after scores, the
//! goal in odom after a goal, the decision's diagnostic after an output).

use std::sync::Arc;

use frontier_selector::{FrontierSelector, SelectorParams};

use super::{Node, NodeTarget};
use crate::harness::Target;
use crate::recording::Recording;
use crate::topics::{Msg, Topic};

pub const TOPICS: [Topic; 4] = [
    Topic::Scores,
    Topic::Odometry,
    Topic::GoalPose,
    Topic::GoalFix,
];

pub struct Frontier(FrontierSelector);

impl Node for Frontier {
    const NAME: &'static str = "frontier_selector";

    fn feed(&mut self, msg: &Msg, now_ns: i64) -> Option<bool> {
        let core = &mut self.0;
        Some(match msg {
            Msg::Scores(m) => {
                let taken = core.on_scores(m).is_ok();
                core.lockstep_output();
                taken
            }
            Msg::Odometry(m) => match core.on_odometry(m, now_ns) {
                Ok(out) => {
                    if let Some(out) = out {
                        out.decision.diagnostic(Self::NAME);
                    }
                    true
                }
                Err(_) => false,
            },
            // The shell logs a new goal in odom (a GPS goal through ENU).
            Msg::GoalPose(m) => {
                let taken = core.on_goal_pose(m).is_ok();
                core.goal_in_odom();
                taken
            }
            Msg::GoalFix(m) => {
                let taken = core.on_goal_fix(m).is_ok();
                core.goal_in_odom();
                taken
            }
            _ => return None,
        })
    }
}

pub fn target(topic: Topic, recording: &Arc<Recording>) -> Box<dyn Target> {
    Box::new(NodeTarget::new(topic, recording, || {
        Frontier(FrontierSelector::new(&SelectorParams::default()))
    }))
}
