//! rosbag2 bags as ROS 2 Jazzy writes them: a directory with `metadata.yaml` and MCAP files (profile `ros2`,
//! `ros2msg` schemas, `cdr` messages, zstd chunks with indexes and statistics).
//!
//! Every farsight tool reads and writes bags through this one crate, so that a bag recorded by `ros2 bag`,
//! one written by replay and one written by a Python `rosbags` script all go through the same checks.
//! Bad input never ends a read silently: a missing file, a foreign profile or encoding, an unknown id or a
//! truncated file is one [`BagError`] that names the file and what is wrong, after every message that could
//! be read.

mod error;
mod metadata;
mod qos;
mod reader;
mod writer;

use std::sync::Arc;

pub use error::BagError;
pub use qos::{Durability, History, Liveliness, Qos, QosDuration, Reliability};
pub use reader::{BagReader, Messages};
pub use writer::BagWriter;

use farsight_msgs::RosMessage;

/// What a bag says about one topic (a rosbag2 "topic_metadata" or an MCAP channel).
#[derive(Debug, Clone, PartialEq)]
pub struct Topic {
    /// Topic name, e.g. `/imu/data`.
    pub name: String,
    /// ROS type name, e.g. `sensor_msgs/msg/Imu`.
    pub type_name: String,
    /// The `ros2msg` schema text (own definition, then dependencies); empty where only metadata.yaml is known.
    pub schema: String,
    /// The QoS profiles the publishers offered while recording.
    pub qos: Vec<Qos>,
    /// `RIHS01_...` type hash, empty when the writer did not know it.
    pub type_description_hash: String,
}

/// A topic and how many messages the bag holds on it.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicCount {
    pub topic: Topic,
    pub message_count: u64,
}

/// One message as stored in the bag: its topic, its times and its CDR bytes (with encapsulation header).
#[derive(Debug, Clone, PartialEq)]
pub struct BagMessage {
    /// Shared by all messages of a channel, so iterating costs no per-message string copies.
    pub topic: Arc<Topic>,
    /// When the recorder received the message [ns]; bags are ordered by it.
    pub log_time: u64,
    /// When the publisher sent it [ns] (equal to `log_time` where unknown).
    pub publish_time: u64,
    pub sequence: u32,
    pub data: Vec<u8>,
}

impl BagMessage {
    /// Decodes the CDR payload as `T`, after checking that the bag's type for this topic is `T`.
    pub fn decode<T: RosMessage>(&self) -> Result<T, BagError> {
        let requested = T::full_name();
        if self.topic.type_name != requested {
            return Err(BagError::TypeMismatch {
                topic: self.topic.name.clone(),
                bag_type: self.topic.type_name.clone(),
                requested,
            });
        }
        farsight_msgs::from_cdr(&self.data).map_err(|source| BagError::Decode {
            topic: self.topic.name.clone(),
            type_name: requested,
            log_time: self.log_time,
            source,
        })
    }
}
