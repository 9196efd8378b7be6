//! Writes a bag directory the way `ros2 bag record` (Jazzy, MCAP storage) does: `<dir>/<dir name>_0.mcap`
//! and `metadata.yaml`, written once the MCAP summary is complete.

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use farsight_msgs::RosMessage;
use mcap::records::{MessageHeader, Metadata};

use crate::metadata::{
    self, BagInfo, FileInfo, MetadataFile, Nanoseconds, TimePoint, TopicMetadata, TopicWithCount,
};
use crate::{BagError, BagMessage, Qos, Topic, qos};

/// rosbag2's MCAP plugin uses the mcap C++ default chunk size.
const CHUNK_SIZE: u64 = 768 * 1024;

struct Channel {
    topic: Arc<Topic>,
    id: u16,
    count: u64,
}

/// A bag being written. Call [`finish`](Self::finish) to get its errors; dropping an unfinished writer
/// still finishes it (summary and metadata.yaml) but can only report a failure on stderr.
pub struct BagWriter {
    dir: PathBuf,
    file_name: String,
    mcap: Option<mcap::Writer<BufWriter<File>>>,
    channels: Vec<Channel>,
    by_topic: HashMap<String, usize>,
    schemas: HashMap<(String, String), u16>,
    bounds: Option<(u64, u64)>,
}

impl BagWriter {
    /// Creates the bag directory `dir` (which must not exist, as with `ros2 bag record -o`).
    pub fn create(dir: impl AsRef<Path>) -> Result<Self, BagError> {
        let dir = dir.as_ref().to_path_buf();
        if dir.exists() {
            return Err(BagError::Exists { path: dir });
        }
        let name = dir
            .file_name()
            .and_then(|n| n.to_str())
            .ok_or_else(|| BagError::Write {
                path: dir.clone(),
                what: "a bag directory needs a UTF-8 final path component".into(),
            })?;
        let file_name = format!("{name}_0.mcap");
        std::fs::create_dir_all(&dir).map_err(BagError::io(&dir))?;
        let path = dir.join(&file_name);
        let file = File::create_new(&path).map_err(BagError::io(&path))?;
        let options = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!(
                "farsight_bag/",
                env!("CARGO_PKG_VERSION"),
                " mcap-rust/0.26"
            ))
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(CHUNK_SIZE));
        let mcap = options
            .create(BufWriter::new(file))
            .map_err(|e| mcap_write_error(&path, e))?;
        Ok(Self {
            dir,
            file_name,
            mcap: Some(mcap),
            channels: Vec::new(),
            by_topic: HashMap::new(),
            schemas: HashMap::new(),
            bounds: None,
        })
    }

    /// The bag directory.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// Registers `topic` for messages of type `T` with the profiles its publisher offered.
    pub fn add_topic<T: RosMessage>(&mut self, topic: &str, qos: &[Qos]) -> Result<(), BagError> {
        self.add_known_topic(topic, &T::full_name(), qos)
            .map(|_| ())
    }

    /// Registers a topic with everything given, e.g. copied from another bag; a topic already registered
    /// must match exactly.
    pub fn add_topic_raw(&mut self, topic: &Topic) -> Result<(), BagError> {
        self.channel_for(topic).map(|_| ())
    }

    /// Writes `msg` on `topic` (registered on first use with [`Qos::default`]), published at `log_time` [ns].
    pub fn write<T: RosMessage>(
        &mut self,
        topic: &str,
        log_time: u64,
        msg: &T,
    ) -> Result<(), BagError> {
        let type_name = T::full_name();
        let data = farsight_msgs::to_cdr(msg).map_err(|source| BagError::Encode {
            topic: topic.to_owned(),
            type_name: type_name.clone(),
            source,
        })?;
        self.write_raw(topic, &type_name, log_time, &data)
    }

    /// Writes CDR bytes (with encapsulation header) of a type farsight_msgs knows, for tools that pass
    /// messages through without decoding them.
    pub fn write_raw(
        &mut self,
        topic: &str,
        type_name: &str,
        log_time: u64,
        cdr: &[u8],
    ) -> Result<(), BagError> {
        let index = match self.by_topic.get(topic) {
            Some(&index) => index,
            None => self.add_known_topic(topic, type_name, &[Qos::default()])?,
        };
        let registered = &self.channels[index].topic.type_name;
        if registered != type_name {
            return Err(self.conflict(topic, registered, type_name));
        }
        let sequence = self.channels[index].count as u32;
        self.write_to(index, sequence, log_time, log_time, cdr)
    }

    /// Copies a message read from another bag: same topic, type, schema, QoS and both times.
    pub fn copy(&mut self, msg: &BagMessage) -> Result<(), BagError> {
        let index = self.channel_for(&msg.topic)?;
        self.write_to(
            index,
            msg.sequence,
            msg.log_time,
            msg.publish_time,
            &msg.data,
        )
    }

    /// Writes the MCAP summary and metadata.yaml.
    pub fn finish(mut self) -> Result<(), BagError> {
        self.finish_files()
    }

    fn add_known_topic(
        &mut self,
        topic: &str,
        type_name: &str,
        qos: &[Qos],
    ) -> Result<usize, BagError> {
        let schema = farsight_msgs::schema_text(type_name).map_err(|source| BagError::Schema {
            type_name: type_name.to_owned(),
            source,
        })?;
        self.channel_for(&Topic {
            name: topic.to_owned(),
            type_name: type_name.to_owned(),
            schema,
            qos: qos.to_vec(),
            type_description_hash: String::new(),
        })
    }

    fn conflict(&self, topic: &str, registered: &str, requested: &str) -> BagError {
        BagError::Write {
            path: self.dir.clone(),
            what: format!("topic {topic} is registered as {registered}, not {requested}"),
        }
    }

    /// The channel index of `topic`, adding schema and channel on first use.
    fn channel_for(&mut self, topic: &Topic) -> Result<usize, BagError> {
        if let Some(&index) = self.by_topic.get(&topic.name) {
            let registered = &self.channels[index].topic;
            if **registered != *topic {
                let what = format!(
                    "topic {} is registered as {} with other schema, QoS or hash than this {}",
                    topic.name, registered.type_name, topic.type_name
                );
                return Err(BagError::Write {
                    path: self.dir.clone(),
                    what,
                });
            }
            return Ok(index);
        }
        let path = self.dir.join(&self.file_name);
        let qos_text = qos::to_yaml(&topic.qos).map_err(|e| BagError::Write {
            path: path.clone(),
            what: format!("QoS of {} does not serialise: {e}", topic.name),
        })?;
        let mcap = self
            .mcap
            .as_mut()
            .expect("the MCAP writer lives until finish");
        let key = (topic.type_name.clone(), topic.schema.clone());
        let schema_id = match self.schemas.get(&key) {
            Some(&id) => id,
            None => {
                let id = mcap
                    .add_schema(&topic.type_name, "ros2msg", topic.schema.as_bytes())
                    .map_err(|e| mcap_write_error(&path, e))?;
                self.schemas.insert(key, id);
                id
            }
        };
        let mut metadata = BTreeMap::from([("offered_qos_profiles".to_owned(), qos_text)]);
        if !topic.type_description_hash.is_empty() {
            metadata.insert(
                "topic_type_hash".to_owned(),
                topic.type_description_hash.clone(),
            );
        }
        let id = mcap
            .add_channel(schema_id, &topic.name, "cdr", &metadata)
            .map_err(|e| mcap_write_error(&path, e))?;
        self.channels.push(Channel {
            topic: Arc::new(topic.clone()),
            id,
            count: 0,
        });
        self.by_topic
            .insert(topic.name.clone(), self.channels.len() - 1);
        Ok(self.channels.len() - 1)
    }

    /// `sequence`: rosbag2 (Jazzy) records none; farsight writes a per-topic count, a copy keeps the source's.
    fn write_to(
        &mut self,
        index: usize,
        sequence: u32,
        log_time: u64,
        publish_time: u64,
        data: &[u8],
    ) -> Result<(), BagError> {
        let channel = &mut self.channels[index];
        let header = MessageHeader {
            channel_id: channel.id,
            sequence,
            log_time,
            publish_time,
        };
        let mcap = self
            .mcap
            .as_mut()
            .expect("the MCAP writer lives until finish");
        mcap.write_to_known_channel(&header, data)
            .map_err(|e| mcap_write_error(&self.dir.join(&self.file_name), e))?;
        channel.count += 1;
        self.bounds = Some(match self.bounds {
            None => (log_time, log_time),
            Some((start, end)) => (start.min(log_time), end.max(log_time)),
        });
        Ok(())
    }

    fn finish_files(&mut self) -> Result<(), BagError> {
        let Some(mut mcap) = self.mcap.take() else {
            return Ok(());
        };
        let path = self.dir.join(&self.file_name);
        let info = self.bag_info();
        let yaml = serde_saphyr::to_string(&MetadataFile {
            rosbag2_bagfile_information: info,
        })
        .map_err(|e| BagError::Write {
            path: self.dir.join(metadata::FILE_NAME),
            what: e.to_string(),
        })?;
        // rosbag2 also keeps the metadata inside the MCAP, so a lone .mcap file can be re-indexed.
        let record = Metadata {
            name: "rosbag2".to_owned(),
            metadata: BTreeMap::from([("serialized_metadata".to_owned(), yaml.clone())]),
        };
        mcap.write_metadata(&record)
            .map_err(|e| mcap_write_error(&path, e))?;
        mcap.finish().map_err(|e| mcap_write_error(&path, e))?;
        let file = mcap.into_inner().into_inner().map_err(|e| BagError::Io {
            path: path.clone(),
            source: e.into_error(),
        })?;
        file.sync_all().map_err(BagError::io(&path))?;
        // Written last and atomically: a bag with metadata.yaml is a complete bag.
        let metadata_path = self.dir.join(metadata::FILE_NAME);
        let partial = self.dir.join(".metadata.yaml.partial");
        let mut out = File::create(&partial).map_err(BagError::io(&partial))?;
        out.write_all(yaml.as_bytes())
            .map_err(BagError::io(&partial))?;
        out.sync_all().map_err(BagError::io(&partial))?;
        std::fs::rename(&partial, &metadata_path).map_err(BagError::io(&metadata_path))
    }

    fn bag_info(&self) -> BagInfo {
        let (start, end) = self.bounds.unwrap_or((0, 0));
        let message_count = self.channels.iter().map(|c| c.count).sum();
        let duration = Nanoseconds {
            nanoseconds: end - start,
        };
        let starting_time = TimePoint {
            nanoseconds_since_epoch: start,
        };
        BagInfo {
            version: metadata::VERSION,
            storage_identifier: "mcap".to_owned(),
            duration,
            starting_time,
            message_count,
            topics_with_message_count: self
                .channels
                .iter()
                .map(|c| TopicWithCount {
                    topic_metadata: TopicMetadata {
                        name: c.topic.name.clone(),
                        type_name: c.topic.type_name.clone(),
                        serialization_format: "cdr".to_owned(),
                        offered_qos_profiles: c.topic.qos.clone(),
                        type_description_hash: c.topic.type_description_hash.clone(),
                    },
                    message_count: c.count,
                })
                .collect(),
            compression_format: String::new(),
            compression_mode: String::new(),
            relative_file_paths: vec![self.file_name.clone()],
            files: vec![FileInfo {
                path: self.file_name.clone(),
                starting_time,
                duration,
                message_count,
            }],
            custom_data: None,
            ros_distro: "jazzy".to_owned(),
        }
    }
}

impl Drop for BagWriter {
    /// Best effort: a tool that returns early with `?` still leaves a readable bag behind.
    fn drop(&mut self) {
        if self.mcap.is_some()
            && let Err(e) = self.finish_files()
        {
            eprintln!(
                "farsight_bag: finishing {} on drop failed: {e}",
                self.dir.display()
            );
        }
    }
}

fn mcap_write_error(path: &Path, e: mcap::McapError) -> BagError {
    BagError::Write {
        path: path.to_path_buf(),
        what: e.to_string(),
    }
}
