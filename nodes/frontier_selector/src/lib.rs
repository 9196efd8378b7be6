//! frontier_selector's pure core (paper section IV-D): the heading scores A_k of `affordance_head` are
//! weighted by a Gaussian D_k around the goal heading, V_k = A_k · D_k, and a waypoint is put at distance H
//! along the best bin's heading, in odom. Without fresh scores, with none valid, or with
//! `use_frontiers: false` (the paper's NFE baseline) the waypoint lies along the goal heading instead.
//! Within H of the goal the waypoint is the goal.
//!
//! The core takes messages and ROS time and returns messages; `src/main.rs` is the ROS shell and the bag
//! replay. Outputs are stamped with the odometry that produced them and rate-limited on odometry stamps, so
//! the same inputs give the same outputs, live or replayed. With `lockstep` (viking_sim's) there is one
//! output per heading-scores message instead, stamped with it.

pub mod geometry;
pub mod inputs;
pub mod params;
pub mod values;

use farsight_msgs::HeadingScores;
use farsight_msgs::diagnostic_msgs::msg::{DiagnosticStatus, KeyValue};
use farsight_msgs::geometry_msgs::msg::{Point, Pose, PoseStamped};
use farsight_msgs::nav_msgs::msg::Odometry;
use farsight_msgs::sensor_msgs::msg::NavSatFix;
use farsight_msgs::std_msgs::msg::Header;
use farsight_msgs::time_of_ns;
use farsight_vehicle::geodesy::{EnuFrame, Geodetic};

pub use geometry::{Pose2, wrap};
pub use inputs::{Goal, InputError, Scores};
pub use params::{EnuOrigin, MapToOdom, SelectorParams};
pub use values::Layout;

/// Why the waypoint follows the goal heading rather than a frontier.
#[derive(Debug, Clone, PartialEq)]
pub enum Fallback {
    /// `use_frontiers: false`, the NFE baseline.
    Disabled,
    /// No heading scores arrived yet.
    NoScores,
    /// The newest scores are `age_s` old against ROS time now (negative: stamped in the future).
    Stale { age_s: f64 },
    /// The scores are fresh but every bin is NaN (the camera saw nothing).
    NoValidBin,
}

/// Where the chosen heading came from.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// k*, the bin of the largest V_k.
    Frontier {
        bin: usize,
    },
    Goal(Fallback),
}

/// What one output was decided from, for diagnostics and tests.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    pub source: Source,
    /// The waypoint's heading in base_link [rad]: θ_k*, or the goal heading.
    pub heading: f64,
    /// θ_goal: the goal's heading in base_link, in (−π, π] [rad].
    pub goal_heading: f64,
    pub goal_distance_m: f64,
    /// The goal is within H: the waypoint is the goal itself, along the goal heading.
    pub at_goal: bool,
}

impl Decision {
    /// One `/diagnostics` status: OK when steering by frontiers (or by choice, NFE), WARN on a fallback.
    pub fn diagnostic(&self, node: &str) -> DiagnosticStatus {
        let (level, message) = match &self.source {
            Source::Frontier { bin } => (0, format!("frontier bin {bin}")),
            Source::Goal(Fallback::Disabled) => {
                (0, "goal heading (use_frontiers false: NFE)".into())
            }
            Source::Goal(Fallback::NoScores) => (1, "goal heading: no heading scores yet".into()),
            Source::Goal(Fallback::Stale { age_s }) => (
                1,
                format!("goal heading: heading scores stale ({age_s:.2} s old)"),
            ),
            Source::Goal(Fallback::NoValidBin) => {
                (1, "goal heading: no valid heading bin (all NaN)".into())
            }
        };
        let kv = |key: &str, value: String| KeyValue {
            key: key.into(),
            value,
        };
        DiagnosticStatus {
            level,
            name: format!("{node}: heading"),
            message,
            hardware_id: node.into(),
            values: vec![
                kv("heading_rad", format!("{:.4}", self.heading)),
                kv("goal_heading_rad", format!("{:.4}", self.goal_heading)),
                kv("goal_distance_m", format!("{:.2}", self.goal_distance_m)),
                kv("at_goal", self.at_goal.to_string()),
            ],
        }
    }
}

/// What one odometry message gives: V_k (base_link) and the waypoint (odom), both with its stamp.
#[derive(Debug, Clone, PartialEq)]
pub struct Outputs {
    pub values: HeadingScores,
    pub waypoint: PoseStamped,
    pub decision: Decision,
}

pub struct FrontierSelector {
    params: SelectorParams,
    enu: EnuFrame,
    scores: Option<Scores>,
    goal: Option<Goal>,
    /// Stamp of the last output and the earliest stamp of the next [ns].
    schedule: Option<(i64, i64)>,
    /// Lockstep: the newest odometry, and the stamp of the newest scores answered.
    vehicle: Option<inputs::Vehicle>,
    answered_ns: i64,
}

fn enu_frame(o: &EnuOrigin) -> EnuFrame {
    EnuFrame::new(Geodetic {
        latitude_deg: o.latitude_deg,
        longitude_deg: o.longitude_deg,
        altitude_m: o.altitude_m,
    })
}

impl FrontierSelector {
    pub fn new(params: &SelectorParams) -> Self {
        Self {
            params: params.clone(),
            enu: enu_frame(&params.enu_origin),
            scores: None,
            goal: None,
            schedule: None,
            vehicle: None,
            answered_ns: i64::MIN,
        }
    }

    /// New parameters (`ros2 param set`); the goal and the newest scores are kept.
    pub fn set_params(&mut self, params: &SelectorParams) {
        self.enu = enu_frame(&params.enu_origin);
        self.params = params.clone();
    }

    pub fn has_goal(&self) -> bool {
        self.goal.is_some()
    }

    /// Keeps the newest valid heading scores A_k.
    pub fn on_scores(&mut self, msg: &HeadingScores) -> Result<(), InputError> {
        self.scores = Some(inputs::scores(msg, &self.params.base_frame)?);
        Ok(())
    }

    /// A goal pose in map or odom replaces any earlier goal.
    pub fn on_goal_pose(&mut self, msg: &PoseStamped) -> Result<(), InputError> {
        let p = &self.params;
        self.goal = Some(inputs::goal_pose(msg, &p.odom_frame, &p.map_frame)?);
        Ok(())
    }

    /// A GPS goal replaces any earlier goal.
    pub fn on_goal_fix(&mut self, msg: &NavSatFix) -> Result<(), InputError> {
        self.goal = Some(inputs::goal_fix(msg)?);
        Ok(())
    }

    /// The goal in odom [m]: map goals through `map_to_odom`, GPS goals through ENU about `enu_origin`
    /// (ENU is the map frame).
    pub fn goal_in_odom(&self) -> Option<[f64; 3]> {
        let in_map = match self.goal? {
            Goal::Odom(p) => return Some(p),
            Goal::Map(p) => p,
            Goal::Fix {
                latitude_deg,
                longitude_deg,
                altitude_m,
            } => self.enu.geodetic_to_enu(Geodetic {
                latitude_deg,
                longitude_deg,
                altitude_m: if altitude_m.is_nan() {
                    self.params.enu_origin.altitude_m
                } else {
                    altitude_m
                },
            }),
        };
        let m = self.params.map_to_odom;
        let odom_in_map = Pose2 {
            x: m.x,
            y: m.y,
            yaw: m.yaw,
        };
        let [x, y] = odom_in_map.to_local([in_map[0], in_map[1]]);
        Some([x, y, in_map[2]])
    }

    /// One odometry message at ROS time `now_ns`: V_k and the waypoint, unless there is no goal yet or the
    /// previous output is less than 1/rate_hz older (on odometry stamps). In lockstep it is only kept.
    pub fn on_odometry(
        &mut self,
        msg: &Odometry,
        now_ns: i64,
    ) -> Result<Option<Outputs>, InputError> {
        let p = &self.params;
        let vehicle = inputs::odometry(msg, &p.odom_frame, &p.base_frame)?;
        if p.lockstep {
            self.vehicle = Some(vehicle);
            return Ok(None);
        }
        if self.goal_in_odom().is_none() || !self.due(vehicle.stamp_ns) {
            return Ok(None);
        }
        Ok(self.decide(&vehicle, vehicle.stamp_ns, now_ns))
    }

    /// Lockstep: the output for the newest heading scores, once, stamped with them (a frame re-sent with
    /// the same stamp is not answered twice); `None` without a goal, odometry, scores or outside lockstep.
    pub fn lockstep_output(&mut self) -> Option<Outputs> {
        let stamp = self.scores.as_ref()?.stamp_ns;
        let vehicle = self.vehicle.filter(|_| self.params.lockstep)?;
        if stamp <= self.answered_ns || self.goal_in_odom().is_none() {
            return None;
        }
        self.answered_ns = stamp;
        self.decide(&vehicle, stamp, stamp)
    }

    /// V_k and the waypoint for the vehicle at `vehicle`, stamped `stamp_ns`, with scores judged fresh
    /// against `now_ns`; `None` without a goal.
    fn decide(&self, vehicle: &inputs::Vehicle, stamp_ns: i64, now_ns: i64) -> Option<Outputs> {
        let goal = self.goal_in_odom()?;
        let p = &self.params;
        let local = vehicle.pose.to_local([goal[0], goal[1]]);
        let goal_heading = wrap(local[1].atan2(local[0]));
        let goal_distance_m = local[0].hypot(local[1]);
        let sigma = p.goal_sigma_rad;

        let fresh = match &self.scores {
            _ if !p.use_frontiers => Err(Fallback::Disabled),
            None => Err(Fallback::NoScores),
            Some(s) => {
                let age_s = (now_ns - s.stamp_ns) as f64 * 1e-9;
                if age_s.abs() > p.scores_timeout_s {
                    Err(Fallback::Stale { age_s })
                } else {
                    Ok(s)
                }
            }
        };
        let (layout, values, source) = match fresh {
            Ok(s) => {
                let (values, best) =
                    values::frontier_values(&s.layout, &s.values, goal_heading, sigma);
                let source = match best {
                    Some(bin) => Source::Frontier { bin },
                    None => Source::Goal(Fallback::NoValidBin),
                };
                (s.layout, values, source)
            }
            Err(why) => {
                let layout = Layout::full_circle(p.fallback_bins as usize);
                let values = values::goal_only(&layout, goal_heading, sigma);
                (layout, values, Source::Goal(why))
            }
        };
        let at_goal = goal_distance_m < p.horizon_m;
        let heading = match source {
            Source::Frontier { bin } if !at_goal => layout.centre(bin),
            _ => goal_heading,
        };
        let position = if at_goal {
            goal
        } else {
            let [x, y] = vehicle.pose.ahead(heading, p.horizon_m);
            [x, y, vehicle.z]
        };
        let stamp = time_of_ns(stamp_ns);
        let values = HeadingScores {
            header: Header {
                stamp: stamp.clone(),
                frame_id: p.base_frame.clone(),
            },
            angle_min: layout.angle_min,
            angle_increment: layout.angle_increment,
            scores: values,
        };
        let waypoint = PoseStamped {
            header: Header {
                stamp,
                frame_id: p.odom_frame.clone(),
            },
            pose: Pose {
                position: Point {
                    x: position[0],
                    y: position[1],
                    z: position[2],
                },
                orientation: geometry::quaternion_from_yaw(wrap(vehicle.pose.yaw + heading)),
            },
        };
        Some(Outputs {
            values,
            waypoint,
            decision: Decision {
                source,
                heading,
                goal_heading,
                goal_distance_m,
                at_goal,
            },
        })
    }

    /// Whether an output is due at odometry stamp `t`. The schedule keeps its phase (50 Hz odometry with
    /// jitter still gives 10 Hz on average) and restarts when time jumps back (a simulator reset, a looped
    /// bag) or when a gap leaves it behind.
    fn due(&mut self, t: i64) -> bool {
        let period = (1e9 / self.params.rate_hz).round() as i64;
        let next = match self.schedule {
            Some((last, next)) if t >= last && t < next => return false,
            Some((last, next)) if t >= last && t < next + period => next + period,
            _ => t + period,
        };
        self.schedule = Some((t, next));
        true
    }
}
