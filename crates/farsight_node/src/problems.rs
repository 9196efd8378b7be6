//! One warning per topic and kind of problem, not one per message of a stream that keeps it: the same problem
//! again is logged at debug level, and a good message makes the next problem news again.

use std::collections::HashMap;

#[derive(Debug, Default)]
pub struct Problems {
    /// The last problem of each topic; cleared when a good message arrives.
    last: HashMap<String, String>,
}

impl Problems {
    /// Records a problem on `topic`; true when it is new for the topic, i.e. worth a warning.
    pub fn report(&mut self, topic: &str, problem: &str) -> bool {
        if self.last.get(topic).is_some_and(|last| last == problem) {
            return false;
        }
        self.last.insert(topic.to_owned(), problem.to_owned());
        true
    }

    /// A good message on `topic`: its next problem is news again.
    pub fn clear(&mut self, topic: &str) {
        self.last.remove(topic);
    }

    /// The outcome of handling one message from `topic`: its value, or `None` after logging why it was
    /// skipped (a warning when the problem is new for the topic).
    pub fn outcome<T, E: std::fmt::Display>(
        &mut self,
        topic: &str,
        result: Result<T, E>,
    ) -> Option<T> {
        match result {
            Ok(value) => {
                self.clear(topic);
                Some(value)
            }
            Err(e) => {
                let problem = e.to_string();
                if self.report(topic, &problem) {
                    tracing::warn!("skipped a message on {topic}: {problem}");
                } else {
                    tracing::debug!("skipped a message on {topic}: {problem}");
                }
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repeats_are_quiet_until_the_problem_changes_or_clears() {
        let mut p = Problems::default();
        assert!(p.report("/a", "short"));
        assert!(!p.report("/a", "short"));
        assert!(p.report("/b", "short"), "topics are separate");
        assert!(p.report("/a", "encoding"));
        p.clear("/a");
        assert!(p.report("/a", "encoding"));
        assert_eq!(p.outcome::<u8, &str>("/a", Ok(3)), Some(3));
        assert_eq!(p.outcome::<u8, &str>("/a", Err("encoding")), None);
        assert!(!p.report("/a", "encoding"), "outcome recorded the problem");
    }
}
