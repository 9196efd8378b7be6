//! One warning per topic and kind of problem, not one per message of a stream that keeps it.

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
    }
}
