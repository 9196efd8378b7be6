//! Reads a bag directory (metadata.yaml + the MCAP files it lists) or a single `.mcap` file.
//!
//! Files with a summary are read through their chunk indexes, which gives log-time order even where chunks
//! overlap in time. Files without one (a recorder that died, a file cut short) are read front to back in
//! file order, and the error that ends them comes after every message before the damage. Several files are
//! merged by log time.

use std::collections::{BTreeMap, BTreeSet, HashMap, VecDeque};
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use mcap::records::{Header, Record};
use mcap::sans_io::{
    IndexedReadEvent, IndexedReader, IndexedReaderOptions, LinearReadEvent, LinearReader,
    LinearReaderOptions, SummaryReadEvent, SummaryReader, SummaryReaderOptions,
};
use mcap::{McapError, Summary};

use crate::metadata::{self, MetadataFile};
use crate::{BagError, BagMessage, Topic, TopicCount, qos};

/// The longest record (and decompressed chunk) read: a length past it is damage, refused before anything
/// is allocated for it (the mcap readers would allocate whatever a length says). The largest messages a
/// bag holds, camera frames, scans and FeatureMaps, are tens of MiB at most.
const RECORD_LIMIT: usize = 256 << 20;

/// An opened bag: its files and topics. Iterate with [`messages`](Self::messages).
#[derive(Debug)]
pub struct BagReader {
    /// metadata.yaml, or the single .mcap file: where the topic counts come from.
    source: PathBuf,
    files: Vec<McapFile>,
    topics: Vec<TopicCount>,
}

/// Type name and hash by topic, as metadata.yaml lists them: a channel must agree on the type, and takes
/// the hash where it lacks `topic_type_hash` (rosbags writes it only into metadata.yaml), so that a copied
/// message keeps it.
type Listed = Arc<HashMap<String, (String, String)>>;

#[derive(Debug)]
struct McapFile {
    path: PathBuf,
    size: u64,
    /// Present when the file's summary could be read and indexes its chunks.
    summary: Option<Arc<Summary>>,
}

impl BagReader {
    /// Opens a bag directory or a single `.mcap` file, checking what can be checked without reading the
    /// messages: metadata.yaml, that the files exist, their MCAP profile, and the channels in summaries.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, BagError> {
        let path = path.as_ref();
        if path.is_dir() {
            Self::open_dir(path)
        } else {
            let file = McapFile::open(path)?;
            let topics = match &file.summary {
                Some(summary) if summary.stats.is_some() => topics_from_summary(path, summary)?,
                _ => file.scan_topics()?,
            };
            Ok(Self {
                source: path.to_path_buf(),
                files: vec![file],
                topics,
            })
        }
    }

    fn open_dir(dir: &Path) -> Result<Self, BagError> {
        let source = dir.join(metadata::FILE_NAME);
        let text = std::fs::read_to_string(&source).map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                BagError::invalid(
                    &source,
                    "missing: not a rosbag2 bag directory (`ros2 bag reindex` rebuilds it from the files)",
                )
            } else {
                BagError::Io {
                    path: source.clone(),
                    source: e,
                }
            }
        })?;
        let info = serde_saphyr::from_str::<MetadataFile>(&text)
            .map_err(|source_err| BagError::Yaml {
                path: source.clone(),
                source: Box::new(source_err),
            })?
            .rosbag2_bagfile_information;
        if info.storage_identifier != "mcap" {
            let what = format!(
                "storage_identifier is `{}`; farsight reads only MCAP bags (`ros2 bag convert` makes one)",
                info.storage_identifier
            );
            return Err(BagError::invalid(&source, what));
        }
        if !matches!(
            info.compression_mode.to_ascii_lowercase().as_str(),
            "" | "none"
        ) {
            let what = format!(
                "compression_mode `{}` ({}) compresses whole files; only MCAP chunk compression is read",
                info.compression_mode, info.compression_format
            );
            return Err(BagError::invalid(&source, what));
        }
        let mut topics = Vec::new();
        for entry in info.topics_with_message_count {
            let meta = entry.topic_metadata;
            if meta.serialization_format != "cdr" {
                let what = format!(
                    "topic {} has serialization_format `{}`, not cdr",
                    meta.name, meta.serialization_format
                );
                return Err(BagError::invalid(&source, what));
            }
            topics.push(TopicCount {
                topic: Topic {
                    name: meta.name,
                    type_name: meta.type_name,
                    schema: String::new(),
                    qos: meta.offered_qos_profiles,
                    type_description_hash: meta.type_description_hash,
                },
                message_count: entry.message_count,
            });
        }
        let mut files = Vec::new();
        for relative in &info.relative_file_paths {
            let path = dir.join(relative);
            if !path.is_file() {
                let what = format!("lists {relative}, which is missing from {}", dir.display());
                return Err(BagError::invalid(&source, what));
            }
            files.push(McapFile::open(&path)?);
        }
        Ok(Self {
            source,
            files,
            topics,
        })
    }

    /// Topics with their types and message counts, as metadata.yaml (or the file's summary) states them.
    pub fn topics(&self) -> &[TopicCount] {
        &self.topics
    }

    /// The MCAP files of the bag, in the order metadata.yaml lists them.
    pub fn files(&self) -> Vec<&Path> {
        self.files.iter().map(|f| f.path.as_path()).collect()
    }

    /// Total message count over all topics.
    pub fn message_count(&self) -> u64 {
        self.topics.iter().map(|t| t.message_count).sum()
    }

    /// Every message, in log-time order.
    pub fn messages(&self) -> Messages {
        self.stream(None)
    }

    /// The messages on the given topics, in log-time order; naming a topic the bag lacks is an error.
    pub fn messages_on(&self, topics: &[&str]) -> Result<Messages, BagError> {
        let known: BTreeSet<&str> = self.topics.iter().map(|t| t.topic.name.as_str()).collect();
        if let Some(missing) = topics.iter().find(|t| !known.contains(**t)) {
            let what = format!("has no topic {missing} (it has {known:?})");
            return Err(BagError::invalid(&self.source, what));
        }
        Ok(self.stream(Some(topics.iter().map(|t| t.to_string()).collect())))
    }

    fn stream(&self, filter: Option<BTreeSet<String>>) -> Messages {
        let expected = self
            .topics
            .iter()
            .filter(|t| filter.as_ref().is_none_or(|f| f.contains(&t.topic.name)))
            .map(|t| (t.topic.name.clone(), t.message_count))
            .collect();
        let filter = filter.map(Arc::new);
        let listed: Listed = Arc::new(
            self.topics
                .iter()
                .map(|t| {
                    let topic = &t.topic;
                    (
                        topic.name.clone(),
                        (topic.type_name.clone(), topic.type_description_hash.clone()),
                    )
                })
                .collect(),
        );
        let mut errors = VecDeque::new();
        let streams = self
            .files
            .iter()
            .map(|file| match file.stream(filter.clone(), listed.clone()) {
                Ok(stream) => Some(stream),
                Err(e) => {
                    errors.push_back(e);
                    None
                }
            })
            .collect::<Vec<_>>();
        Messages {
            source: self.source.clone(),
            heads: vec![None; streams.len()],
            failed: !errors.is_empty(),
            streams,
            errors,
            started: false,
            done: false,
            expected,
            counts: HashMap::new(),
        }
    }
}

/// Messages of a bag in log-time order. An `Err` reports one file that could not be read further (or
/// counts that disagree with metadata.yaml); iteration then goes on with the other files.
pub struct Messages {
    source: PathBuf,
    streams: Vec<Option<FileStream>>,
    /// The next message of each file, so that files are merged by log time.
    heads: Vec<Option<BagMessage>>,
    errors: VecDeque<BagError>,
    started: bool,
    done: bool,
    failed: bool,
    expected: BTreeMap<String, u64>,
    counts: HashMap<String, u64>,
}

impl Messages {
    fn refill(&mut self, index: usize) {
        let Some(stream) = self.streams[index].as_mut() else {
            return;
        };
        match stream.next() {
            Some(Ok(msg)) => self.heads[index] = Some(msg),
            Some(Err(e)) => {
                self.errors.push_back(e);
                self.failed = true;
                self.streams[index] = None;
            }
            None => self.streams[index] = None,
        }
    }

    /// Nothing is lost silently: a file holding fewer (or more) messages than metadata.yaml promises is an
    /// error, e.g. messages outside the chunks that the indexes reach.
    fn check_counts(&self) -> Option<BagError> {
        let wrong: Vec<String> = self
            .expected
            .iter()
            .filter_map(|(topic, &expected)| {
                let read = self.counts.get(topic).copied().unwrap_or(0);
                (read != expected).then(|| format!("{topic}: {expected} promised, {read} read"))
            })
            .collect();
        let extra: Vec<&String> = self
            .counts
            .keys()
            .filter(|t| !self.expected.contains_key(*t))
            .collect();
        if wrong.is_empty() && extra.is_empty() {
            return None;
        }
        let what = format!(
            "message counts disagree with the files ({}){}",
            wrong.join("; "),
            if extra.is_empty() {
                String::new()
            } else {
                format!("; topics in the files but not listed: {extra:?}")
            }
        );
        Some(BagError::invalid(&self.source, what))
    }
}

impl Iterator for Messages {
    type Item = Result<BagMessage, BagError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some(e) = self.errors.pop_front() {
                return Some(Err(e));
            }
            if !self.started {
                self.started = true;
                (0..self.streams.len()).for_each(|i| self.refill(i));
                continue;
            }
            let earliest = self
                .heads
                .iter()
                .enumerate()
                .filter_map(|(i, head)| head.as_ref().map(|m| (m.log_time, i)))
                .min();
            if let Some((_, index)) = earliest {
                let msg = self.heads[index].take().expect("the earliest head exists");
                self.refill(index);
                *self.counts.entry(msg.topic.name.clone()).or_default() += 1;
                return Some(Ok(msg));
            }
            if self.done {
                return None;
            }
            self.done = true;
            if !self.failed {
                self.errors.extend(self.check_counts());
            }
        }
    }
}

impl McapFile {
    fn open(path: &Path) -> Result<Self, BagError> {
        let mut file = File::open(path).map_err(BagError::io(path))?;
        let size = file.metadata().map_err(BagError::io(path))?.len();
        let header = read_header(path, &mut file, size)?;
        check_profile(path, &header)?;
        // A summary that cannot be read only costs speed: the linear read sees every record anyway.
        let summary = read_summary(&mut file, size).filter(|s| !s.chunk_indexes.is_empty());
        if let Some(summary) = &summary {
            for channel in summary.channels.values() {
                channel_topic(path, channel)?;
            }
        }
        Ok(Self {
            path: path.to_path_buf(),
            size,
            summary: summary.map(Arc::new),
        })
    }

    fn stream(
        &self,
        filter: Option<Arc<BTreeSet<String>>>,
        listed: Listed,
    ) -> Result<FileStream, BagError> {
        let file = File::open(&self.path).map_err(BagError::io(&self.path))?;
        let kind = match &self.summary {
            Some(summary) => {
                let mut options =
                    IndexedReaderOptions::new().with_record_length_limit(RECORD_LIMIT);
                if let Some(topics) = &filter {
                    options = options.include_topics(topics.iter().cloned());
                }
                let reader = IndexedReader::new_with_options(summary, options)
                    .map_err(|e| self.mcap_error(0, 0, e))?;
                let channels = summary
                    .channels
                    .iter()
                    .map(|(&id, channel)| {
                        Ok((
                            id,
                            Arc::new(reconcile(
                                &self.path,
                                channel_topic(&self.path, channel)?,
                                &listed,
                            )?),
                        ))
                    })
                    .collect::<Result<_, BagError>>()?;
                let chunks = summary
                    .chunk_indexes
                    .iter()
                    .filter_map(|c| Some((c.compressed_data_offset().ok()?, c.clone())))
                    .collect();
                Kind::Indexed {
                    reader,
                    channels,
                    chunks,
                    buf: Vec::new(),
                    file,
                }
            }
            None => Kind::Linear {
                reader: LinearReader::new_with_options(
                    LinearReaderOptions::default()
                        .with_validate_chunk_crcs(true)
                        .with_record_length_limit(RECORD_LIMIT),
                ),
                file: BufReader::with_capacity(1 << 20, file),
                schemas: HashMap::new(),
                channels: HashMap::new(),
                filter,
                listed,
            },
        };
        Ok(FileStream {
            path: self.path.clone(),
            size: self.size,
            messages: 0,
            offset: 0,
            kind,
        })
    }

    /// Topics and counts of a file without a usable summary, by reading it once (a damaged file's topics
    /// are those before the damage; iterating reports the damage).
    fn scan_topics(&self) -> Result<Vec<TopicCount>, BagError> {
        let mut topics: Vec<TopicCount> = Vec::new();
        for msg in self.stream(None, Listed::default())? {
            let Ok(msg) = msg else { break };
            match topics.iter_mut().find(|t| t.topic.name == msg.topic.name) {
                Some(t) => t.message_count += 1,
                None => topics.push(TopicCount {
                    topic: (*msg.topic).clone(),
                    message_count: 1,
                }),
            }
        }
        Ok(topics)
    }

    fn mcap_error(&self, messages: u64, offset: u64, source: McapError) -> BagError {
        BagError::Mcap {
            path: self.path.clone(),
            messages,
            offset,
            size: self.size,
            source,
        }
    }
}

/// mcap's indexed reader decompresses a chunk without checking its CRC (its linear reader does): the CRC
/// of the chunk's records, from the chunk's own header, against what `compressed` decompresses to. A CRC
/// of 0 means none was computed.
fn check_chunk_crc(
    file: &mut File,
    chunk: &mcap::records::ChunkIndex,
    compressed: &[u8],
) -> Result<(), String> {
    // Chunk record: opcode (1), length (8), message start and end time (8 + 8), uncompressed size (8),
    // then the CRC (4).
    let mut crc = [0; 4];
    file.seek(SeekFrom::Start(chunk.chunk_start_offset + 33))
        .and_then(|_| file.read_exact(&mut crc))
        .map_err(|e| format!("the chunk at offset {}: {e}", chunk.chunk_start_offset))?;
    let expected = u32::from_le_bytes(crc);
    if expected == 0 {
        return Ok(());
    }
    let size = chunk.uncompressed_size;
    if size > RECORD_LIMIT as u64 {
        return Err(format!(
            "the chunk at offset {} says it holds {size} bytes, more than any bag message ({RECORD_LIMIT})",
            chunk.chunk_start_offset
        ));
    }
    let records = match chunk.compression.as_str() {
        "" => std::borrow::Cow::Borrowed(compressed),
        "zstd" => {
            std::borrow::Cow::Owned(zstd::bulk::decompress(compressed, size as usize).map_err(
                |e| format!("the zstd chunk at offset {}: {e}", chunk.chunk_start_offset),
            )?)
        }
        "lz4" => {
            let mut out = Vec::with_capacity(size as usize);
            lz4::Decoder::new(compressed)
                .and_then(|d| d.take(size).read_to_end(&mut out))
                .map_err(|e| {
                    format!("the lz4 chunk at offset {}: {e}", chunk.chunk_start_offset)
                })?;
            std::borrow::Cow::Owned(out)
        }
        // mcap refuses it when it decompresses the chunk, naming the compression.
        _ => return Ok(()),
    };
    let actual = crc32fast::hash(&records);
    if actual != expected {
        return Err(format!(
            "the chunk at offset {} is damaged: its records' CRC is {actual:#010x}, its header says {expected:#010x}",
            chunk.chunk_start_offset
        ));
    }
    Ok(())
}

fn topics_from_summary(path: &Path, summary: &Summary) -> Result<Vec<TopicCount>, BagError> {
    let counts = summary.stats.as_ref().map(|s| &s.channel_message_counts);
    let mut ids: Vec<&u16> = summary.channels.keys().collect();
    ids.sort();
    ids.into_iter()
        .map(|id| {
            Ok(TopicCount {
                topic: channel_topic(path, &summary.channels[id])?,
                message_count: counts.and_then(|c| c.get(id)).copied().unwrap_or(0),
            })
        })
        .collect()
}

/// The first record of an MCAP file, which the specification requires to be its Header.
fn read_header(path: &Path, file: &mut File, size: u64) -> Result<Header, BagError> {
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default().with_record_length_limit(RECORD_LIMIT),
    );
    let mut offset = 0;
    let error = |offset, source| BagError::Mcap {
        path: path.to_path_buf(),
        messages: 0,
        offset,
        size,
        source,
    };
    while let Some(event) = reader.next_event() {
        match event.map_err(|e| error(offset, e))? {
            LinearReadEvent::ReadRequest(n) => {
                let read = file.read(reader.insert(n)).map_err(BagError::io(path))?;
                offset += read as u64;
                reader.notify_read(read);
            }
            LinearReadEvent::Record { opcode, data } => {
                return match mcap::parse_record(opcode, data).map_err(|e| error(offset, e))? {
                    Record::Header(header) => Ok(header),
                    _ => Err(BagError::invalid(
                        path,
                        format!(
                            "starts with record opcode {opcode:#04x} instead of the MCAP Header"
                        ),
                    )),
                };
            }
        }
    }
    Err(BagError::invalid(path, "holds no MCAP Header record"))
}

fn check_profile(path: &Path, header: &Header) -> Result<(), BagError> {
    if header.profile == "ros2" {
        return Ok(());
    }
    let what = format!(
        "MCAP profile is `{}` (written by `{}`), not `ros2`: not a rosbag2 file",
        header.profile, header.library
    );
    Err(BagError::invalid(path, what))
}

fn read_summary(file: &mut File, size: u64) -> Option<Summary> {
    let mut reader = SummaryReader::new_with_options(
        SummaryReaderOptions::default()
            .with_file_size(size)
            .with_record_length_limit(RECORD_LIMIT),
    );
    while let Some(event) = reader.next_event() {
        match event.ok()? {
            SummaryReadEvent::ReadRequest(n) => {
                let read = file.read(reader.insert(n)).ok()?;
                reader.notify_read(read);
            }
            SummaryReadEvent::SeekRequest(to) => reader.notify_seeked(file.seek(to).ok()?),
        }
    }
    reader.finish()
}

fn reconcile(path: &Path, mut topic: Topic, listed: &Listed) -> Result<Topic, BagError> {
    let Some((type_name, hash)) = listed.get(&topic.name) else {
        return Ok(topic);
    };
    if *type_name != topic.type_name {
        let what = format!(
            "topic {} holds {} here but {type_name} in metadata.yaml",
            topic.name, topic.type_name
        );
        return Err(BagError::invalid(path, what));
    }
    if topic.type_description_hash.is_empty() {
        topic.type_description_hash = hash.clone();
    }
    Ok(topic)
}

fn channel_topic(path: &Path, channel: &mcap::Channel) -> Result<Topic, BagError> {
    let schema = channel
        .schema
        .as_ref()
        .map(|s| (s.name.as_str(), s.encoding.as_str(), s.data.as_ref()));
    topic_of(
        path,
        &channel.topic,
        &channel.message_encoding,
        &channel.metadata,
        schema,
    )
}

/// Checks one channel the way rosbag2 needs it (cdr messages, a ros2msg/ros2idl schema naming the type).
fn topic_of(
    path: &Path,
    topic: &str,
    message_encoding: &str,
    metadata: &BTreeMap<String, String>,
    schema: Option<(&str, &str, &[u8])>,
) -> Result<Topic, BagError> {
    let invalid = |what: String| BagError::invalid(path, format!("topic {topic}: {what}"));
    if message_encoding != "cdr" {
        return Err(invalid(format!(
            "message encoding is `{message_encoding}`, not cdr"
        )));
    }
    let Some((type_name, encoding, data)) = schema else {
        return Err(invalid("channel has no schema, so no ROS type".into()));
    };
    if !matches!(encoding, "ros2msg" | "ros2idl") {
        return Err(invalid(format!(
            "schema encoding is `{encoding}`, not ros2msg or ros2idl"
        )));
    }
    let schema =
        String::from_utf8(data.to_vec()).map_err(|_| invalid("schema text is not UTF-8".into()))?;
    let qos = qos::from_yaml(
        metadata
            .get("offered_qos_profiles")
            .map_or("", String::as_str),
    )
    .map_err(|e| invalid(format!("offered_qos_profiles does not parse: {e}")))?;
    Ok(Topic {
        name: topic.to_owned(),
        type_name: type_name.to_owned(),
        schema,
        qos,
        type_description_hash: metadata.get("topic_type_hash").cloned().unwrap_or_default(),
    })
}

/// The messages of one MCAP file.
struct FileStream {
    path: PathBuf,
    size: u64,
    messages: u64,
    /// Bytes read so far (linear) or the offset of the last chunk requested (indexed): how far it got.
    offset: u64,
    kind: Kind,
}

enum Kind {
    Indexed {
        reader: IndexedReader,
        channels: HashMap<u16, Arc<Topic>>,
        /// The summary's chunk indexes by where their compressed data starts (what the reader asks for).
        chunks: HashMap<u64, mcap::records::ChunkIndex>,
        buf: Vec<u8>,
        file: File,
    },
    Linear {
        reader: LinearReader,
        file: BufReader<File>,
        /// id → (name, encoding, text) as seen so far.
        schemas: HashMap<u16, (String, String, Vec<u8>)>,
        /// id → topic, or None when the filter excludes it.
        channels: HashMap<u16, Option<Arc<Topic>>>,
        filter: Option<Arc<BTreeSet<String>>>,
        listed: Listed,
    },
}

impl FileStream {
    fn mcap_error(&self, source: McapError) -> BagError {
        BagError::Mcap {
            path: self.path.clone(),
            messages: self.messages,
            offset: self.offset,
            size: self.size,
            source,
        }
    }

    fn message(
        &mut self,
        topic: Arc<Topic>,
        header: &mcap::records::MessageHeader,
        data: &[u8],
    ) -> BagMessage {
        self.messages += 1;
        BagMessage {
            topic,
            log_time: header.log_time,
            publish_time: header.publish_time,
            sequence: header.sequence,
            data: data.to_vec(),
        }
    }

    fn next_indexed(&mut self) -> Option<Result<BagMessage, BagError>> {
        let Kind::Indexed {
            reader,
            channels,
            chunks,
            buf,
            file,
        } = &mut self.kind
        else {
            unreachable!("called for indexed files only")
        };
        loop {
            let event = match reader.next_event()? {
                Ok(event) => event,
                Err(e) => return Some(Err(self.mcap_error(e))),
            };
            match event {
                IndexedReadEvent::ReadChunkRequest { offset, length } => {
                    self.offset = offset;
                    // The length comes from the file's chunk index: check it before allocating for it.
                    if offset.saturating_add(length as u64) > self.size {
                        let what = format!(
                            "the chunk index puts a chunk of {length} bytes at offset {offset}, past the end of the file ({} bytes)",
                            self.size
                        );
                        return Some(Err(BagError::invalid(&self.path, what)));
                    }
                    buf.resize(length, 0);
                    let read = file
                        .seek(SeekFrom::Start(offset))
                        .and_then(|_| file.read_exact(buf));
                    if let Err(e) = read {
                        return Some(Err(self.mcap_error(e.into())));
                    }
                    if let Some(chunk) = chunks.get(&offset)
                        && let Err(what) = check_chunk_crc(file, chunk, buf)
                    {
                        return Some(Err(BagError::invalid(&self.path, what)));
                    }
                    if let Err(e) = reader.insert_chunk_record_data(offset, buf) {
                        return Some(Err(self.mcap_error(e)));
                    }
                }
                IndexedReadEvent::Message { header, data } => {
                    let Some(topic) = channels.get(&header.channel_id).cloned() else {
                        let what = format!(
                            "message references unknown channel id {}",
                            header.channel_id
                        );
                        return Some(Err(BagError::invalid(&self.path, what)));
                    };
                    let data = data.to_vec();
                    return Some(Ok(self.message(topic, &header, &data)));
                }
            }
        }
    }

    fn next_linear(&mut self) -> Option<Result<BagMessage, BagError>> {
        let Kind::Linear {
            reader,
            file,
            schemas,
            channels,
            filter,
            listed,
        } = &mut self.kind
        else {
            unreachable!("called for linear files only")
        };
        loop {
            let event = match reader.next_event()? {
                Ok(event) => event,
                Err(e) => return Some(Err(self.mcap_error(e))),
            };
            let (opcode, data) = match event {
                LinearReadEvent::ReadRequest(n) => {
                    let read = match file.read(reader.insert(n)) {
                        Ok(read) => read,
                        Err(e) => return Some(Err(self.mcap_error(e.into()))),
                    };
                    self.offset += read as u64;
                    reader.notify_read(read);
                    continue;
                }
                LinearReadEvent::Record { opcode, data } => (opcode, data),
            };
            let record = match mcap::parse_record(opcode, data) {
                Ok(record) => record,
                Err(e) => return Some(Err(self.mcap_error(e))),
            };
            let invalid = |what: String| Some(Err(BagError::invalid(&self.path, what)));
            match record {
                Record::Schema { header, data } => {
                    if header.id == 0 {
                        return invalid(format!("schema {} has the reserved id 0", header.name));
                    }
                    schemas.insert(header.id, (header.name, header.encoding, data.into_owned()));
                }
                Record::Channel(channel) => {
                    if channel.schema_id == 0 {
                        return invalid(format!(
                            "topic {}: channel has no schema, so no ROS type",
                            channel.topic
                        ));
                    }
                    let Some((name, encoding, text)) = schemas.get(&channel.schema_id) else {
                        let what = format!(
                            "channel {} references unknown schema id {}",
                            channel.topic, channel.schema_id
                        );
                        return invalid(what);
                    };
                    let schema = Some((name.as_str(), encoding.as_str(), text.as_slice()));
                    let topic = topic_of(
                        &self.path,
                        &channel.topic,
                        &channel.message_encoding,
                        &channel.metadata,
                        schema,
                    )
                    .and_then(|topic| reconcile(&self.path, topic, listed));
                    let topic = match topic {
                        Ok(topic) => topic,
                        Err(e) => return Some(Err(e)),
                    };
                    let wanted = filter.as_ref().is_none_or(|f| f.contains(&topic.name));
                    channels.insert(channel.id, wanted.then(|| Arc::new(topic)));
                }
                Record::Message { header, data } => match channels.get(&header.channel_id) {
                    None => {
                        return invalid(format!(
                            "message references unknown channel id {}",
                            header.channel_id
                        ));
                    }
                    Some(None) => {}
                    Some(Some(topic)) => {
                        let (topic, data) = (topic.clone(), data.into_owned());
                        return Some(Ok(self.message(topic, &header, &data)));
                    }
                },
                _ => {}
            }
        }
    }
}

impl Iterator for FileStream {
    type Item = Result<BagMessage, BagError>;

    fn next(&mut self) -> Option<Self::Item> {
        match self.kind {
            Kind::Indexed { .. } => self.next_indexed(),
            Kind::Linear { .. } => self.next_linear(),
        }
    }
}
