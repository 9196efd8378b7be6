//! Renders the default world's satellite image and true cost map into `docs/img/` (and, with a directory
//! argument, every product into it), printing how long each step took.
//!
//! `cargo run --release -p farsight_world --example render_world [-- OUT_DIR]`

use std::path::PathBuf;
use std::time::Instant;

use farsight_world::products::{self, SatelliteParams};
use farsight_world::{WorldParams, generate, truth};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let params = WorldParams::default();
    let t = Instant::now();
    let g = generate(&params)?;
    println!(
        "generate {}×{} cells: {:.2} s, {} trees, {} trails",
        g.world.heights.width,
        g.world.heights.height,
        t.elapsed().as_secs_f64(),
        g.world.trees.all().len(),
        g.trails.trails.len()
    );
    let t = Instant::now();
    let sat = products::satellite_image(&g.world, &SatelliteParams::default());
    println!(
        "satellite {}×{}: {:.2} s",
        sat.width(),
        sat.height(),
        t.elapsed().as_secs_f64()
    );
    let t = Instant::now();
    let cost = truth::true_cost(&g.world, params.lethal_slope_rad);
    println!("true cost: {:.2} s", t.elapsed().as_secs_f64());
    let docs = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/img");
    std::fs::create_dir_all(&docs)?;
    products::write_png(&docs.join("world_satellite.png"), &sat)?;
    products::write_png(
        &docs.join("world_truecost.png"),
        &products::cost_image(&cost),
    )?;
    if let Some(dir) = std::env::args().nth(1).map(PathBuf::from) {
        std::fs::create_dir_all(&dir)?;
        products::write_satellite_geotiff(&dir.join("satellite.tif"), &g.world, &sat)?;
        products::write_grid_geotiff(
            &dir.join("dem.tif"),
            &g.world.heights,
            g.world.origin,
            "height_m",
        )?;
        products::write_grid_geotiff(
            &dir.join("true_cost.tif"),
            &cost,
            g.world.origin,
            "true_cost",
        )?;
        let autumn = SatelliteParams {
            season: products::Season::Autumn,
            ..SatelliteParams::default()
        };
        products::write_png(
            &dir.join("satellite_autumn.png"),
            &products::satellite_image(&g.world, &autumn),
        )?;
        let winter = SatelliteParams {
            season: products::Season::Winter,
            appearance_seed: Some(7),
            canopy_change: 0.1,
            ..SatelliteParams::default()
        };
        products::write_png(
            &dir.join("satellite_winter.png"),
            &products::satellite_image(&g.world, &winter),
        )?;
        std::fs::write(dir.join("trails.json"), serde_json::to_string(&g.trails)?)?;
    }
    Ok(())
}
