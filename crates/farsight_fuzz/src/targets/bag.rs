//! farsight_bag's reader on mutated bags: a bag written by `BagWriter` from the recording's first 0.2 s
//! (IMU, odometry, heading scores), then either its MCAP file mutated and opened alone, or its
//! metadata.yaml mutated beside the intact file and the directory opened; every message is read. Opening
//! refused is "undecodable", a read that ends in an error "refused".

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use farsight_bag::{BagReader, BagWriter};
use tempfile::TempDir;

use crate::harness::{Outcome, Target};
use crate::mutate::Layout;
use crate::recording::Recording;
use crate::topics::Msg;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Mcap,
    Metadata,
}

impl Kind {
    pub const ALL: [Kind; 2] = [Kind::Mcap, Kind::Metadata];

    pub fn name(self) -> &'static str {
        match self {
            Kind::Mcap => "farsight_bag:mcap",
            Kind::Metadata => "farsight_bag:metadata.yaml",
        }
    }
}

pub struct BagTarget {
    kind: Kind,
    _dir: TempDir,
    /// What the inputs replace, where they are written, and what is opened.
    seed: Vec<u8>,
    file: PathBuf,
    open: PathBuf,
}

/// The bag of the recording's first 0.2 s, in `dir/bag`.
fn write_bag(recording: &Recording, dir: &TempDir) -> Result<PathBuf, String> {
    let path = dir.path().join("bag");
    let mut writer = BagWriter::create(&path).map_err(|e| e.to_string())?;
    let first = recording.events[0].stamp_ns;
    let opening = recording
        .events
        .iter()
        .take_while(|e| e.stamp_ns - first < 200_000_000);
    for event in opening {
        let log_time = event.stamp_ns as u64;
        let topic = event.msg.topic().name();
        let written = match &event.msg {
            Msg::Imu(m) => writer.write(topic, log_time, m),
            Msg::Odometry(m) => writer.write(topic, log_time, &**m),
            Msg::Scores(m) => writer.write(topic, log_time, m),
            _ => Ok(()),
        };
        written.map_err(|e| e.to_string())?;
    }
    writer.finish().map_err(|e| e.to_string())?;
    Ok(path)
}

/// Rewrites the file in place: ext4 flushes a file truncated to zero and written again when it is closed
/// (auto_da_alloc), which made every input wait for the disk.
fn overwrite(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut file = std::fs::OpenOptions::new().write(true).open(path)?;
    file.write_all(bytes)?;
    file.set_len(bytes.len() as u64)
}

pub fn target(kind: Kind, recording: &Arc<Recording>) -> Result<Box<dyn Target>, String> {
    let dir = TempDir::new().map_err(|e| e.to_string())?;
    let bag = write_bag(recording, &dir)?;
    let mcap = bag.join("bag_0.mcap");
    let (file, open) = match kind {
        Kind::Mcap => (mcap.clone(), mcap),
        Kind::Metadata => (bag.join("metadata.yaml"), bag),
    };
    let seed = std::fs::read(&file).map_err(|e| e.to_string())?;
    Ok(Box::new(BagTarget {
        kind,
        _dir: dir,
        seed,
        file,
        open,
    }))
}

impl Target for BagTarget {
    fn name(&self) -> &str {
        self.kind.name()
    }

    fn layout(&self) -> Layout {
        Layout::Packed
    }

    /// mcap 0.26 parses records with binrw, which reserves a string's or byte array's u32 length before
    /// reading it (up to 4 GiB, never written; an upstream limit): more than a u32 is still a finding.
    fn allocation_limit(&self) -> usize {
        1 << 32
    }

    fn seed(&self) -> &[u8] {
        &self.seed
    }

    fn run(&mut self, input: &[u8]) -> Outcome {
        overwrite(&self.file, input).expect("the temporary bag is writable");
        let Ok(reader) = BagReader::open(&self.open) else {
            return Outcome::Undecodable;
        };
        // Every message, also after an error (the reader goes on with the other files).
        let errors = reader.messages().filter(Result::is_err).count();
        if errors == 0 {
            Outcome::Accepted
        } else {
            Outcome::Refused
        }
    }

    /// The reader keeps no state between inputs.
    fn reset(&mut self) {}
}
