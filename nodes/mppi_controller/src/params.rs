//! mppi_controller's parameters (`params/mppi_controller.yaml`).

use farsight_node::{Invalid, NodeParams, ensure};
use serde::{Deserialize, Serialize};

/// The kinematic bicycle the rollouts drive; the defaults are the Viking's (`farsight_vehicle`'s
/// `VehicleParams`), except that the controller never plans in reverse.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VehicleModel {
    /// Rear axle (base_link) to front axle [m].
    pub wheelbase_m: f64,
    /// Front wheel angle limit, either side [rad].
    pub max_steering_rad: f64,
    /// Steering actuator rate limit [rad/s].
    pub max_steering_rate_rad_s: f64,
    /// First-order lag of the steering behind its rate-limited setpoint [s].
    pub steering_time_constant_s: f64,
    /// Forward speed limit [m/s].
    pub max_speed_m_s: f64,
    /// Reverse speed the controller may command, as a magnitude [m/s]; 0 = forward only.
    pub max_reverse_speed_m_s: f64,
    /// First-order lag of the speed behind the commanded speed [s].
    pub speed_time_constant_s: f64,
    /// Most speed gained per second [m/s²].
    pub max_acceleration_m_s2: f64,
    /// Most speed lost per second [m/s²].
    pub max_braking_m_s2: f64,
}

impl Default for VehicleModel {
    fn default() -> Self {
        Self {
            wheelbase_m: 3.0,
            max_steering_rad: 0.52,
            max_steering_rate_rad_s: 0.45,
            steering_time_constant_s: 0.1,
            max_speed_m_s: 6.0,
            max_reverse_speed_m_s: 0.0,
            speed_time_constant_s: 0.5,
            max_acceleration_m_s2: 3.0,
            max_braking_m_s2: 5.0,
        }
    }
}

/// Traversal of the cost map, sampled at points along the body's centre line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CostmapCriticParams {
    /// Cost per metre driven over cost 1 ground (scaled by the cell cost in [0,1]).
    pub weight: f64,
    /// Cell cost assumed for unknown (NaN) cells, in [0,1].
    pub unknown_cost: f64,
    /// Cell cost assumed outside the map, in [0,1].
    pub off_map_cost: f64,
    /// Cells at or above this cost are lethal.
    pub lethal_threshold: f64,
    /// Added for every step with a body point on a lethal cell; must dominate every other cost.
    pub lethal_cost: f64,
    /// Forward offsets from base_link along the body where the cost is looked up [m].
    pub body_points_m: Vec<f64>,
    /// The cost is also looked up this far to either side of each body point: half the vehicle's width, so
    /// that a trunk beside the centre line is lethal as the protocol's footprint says [m]; 0 = centre line.
    pub half_width_m: f64,
}

impl Default for CostmapCriticParams {
    fn default() -> Self {
        Self {
            weight: 2.0,
            unknown_cost: 0.5,
            off_map_cost: 0.8,
            lethal_threshold: 1.0,
            lethal_cost: 1.0e6,
            body_points_m: vec![0.0, 1.5, 3.0],
            half_width_m: 0.75,
        }
    }
}

/// Mean distance of the trajectory to the waypoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GoalCriticParams {
    /// Cost per metre of mean distance.
    pub weight: f64,
}

impl Default for GoalCriticParams {
    fn default() -> Self {
        Self { weight: 1.0 }
    }
}

/// Terminal heading along the waypoint's orientation, once the trajectory ends near the waypoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GoalAngleCriticParams {
    /// Cost of a terminal heading opposite to the waypoint's (it grows as 1 - cos of the difference).
    pub weight: f64,
    /// Only trajectories that end within this distance of the waypoint are scored [m].
    pub activation_distance_m: f64,
}

impl Default for GoalAngleCriticParams {
    fn default() -> Self {
        Self {
            weight: 4.0,
            activation_distance_m: 5.0,
        }
    }
}

/// Step-to-step change of the commands (the first step against the command last sent).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SmoothnessCriticParams {
    /// Cost per (m/s)² of speed command change.
    pub speed_weight: f64,
    /// Cost per rad² of steering command change.
    pub steering_weight: f64,
}

impl Default for SmoothnessCriticParams {
    fn default() -> Self {
        Self {
            speed_weight: 0.05,
            steering_weight: 0.5,
        }
    }
}

/// Mean squared difference to a target speed that ramps down to 0 at the waypoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpeedCriticParams {
    /// Cost per (m/s)² of mean squared speed error.
    pub weight: f64,
    pub target_speed_m_s: f64,
    /// The target falls linearly to 0 over the last this many metres to the waypoint [m].
    pub slow_down_distance_m: f64,
}

impl Default for SpeedCriticParams {
    fn default() -> Self {
        Self {
            weight: 0.5,
            target_speed_m_s: 4.0,
            slow_down_distance_m: 8.0,
        }
    }
}

/// Backing up when every trajectory tried crosses lethal ground (as Nav2's back-up behaviour): straight back
/// over ground the cost map does not call lethal, then MPPI plans again from there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecoveryParams {
    /// How long (ROS time) no safe trajectory is found before backing up; 0: never back up [s].
    pub after_s: f64,
    /// How far to back up [m].
    pub distance_m: f64,
    pub speed_m_s: f64,
    /// The way back is read this far beyond `distance_m` behind base_link (the rear axle), for the rear
    /// overhang [m].
    pub rear_clearance_m: f64,
    /// Half the vehicle's width: the way back is read on the centre line and this far to either side [m].
    pub half_width_m: f64,
    /// Backing up also when, while driving, the vehicle has moved less than `stall_distance_m` in this
    /// long (ROS time): the best plan is to stand still (every way on is lethal but waiting), or the wheels
    /// spin — Nav2's progress checker; 0: never [s].
    pub stall_s: f64,
    pub stall_distance_m: f64,
}

impl Default for RecoveryParams {
    fn default() -> Self {
        Self {
            after_s: 1.0,
            distance_m: 3.0,
            speed_m_s: 1.0,
            rear_clearance_m: 1.0,
            half_width_m: 0.75,
            stall_s: 10.0,
            stall_distance_m: 0.5,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MppiParams {
    /// Commands per second on /viking/cmd (wall clock) [Hz].
    pub control_hz: f64,
    /// K sampled control sequences per iteration.
    pub samples: i64,
    /// T steps per sequence.
    pub steps: i64,
    /// Step length of the rollouts [s].
    pub dt_s: f64,
    /// MPPI iterations per command.
    pub iterations: i64,
    /// λ of the softmax over trajectory costs.
    pub temperature: f64,
    /// Standard deviation of the Gaussian noise on the speed command [m/s].
    pub speed_std_m_s: f64,
    /// Standard deviation of the Gaussian noise on the steering command [rad].
    pub steering_std_rad: f64,
    /// Step-to-step correlation a of the noise (AR(1)), in [0, 1): smooth candidate sequences that the
    /// rate-limited steering can follow.
    pub noise_correlation: f64,
    /// Seed of the ChaCha8 noise streams: the same seed and inputs give the same commands.
    pub seed: i64,
    /// Threads for rollouts and costs; 1 runs them on the calling thread.
    pub threads: i64,
    /// Frame of the odometry, the cost map and the waypoint.
    pub odom_frame: String,
    /// Frame of the commands.
    pub base_frame: String,
    /// Closer than this to the waypoint the controller stops [m].
    pub goal_tolerance_m: f64,
    /// Stop when the newest odometry is older than this (its stamp against ROS time) [s].
    pub odom_timeout_s: f64,
    /// Stop when the newest cost map is older than this [s].
    pub costmap_timeout_s: f64,
    /// Stop when the newest waypoint is older than this [s].
    pub waypoint_timeout_s: f64,
    /// Stop when the cost map's evidence (its `info.map_load_time`) is older than this: a map that is still
    /// published but no longer updated, as salon_costmap's is when the LiDAR or radio_features died [s].
    pub costmap_evidence_timeout_s: f64,
    /// Stop when any input was last received longer ago than this on the wall clock (a dead /clock freezes
    /// ROS time, so stamps alone cannot tell) [s].
    pub receive_timeout_s: f64,
    /// viking_sim's lockstep: instead of on the `control_hz` timer, one command per camera frame — when a
    /// waypoint or cost map with a new stamp arrives and all three inputs have caught up with that stamp
    /// (or `lockstep_wait_s` has passed on the wall clock), stamped with it — so that the command the world
    /// waits for is computed from that frame's inputs, whatever the machine's speed.
    pub lockstep: bool,
    /// In lockstep, how long (wall clock) a new stamp waits for the other inputs before the command is
    /// computed from what there is (a dead input then gives a stop, as on the timer). Generous: a node's
    /// first inference (ONNX session warm-up) may take this long, and only a broken graph waits [s].
    pub lockstep_wait_s: f64,
    pub vehicle: VehicleModel,
    pub costmap_critic: CostmapCriticParams,
    pub goal_critic: GoalCriticParams,
    pub goal_angle_critic: GoalAngleCriticParams,
    pub smoothness_critic: SmoothnessCriticParams,
    pub speed_critic: SpeedCriticParams,
    pub recovery: RecoveryParams,
}

impl Default for MppiParams {
    fn default() -> Self {
        Self {
            control_hz: 20.0,
            samples: 2048,
            steps: 50,
            dt_s: 0.1,
            iterations: 1,
            temperature: 1.0,
            speed_std_m_s: 1.0,
            steering_std_rad: 0.3,
            noise_correlation: 0.9,
            seed: 0,
            threads: 1,
            odom_frame: "odom".into(),
            base_frame: "base_link".into(),
            goal_tolerance_m: 1.0,
            odom_timeout_s: 0.3,
            costmap_timeout_s: 0.5,
            waypoint_timeout_s: 1.0,
            costmap_evidence_timeout_s: 1.0,
            receive_timeout_s: 2.0,
            lockstep: false,
            lockstep_wait_s: 2.0,
            vehicle: VehicleModel::default(),
            costmap_critic: CostmapCriticParams::default(),
            goal_critic: GoalCriticParams::default(),
            goal_angle_critic: GoalAngleCriticParams::default(),
            smoothness_critic: SmoothnessCriticParams::default(),
            speed_critic: SpeedCriticParams::default(),
            recovery: RecoveryParams::default(),
        }
    }
}

fn positive(value: f64, key: &str) -> Result<(), Invalid> {
    ensure(value.is_finite() && value > 0.0, key, "a finite number > 0")
}

fn non_negative(value: f64, key: &str) -> Result<(), Invalid> {
    ensure(
        value.is_finite() && value >= 0.0,
        key,
        "a finite number >= 0",
    )
}

fn unit(value: f64, key: &str) -> Result<(), Invalid> {
    ensure((0.0..=1.0).contains(&value), key, "a cost in [0, 1]")
}

impl NodeParams for MppiParams {
    fn validate(&self) -> Result<(), Invalid> {
        ensure(
            self.control_hz.is_finite() && (1.0..=200.0).contains(&self.control_hz),
            "control_hz",
            "1..=200 Hz",
        )?;
        ensure((1..=65536).contains(&self.samples), "samples", "1..=65536")?;
        ensure((1..=1000).contains(&self.steps), "steps", "1..=1000")?;
        // The rollout's arc uses short series of sin/cos: exact in f32 for turns up to ~0.3 rad per step.
        ensure(
            self.dt_s.is_finite() && self.dt_s > 0.0 && self.dt_s <= 0.5,
            "dt_s",
            "(0, 0.5] s",
        )?;
        ensure(
            (1..=100).contains(&self.iterations),
            "iterations",
            "1..=100",
        )?;
        positive(self.temperature, "temperature")?;
        non_negative(self.speed_std_m_s, "speed_std_m_s")?;
        non_negative(self.steering_std_rad, "steering_std_rad")?;
        ensure(
            (0.0..1.0).contains(&self.noise_correlation),
            "noise_correlation",
            "[0, 1)",
        )?;
        ensure(self.seed >= 0, "seed", "an integer >= 0")?;
        ensure((1..=64).contains(&self.threads), "threads", "1..=64")?;
        ensure(!self.odom_frame.is_empty(), "odom_frame", "a frame id")?;
        ensure(!self.base_frame.is_empty(), "base_frame", "a frame id")?;
        non_negative(self.goal_tolerance_m, "goal_tolerance_m")?;
        positive(self.odom_timeout_s, "odom_timeout_s")?;
        positive(self.costmap_timeout_s, "costmap_timeout_s")?;
        positive(self.waypoint_timeout_s, "waypoint_timeout_s")?;
        positive(
            self.costmap_evidence_timeout_s,
            "costmap_evidence_timeout_s",
        )?;
        positive(self.receive_timeout_s, "receive_timeout_s")?;
        positive(self.lockstep_wait_s, "lockstep_wait_s")?;

        let v = &self.vehicle;
        positive(v.wheelbase_m, "vehicle.wheelbase_m")?;
        ensure(
            v.max_steering_rad.is_finite() && v.max_steering_rad > 0.0 && v.max_steering_rad <= 1.2,
            "vehicle.max_steering_rad",
            "(0, 1.2] rad",
        )?;
        positive(v.max_steering_rate_rad_s, "vehicle.max_steering_rate_rad_s")?;
        non_negative(
            v.steering_time_constant_s,
            "vehicle.steering_time_constant_s",
        )?;
        ensure(
            v.max_speed_m_s.is_finite() && v.max_speed_m_s > 0.0 && v.max_speed_m_s <= 30.0,
            "vehicle.max_speed_m_s",
            "(0, 30] m/s",
        )?;
        ensure(
            v.max_reverse_speed_m_s.is_finite()
                && (0.0..=v.max_speed_m_s).contains(&v.max_reverse_speed_m_s),
            "vehicle.max_reverse_speed_m_s",
            "0..=vehicle.max_speed_m_s",
        )?;
        non_negative(v.speed_time_constant_s, "vehicle.speed_time_constant_s")?;
        positive(v.max_acceleration_m_s2, "vehicle.max_acceleration_m_s2")?;
        positive(v.max_braking_m_s2, "vehicle.max_braking_m_s2")?;

        let c = &self.costmap_critic;
        non_negative(c.weight, "costmap_critic.weight")?;
        unit(c.unknown_cost, "costmap_critic.unknown_cost")?;
        unit(c.off_map_cost, "costmap_critic.off_map_cost")?;
        ensure(
            c.lethal_threshold > 0.0 && c.lethal_threshold <= 1.0,
            "costmap_critic.lethal_threshold",
            "a cost in (0, 1]",
        )?;
        // Lethal must outweigh everything else, and stay finite so that the softmax has no inf - inf.
        ensure(
            c.lethal_cost.is_finite() && (1.0e3..=1.0e12).contains(&c.lethal_cost),
            "costmap_critic.lethal_cost",
            "1e3..=1e12",
        )?;
        ensure(
            !c.body_points_m.is_empty()
                && c.body_points_m.len() <= 16
                && c.body_points_m
                    .iter()
                    .all(|o| o.is_finite() && o.abs() <= 20.0),
            "costmap_critic.body_points_m",
            "1 to 16 finite offsets within ±20 m",
        )?;
        ensure(
            c.half_width_m.is_finite() && (0.0..=5.0).contains(&c.half_width_m),
            "costmap_critic.half_width_m",
            "0..=5 m",
        )?;
        non_negative(self.goal_critic.weight, "goal_critic.weight")?;
        non_negative(self.goal_angle_critic.weight, "goal_angle_critic.weight")?;
        non_negative(
            self.goal_angle_critic.activation_distance_m,
            "goal_angle_critic.activation_distance_m",
        )?;
        let s = &self.smoothness_critic;
        non_negative(s.speed_weight, "smoothness_critic.speed_weight")?;
        non_negative(s.steering_weight, "smoothness_critic.steering_weight")?;
        let s = &self.speed_critic;
        non_negative(s.weight, "speed_critic.weight")?;
        ensure(
            s.target_speed_m_s.is_finite() && (0.0..=v.max_speed_m_s).contains(&s.target_speed_m_s),
            "speed_critic.target_speed_m_s",
            "0..=vehicle.max_speed_m_s",
        )?;
        positive(s.slow_down_distance_m, "speed_critic.slow_down_distance_m")?;
        let r = &self.recovery;
        non_negative(r.after_s, "recovery.after_s")?;
        ensure(
            r.distance_m.is_finite() && r.distance_m > 0.0 && r.distance_m <= 20.0,
            "recovery.distance_m",
            "(0, 20] m",
        )?;
        ensure(
            r.speed_m_s.is_finite() && r.speed_m_s > 0.0 && r.speed_m_s <= 3.0,
            "recovery.speed_m_s",
            "(0, 3] m/s",
        )?;
        non_negative(r.rear_clearance_m, "recovery.rear_clearance_m")?;
        non_negative(r.half_width_m, "recovery.half_width_m")?;
        non_negative(r.stall_s, "recovery.stall_s")?;
        positive(r.stall_distance_m, "recovery.stall_distance_m")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use farsight_node::ParamError;
    use farsight_node::params::{ParamTable, Source, read_param_file};
    use ros2_client::ParameterValue;

    #[test]
    fn the_shipped_parameter_file_holds_the_defaults() {
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../params/mppi_controller.yaml");
        let mut table = ParamTable::defaults::<MppiParams>();
        let given = read_param_file(&file, "/mppi_controller").unwrap();
        // Every parameter is in the file, so the file documents them all.
        assert_eq!(
            given.len() + 1,
            table.iter().count(),
            "the file should hold every parameter (use_sim_time aside)"
        );
        for (key, value) in given {
            table
                .set("/mppi_controller", &key, value, Source::File(file.clone()))
                .unwrap();
        }
        assert_eq!(table.build::<MppiParams>().unwrap(), MppiParams::default());
    }

    /// A bad value through the parameter table gives one error that names the key and what is allowed.
    fn refused(key: &str, value: ParameterValue) -> ParamError {
        let mut table = ParamTable::defaults::<MppiParams>();
        table
            .set("/mppi_controller", key, value, Source::CommandLine)
            .unwrap();
        table.build::<MppiParams>().unwrap_err()
    }

    #[test]
    fn bad_values_give_one_error_naming_the_key() {
        MppiParams::default().validate().unwrap();
        for (key, value) in [
            ("samples", ParameterValue::Integer(0)),
            ("threads", ParameterValue::Integer(0)),
            ("dt_s", ParameterValue::Double(-0.1)),
            ("temperature", ParameterValue::Double(0.0)),
            ("odom_timeout_s", ParameterValue::Double(0.0)),
            ("vehicle.max_steering_rad", ParameterValue::Double(2.0)),
            ("costmap_critic.unknown_cost", ParameterValue::Double(1.5)),
            ("costmap_critic.lethal_cost", ParameterValue::Double(10.0)),
            (
                "costmap_critic.body_points_m",
                ParameterValue::DoubleArray(vec![]),
            ),
            ("costmap_critic.half_width_m", ParameterValue::Double(-0.5)),
            ("speed_critic.target_speed_m_s", ParameterValue::Double(7.0)),
            ("recovery.after_s", ParameterValue::Double(-1.0)),
            ("recovery.speed_m_s", ParameterValue::Double(0.0)),
            ("lockstep_wait_s", ParameterValue::Double(0.0)),
        ] {
            match refused(key, value) {
                ParamError::Range {
                    key: named,
                    allowed,
                    ..
                } => {
                    assert_eq!(named, key);
                    assert!(!allowed.is_empty());
                }
                other => panic!("{key}: {other}"),
            }
        }
    }
}
