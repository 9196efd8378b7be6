//! When to restart a node that died.

use std::time::Duration;

/// A node that ran at least this long before dying is considered to have worked; its next restart waits only
/// the configured delay again.
pub(crate) const STABLE_AFTER: Duration = Duration::from_secs(30);
/// The longest wait between restarts, so a node that keeps crashing costs little but still comes back.
pub(crate) const MAX_DELAY: Duration = Duration::from_secs(30);
/// The first doubled wait when the configured delay is 0, so a crash loop never spins.
const MIN_DOUBLED: Duration = Duration::from_millis(100);

/// Exponential back-off: the first restart waits `respawn_delay` (as ros2 launch does); each further death
/// after a short run doubles the wait up to [`MAX_DELAY`]; a run of [`STABLE_AFTER`] resets it.
#[derive(Debug, Clone)]
pub(crate) struct Backoff {
    base: Duration,
    last: Option<Duration>,
}

impl Backoff {
    pub(crate) fn new(respawn_delay: Duration) -> Backoff {
        Backoff {
            base: respawn_delay,
            last: None,
        }
    }

    /// The wait before the next start, given how long the process that just died had run.
    pub(crate) fn next_delay(&mut self, ran_for: Duration) -> Duration {
        let delay = match self.last {
            Some(last) if ran_for < STABLE_AFTER => {
                let doubled = if last.is_zero() {
                    MIN_DOUBLED
                } else {
                    last.saturating_mul(2)
                };
                doubled.min(MAX_DELAY.max(self.base))
            }
            _ => self.base,
        };
        self.last = Some(delay);
        delay
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const QUICK: Duration = Duration::from_millis(50);

    #[test]
    fn doubles_while_the_node_keeps_dying_quickly_and_stops_at_the_cap() {
        let mut b = Backoff::new(Duration::from_secs(1));
        let delays: Vec<u64> = (0..8).map(|_| b.next_delay(QUICK).as_secs()).collect();
        assert_eq!(delays, [1, 2, 4, 8, 16, 30, 30, 30]);
    }

    #[test]
    fn resets_after_a_stable_run() {
        let mut b = Backoff::new(Duration::from_millis(500));
        for _ in 0..4 {
            b.next_delay(QUICK);
        }
        assert_eq!(
            b.next_delay(Duration::from_secs(29)),
            Duration::from_secs(8)
        );
        assert_eq!(b.next_delay(STABLE_AFTER), Duration::from_millis(500));
        assert_eq!(b.next_delay(QUICK), Duration::from_secs(1));
    }

    #[test]
    fn a_zero_delay_restarts_at_once_then_backs_off() {
        let mut b = Backoff::new(Duration::ZERO);
        let delays: Vec<u128> = (0..4).map(|_| b.next_delay(QUICK).as_millis()).collect();
        assert_eq!(delays, [0, 100, 200, 400]);
    }
}
