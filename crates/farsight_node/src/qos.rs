//! The QoS presets of farsight's topics, after rclcpp's `SensorDataQoS` and command conventions.

use ros2_client::QosProfile;
use ros2_client::qos::{Durability, History, Reliability, WhenFull};

/// Camera, LiDAR, IMU and features: best effort, keep the last few; a late sample is worth less than the next.
pub fn sensor_data() -> QosProfile {
    QosProfile::subscription_default()
        .reliability(Reliability::BestEffort)
        .history(History::KeepLast { depth: 5 })
}

/// IMU and odometry where every sample counts (a Welch window, a pose buffer): best effort, as the drivers
/// publish them, but a deep history on both sides, so that a burst (a simulator's ten IMU samples between
/// two camera frames, sent within a millisecond) is not overwritten before it is sent or taken.
pub fn sensor_stream() -> QosProfile {
    sensor_data().history(History::KeepLast { depth: 200 })
}

/// Actuation commands and waypoints: reliable, keep only the newest; an old command must never be replayed.
pub fn commands() -> QosProfile {
    QosProfile::publisher_default()
        .reliability(Reliability::Reliable {
            when_full: WhenFull::Fail,
        })
        .history(History::KeepLast { depth: 1 })
}

/// The ROS 2 default for everything else (rclcpp's `QoS(10)`): reliable, volatile, keep last 10.
pub fn default() -> QosProfile {
    QosProfile::publisher_default().history(History::KeepLast { depth: 10 })
}

/// Latched state such as goals and maps: late joiners get the last value.
pub fn latched() -> QosProfile {
    default()
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
}
