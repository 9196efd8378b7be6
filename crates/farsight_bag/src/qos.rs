//! QoS profiles as rosbag2 stores them (`offered_qos_profiles`): policy names in metadata.yaml version 9,
//! numbers in older bags; both are read, names are written.

use serde::{Deserialize, Serialize};

/// A policy value as it appears in a bag: a Jazzy name (`keep_last`) or a Humble-era number (`1`).
#[derive(Deserialize)]
#[serde(untagged)]
enum PolicyValue {
    Name(String),
    Number(u8),
}

macro_rules! qos_policy {
    ($(#[$doc:meta])* $policy:ident { $($variant:ident = $number:literal $name:literal,)* }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
        #[serde(try_from = "PolicyValue", into = "&'static str")]
        pub enum $policy { $($variant,)* }

        impl From<$policy> for &'static str {
            fn from(value: $policy) -> Self {
                match value { $($policy::$variant => $name,)* }
            }
        }

        impl TryFrom<PolicyValue> for $policy {
            type Error = String;
            fn try_from(value: PolicyValue) -> Result<Self, String> {
                match value {
                    $(PolicyValue::Name(name) if name.eq_ignore_ascii_case($name) => Ok(Self::$variant),)*
                    $(PolicyValue::Number($number) => Ok(Self::$variant),)*
                    PolicyValue::Name(other) => Err(format!(
                        concat!("`{}` is not a ", stringify!($policy), " policy (", $($name, " ",)* ")"), other)),
                    PolicyValue::Number(other) => Err(format!(
                        concat!("{} is not a ", stringify!($policy), " policy number"), other)),
                }
            }
        }
    };
}

qos_policy! {
    /// rmw_qos_history_policy_e.
    History { SystemDefault = 0 "system_default", KeepLast = 1 "keep_last", KeepAll = 2 "keep_all", Unknown = 3 "unknown", }
}
qos_policy! {
    /// rmw_qos_reliability_policy_e.
    Reliability {
        SystemDefault = 0 "system_default", Reliable = 1 "reliable", BestEffort = 2 "best_effort",
        Unknown = 3 "unknown", BestAvailable = 4 "best_available",
    }
}
qos_policy! {
    /// rmw_qos_durability_policy_e.
    Durability {
        SystemDefault = 0 "system_default", TransientLocal = 1 "transient_local", Volatile = 2 "volatile",
        Unknown = 3 "unknown", BestAvailable = 4 "best_available",
    }
}
qos_policy! {
    /// rmw_qos_liveliness_policy_e (2, manual_by_node, is deprecated and read as unknown).
    Liveliness {
        SystemDefault = 0 "system_default", Automatic = 1 "automatic", ManualByTopic = 3 "manual_by_topic",
        Unknown = 4 "unknown", BestAvailable = 5 "best_available",
    }
}

/// A QoS time as rmw_time_t.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct QosDuration {
    pub sec: u64,
    pub nsec: u64,
}

impl QosDuration {
    /// RMW_DURATION_INFINITE as Jazzy's rosbag2 writes it.
    pub const INFINITE: Self = Self {
        sec: 9_223_372_036,
        nsec: 854_775_807,
    };
}

/// One offered QoS profile, field for field as rosbag2 serialises it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Qos {
    pub history: History,
    pub depth: u32,
    pub reliability: Reliability,
    pub durability: Durability,
    pub deadline: QosDuration,
    pub lifespan: QosDuration,
    pub liveliness: Liveliness,
    pub liveliness_lease_duration: QosDuration,
    pub avoid_ros_namespace_conventions: bool,
}

impl Default for Qos {
    /// rclcpp's default publisher profile: keep last 10, reliable, volatile.
    fn default() -> Self {
        Self {
            history: History::KeepLast,
            depth: 10,
            reliability: Reliability::Reliable,
            durability: Durability::Volatile,
            deadline: QosDuration::INFINITE,
            lifespan: QosDuration::INFINITE,
            liveliness: Liveliness::Automatic,
            liveliness_lease_duration: QosDuration::INFINITE,
            avoid_ros_namespace_conventions: false,
        }
    }
}

impl Qos {
    /// The sensor-data preset (keep last 5, best effort), as cameras and LiDARs publish.
    pub fn sensor_data() -> Self {
        Self {
            depth: 5,
            reliability: Reliability::BestEffort,
            ..Self::default()
        }
    }
}

/// The YAML text stored in an MCAP channel's `offered_qos_profiles` metadata. It must parse to the same
/// profiles as metadata.yaml, or rosbags' AnyReader silently matches no connection.
pub(crate) fn to_yaml(profiles: &[Qos]) -> Result<String, serde_saphyr::SerializeError> {
    if profiles.is_empty() {
        return Ok("[]".to_owned());
    }
    Ok(serde_saphyr::to_string(&profiles)?.trim_end().to_owned())
}

/// Profiles from a channel's metadata text (empty text or `[]` mean none).
pub(crate) fn from_yaml(text: &str) -> Result<Vec<Qos>, serde_saphyr::Error> {
    if text.trim().is_empty() {
        return Ok(Vec::new());
    }
    serde_saphyr::from_str(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_numbers_are_read() {
        let profiles = vec![Qos::default(), Qos::sensor_data()];
        let text = to_yaml(&profiles).unwrap();
        assert!(text.contains("reliability: best_effort"), "{text}");
        assert_eq!(from_yaml(&text).unwrap(), profiles);
        let humble = "- history: 1\n  depth: 5\n  reliability: 2\n  durability: 2\n  deadline:\n    sec: 0\n    nsec: 0\n  lifespan:\n    sec: 0\n    nsec: 0\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 0\n    nsec: 0\n  avoid_ros_namespace_conventions: false";
        let read = from_yaml(humble).unwrap();
        assert_eq!(read[0].reliability, Reliability::BestEffort);
        assert_eq!(read[0].durability, Durability::Volatile);
        assert!(from_yaml("- history: sometimes").is_err());
    }
}
