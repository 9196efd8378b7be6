//! Which outputs are due at each simulation step. Time is integer nanoseconds so that every run of the same
//! scenario produces the same stamps, bit for bit.

/// Rates of everything the simulator publishes, as periods in whole simulation steps.
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    pub step_ns: i64,
    /// `None`: the stream is off.
    periods: [Option<u64>; Stream::COUNT],
}

/// What the simulator can publish.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    Clock,
    Imu,
    Odometry,
    Gps,
    Camera,
    Lidar,
}

impl Stream {
    const COUNT: usize = 6;
    const ALL: [Stream; Stream::COUNT] = [
        Stream::Clock,
        Stream::Imu,
        Stream::Odometry,
        Stream::Gps,
        Stream::Camera,
        Stream::Lidar,
    ];
}

impl Schedule {
    /// `rates_hz` in the order of [`Stream`] (0 turns a stream off); each rate must divide the step rate
    /// (checked by the parameters), so the schedule never drifts.
    pub fn new(step_hz: u32, rates_hz: [u32; Stream::COUNT]) -> Self {
        let periods = rates_hz.map(|r| (r > 0).then(|| u64::from(step_hz / r).max(1)));
        Self {
            step_ns: 1_000_000_000 / i64::from(step_hz),
            periods,
        }
    }

    /// The outputs due at step `k` (step 0 publishes everything).
    pub fn due(&self, k: u64) -> impl Iterator<Item = Stream> + '_ {
        Stream::ALL
            .into_iter()
            .filter(move |o| self.periods[*o as usize].is_some_and(|p| k.is_multiple_of(p)))
    }

    /// Simulation time of step `k` [ns].
    pub fn time_ns(&self, k: u64) -> i64 {
        k as i64 * self.step_ns
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_over_one_second() {
        let s = Schedule::new(100, [100, 100, 50, 10, 10, 10]);
        let mut counts = [0; Stream::COUNT];
        for k in 0..100 {
            for o in s.due(k) {
                counts[o as usize] += 1;
            }
        }
        assert_eq!(counts, [100, 100, 50, 10, 10, 10]);
        assert_eq!(s.time_ns(150), 1_500_000_000);
        let off = Schedule::new(100, [100, 100, 50, 10, 0, 0]);
        assert!((0..100).all(|k| {
            off.due(k)
                .all(|o| !matches!(o, Stream::Camera | Stream::Lidar))
        }));
    }
}
