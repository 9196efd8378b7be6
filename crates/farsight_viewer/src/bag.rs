//! Bag mode: every message of a rosbag2 bag in log-time order, no DDS, as fast as Rerun takes them.

use farsight_bag::BagReader;

use crate::input;
use crate::sink::Viewer;

/// How a replay went.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Replayed {
    pub shown: u64,
    pub skipped: u64,
    /// Messages on topics the viewer does not show.
    pub ignored: u64,
}

/// Shows every message of the bag; a file that breaks off is warned about after every message that could be
/// read from it.
pub fn replay(reader: &BagReader, viewer: &mut Viewer) -> Replayed {
    let mut replayed = Replayed::default();
    for msg in reader.messages() {
        let msg = match msg {
            Ok(msg) => msg,
            Err(e) => {
                tracing::warn!("{e}");
                continue;
            }
        };
        let Some(input) = input::decode(&msg) else {
            replayed.ignored += 1;
            continue;
        };
        // The log time stands in for header stamps that are zero.
        let received_ns = i64::try_from(msg.log_time).unwrap_or(i64::MAX);
        if viewer.show(&msg.topic.name, input, received_ns) {
            replayed.shown += 1;
        } else {
            replayed.skipped += 1;
        }
    }
    replayed
}
