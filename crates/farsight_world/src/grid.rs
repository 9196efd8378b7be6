//! A georeferenced raster in local ENU metres.

/// `width × height` cells of `resolution` metres, row-major, row 0 at the south edge `origin[1]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid<T> {
    pub width: usize,
    pub height: usize,
    /// Cell size [m].
    pub resolution: f64,
    /// ENU (x, y) of the south-west corner of cell (0, 0).
    pub origin: [f64; 2],
    pub data: Vec<T>,
}

impl<T: Clone> Grid<T> {
    pub fn filled(
        width: usize,
        height: usize,
        resolution: f64,
        origin: [f64; 2],
        value: T,
    ) -> Self {
        Self {
            width,
            height,
            resolution,
            origin,
            data: vec![value; width * height],
        }
    }
}

impl<T> Grid<T> {
    /// The cell (col, row) holding (x, y), if inside.
    pub fn cell_of(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let col = ((x - self.origin[0]) / self.resolution).floor();
        let row = ((y - self.origin[1]) / self.resolution).floor();
        (col >= 0.0 && row >= 0.0 && (col as usize) < self.width && (row as usize) < self.height)
            .then_some((col as usize, row as usize))
    }

    /// ENU centre of cell (col, row).
    pub fn center(&self, col: usize, row: usize) -> [f64; 2] {
        [
            self.origin[0] + (col as f64 + 0.5) * self.resolution,
            self.origin[1] + (row as f64 + 0.5) * self.resolution,
        ]
    }

    pub fn get(&self, col: usize, row: usize) -> Option<&T> {
        (col < self.width && row < self.height).then(|| &self.data[row * self.width + col])
    }

    pub fn get_mut(&mut self, col: usize, row: usize) -> Option<&mut T> {
        (col < self.width && row < self.height).then(|| &mut self.data[row * self.width + col])
    }

    pub fn at(&self, x: f64, y: f64) -> Option<&T> {
        self.cell_of(x, y).and_then(|(c, r)| self.get(c, r))
    }

    /// Extent in metres: (east-west, north-south).
    pub fn size_m(&self) -> [f64; 2] {
        [
            self.width as f64 * self.resolution,
            self.height as f64 * self.resolution,
        ]
    }
}

impl Grid<f32> {
    /// Bilinear interpolation between cell centres (clamped to the outer centres at the edges).
    pub fn bilinear(&self, x: f64, y: f64) -> Option<f64> {
        self.cell_of(x, y)?;
        let fx = ((x - self.origin[0]) / self.resolution - 0.5).clamp(0.0, (self.width - 1) as f64);
        let fy =
            ((y - self.origin[1]) / self.resolution - 0.5).clamp(0.0, (self.height - 1) as f64);
        let (c0, r0) = (fx.floor() as usize, fy.floor() as usize);
        let (c1, r1) = ((c0 + 1).min(self.width - 1), (r0 + 1).min(self.height - 1));
        let (tx, ty) = (fx - c0 as f64, fy - r0 as f64);
        let v = |c, r| f64::from(self.data[r * self.width + c]);
        let south = v(c0, r0) * (1.0 - tx) + v(c1, r0) * tx;
        let north = v(c0, r1) * (1.0 - tx) + v(c1, r1) * tx;
        Some(south * (1.0 - ty) + north * ty)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_and_bilinear_plane() {
        // z = 2x + 3y is reproduced exactly by bilinear interpolation inside the centres.
        let mut g = Grid::filled(10, 8, 0.5, [-2.0, 1.0], 0.0f32);
        for r in 0..8 {
            for c in 0..10 {
                let [x, y] = g.center(c, r);
                *g.get_mut(c, r).unwrap() = (2.0 * x + 3.0 * y) as f32;
            }
        }
        assert_eq!(g.cell_of(-2.0, 1.0), Some((0, 0)));
        assert_eq!(g.cell_of(2.99, 4.99), Some((9, 7)));
        assert_eq!(g.cell_of(3.0, 1.0), None);
        let z = g.bilinear(0.3, 2.2).unwrap();
        assert!((z - (0.6 + 6.6)).abs() < 1e-5, "{z}");
    }
}
