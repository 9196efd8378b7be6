//! Truncated and malformed bags end in one error that names the file and what is wrong, after every
//! message that could be read; nothing stops silently.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use farsight_bag::{BagError, BagMessage, BagReader, BagWriter};
use farsight_msgs::sensor_msgs::msg::Imu;

/// A finished bag of `n` IMU messages, several zstd chunks long.
fn imu_bag(dir: &Path, n: u32) -> Vec<Vec<u8>> {
    let mut writer = BagWriter::create(dir).unwrap();
    let mut written = Vec::new();
    for i in 0..n {
        let mut imu = Imu::default();
        imu.header.stamp.sec = i as i32;
        // Values that do not compress away, so the file holds several chunks.
        imu.linear_acceleration.x = (f64::from(i) * 0.7).sin();
        imu.angular_velocity_covariance = [f64::from(i).sqrt(); 9];
        writer
            .write("/imu/data", u64::from(i) * 10_000_000, &imu)
            .unwrap();
        written.push(farsight_msgs::to_cdr(&imu).unwrap());
    }
    writer.finish().unwrap();
    written
}

fn read_until_error(path: &Path) -> (Vec<BagMessage>, Vec<BagError>) {
    let bag = BagReader::open(path).unwrap();
    let (mut ok, mut errors) = (Vec::new(), Vec::new());
    for item in bag.messages() {
        match item {
            Ok(msg) => {
                assert!(errors.is_empty(), "a message came after the error");
                ok.push(msg);
            }
            Err(e) => errors.push(e),
        }
    }
    (ok, errors)
}

fn cut(path: &Path, keep: u64) {
    let file = std::fs::OpenOptions::new().write(true).open(path).unwrap();
    file.set_len(keep).unwrap();
}

#[test]
fn a_file_cut_mid_chunk_yields_what_precedes_the_cut_then_names_file_and_progress() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("cut");
    let written = imu_bag(&dir, 12_000);
    let mcap = dir.join("cut_0.mcap");
    let size = std::fs::metadata(&mcap).unwrap().len();
    cut(&mcap, size * 55 / 100);

    let (read, errors) = read_until_error(&dir);
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert!(
        read.len() > 1000 && read.len() < written.len(),
        "{} of {} read",
        read.len(),
        written.len()
    );
    for (i, msg) in read.iter().enumerate() {
        assert_eq!(msg.data, written[i], "message {i} before the cut");
        assert_eq!(msg.log_time, i as u64 * 10_000_000);
    }
    match &errors[0] {
        BagError::Mcap {
            path,
            messages,
            offset,
            size: total,
            ..
        } => {
            assert_eq!(path, &mcap);
            assert_eq!(*messages as usize, read.len());
            assert_eq!(*total, size * 55 / 100);
            assert_eq!(
                *offset, *total,
                "the reader got to the end of what is there"
            );
        }
        other => panic!("expected the MCAP error, got {other}"),
    }
    let text = errors[0].to_string();
    assert!(
        text.contains("cut_0.mcap") && text.contains(&format!("after {} messages", read.len())),
        "{text}"
    );

    // The lone file reads the same way.
    let (alone, errors) = read_until_error(&mcap);
    assert_eq!((alone.len(), errors.len()), (read.len(), 1));
}

#[test]
fn a_file_cut_in_its_summary_yields_every_message_then_an_error() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("tail");
    let written = imu_bag(&dir, 500);
    let mcap = dir.join("tail_0.mcap");
    let size = std::fs::metadata(&mcap).unwrap().len();
    cut(&mcap, size - 40);
    let (read, errors) = read_until_error(&dir);
    assert_eq!(read.len(), written.len());
    assert_eq!(errors.len(), 1);
    assert!(
        errors[0].to_string().contains("tail_0.mcap"),
        "{}",
        errors[0]
    );
}

#[test]
fn missing_metadata_or_listed_file_is_named() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bag");
    imu_bag(&dir, 10);
    let metadata = dir.join("metadata.yaml");
    let text = std::fs::read_to_string(&metadata).unwrap();

    std::fs::write(&metadata, text.replace("bag_0.mcap", "bag_1.mcap")).unwrap();
    let err = BagReader::open(&dir).unwrap_err().to_string();
    assert!(
        err.contains("metadata.yaml") && err.contains("bag_1.mcap") && err.contains("missing"),
        "{err}"
    );

    std::fs::write(
        &metadata,
        text.replace("message_count: 10", "message_count: 11"),
    )
    .unwrap();
    let bag = BagReader::open(&dir).unwrap();
    let items: Vec<_> = bag.messages().collect();
    assert_eq!(items.iter().filter(|m| m.is_ok()).count(), 10);
    let err = items.last().unwrap().as_ref().unwrap_err().to_string();
    assert!(err.contains("/imu/data: 11 promised, 10 read"), "{err}");

    std::fs::write(
        &metadata,
        text.replace("storage_identifier: mcap", "storage_identifier: sqlite3"),
    )
    .unwrap();
    let err = BagReader::open(&dir).unwrap_err().to_string();
    assert!(
        err.contains("metadata.yaml") && err.contains("sqlite3"),
        "{err}"
    );

    std::fs::remove_file(&metadata).unwrap();
    let err = BagReader::open(&dir).unwrap_err().to_string();
    assert!(
        err.contains("metadata.yaml") && err.contains("missing"),
        "{err}"
    );
}

/// An MCAP file written with the mcap crate directly, so that it can break rosbag2's rules.
fn raw_mcap(path: &Path, profile: &str, encoding: &str, chunked: bool) -> PathBuf {
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut w = mcap::WriteOptions::new()
        .profile(profile)
        .use_chunks(chunked)
        .compression(None)
        .create(file)
        .unwrap();
    let schema = w
        .add_schema("sensor_msgs/msg/Imu", "ros2msg", b"std_msgs/Header header")
        .unwrap();
    let channel = w
        .add_channel(schema, "/imu/data", encoding, &BTreeMap::new())
        .unwrap();
    let header = mcap::records::MessageHeader {
        channel_id: channel,
        sequence: 0,
        log_time: 1,
        publish_time: 1,
    };
    w.write_to_known_channel(&header, b"MARKERPAYLOAD").unwrap();
    w.finish().unwrap();
    path.to_path_buf()
}

#[test]
fn foreign_profile_and_encoding_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let err = BagReader::open(raw_mcap(&tmp.path().join("p.mcap"), "", "cdr", true))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("p.mcap") && err.contains("profile") && err.contains("ros2"),
        "{err}"
    );
    let err = BagReader::open(raw_mcap(&tmp.path().join("e.mcap"), "ros2", "json", true))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("e.mcap") && err.contains("/imu/data") && err.contains("json"),
        "{err}"
    );
}

/// Replaces the first occurrence of `find` in the file.
fn patch(path: &Path, find: &[u8], replace: &[u8]) {
    let mut bytes = std::fs::read(path).unwrap();
    let at = bytes
        .windows(find.len())
        .position(|w| w == find)
        .expect("pattern in file");
    bytes[at..at + replace.len()].copy_from_slice(replace);
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn unknown_channel_and_schema_ids_are_named() {
    let tmp = tempfile::tempdir().unwrap();
    // Message record: channel id (u16), sequence (u32), two u64 times, then the payload.
    let path = raw_mcap(&tmp.path().join("c.mcap"), "ros2", "cdr", false);
    let mut before = 1u16.to_le_bytes().to_vec();
    before.extend([0; 4]);
    before.extend(1u64.to_le_bytes());
    before.extend(1u64.to_le_bytes());
    before.extend(b"MARKER");
    let mut after = before.clone();
    after[..2].copy_from_slice(&99u16.to_le_bytes());
    patch(&path, &before, &after);
    let (read, errors) = read_until_error(&path);
    assert!(read.is_empty());
    let text = errors[0].to_string();
    assert!(
        text.contains("c.mcap") && text.contains("unknown channel id 99"),
        "{text}"
    );

    // Channel record: id (u16), schema id (u16), then the topic as u32 length and bytes.
    let path = raw_mcap(&tmp.path().join("s.mcap"), "ros2", "cdr", false);
    let topic = b"/imu/data";
    let mut before = vec![1, 0, 1, 0];
    before.extend((topic.len() as u32).to_le_bytes());
    before.extend(topic);
    let mut after = before.clone();
    after[2..4].copy_from_slice(&77u16.to_le_bytes());
    patch(&path, &before, &after);
    let (_, errors) = read_until_error(&path);
    let text = errors[0].to_string();
    assert!(
        text.contains("s.mcap") && text.contains("unknown schema id 77"),
        "{text}"
    );
}

/// Sets the sizes of the first chunk index to what `sizes` makes of (compressed, uncompressed), and the
/// summary CRC to 0 ("not computed"), so that the summary is still read and the index used.
fn patch_chunk_index(path: &Path, sizes: impl Fn(u64, u64) -> (u64, u64)) {
    let bytes = std::fs::read(path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let index = &summary.chunk_indexes[0];
    // ChunkIndex: ..., compression (u32 length, name), compressed_size (u64), uncompressed_size (u64).
    let record = |(compressed, uncompressed): (u64, u64)| {
        let mut bytes = (index.compression.len() as u32).to_le_bytes().to_vec();
        bytes.extend(index.compression.as_bytes());
        bytes.extend(compressed.to_le_bytes());
        bytes.extend(uncompressed.to_le_bytes());
        bytes
    };
    let was = (index.compressed_size, index.uncompressed_size);
    patch(path, &record(was), &record(sizes(was.0, was.1)));
    let mut bytes = std::fs::read(path).unwrap();
    let n = bytes.len();
    bytes[n - 12..n - 8].copy_from_slice(&[0; 4]);
    std::fs::write(path, bytes).unwrap();
}

/// Reading `path` gives no message, then an error naming `file` and saying `what`.
fn nothing_read_then(path: &Path, file: &str, what: &str) {
    let (read, errors) = read_until_error(path);
    assert!(read.is_empty());
    let text = errors[0].to_string();
    assert!(text.contains(file) && text.contains(what), "{text}");
}

/// A chunk index whose chunk runs past the end of the file is an error naming it, before anything is
/// allocated for it (the reader resized its buffer to whatever the index said: here 1 MiB, in a file of a
/// few hundred bytes; lengths past any message's are refused before, see below).
#[test]
fn a_chunk_index_past_the_end_of_the_file_is_named() {
    let tmp = tempfile::tempdir().unwrap();
    let path = raw_mcap(&tmp.path().join("i.mcap"), "ros2", "cdr", true);
    patch_chunk_index(&path, |_, uncompressed| (1 << 20, uncompressed));
    nothing_read_then(&path, "i.mcap", "past the end of the file");
}

/// Offsets of the records of an MCAP file (after the 8-byte magic): opcode (u8), length (u64), content.
fn records(bytes: &[u8]) -> Vec<(u8, usize)> {
    let mut at = 8;
    let mut found = Vec::new();
    while at + 9 <= bytes.len() - 8 {
        found.push((bytes[at], at));
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap());
        at += 9 + len as usize;
    }
    found
}

/// A record length from a damaged file is refused before the reader allocates for it. Found by
/// farsight_fuzz: a summary record whose length became 8.7e18 made the linear read (the summary being
/// unusable) resize its buffer to it, and the process aborted instead of reporting the file.
#[test]
fn a_record_longer_than_any_message_is_an_error_not_an_allocation() {
    let tmp = tempfile::tempdir().unwrap();
    imu_bag(&tmp.path().join("bag"), 50);
    let path = tmp.path().join("bag/bag_0.mcap");
    let mut bytes = std::fs::read(&path).unwrap();
    let found = records(&bytes);
    let data_end = found.iter().position(|(op, _)| *op == 0x0f).unwrap();
    let (_, summary_record) = found[data_end + 1];
    bytes[summary_record + 1..summary_record + 9].copy_from_slice(&(1u64 << 40).to_le_bytes());
    std::fs::write(&path, bytes).unwrap();

    let (read, errors) = read_until_error(&path);
    assert_eq!(read.len(), 50, "every message before the damage");
    let text = errors[0].to_string();
    assert!(
        text.contains("bag_0.mcap") && text.contains("exceeds limit"),
        "{text}"
    );
}

/// The same for a chunk index promising a 1 TiB chunk once decompressed: the zstd reader would have
/// resized its output to that.
#[test]
fn a_chunk_index_with_a_huge_uncompressed_size_is_an_error_not_an_allocation() {
    let tmp = tempfile::tempdir().unwrap();
    imu_bag(&tmp.path().join("bag"), 50);
    let path = tmp.path().join("bag/bag_0.mcap");
    patch_chunk_index(&path, |compressed, _| (compressed, 1 << 40));
    nothing_read_then(&path, "bag_0.mcap", "exceeds limit");
}

/// A damaged byte inside an indexed file's chunk is reported by its CRC: mcap's indexed reader checks none,
/// and an uncompressed chunk (as other writers make them) read back the damaged payload as if it were good.
#[test]
fn a_damaged_chunk_of_an_indexed_file_fails_its_crc() {
    let tmp = tempfile::tempdir().unwrap();
    let path = raw_mcap(&tmp.path().join("c.mcap"), "ros2", "cdr", true);
    let (read, errors) = read_until_error(&path);
    assert_eq!(
        (read.len(), errors.len()),
        (1, 0),
        "the undamaged file reads"
    );
    patch(&path, b"MARKERPAYLOAD", b"MARKERPAYLOAX");
    let summary = mcap::Summary::read(&std::fs::read(&path).unwrap())
        .unwrap()
        .expect("the summary is intact, so the index is used");
    assert_eq!(summary.chunk_indexes[0].compression, "");
    nothing_read_then(&path, "c.mcap", "CRC");
}
