//! `metadata.yaml` (rosbag2_bagfile_information), in the layout of version 9 (Jazzy). Reading also accepts
//! older versions: fields that came later default, and `offered_qos_profiles` may be a YAML string.

use std::collections::BTreeMap;

use serde::{Deserialize, Deserializer, Serialize};

use crate::qos::{self, Qos};

pub(crate) const FILE_NAME: &str = "metadata.yaml";
pub(crate) const VERSION: u32 = 9;

#[derive(Debug, Serialize, Deserialize)]
pub(crate) struct MetadataFile {
    pub rosbag2_bagfile_information: BagInfo,
}

#[derive(Debug, Serialize, Deserialize)]
pub(crate) struct BagInfo {
    pub version: u32,
    pub storage_identifier: String,
    pub duration: Nanoseconds,
    pub starting_time: TimePoint,
    pub message_count: u64,
    pub topics_with_message_count: Vec<TopicWithCount>,
    #[serde(default)]
    pub compression_format: String,
    #[serde(default)]
    pub compression_mode: String,
    pub relative_file_paths: Vec<String>,
    #[serde(default)]
    pub files: Vec<FileInfo>,
    #[serde(default)]
    pub custom_data: Option<BTreeMap<String, String>>,
    #[serde(default)]
    pub ros_distro: String,
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub(crate) struct Nanoseconds {
    pub nanoseconds: u64,
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub(crate) struct TimePoint {
    pub nanoseconds_since_epoch: u64,
}

#[derive(Debug, Serialize, Deserialize)]
pub(crate) struct TopicWithCount {
    pub topic_metadata: TopicMetadata,
    pub message_count: u64,
}

#[derive(Debug, Serialize, Deserialize)]
pub(crate) struct TopicMetadata {
    pub name: String,
    #[serde(rename = "type")]
    pub type_name: String,
    pub serialization_format: String,
    #[serde(default, deserialize_with = "profiles")]
    pub offered_qos_profiles: Vec<Qos>,
    #[serde(default)]
    pub type_description_hash: String,
}

#[derive(Debug, Serialize, Deserialize)]
pub(crate) struct FileInfo {
    pub path: String,
    pub starting_time: TimePoint,
    pub duration: Nanoseconds,
    pub message_count: u64,
}

/// Version 9 stores a list; versions up to 8 a string holding YAML.
fn profiles<'de, D: Deserializer<'de>>(deserializer: D) -> Result<Vec<Qos>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Stored {
        List(Vec<Qos>),
        Text(String),
    }
    match Stored::deserialize(deserializer)? {
        Stored::List(list) => Ok(list),
        Stored::Text(text) => qos::from_yaml(&text).map_err(serde::de::Error::custom),
    }
}
