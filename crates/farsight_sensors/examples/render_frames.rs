//! Renders sample camera frames (and a top view of one LiDAR scan) of the default generated world into
//! `docs/img/`, so that a person can judge whether they look like trails in woods.
//!
//! `cargo run --release -p farsight_sensors --example render_frames`

#[path = "support/views.rs"]
mod views;

use std::path::PathBuf;
use std::time::Instant;

use farsight_sensors::{Camera, HitKind, Lidar, Scene};
use farsight_world::{WorldParams, generate};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let g = generate(&WorldParams::default())?;
    let scene = Scene::new(g.world.clone());
    let docs = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/img");
    std::fs::create_dir_all(&docs)?;
    let camera = Camera::default();
    for (name, pose) in views::views(&g) {
        let t = Instant::now();
        let frame = camera.render(&scene, &pose);
        println!(
            "{name}: {pose:?}, {:.0} ms",
            t.elapsed().as_secs_f64() * 1e3
        );
        let img =
            image::RgbImage::from_raw(frame.width, frame.height, frame.rgb).expect("rgb8 buffer");
        img.save(docs.join(format!("camera_{name}.png")))?;
        if name == "trail_forest" {
            save_lidar_top_view(
                &Lidar::default(),
                &scene,
                &pose,
                &docs.join("lidar_trail_forest.png"),
            )?;
        }
    }
    Ok(())
}

/// The scan seen from above, 0.1 m a pixel over ±40 m: ground grey by height, trunks red, crowns green.
fn save_lidar_top_view(
    lidar: &Lidar,
    scene: &Scene,
    pose: &farsight_sensors::Pose,
    path: &std::path::Path,
) -> image::ImageResult<()> {
    let n = 800u32;
    let mut img = image::RgbImage::from_pixel(n, n, image::Rgb([16, 16, 24]));
    for p in lidar.scan(scene, pose) {
        let (col, row) = (
            (p.y * -10.0 + n as f32 / 2.0) as i64,
            (p.x * -10.0 + n as f32 / 2.0) as i64,
        );
        if col < 0 || row < 0 || col >= n as i64 || row >= n as i64 {
            continue;
        }
        let c = match p.kind {
            HitKind::Trunk => [255, 60, 40],
            HitKind::Crown => [60, 200, 70],
            _ => {
                let g = (140.0 + 25.0 * p.z).clamp(40.0, 255.0) as u8;
                [g, g, g]
            }
        };
        img.put_pixel(col as u32, row as u32, image::Rgb(c));
    }
    img.save(path)
}
