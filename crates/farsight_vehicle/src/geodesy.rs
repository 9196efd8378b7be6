//! WGS84 geodesy: geodetic ↔ ECEF ↔ local ENU, exact on the ellipsoid (no flat-earth shortcut), so that GPS
//! fixes, GPS goals and the offline registration of drive logs into the satellite frame agree to the millimetre
//! over the few kilometres a course spans.
//!
//! Usable on its own: `frontier_selector` turns GPS goals into local ENU with [`EnuFrame::geodetic_to_enu`].

use farsight_world::GeoOrigin;

/// WGS84 semi-major axis [m].
pub const WGS84_A: f64 = 6_378_137.0;
/// WGS84 flattening.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
/// WGS84 semi-minor axis [m].
pub const WGS84_B: f64 = WGS84_A * (1.0 - WGS84_F);
/// WGS84 first eccentricity squared.
pub const WGS84_E2: f64 = WGS84_F * (2.0 - WGS84_F);

/// A point on or near the Earth: latitude and longitude in degrees, height above the ellipsoid in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geodetic {
    pub latitude_deg: f64,
    pub longitude_deg: f64,
    pub altitude_m: f64,
}

impl From<GeoOrigin> for Geodetic {
    fn from(o: GeoOrigin) -> Self {
        Self {
            latitude_deg: o.latitude_deg,
            longitude_deg: o.longitude_deg,
            altitude_m: o.altitude_m,
        }
    }
}

/// Geodetic → Earth-centred, Earth-fixed Cartesian [m].
pub fn geodetic_to_ecef(p: Geodetic) -> [f64; 3] {
    let (sin_lat, cos_lat) = p.latitude_deg.to_radians().sin_cos();
    let (sin_lon, cos_lon) = p.longitude_deg.to_radians().sin_cos();
    // Prime-vertical radius of curvature.
    let n = WGS84_A / (1.0 - WGS84_E2 * sin_lat * sin_lat).sqrt();
    let h = p.altitude_m;
    [
        (n + h) * cos_lat * cos_lon,
        (n + h) * cos_lat * sin_lon,
        (n * (1.0 - WGS84_E2) + h) * sin_lat,
    ]
}

/// ECEF → geodetic, with Heikkinen's closed form (exact, no iteration, valid from the Earth's core to orbit
/// except on the polar axis itself, where the longitude is undefined and reported as 0).
pub fn ecef_to_geodetic([x, y, z]: [f64; 3]) -> Geodetic {
    let (a, b, e2) = (WGS84_A, WGS84_B, WGS84_E2);
    let ep2 = (a * a - b * b) / (b * b);
    let p = x.hypot(y);
    let f = 54.0 * b * b * z * z;
    let g = p * p + (1.0 - e2) * z * z - e2 * (a * a - b * b);
    let c = e2 * e2 * f * p * p / (g * g * g);
    let s = (1.0 + c + (c * c + 2.0 * c).sqrt()).cbrt();
    let k = s + 1.0 + 1.0 / s;
    let pp = f / (3.0 * k * k * g * g);
    let q = (1.0 + 2.0 * e2 * e2 * pp).sqrt();
    let r0 = -(pp * e2 * p) / (1.0 + q)
        + (0.5 * a * a * (1.0 + 1.0 / q)
            - pp * (1.0 - e2) * z * z / (q * (1.0 + q))
            - 0.5 * pp * p * p)
            .max(0.0)
            .sqrt();
    let t = p - e2 * r0;
    let u = t.hypot(z);
    let v = (t * t + (1.0 - e2) * z * z).sqrt();
    let z0 = b * b * z / (a * v);
    Geodetic {
        latitude_deg: (z + ep2 * z0).atan2(p).to_degrees(),
        longitude_deg: y.atan2(x).to_degrees(),
        altitude_m: u * (1.0 - b * b / (a * v)),
    }
}

/// A local east-north-up tangent frame at a geodetic origin: the world's local metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnuFrame {
    origin: Geodetic,
    origin_ecef: [f64; 3],
    /// Rows are the east, north and up unit vectors in ECEF.
    rot: [[f64; 3]; 3],
}

impl EnuFrame {
    pub fn new(origin: impl Into<Geodetic>) -> Self {
        let origin = origin.into();
        let (sin_lat, cos_lat) = origin.latitude_deg.to_radians().sin_cos();
        let (sin_lon, cos_lon) = origin.longitude_deg.to_radians().sin_cos();
        Self {
            origin,
            origin_ecef: geodetic_to_ecef(origin),
            rot: [
                [-sin_lon, cos_lon, 0.0],
                [-sin_lat * cos_lon, -sin_lat * sin_lon, cos_lat],
                [cos_lat * cos_lon, cos_lat * sin_lon, sin_lat],
            ],
        }
    }

    pub fn origin(&self) -> Geodetic {
        self.origin
    }

    /// ECEF → local ENU [m].
    pub fn ecef_to_enu(&self, ecef: [f64; 3]) -> [f64; 3] {
        let d = [
            ecef[0] - self.origin_ecef[0],
            ecef[1] - self.origin_ecef[1],
            ecef[2] - self.origin_ecef[2],
        ];
        self.rot
            .map(|row| row[0] * d[0] + row[1] * d[1] + row[2] * d[2])
    }

    /// Local ENU [m] → ECEF.
    pub fn enu_to_ecef(&self, enu: [f64; 3]) -> [f64; 3] {
        let r = &self.rot;
        std::array::from_fn(|i| {
            self.origin_ecef[i] + r[0][i] * enu[0] + r[1][i] * enu[1] + r[2][i] * enu[2]
        })
    }

    /// Local ENU [m] → geodetic (what a GPS receiver at that point reports).
    pub fn enu_to_geodetic(&self, enu: [f64; 3]) -> Geodetic {
        ecef_to_geodetic(self.enu_to_ecef(enu))
    }

    /// Geodetic → local ENU [m] (a GPS goal or fix in the world's metres).
    pub fn geodetic_to_enu(&self, p: Geodetic) -> [f64; 3] {
        self.ecef_to_enu(geodetic_to_ecef(p))
    }
}
