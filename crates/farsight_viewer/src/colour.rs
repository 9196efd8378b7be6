//! Colours of the costmap: traversability at a glance, unknown ground left see-through.

/// RGBA of one cost: free (0) green, through yellow (0.5) to orange just below 1, lethal (1) pure red so that
/// it stands apart from the ramp; unknown (NaN) fully transparent.
pub fn cost_rgba(cost: f32) -> [u8; 4] {
    const FREE: [f32; 3] = [40.0, 200.0, 70.0];
    const MIDDLE: [f32; 3] = [240.0, 200.0, 40.0];
    const HIGH: [f32; 3] = [245.0, 120.0, 30.0];
    if cost.is_nan() {
        return [0, 0, 0, 0];
    }
    if cost >= 1.0 {
        return [255, 0, 0, 255];
    }
    let (from, to, t) = if cost < 0.5 {
        (FREE, MIDDLE, cost.max(0.0) / 0.5)
    } else {
        (MIDDLE, HIGH, (cost - 0.5) / 0.5)
    };
    let channel = |i: usize| (from[i] + (to[i] - from[i]) * t).round() as u8;
    [channel(0), channel(1), channel(2), 255]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lethal_red_free_green_unknown_transparent() {
        assert_eq!(cost_rgba(1.0), [255, 0, 0, 255]);
        let [r, g, b, a] = cost_rgba(0.0);
        assert!(
            g > r && g > b && a == 255,
            "free is green: {:?}",
            [r, g, b, a]
        );
        assert_eq!(cost_rgba(f32::NAN)[3], 0);
    }

    #[test]
    fn rising_cost_only_reddens() {
        // Red never falls and green never rises along the ramp, so a costlier cell never looks safer.
        let ramp: Vec<[u8; 4]> = (0..=100).map(|i| cost_rgba(i as f32 / 100.0)).collect();
        for pair in ramp.windows(2) {
            let (lo, hi) = (pair[0], pair[1]);
            assert!(hi[0] >= lo[0] && hi[1] <= lo[1] + 1, "{lo:?} -> {hi:?}");
            assert_eq!(hi[3], 255);
        }
    }
}
