//! The BEV map: a square of cells in the odom frame around the vehicle holding, per cell, the EMA of its
//! residual descriptors, the LiDAR height span, and the cached GP cost. It scrolls by whole cells: cells that
//! leave are forgotten, cells that enter are unknown; nothing is resampled.

/// Cell (i, j) is column i along odom x and row j along odom y; it covers
/// [(origin_i + i)·res, (origin_i + i + 1)·res) × [(origin_j + j)·res, …). Index j·side + i (CostMap order).
#[derive(Debug, Clone)]
pub struct Grid {
    pub side: usize,
    pub resolution: f64,
    /// Odom cell index of cell (0, 0).
    pub origin: [i64; 2],
    pub dims: usize,
    /// side²·dims descriptor values; meaningful where `known`.
    pub descriptors: Vec<f32>,
    pub known: Vec<bool>,
    /// Lowest and highest LiDAR return in the cell (odom z) since it entered the map.
    pub z_min: Vec<f32>,
    pub z_max: Vec<f32>,
    /// The GP's clamped mean + risk·std for the cell's descriptor, and the GP version it came from (0: none).
    pub cost: Vec<f32>,
    pub version: Vec<u32>,
    /// The descriptor changed since the cell was last predicted.
    pub dirty: Vec<bool>,
}

/// Moves the cells of a side×side layer (`per` values each) by (dx, dy) cells: new (i, j) = old (i+dx, j+dy).
fn shift<T: Copy>(layer: &mut Vec<T>, side: usize, per: usize, dx: i64, dy: i64, fill: T) {
    let mut out = vec![fill; layer.len()];
    let s = side as i64;
    for j in 0..s {
        let oj = j + dy;
        if !(0..s).contains(&oj) {
            continue;
        }
        // The run of columns whose source is inside the old map.
        let (i0, i1) = ((-dx).max(0), (s - dx).min(s));
        if i0 >= i1 {
            continue;
        }
        let dst = ((j * s + i0) as usize) * per;
        let src = ((oj * s + i0 + dx) as usize) * per;
        let len = ((i1 - i0) as usize) * per;
        out[dst..dst + len].copy_from_slice(&layer[src..src + len]);
    }
    *layer = out;
}

impl Grid {
    pub fn new(side: usize, resolution: f64, dims: usize) -> Self {
        let n = side * side;
        Self {
            side,
            resolution,
            origin: [0, 0],
            dims,
            descriptors: vec![0.0; n * dims],
            known: vec![false; n],
            z_min: vec![f32::INFINITY; n],
            z_max: vec![f32::NEG_INFINITY; n],
            cost: vec![f32::NAN; n],
            version: vec![0; n],
            dirty: vec![false; n],
        }
    }

    /// The cell index holding odom point (x, y), if inside the map. In f64, so that a finite but huge
    /// coordinate (a LiDAR return or a pose from a broken driver) is off the map instead of an overflow.
    pub fn index(&self, x: f64, y: f64) -> Option<usize> {
        let i = (x / self.resolution).floor() - self.origin[0] as f64;
        let j = (y / self.resolution).floor() - self.origin[1] as f64;
        let s = self.side as f64;
        ((0.0..s).contains(&i) && (0.0..s).contains(&j))
            .then(|| j as usize * self.side + i as usize)
    }

    /// Odom position of the map's lower-left corner.
    pub fn origin_m(&self) -> [f64; 2] {
        [
            self.origin[0] as f64 * self.resolution,
            self.origin[1] as f64 * self.resolution,
        ]
    }

    /// Scrolls so that the vehicle at odom (x, y) is in the centre cell.
    pub fn centre_on(&mut self, x: f64, y: f64) {
        let half = (self.side / 2) as i64;
        // Clamped well inside i64 so that the shift below cannot overflow; any jump beyond the map's side
        // empties it all the same.
        const FAR_CELLS: f64 = (1u64 << 52) as f64;
        let cell =
            |v: f64| (v / self.resolution).floor().clamp(-FAR_CELLS, FAR_CELLS) as i64 - half;
        let target = [cell(x), cell(y)];
        let (dx, dy) = (target[0] - self.origin[0], target[1] - self.origin[1]);
        if dx == 0 && dy == 0 {
            return;
        }
        let (s, d) = (self.side, self.dims);
        shift(&mut self.descriptors, s, d, dx, dy, 0.0);
        shift(&mut self.known, s, 1, dx, dy, false);
        shift(&mut self.z_min, s, 1, dx, dy, f32::INFINITY);
        shift(&mut self.z_max, s, 1, dx, dy, f32::NEG_INFINITY);
        shift(&mut self.cost, s, 1, dx, dy, f32::NAN);
        shift(&mut self.version, s, 1, dx, dy, 0);
        shift(&mut self.dirty, s, 1, dx, dy, false);
        self.origin = target;
    }

    pub fn descriptor(&self, cell: usize) -> &[f32] {
        &self.descriptors[cell * self.dims..(cell + 1) * self.dims]
    }

    /// Blends a scan's mean descriptor into the cell: the first one is taken as is, later ones by EMA.
    pub fn blend(&mut self, cell: usize, mean: &[f32], alpha: f32) {
        let d = &mut self.descriptors[cell * self.dims..(cell + 1) * self.dims];
        if self.known[cell] {
            for (v, m) in d.iter_mut().zip(mean) {
                *v += alpha * (m - *v);
            }
        } else {
            d.copy_from_slice(mean);
            self.known[cell] = true;
        }
        self.dirty[cell] = true;
    }

    pub fn add_height(&mut self, cell: usize, z: f32) {
        self.z_min[cell] = self.z_min[cell].min(z);
        self.z_max[cell] = self.z_max[cell].max(z);
    }

    /// The cell's LiDAR height span (max − min), 0 without returns.
    pub fn step(&self, cell: usize) -> f32 {
        (self.z_max[cell] - self.z_min[cell]).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scrolling_keeps_each_cell_at_its_odom_position() {
        let mut g = Grid::new(10, 0.5, 2);
        g.centre_on(0.0, 0.0);
        assert_eq!(g.origin, [-5, -5]);
        // Mark odom (1.2, -0.3) and (-2.4, 2.1).
        let a = g.index(1.2, -0.3).unwrap();
        let b = g.index(-2.4, 2.1).unwrap();
        g.blend(a, &[1.0, 2.0], 1.0);
        g.add_height(b, 3.0);
        // Drive 2.1 m east and 1.0 m north: the origin moves by (4, 2) cells.
        g.centre_on(2.1, 1.0);
        assert_eq!(g.origin, [-1, -3]);
        let a2 = g.index(1.2, -0.3).unwrap();
        assert!(g.known[a2]);
        assert_eq!(g.descriptor(a2), &[1.0, 2.0]);
        // (-2.4, 2.1) is now left of the map (x cell −5 < −1): gone, and nothing else holds it.
        assert!(g.index(-2.4, 2.1).is_none());
        assert_eq!(g.known.iter().filter(|k| **k).count(), 1);
        assert!(g.z_max.iter().all(|z| *z == f32::NEG_INFINITY));
        // Driving back: the cell that left comes back unknown.
        g.centre_on(0.0, 0.0);
        let b2 = g.index(-2.4, 2.1).unwrap();
        assert!(!g.known[b2] && g.step(b2) == 0.0);
        assert_eq!(g.descriptor(g.index(1.2, -0.3).unwrap()), &[1.0, 2.0]);
    }

    /// Finite but huge coordinates are off the map, and a pose out there scrolls the map empty; neither
    /// overflows (the i64 arithmetic did).
    #[test]
    fn huge_coordinates_are_off_the_map_and_do_not_overflow() {
        let mut g = Grid::new(10, 0.5, 1);
        g.centre_on(0.0, 0.0);
        let a = g.index(0.3, 0.3).unwrap();
        g.blend(a, &[1.0], 1.0);
        for (x, y) in [
            (1e30, 0.0),
            (-1e30, 0.0),
            (0.0, f64::MAX),
            (f64::MIN, f64::MIN),
        ] {
            assert_eq!(g.index(x, y), None, "({x}, {y})");
        }
        g.centre_on(1e300, -1e300);
        g.centre_on(0.0, 0.0);
        assert_eq!(g.origin, [-5, -5]);
        assert!(g.known.iter().all(|k| !k), "the map came back empty");
    }

    #[test]
    fn ema_blends_later_scans() {
        let mut g = Grid::new(4, 1.0, 1);
        g.blend(0, &[1.0], 0.25);
        g.blend(0, &[3.0], 0.25);
        assert_eq!(g.descriptor(0), &[1.5]);
    }
}
