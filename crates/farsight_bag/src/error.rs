//! One error type for the crate: every variant names the file (or topic) and what is wrong with it.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum BagError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The bag's structure is wrong: a missing file, a foreign profile or encoding, an unknown id, counts
    /// that disagree with metadata.yaml.
    #[error("{}: {what}", path.display())]
    Invalid { path: PathBuf, what: String },
    /// The MCAP container could not be read further (truncated, corrupt chunk, bad CRC).
    #[error(
        "{}: unreadable after {messages} messages, at byte {offset} of {size}: {source}",
        path.display()
    )]
    Mcap {
        path: PathBuf,
        messages: u64,
        offset: u64,
        size: u64,
        source: mcap::McapError,
    },
    #[error("{}: {source}", path.display())]
    Yaml {
        path: PathBuf,
        // Boxed: the YAML error is large and rare; every other Result stays small.
        source: Box<serde_saphyr::Error>,
    },
    #[error("{} already exists; a bag is never overwritten", path.display())]
    Exists { path: PathBuf },
    #[error("topic {topic} holds {bag_type} in the bag, not the requested {requested}")]
    TypeMismatch {
        topic: String,
        bag_type: String,
        requested: String,
    },
    #[error(
        "topic {topic}: message at log time {log_time} ns does not decode as {type_name}: {source}"
    )]
    Decode {
        topic: String,
        type_name: String,
        log_time: u64,
        source: farsight_msgs::CdrError,
    },
    #[error("topic {topic}: cannot encode {type_name}: {source}")]
    Encode {
        topic: String,
        type_name: String,
        source: farsight_msgs::CdrError,
    },
    #[error("no ros2msg schema for {type_name}: {source}")]
    Schema {
        type_name: String,
        source: farsight_msgs::MsgDefError,
    },
    #[error("{}: cannot write: {what}", path.display())]
    Write { path: PathBuf, what: String },
}

impl BagError {
    pub(crate) fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.into();
        move |source| Self::Io { path, source }
    }

    pub(crate) fn invalid(path: impl Into<PathBuf>, what: impl Into<String>) -> Self {
        Self::Invalid {
            path: path.into(),
            what: what.into(),
        }
    }
}
