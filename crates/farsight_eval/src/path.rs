//! The goal-conditioned metrics of Table II: where a path leaves the disc of radius H around the start, the
//! heading error between two paths there, and the Modified Hausdorff Distance between them.

/// A path counts as reaching the circle of radius H at a vertex at least H·(1 − this) from the start, so that
/// a path ending on the circle (as [`LocalPlanner`](crate::LocalPlanner)'s do) reaches it despite rounding.
pub const REACH_TOLERANCE: f64 = 1e-9;

/// Why a path metric is not defined.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PathError {
    #[error("the {0} path is empty")]
    Empty(&'static str),
    #[error("the {0} path has a non-finite coordinate")]
    NonFinite(&'static str),
    #[error("radius {0} m: must be finite and > 0")]
    Radius(f64),
    #[error("the {0} path does not reach the circle of radius H")]
    DidNotReach(&'static str),
}

/// A path cut where it first leaves the disc.
#[derive(Debug, Clone, PartialEq)]
pub struct Truncated {
    /// The path's vertices inside the disc, then the exit point (the whole path if it never leaves).
    pub path: Vec<[f64; 2]>,
    /// Where the path first reaches the circle, interpolated on the crossing segment; `None` if it never does.
    /// A path whose first vertex is already outside exits at that vertex.
    pub exit: Option<[f64; 2]>,
}

/// Modified Hausdorff Distance (Dubuisson & Jain, 1994) between two point sets:
/// max(mean over p ∈ a of min over q ∈ b of |p − q|, the same from b to a). Paths are compared by their
/// vertices, so both should be sampled about as densely (`TravelTime::trace` steps half a cell).
pub fn modified_hausdorff(a: &[[f64; 2]], b: &[[f64; 2]]) -> Result<f64, PathError> {
    check(a, "first")?;
    check(b, "second")?;
    let directed = |from: &[[f64; 2]], to: &[[f64; 2]]| {
        from.iter()
            .map(|&p| {
                to.iter()
                    .map(|&q| distance(p, q))
                    .fold(f64::INFINITY, f64::min)
            })
            .sum::<f64>()
            / from.len() as f64
    };
    Ok(directed(a, b).max(directed(b, a)))
}

/// `path` from its first vertex until it first reaches the circle of radius `radius` around `start` (see
/// [`REACH_TOLERANCE`]), with the exit point interpolated on the circle.
pub fn truncate_to_radius(
    path: &[[f64; 2]],
    start: [f64; 2],
    radius: f64,
) -> Result<Truncated, PathError> {
    if !(radius.is_finite() && radius > 0.0) {
        return Err(PathError::Radius(radius));
    }
    let reach = radius * (1.0 - REACH_TOLERANCE);
    let Some(i) = path.iter().position(|&p| distance(p, start) >= reach) else {
        return Ok(Truncated {
            path: path.to_vec(),
            exit: None,
        });
    };
    let exit = if i == 0 {
        path[0]
    } else {
        circle_crossing(path[i - 1], path[i], start, radius)
    };
    let mut inside = path[..i].to_vec();
    inside.push(exit);
    Ok(Truncated {
        path: inside,
        exit: Some(exit),
    })
}

/// The point where the segment from `inside` (within the circle) to `outside` meets the circle: the positive
/// root t of |u + t·v| = r with u = inside − centre, v = outside − inside, in its cancellation-free form, kept
/// on the segment for an `outside` that is only within [`REACH_TOLERANCE`] of the circle.
fn circle_crossing(inside: [f64; 2], outside: [f64; 2], centre: [f64; 2], r: f64) -> [f64; 2] {
    let u = [inside[0] - centre[0], inside[1] - centre[1]];
    let v = [outside[0] - inside[0], outside[1] - inside[1]];
    let a = v[0] * v[0] + v[1] * v[1];
    let b = 2.0 * (u[0] * v[0] + u[1] * v[1]);
    let c = (u[0] * u[0] + u[1] * u[1]) - r * r;
    let root = (b * b - 4.0 * a * c).max(0.0).sqrt();
    let t = if b >= 0.0 {
        -2.0 * c / (b + root)
    } else {
        (root - b) / (2.0 * a)
    };
    let t = t.clamp(0.0, 1.0);
    [inside[0] + t * v[0], inside[1] + t * v[1]]
}

/// The angle (radians, in [0, π]) between the directions from `start` to where `local` and `global` first
/// reach the circle of radius `radius`; [`PathError::DidNotReach`] names a path that stays inside.
pub fn heading_error(
    local: &[[f64; 2]],
    global: &[[f64; 2]],
    start: [f64; 2],
    radius: f64,
) -> Result<f64, PathError> {
    let exit = |path: &[[f64; 2]], name| {
        check(path, name)?;
        let p = truncate_to_radius(path, start, radius)?
            .exit
            .ok_or(PathError::DidNotReach(name))?;
        Ok::<_, PathError>([p[0] - start[0], p[1] - start[1]])
    };
    let (a, b) = (exit(local, "local")?, exit(global, "global")?);
    // atan2(cross, dot) is the unsigned angle without wrapping two headings.
    Ok((a[0] * b[1] - a[1] * b[0])
        .atan2(a[0] * b[0] + a[1] * b[1])
        .abs())
}

fn check(path: &[[f64; 2]], name: &'static str) -> Result<(), PathError> {
    if path.is_empty() {
        Err(PathError::Empty(name))
    } else if path.iter().flatten().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(PathError::NonFinite(name))
    }
}

pub(crate) fn distance(p: [f64; 2], q: [f64; 2]) -> f64 {
    (p[0] - q[0]).hypot(p[1] - q[1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// `n + 1` evenly spaced points from `a` to `b`.
    fn segment(a: [f64; 2], b: [f64; 2], n: usize) -> Vec<[f64; 2]> {
        (0..=n)
            .map(|k| {
                let t = k as f64 / n as f64;
                [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
            })
            .collect()
    }

    fn ray(start: [f64; 2], heading: f64, length: f64) -> Vec<[f64; 2]> {
        let end = [
            start[0] + length * heading.cos(),
            start[1] + length * heading.sin(),
        ];
        segment(start, end, 37)
    }

    #[test]
    fn heading_error_of_two_rays_is_their_angle() {
        let start = [3.0, -2.0];
        for (a, b) in [(0.3, 1.1), (-3.0, 3.0), (2.0, 2.0), (0.0, PI), (-0.5, 2.5)] {
            let error =
                heading_error(&ray(start, a, 14.0), &ray(start, b, 9.0), start, 8.0).unwrap();
            let d: f64 = a - b;
            let expected = d.sin().atan2(d.cos()).abs();
            assert!(
                (error - expected).abs() < 1e-12,
                "{a} {b}: {error} vs {expected}"
            );
        }
        let short = ray(start, 0.0, 5.0);
        assert_eq!(
            heading_error(&short, &ray(start, 1.0, 9.0), start, 8.0),
            Err(PathError::DidNotReach("local"))
        );
        assert_eq!(
            heading_error(&ray(start, 1.0, 9.0), &short, start, 8.0),
            Err(PathError::DidNotReach("global"))
        );
        assert_eq!(
            heading_error(&[], &short, start, 8.0),
            Err(PathError::Empty("local"))
        );
    }

    #[test]
    fn mhd_of_parallel_segments_is_their_offset() {
        let a = segment([0.0, 0.0], [10.0, 0.0], 40);
        let b = segment([0.0, 1.75], [10.0, 1.75], 40);
        assert_eq!(modified_hausdorff(&a, &b), Ok(1.75));
        assert_eq!(modified_hausdorff(&a, &a), Ok(0.0));
        // A point set and a lone point: the mean distance from the set (3.5 here) dominates the single one (0).
        let line = [[0.0, 0.0], [7.0, 0.0]];
        assert_eq!(modified_hausdorff(&line, &[[0.0, 0.0]]), Ok(3.5));
        assert_eq!(
            modified_hausdorff(&a, &[[f64::NAN, 0.0]]),
            Err(PathError::NonFinite("second"))
        );
    }

    #[test]
    fn truncation_exits_on_the_circle() {
        let start = [1.0, 2.0];
        // Along +x from the start, with vertices at 1 m: the exit of r = 4.5 is (5.5, 2).
        let path = segment(start, [11.0, 2.0], 10);
        let cut = truncate_to_radius(&path, start, 4.5).unwrap();
        let exit = cut.exit.unwrap();
        assert!(distance(exit, [5.5, 2.0]) < 1e-12, "{exit:?}");
        assert_eq!(cut.path.len(), 6);
        assert_eq!(cut.path[..5], path[..5]);
        // A diagonal crossing: the exit lies on the circle and on the crossing segment.
        let path = [start, [2.0, 3.0], [5.0, 7.0], [9.0, 9.0]];
        let exit = truncate_to_radius(&path, start, 3.0).unwrap().exit.unwrap();
        assert!((distance(exit, start) - 3.0).abs() < 1e-12);
        let (p, q) = (path[1], path[2]);
        let cross = (q[0] - p[0]) * (exit[1] - p[1]) - (q[1] - p[1]) * (exit[0] - p[0]);
        assert!(cross.abs() < 1e-12 && exit[0] > p[0] && exit[0] < q[0]);
        // A path that stays inside is returned whole, one that starts outside exits at once.
        let inside = truncate_to_radius(&path, start, 50.0).unwrap();
        assert_eq!((inside.path.as_slice(), inside.exit), (&path[..], None));
        let outside = truncate_to_radius(&path[2..], start, 3.0).unwrap();
        assert_eq!(outside.exit, Some(path[2]));
        assert_eq!(
            truncate_to_radius(&path, start, 0.0),
            Err(PathError::Radius(0.0))
        );
    }
}
