//! Where a north-up raster's pixels are on the Earth.
//!
//! Pixel coordinates are continuous `[col, row]`: pixel (0, 0) covers [0, 1)², so its centre is (0.5, 0.5).
//! Model coordinates (the CRS's own units) are an axis-aligned affine of them; the CRS turns those into WGS84.
//! A local ENU view (any [`EnuFrame`]) goes through WGS84 exactly, on the level surface through the frame's
//! origin, so drive logs registered by GPS and satellite pixels meet in the same metres.

use farsight_vehicle::geodesy::{EnuFrame, Geodetic};
use farsight_world::{GeoOrigin, Grid};

/// The sphere radius EPSG:3857 projects WGS84 latitude and longitude with (the WGS84 semi-major axis).
pub const WEB_MERCATOR_R: f64 = 6_378_137.0;

/// The coordinate reference system of a raster's model coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Crs {
    /// Local ENU metres (x east, y north) in the tangent plane at an origin: the simulator's products.
    LocalEnu(GeoOrigin),
    /// EPSG:3857 Web Mercator metres: WGS84 latitude and longitude through the spherical Mercator formulas.
    WebMercator,
    /// EPSG:4326: x is longitude, y latitude, in degrees.
    Geographic,
}

/// A north-up raster's georeference: model coordinates = `(west + col·scale[0], north − row·scale[1])`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Georef {
    pub crs: Crs,
    /// Model coordinates of the outer north-west corner of pixel (0, 0).
    pub west: f64,
    pub north: f64,
    /// Model units per pixel along a row (east) and down a column (south), both positive.
    pub scale: [f64; 2],
    pub width: u32,
    pub height: u32,
}

impl Georef {
    /// A simulator raster on `grid`'s cells, north row first (as `write_grid_geotiff` writes one; the satellite
    /// image too when it has the grid's resolution).
    pub fn of_grid<T>(origin: GeoOrigin, grid: &Grid<T>) -> Self {
        Self {
            crs: Crs::LocalEnu(origin),
            west: grid.origin[0],
            north: grid.origin[1] + grid.size_m()[1],
            scale: [grid.resolution; 2],
            width: grid.width as u32,
            height: grid.height as u32,
        }
    }

    /// Pixel → model coordinates.
    pub fn pixel_to_model(&self, [col, row]: [f64; 2]) -> [f64; 2] {
        [
            self.west + col * self.scale[0],
            self.north - row * self.scale[1],
        ]
    }

    /// Model coordinates → pixel.
    pub fn model_to_pixel(&self, [x, y]: [f64; 2]) -> [f64; 2] {
        [
            (x - self.west) / self.scale[0],
            (self.north - y) / self.scale[1],
        ]
    }

    /// Pixel → WGS84. Web Mercator and geographic pixels lie on the ellipsoid (altitude 0); local ENU pixels
    /// lie in their tangent plane, so their altitude grows with the distance from the origin.
    pub fn pixel_to_geodetic(&self, pixel: [f64; 2]) -> Geodetic {
        let [x, y] = self.pixel_to_model(pixel);
        match self.crs {
            Crs::LocalEnu(origin) => EnuFrame::new(origin).enu_to_geodetic([x, y, 0.0]),
            Crs::WebMercator => Geodetic {
                latitude_deg: (y / WEB_MERCATOR_R).sinh().atan().to_degrees(),
                longitude_deg: (x / WEB_MERCATOR_R).to_degrees(),
                altitude_m: 0.0,
            },
            Crs::Geographic => Geodetic {
                latitude_deg: y,
                longitude_deg: x,
                altitude_m: 0.0,
            },
        }
    }

    /// WGS84 → pixel (the altitude only matters for local ENU, where the point is projected along the
    /// origin's up axis onto the tangent plane).
    pub fn geodetic_to_pixel(&self, p: Geodetic) -> [f64; 2] {
        let model = match self.crs {
            Crs::LocalEnu(origin) => {
                let [e, n, _] = EnuFrame::new(origin).geodetic_to_enu(p);
                [e, n]
            }
            Crs::WebMercator => {
                let lat = p.latitude_deg.to_radians();
                [
                    WEB_MERCATOR_R * p.longitude_deg.to_radians(),
                    WEB_MERCATOR_R * lat.tan().asinh(),
                ]
            }
            Crs::Geographic => [p.longitude_deg, p.latitude_deg],
        };
        self.model_to_pixel(model)
    }

    /// The centre of the raster in WGS84.
    pub fn centre(&self) -> Geodetic {
        self.pixel_to_geodetic([0.5 * f64::from(self.width), 0.5 * f64::from(self.height)])
    }

    /// Pixel → east and north metres in `frame`.
    ///
    /// A local ENU raster seen in its own frame is the plain affine of its sidecar; anything else goes
    /// through WGS84, with ground points at the frame origin's ellipsoid height (the pixels of a Web
    /// Mercator or geographic image carry no height) or, for a local ENU raster, in its tangent plane.
    pub fn pixel_to_enu(&self, frame: &EnuFrame, pixel: [f64; 2]) -> [f64; 2] {
        if self.is_plane_of(frame) {
            return self.pixel_to_model(pixel);
        }
        let mut p = self.pixel_to_geodetic(pixel);
        if !matches!(self.crs, Crs::LocalEnu(_)) {
            p.altitude_m = frame.origin().altitude_m;
        }
        let [e, n, _] = frame.geodetic_to_enu(p);
        [e, n]
    }

    /// East and north metres in `frame` → pixel: the exact inverse of [`Georef::pixel_to_enu`].
    ///
    /// Solved by Newton steps with the Jacobian at the raster's centre: the map is affine to within a
    /// few 1e-4 over any image, so each step gains about four digits and three or four reach 1e-12 px.
    pub fn enu_to_pixel(&self, frame: &EnuFrame, enu: [f64; 2]) -> [f64; 2] {
        if self.is_plane_of(frame) {
            return self.model_to_pixel(enu);
        }
        let inverse = self.inverse_jacobian(frame);
        let mut pixel = [0.5 * f64::from(self.width), 0.5 * f64::from(self.height)];
        for _ in 0..20 {
            let at = self.pixel_to_enu(frame, pixel);
            let r = [enu[0] - at[0], enu[1] - at[1]];
            let step = [
                inverse[0][0] * r[0] + inverse[0][1] * r[1],
                inverse[1][0] * r[0] + inverse[1][1] * r[1],
            ];
            pixel = [pixel[0] + step[0], pixel[1] + step[1]];
            if step[0].abs().max(step[1].abs()) < 1e-12 {
                break;
            }
        }
        pixel
    }

    /// Ground size [m] of one pixel at the raster's centre: `[east-west, north-south]`.
    ///
    /// Exact on the WGS84 ellipsoid, so a Web Mercator pixel measures `scale·cos(lat)` only to within the
    /// ellipsoid's 0.3–0.7 % (EPSG:3857 puts ellipsoidal coordinates through spherical formulas).
    pub fn pixel_size_m(&self) -> [f64; 2] {
        if let Crs::LocalEnu(_) = self.crs {
            return self.scale;
        }
        let frame = EnuFrame::new(self.centre());
        let [c, r] = [0.5 * f64::from(self.width), 0.5 * f64::from(self.height)];
        let metres = |a: [f64; 2], b: [f64; 2]| {
            let (a, b) = (self.pixel_to_enu(&frame, a), self.pixel_to_enu(&frame, b));
            (a[0] - b[0]).hypot(a[1] - b[1])
        };
        [
            metres([c - 0.5, r], [c + 0.5, r]),
            metres([c, r - 0.5], [c, r + 0.5]),
        ]
    }

    /// True when `frame` is the tangent frame this local ENU raster is drawn in.
    fn is_plane_of(&self, frame: &EnuFrame) -> bool {
        matches!(self.crs, Crs::LocalEnu(o) if Geodetic::from(o) == frame.origin())
    }

    /// Inverse of d(enu)/d(pixel) at the raster's centre, by central differences over one pixel.
    fn inverse_jacobian(&self, frame: &EnuFrame) -> [[f64; 2]; 2] {
        let [c, r] = [0.5 * f64::from(self.width), 0.5 * f64::from(self.height)];
        let d = |a: [f64; 2], b: [f64; 2]| {
            let (a, b) = (self.pixel_to_enu(frame, a), self.pixel_to_enu(frame, b));
            [a[0] - b[0], a[1] - b[1]]
        };
        let dc = d([c + 0.5, r], [c - 0.5, r]);
        let dr = d([c, r + 0.5], [c, r - 0.5]);
        // Columns of the Jacobian are d(enu)/dcol and d(enu)/drow.
        let det = dc[0] * dr[1] - dr[0] * dc[1];
        [[dr[1] / det, -dr[0] / det], [-dc[1] / det, dc[0] / det]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mercator() -> Georef {
        Georef {
            crs: Crs::WebMercator,
            west: 14_321_853.115_736_904,
            north: 4_533_021.525_424_092,
            scale: [0.597_164_034_843_444_8; 2],
            width: 1024,
            height: 1024,
        }
    }

    fn local() -> Georef {
        Georef {
            crs: Crs::LocalEnu(GeoOrigin {
                latitude_deg: 40.465,
                longitude_deg: -79.787,
                altitude_m: 300.0,
            }),
            west: -256.0,
            north: 200.0,
            scale: [0.5, 0.5],
            width: 1024,
            height: 800,
        }
    }

    fn geographic() -> Georef {
        Georef {
            crs: Crs::Geographic,
            west: -79.8,
            north: 40.5,
            scale: [1e-5, 1e-5],
            width: 2000,
            height: 1500,
        }
    }

    const PIXELS: [[f64; 2]; 5] = [
        [0.0, 0.0],
        [0.5, 0.5],
        [1023.7, 11.2],
        [512.0, 512.0],
        [3.25, 799.9],
    ];

    /// Worst round-trip error [px] over `PIXELS`.
    fn worst(g: &Georef, there_and_back: impl Fn([f64; 2]) -> [f64; 2]) -> f64 {
        let err = |p: [f64; 2]| {
            let back = there_and_back(p);
            (back[0] - p[0]).abs().max((back[1] - p[1]).abs())
        };
        let e = PIXELS.map(err).into_iter().fold(0.0, f64::max);
        eprintln!("{:?}: worst round trip {e:.1e} px", g.crs);
        e
    }

    // f64 itself resolves absolute positions only to ~2e-9 m (Mercator metres near 1.4e7, ECEF near 6.4e6,
    // degrees near 125), i.e. a few 1e-9 px: that, not the formulas, bounds the round trips.
    const ROUND_TRIP_PX: f64 = 1e-8;

    #[test]
    fn geodetic_round_trips() {
        for g in [mercator(), local(), geographic()] {
            let e = worst(&g, |p| g.geodetic_to_pixel(g.pixel_to_geodetic(p)));
            assert!(e < ROUND_TRIP_PX, "{:?}: {e:e} px", g.crs);
        }
    }

    #[test]
    fn enu_round_trips_in_foreign_frames() {
        for g in [mercator(), local(), geographic()] {
            // A frame 300 m off the image's centre and 50 m higher: the general path through WGS84.
            let mut o = g.pixel_to_geodetic([100.0, 700.0]);
            o.altitude_m += 50.0;
            let frame = EnuFrame::new(o);
            let e = worst(&g, |p| g.enu_to_pixel(&frame, g.pixel_to_enu(&frame, p)));
            assert!(e < ROUND_TRIP_PX, "{:?}: {e:e} px", g.crs);
        }
    }

    #[test]
    fn local_enu_in_its_own_frame_is_the_sidecar_affine() {
        let g = local();
        let Crs::LocalEnu(origin) = g.crs else {
            unreachable!()
        };
        let frame = EnuFrame::new(origin);
        assert_eq!(g.pixel_to_enu(&frame, [0.5, 0.5]), [-255.75, 199.75]);
        assert_eq!(g.enu_to_pixel(&frame, [0.0, 0.0]), [512.0, 400.0]);
        assert_eq!(g.pixel_size_m(), [0.5, 0.5]);
        // Through WGS84 the same point lands within a micrometre of the affine.
        let p = g.pixel_to_geodetic([1000.0, 20.0]);
        let [e, n, u] = frame.geodetic_to_enu(p);
        assert!((e - 244.0).abs() < 1e-6 && (n - 190.0).abs() < 1e-6 && u.abs() < 1e-6);
    }

    #[test]
    fn geographic_pixel_size_is_the_ellipsoid_arc() {
        let g = geographic();
        let lat = g.centre().latitude_deg.to_radians();
        let (a, e2) = (
            farsight_vehicle::geodesy::WGS84_A,
            farsight_vehicle::geodesy::WGS84_E2,
        );
        let w = (1.0 - e2 * lat.sin().powi(2)).sqrt();
        // Parallel and meridian arcs of 1e-5 degree.
        let east = a / w * lat.cos() * 1e-5_f64.to_radians();
        let north = a * (1.0 - e2) / w.powi(3) * 1e-5_f64.to_radians();
        let [sx, sy] = g.pixel_size_m();
        assert!((sx - east).abs() < 1e-9 && (sy - north).abs() < 1e-9);
    }
}
