//! What `/diagnostics` says about a node: rates of its inputs and outputs, how long ago each input last
//! arrived, and how many of its messages could not be decoded.
//! Pure bookkeeping over times in nanoseconds; the shell publishes it once a second.

use std::collections::{BTreeMap, VecDeque};

use farsight_msgs::diagnostic_msgs::msg::{DiagnosticStatus, KeyValue};

const WINDOW_NS: i64 = 5_000_000_000;
const OK: u8 = 0;
const WARN: u8 = 1;
const ERROR: u8 = 2;

#[derive(Debug, Default)]
struct Stream {
    /// Receive or send times within the last window.
    times: VecDeque<i64>,
    /// Age limit for inputs; `None` for outputs.
    max_age_ns: Option<i64>,
    last_ns: Option<i64>,
    total: u64,
    /// Messages that did not decode, and the newest one's time and problem.
    undecodable: u64,
    last_undecodable: Option<(i64, String)>,
}

impl Stream {
    fn record(&mut self, now_ns: i64) {
        self.times.push_back(now_ns);
        self.last_ns = Some(now_ns);
        self.total += 1;
        while self.times.front().is_some_and(|&t| now_ns - t > WINDOW_NS) {
            self.times.pop_front();
        }
    }

    fn rate_hz(&self, now_ns: i64) -> f64 {
        let recent = self
            .times
            .iter()
            .filter(|&&t| now_ns - t <= WINDOW_NS)
            .count();
        recent as f64 / (WINDOW_NS as f64 * 1e-9)
    }
}

/// Rates and ages of one node's topics.
#[derive(Debug)]
pub struct Diagnostics {
    node: String,
    inputs: BTreeMap<String, Stream>,
    outputs: BTreeMap<String, Stream>,
}

impl Diagnostics {
    pub fn new(node: &str) -> Self {
        Self {
            node: node.to_owned(),
            inputs: BTreeMap::new(),
            outputs: BTreeMap::new(),
        }
    }

    /// Declares an input that is stale when its newest message is older than `max_age_ns`.
    pub fn watch_input(&mut self, topic: &str, max_age_ns: i64) {
        self.inputs.entry(topic.to_owned()).or_default().max_age_ns = Some(max_age_ns);
    }

    /// A message arrived at `now_ns`.
    pub fn on_input(&mut self, topic: &str, now_ns: i64) {
        self.inputs
            .entry(topic.to_owned())
            .or_default()
            .record(now_ns);
    }

    /// A message on `topic` that could not be decoded, at `now_ns`; true when its problem differs from the
    /// previous one's (worth a warning rather than a debug line).
    pub fn on_undecodable(&mut self, topic: &str, problem: &str, now_ns: i64) -> bool {
        let input = self.inputs.entry(topic.to_owned()).or_default();
        input.undecodable += 1;
        let new = input
            .last_undecodable
            .as_ref()
            .is_none_or(|(_, last)| last != problem);
        input.last_undecodable = Some((now_ns, problem.to_owned()));
        new
    }

    pub fn on_output(&mut self, topic: &str, now_ns: i64) {
        self.outputs
            .entry(topic.to_owned())
            .or_default()
            .record(now_ns);
    }

    /// One status per topic: inputs are WARN when stale or when a message failed to decode in the last
    /// window, and ERROR when nothing ever came.
    pub fn statuses(&self, now_ns: i64) -> Vec<DiagnosticStatus> {
        let kv = |key: &str, value: String| KeyValue {
            key: key.to_owned(),
            value,
        };
        let mut out = Vec::new();
        for (topic, s) in &self.inputs {
            let age_s = s.last_ns.map(|t| (now_ns - t) as f64 * 1e-9);
            let (level, message) = match (age_s, s.max_age_ns) {
                (None, _) => (ERROR, "no message received yet".to_owned()),
                (Some(age), Some(max)) if age > max as f64 * 1e-9 => {
                    (WARN, format!("stale: newest is {age:.2} s old"))
                }
                _ => (OK, "ok".to_owned()),
            };
            let (level, message) = match &s.last_undecodable {
                Some((t, problem)) if now_ns - t <= WINDOW_NS => (
                    level.max(WARN),
                    format!(
                        "{message}; {} undecodable, newest: {problem}",
                        s.undecodable
                    ),
                ),
                _ => (level, message),
            };
            let mut values = vec![
                kv("rate_hz", format!("{:.2}", s.rate_hz(now_ns))),
                kv("received", s.total.to_string()),
                kv("undecodable", s.undecodable.to_string()),
            ];
            if let Some(age) = age_s {
                values.push(kv("age_s", format!("{age:.3}")));
            }
            out.push(self.status(&format!("input {topic}"), level, message, values));
        }
        for (topic, s) in &self.outputs {
            let values = vec![
                kv("rate_hz", format!("{:.2}", s.rate_hz(now_ns))),
                kv("sent", s.total.to_string()),
            ];
            out.push(self.status(&format!("output {topic}"), OK, "ok".into(), values));
        }
        out
    }

    fn status(
        &self,
        what: &str,
        level: u8,
        message: String,
        values: Vec<KeyValue>,
    ) -> DiagnosticStatus {
        DiagnosticStatus {
            level,
            name: format!("{}: {what}", self.node),
            message,
            hardware_id: self.node.clone(),
            values,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: i64 = 1_000_000_000;

    #[test]
    fn rates_ages_and_staleness() {
        let mut d = Diagnostics::new("/demo/listener");
        d.watch_input("/features", S / 2);
        assert_eq!(d.statuses(0)[0].level, ERROR);
        for i in 0..50 {
            d.on_input("/features", 10 * S + i * S / 10);
            d.on_output("/out", 10 * S + i * S / 10);
        }
        let now = 10 * S + 49 * S / 10;
        let statuses = d.statuses(now);
        let input = &statuses[0];
        assert_eq!(
            (input.level, input.name.as_str()),
            (OK, "/demo/listener: input /features")
        );
        assert_eq!(
            input.values[0].value, "10.00",
            "50 messages in the 5 s window"
        );
        assert_eq!(input.values[2].value, "0", "nothing undecodable");
        assert_eq!(input.values[3].value, "0.000");
        assert_eq!(statuses[1].values[0].value, "10.00");
        let later = d.statuses(now + S);
        assert_eq!(later[0].level, WARN);
        assert!(
            later[0].message.contains("1.00 s old"),
            "{}",
            later[0].message
        );
    }

    #[test]
    fn undecodable_messages_warn_for_a_window_and_are_counted() {
        let mut d = Diagnostics::new("/n");
        d.watch_input("/odom", S);
        assert!(d.on_undecodable("/odom", "short", 10 * S));
        assert!(!d.on_undecodable("/odom", "short", 10 * S), "a repeat");
        assert!(d.on_undecodable("/odom", "encoding", 10 * S));
        let never = &d.statuses(10 * S)[0];
        assert_eq!(never.level, ERROR, "garbage is not a message received");
        assert_eq!(never.values[1].value, "0");
        assert_eq!(never.values[2].value, "3");
        d.on_input("/odom", 11 * S);
        let fresh = &d.statuses(11 * S)[0];
        assert_eq!(fresh.level, WARN);
        assert_eq!(fresh.message, "ok; 3 undecodable, newest: encoding");
        let later = &d.statuses(15 * S + S / 2)[0];
        assert_eq!(later.level, WARN, "stale by then");
        d.on_input("/odom", 15 * S);
        let quiet = &d.statuses(15 * S + S / 2)[0];
        assert_eq!((quiet.level, quiet.message.as_str()), (OK, "ok"));
        assert_eq!(quiet.values[2].value, "3", "the count stays");
    }
}
