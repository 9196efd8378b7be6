//! Latest wins where a backlog can build (without lockstep). One map update takes 0.1–0.25 s while LiDAR
//! scans and FeatureMaps keep coming; taken one by one in arrival order, a burst of them would be mapped long
//! after it was news, each stale scan delaying the newest. So everything waiting is taken at once, and a
//! scan or FeatureMap superseded by a newer one of its kind in the same batch is dropped. Odometry and IMU
//! samples are never dropped: the pose history and the vibration spectrum need every one.

/// Drops from `batch` each item that a later item of the same kind supersedes (`kind` gives `None` for an
/// item that is never superseded), keeping the others in order; returns how many were dropped.
pub fn keep_newest<T, K: PartialEq>(batch: &mut Vec<T>, kind: impl Fn(&T) -> Option<K>) -> usize {
    let mut seen: Vec<K> = Vec::new();
    // From the newest back: an item is kept if no later one of its kind was seen.
    let keep: Vec<bool> = batch
        .iter()
        .rev()
        .map(|item| match kind(item) {
            None => true,
            Some(k) if seen.contains(&k) => false,
            Some(k) => {
                seen.push(k);
                true
            }
        })
        .collect();
    let before = batch.len();
    let mut keep = keep.into_iter().rev();
    batch.retain(|_| keep.next().unwrap_or(true));
    before - batch.len()
}

#[cfg(test)]
mod tests {
    use super::keep_newest;

    /// Odometry `o`, IMU `i`, LiDAR `p`, features `f`, numbered by arrival.
    fn kind(item: &&str) -> Option<char> {
        let k = item.chars().next().unwrap();
        matches!(k, 'p' | 'f').then_some(k)
    }

    #[test]
    fn only_the_newest_scan_and_features_of_a_batch_are_kept_and_every_pose_and_imu_sample() {
        let mut batch = vec!["o1", "p1", "i1", "p2", "f1", "o2", "f2", "i2", "p3"];
        assert_eq!(keep_newest(&mut batch, kind), 3);
        assert_eq!(batch, ["o1", "i1", "o2", "f2", "i2", "p3"]);
    }

    #[test]
    fn a_batch_without_a_superseded_item_is_left_as_it_is() {
        let mut batch = vec!["f1", "o1", "p1", "i1"];
        assert_eq!(keep_newest(&mut batch, kind), 0);
        assert_eq!(batch, ["f1", "o1", "p1", "i1"]);
        let mut empty: Vec<&str> = Vec::new();
        assert_eq!(keep_newest(&mut empty, kind), 0);
    }
}
