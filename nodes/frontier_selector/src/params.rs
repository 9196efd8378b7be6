//! frontier_selector's parameters (`params/frontier_selector.yaml`).

use farsight_node::{Invalid, NodeParams, ensure};
use serde::{Deserialize, Serialize};

/// The transform map → odom as tf states it: odom's origin [m] and yaw [rad] in map.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct MapToOdom {
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
}

/// The geodetic point of ENU (0, 0, 0), where GPS goals are turned into metres of the `map` frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EnuOrigin {
    pub latitude_deg: f64,
    pub longitude_deg: f64,
    /// Height above the WGS84 ellipsoid [m].
    pub altitude_m: f64,
}

impl Default for EnuOrigin {
    /// The simulator's default world origin (Gascola, the paper's test site).
    fn default() -> Self {
        Self {
            latitude_deg: 40.465,
            longitude_deg: -79.787,
            altitude_m: 300.0,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SelectorParams {
    /// H: distance of the waypoint along the chosen heading [m].
    pub horizon_m: f64,
    /// Half the side of the local costmap [m]; the waypoint must lie inside it, so H must be smaller.
    pub costmap_half_width_m: f64,
    /// σ of the Gaussian D_k around the goal heading [rad].
    pub goal_sigma_rad: f64,
    /// Heading scores older than this (their stamp against ROS time now) are stale [s].
    pub scores_timeout_s: f64,
    /// false: always steer along the goal heading (the paper's NFE baseline).
    pub use_frontiers: bool,
    /// Most outputs per second, counted on odometry stamps [Hz].
    pub rate_hz: f64,
    /// viking_sim's lockstep: one output per heading-scores message (per camera frame), stamped with it and
    /// decided from it and the newest odometry, instead of on odometry at `rate_hz` — so the waypoint the
    /// world waits for comes from that frame.
    pub lockstep: bool,
    /// Bins of V_k = D_k over the full circle when no scores are used (stale, missing, NFE).
    pub fallback_bins: i64,
    pub map_to_odom: MapToOdom,
    pub enu_origin: EnuOrigin,
    pub odom_frame: String,
    pub map_frame: String,
    /// Frame of the heading scores and of the odometry's child.
    pub base_frame: String,
}

impl Default for SelectorParams {
    fn default() -> Self {
        Self {
            horizon_m: 20.0,
            costmap_half_width_m: 50.0,
            goal_sigma_rad: 0.5,
            scores_timeout_s: 1.0,
            use_frontiers: true,
            rate_hz: 10.0,
            lockstep: false,
            fallback_bins: 72,
            map_to_odom: MapToOdom::default(),
            enu_origin: EnuOrigin::default(),
            odom_frame: "odom".into(),
            map_frame: "map".into(),
            base_frame: "base_link".into(),
        }
    }
}

impl NodeParams for SelectorParams {
    // main.rs hands every change to `FrontierSelector::set_params`.
    const APPLIED_LIVE: bool = true;

    fn validate(&self) -> Result<(), Invalid> {
        ensure(
            self.costmap_half_width_m.is_finite() && self.costmap_half_width_m > 0.0,
            "costmap_half_width_m",
            "a finite distance > 0 m",
        )?;
        ensure(
            self.horizon_m > 0.0 && self.horizon_m < self.costmap_half_width_m,
            "horizon_m",
            format!(
                "a distance > 0 m and below costmap_half_width_m ({} m)",
                self.costmap_half_width_m
            ),
        )?;
        ensure(
            self.goal_sigma_rad.is_finite() && self.goal_sigma_rad > 0.0,
            "goal_sigma_rad",
            "a finite angle > 0 rad",
        )?;
        ensure(
            self.scores_timeout_s.is_finite() && self.scores_timeout_s > 0.0,
            "scores_timeout_s",
            "a finite time > 0 s",
        )?;
        ensure(
            self.rate_hz > 0.0 && self.rate_hz <= 1000.0,
            "rate_hz",
            "a rate in (0, 1000] Hz",
        )?;
        ensure(
            (1..=4096).contains(&self.fallback_bins),
            "fallback_bins",
            "1..=4096",
        )?;
        for (key, value) in [
            ("map_to_odom.x", self.map_to_odom.x),
            ("map_to_odom.y", self.map_to_odom.y),
            ("map_to_odom.yaw", self.map_to_odom.yaw),
            ("enu_origin.altitude_m", self.enu_origin.altitude_m),
        ] {
            ensure(value.is_finite(), key, "a finite number")?;
        }
        ensure(
            (-90.0..=90.0).contains(&self.enu_origin.latitude_deg),
            "enu_origin.latitude_deg",
            "a latitude in [-90, 90] degrees",
        )?;
        ensure(
            (-180.0..=180.0).contains(&self.enu_origin.longitude_deg),
            "enu_origin.longitude_deg",
            "a longitude in [-180, 180] degrees",
        )?;
        for (key, frame) in [
            ("odom_frame", &self.odom_frame),
            ("map_frame", &self.map_frame),
            ("base_frame", &self.base_frame),
        ] {
            ensure(!frame.trim_matches('/').is_empty(), key, "a frame id")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use farsight_node::ParamError;
    use farsight_node::params::{ParamTable, Source, read_param_file};

    #[test]
    fn the_shipped_parameter_file_holds_the_defaults() {
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../params/frontier_selector.yaml");
        let mut table = ParamTable::defaults::<SelectorParams>();
        for (key, value) in read_param_file(&file, "/frontier_selector").unwrap() {
            table
                .set(
                    "/frontier_selector",
                    &key,
                    value,
                    Source::File(file.clone()),
                )
                .unwrap();
        }
        assert_eq!(
            table.build::<SelectorParams>().unwrap(),
            SelectorParams::default()
        );
    }

    /// Each bad value is refused with its own key, through the same path a parameter file takes.
    #[test]
    fn bad_values_name_their_key() {
        use ros2_client::ParameterValue::{Double, Integer, String as Text};
        SelectorParams::default().validate().unwrap();
        let cases = [
            ("horizon_m", Double(50.0)),
            ("horizon_m", Double(0.0)),
            ("costmap_half_width_m", Double(-1.0)),
            ("goal_sigma_rad", Double(0.0)),
            ("scores_timeout_s", Double(-1.0)),
            ("rate_hz", Double(0.0)),
            ("fallback_bins", Integer(0)),
            ("enu_origin.latitude_deg", Double(91.0)),
            ("enu_origin.longitude_deg", Double(-181.0)),
            ("odom_frame", Text("/".into())),
            ("base_frame", Text(String::new())),
        ];
        for (key, value) in cases {
            let mut table = ParamTable::defaults::<SelectorParams>();
            table
                .set(
                    "/frontier_selector",
                    key,
                    value.clone(),
                    Source::CommandLine,
                )
                .unwrap();
            match table.build::<SelectorParams>() {
                Err(ParamError::Range { key: named, .. }) => {
                    assert_eq!(named, key, "{value:?}")
                }
                other => panic!("{key} = {value:?} gave {other:?}"),
            }
        }
        // Non-finite numbers cannot pass through a parameter table (JSON has none); built directly, they
        // are still refused by name.
        let bad = SelectorParams {
            map_to_odom: MapToOdom {
                yaw: f64::INFINITY,
                ..Default::default()
            },
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().key, "map_to_odom.yaw");
    }
}
