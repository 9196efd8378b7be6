//! salon_costmap: the shell's `take` (FeatureMap, PointCloud2, Imu, Odometry into the core) and, on its
//! timer, `update` and the published CostMap with its occupancy mirror.

use std::sync::Arc;

use salon_costmap::{SalonCostmap, SalonParams, occupancy};

use super::{Node, NodeTarget};
use crate::harness::Target;
use crate::recording::Recording;
use crate::topics::{Msg, Topic};

pub const TOPICS: [Topic; 4] = [Topic::Features, Topic::Points, Topic::Imu, Topic::Odometry];

/// The defaults with a 40×40 map, the k-means fit after 64 features and a 40-sample GP, so that the centres
/// and the GP exist within the recording and a million inputs take minutes; the code paths are the same.
pub fn params() -> SalonParams {
    SalonParams {
        map_cells: 40,
        kmeans_samples: 64,
        buffer_size: 40,
        predict_budget: 200,
        ..SalonParams::default()
    }
}

pub struct Salon(SalonCostmap);

impl Node for Salon {
    const NAME: &'static str = "salon_costmap";

    fn feed(&mut self, msg: &Msg, _now_ns: i64) -> Option<bool> {
        let core = &mut self.0;
        Some(match msg {
            Msg::Features(m) => core.on_features(m).is_ok(),
            Msg::Points(m) => core.on_points(m).is_ok(),
            Msg::Imu(m) => core.on_imu(m).is_ok(),
            Msg::Odometry(m) => core.on_odometry(m).is_ok(),
            _ => return None,
        })
    }

    /// The shell's publish: nothing before the first pose.
    fn step(&mut self, now_ns: i64) {
        if self.0.latest_odom_ns().is_some() {
            self.0.update(now_ns);
            occupancy(&self.0.costmap());
        }
    }
}

pub fn target(topic: Topic, recording: &Arc<Recording>) -> Box<dyn Target> {
    Box::new(NodeTarget::new(topic, recording, || {
        Salon(SalonCostmap::new(params()))
    }))
}
