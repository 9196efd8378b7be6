//! Bad input gives a typed error, never a panic.

use farsight_fmm::{FmmError, Grid, Point, point_source_phi, travel_time, travel_time_from_point};

fn grid() -> Grid {
    Grid::new(20, 10, 1.0).unwrap()
}

fn point(x: f64, y: f64) -> Point {
    Point { x, y }
}

#[test]
fn grid_size_and_cell_size() {
    for (w, h) in [(0, 10), (10, 0), (usize::MAX, 2)] {
        assert_eq!(
            Grid::new(w, h, 1.0),
            Err(FmmError::GridSize {
                width: w,
                height: h
            })
        );
    }
    for dx in [0.0, -1.0, f64::INFINITY] {
        assert_eq!(Grid::new(5, 5, dx), Err(FmmError::CellSize(dx)));
    }
    assert!(matches!(Grid::new(5, 5, f64::NAN), Err(FmmError::CellSize(d)) if d.is_nan()));
}

#[test]
fn mismatched_sizes() {
    let g = grid();
    let phi = point_source_phi(&g, point(5.0, 5.0)).unwrap();
    assert_eq!(
        travel_time(&g, &[1.0; 199], &phi).unwrap_err(),
        FmmError::SizeMismatch {
            what: "speed",
            expected: 200,
            got: 199
        }
    );
    assert_eq!(
        travel_time(&g, &[1.0; 200], &phi[..10]).unwrap_err(),
        FmmError::SizeMismatch {
            what: "phi",
            expected: 200,
            got: 10
        }
    );
}

#[test]
fn nan_negative_or_infinite_speed() {
    let g = grid();
    for bad in [f64::NAN, -0.5, f64::INFINITY] {
        let mut speed = vec![1.0; 200];
        speed[37] = bad;
        match travel_time_from_point(&g, &speed, point(5.0, 5.0)) {
            Err(FmmError::Speed { index: 37, value }) => {
                assert!(value.is_nan() || value == bad)
            }
            other => panic!("speed {bad}: {other:?}"),
        }
    }
}

#[test]
fn non_finite_phi() {
    let g = grid();
    let mut phi = point_source_phi(&g, point(5.0, 5.0)).unwrap();
    phi[3] = f64::NAN;
    assert!(matches!(
        travel_time(&g, &[1.0; 200], &phi),
        Err(FmmError::Phi { index: 3, .. })
    ));
}

#[test]
fn source_without_a_zero_crossing() {
    let g = grid();
    assert_eq!(
        travel_time(&g, &[1.0; 200], &[1.0; 200]).unwrap_err(),
        FmmError::NoSource
    );
    // The zero level set lies only in impassable cells.
    let mut speed = vec![1.0; 200];
    for row in 3..8 {
        for col in 3..8 {
            speed[row * 20 + col] = 0.0;
        }
    }
    assert_eq!(
        travel_time_from_point(&g, &speed, point(5.0, 5.0)).unwrap_err(),
        FmmError::NoSource
    );
}

#[test]
fn source_outside_the_grid() {
    let g = grid();
    for (x, y) in [(-0.1, 5.0), (19.1, 5.0), (5.0, 9.5), (f64::NAN, 1.0)] {
        assert!(matches!(
            travel_time_from_point(&g, &[1.0; 200], point(x, y)),
            Err(FmmError::OutsideGrid { .. })
        ));
    }
}

#[test]
fn goals_outside_unreachable_or_impassable() {
    let g = grid();
    // Column 12 is a wall: everything right of it is unreachable.
    let mut speed = vec![1.0; 200];
    for row in 0..10 {
        speed[row * 20 + 12] = 0.0;
    }
    let field = travel_time_from_point(&g, &speed, point(4.0, 4.0)).unwrap();
    assert!(matches!(
        field.trace(point(25.0, 4.0)),
        Err(FmmError::OutsideGrid { .. })
    ));
    assert!(matches!(
        field.trace(point(f64::NAN, 4.0)),
        Err(FmmError::OutsideGrid { .. })
    ));
    assert_eq!(
        field.trace(point(16.0, 4.0)),
        Err(FmmError::Unreachable { x: 16.0, y: 4.0 })
    );
    assert_eq!(
        field.trace(point(12.2, 4.0)),
        Err(FmmError::Unreachable { x: 12.2, y: 4.0 })
    );
    assert!(field.trace(point(10.0, 9.0)).is_ok());
    // Goals behind the wall are left out, and a centre outside the grid gives none.
    let goals = field.circle_goals(point(4.0, 4.0), 10.0, 8, 0.0);
    assert!(!goals.is_empty() && goals.iter().all(|g| g.point.x < 11.5));
    assert!(
        field
            .circle_goals(point(-1.0, 4.0), 10.0, 8, 0.0)
            .is_empty()
    );
}
