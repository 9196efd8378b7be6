//! Features of a satellite GeoTIFF with the default DINOv2, timed, and their first three PCA channels as a
//! false-colour PNG:
//!
//!     ORT_DYLIB_PATH=.cache/onnxruntime/libonnxruntime.so.1.31.1 \
//!     cargo run --release -p farsight_satellite --example satellite_features -- IMAGE.tif OUT.png [THREADS]

use std::path::PathBuf;
use std::time::Instant;

use farsight_satellite::{FeatureParams, SatelliteImage, Vfm, satellite_features};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [image, png, rest @ ..] = &args[..] else {
        return Err("usage: satellite_features IMAGE.tif OUT.png [THREADS]".into());
    };
    let threads = rest.first().map_or(Ok(2), |t| t.parse())?;
    let model = PathBuf::from(".cache/models/dinov2_vits14_backbone.onnx");

    let t0 = Instant::now();
    let image = SatelliteImage::read(image.as_ref())?;
    let t1 = Instant::now();
    let mut vfm = Vfm::dinov2(&model, threads)?;
    let t2 = Instant::now();
    let mut last_tile = t2;
    let features = satellite_features(
        &image,
        &FeatureParams::default(),
        &mut vfm,
        &mut |done, total| {
            last_tile = Instant::now();
            eprint!("\rtile {done}/{total}");
        },
    )?;
    let t3 = Instant::now();
    let secs = |a: Instant, b: Instant| (b - a).as_secs_f64();
    let map = &features.map;
    eprintln!(
        "\n{}×{} px: read {:.2} s, model load {:.2} s, tiles {:.2} s, blend-to-pixels (PCA, upsample) {:.2} s; \
         total {:.2} s; explained variance of {} channels {:.3}",
        map.width,
        map.height,
        secs(t0, t1),
        secs(t1, t2),
        secs(t2, last_tile),
        secs(last_tile, t3),
        secs(t0, t3),
        map.dim,
        features.pca.explained_variance_ratio.iter().sum::<f64>()
    );

    // Channels 0..3 stretched over their 1st..99th percentiles.
    let stretch: Vec<(f32, f32)> = (0..3)
        .map(|d| {
            let mut v: Vec<f32> = map.data.iter().skip(d).step_by(map.dim).copied().collect();
            v.sort_by(f32::total_cmp);
            (v[v.len() / 100], v[v.len() * 99 / 100])
        })
        .collect();
    let out = image::RgbImage::from_fn(map.width as u32, map.height as u32, |x, y| {
        let f = map.at(x as usize, y as usize);
        image::Rgb(std::array::from_fn(|d| {
            let (lo, hi) = stretch[d];
            ((f[d] - lo) / (hi - lo) * 255.0).clamp(0.0, 255.0) as u8
        }))
    });
    out.save(png)?;
    Ok(())
}
