//! Lockstep's input order. The simulator sends one step's odometry, IMU and LiDAR together, and the node's
//! subscriptions hand them over in whatever order their tasks run; the map depends on that order (a scan
//! placed before or after the odometry of its own stamp, a tyre label before or after the scan under it). In
//! lockstep they are held until the frame's FeatureMap and taken in stamp order, odometry first within a
//! stamp, then IMU, then LiDAR: the same map from the same inputs, whatever the timing.

/// Inputs held with their stamp and rank (the order within one stamp).
#[derive(Debug)]
pub struct StampOrder<T> {
    held: Vec<(i64, u8, T)>,
    /// At most this many held; beyond, the oldest go out without waiting (a FeatureMap that never comes).
    capacity: usize,
}

impl<T> StampOrder<T> {
    pub fn new(capacity: usize) -> Self {
        Self {
            held: Vec::new(),
            capacity,
        }
    }

    /// Holds `item`; returns what overflowed, oldest first.
    pub fn push(&mut self, stamp_ns: i64, rank: u8, item: T) -> Vec<T> {
        self.held.push((stamp_ns, rank, item));
        if self.held.len() <= self.capacity {
            return Vec::new();
        }
        self.sort();
        let over = self.held.len() - self.capacity;
        self.held.drain(..over).map(|(_, _, t)| t).collect()
    }

    /// Everything held stamped at or before `stamp_ns`, in (stamp, rank, arrival) order.
    pub fn through(&mut self, stamp_ns: i64) -> Vec<T> {
        self.sort();
        let n = self.held.partition_point(|(s, _, _)| *s <= stamp_ns);
        self.held.drain(..n).map(|(_, _, t)| t).collect()
    }

    /// Stable: equal stamps and ranks keep their arrival order.
    fn sort(&mut self) {
        self.held.sort_by_key(|(s, r, _)| (*s, *r));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inputs_come_out_in_stamp_then_rank_then_arrival_order() {
        let mut q = StampOrder::new(10);
        for (stamp, rank, name) in [
            (20, 2, "scan 20"),
            (10, 1, "imu 10"),
            (20, 0, "odom 20"),
            (10, 0, "odom 10"),
            (30, 0, "odom 30"),
            (20, 1, "imu 20 a"),
            (20, 1, "imu 20 b"),
        ] {
            assert!(q.push(stamp, rank, name).is_empty());
        }
        assert_eq!(
            q.through(20),
            [
                "odom 10", "imu 10", "odom 20", "imu 20 a", "imu 20 b", "scan 20"
            ]
        );
        assert!(q.through(25).is_empty());
        assert_eq!(q.through(30), ["odom 30"]);
    }

    #[test]
    fn beyond_its_capacity_the_oldest_go_out() {
        let mut q = StampOrder::new(2);
        assert!(q.push(30, 0, "c").is_empty());
        assert!(q.push(10, 0, "a").is_empty());
        assert_eq!(q.push(20, 0, "b"), ["a"]);
        assert_eq!(q.through(i64::MAX), ["b", "c"]);
    }
}
