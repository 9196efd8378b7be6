//! Writes the untrained decoder as an ONNX file: `cargo run -p farsight_decoder --example export_decoder --
//! OUT.onnx [--channels 384] [--seed 0]`.

use clap::Parser;
use farsight_decoder::Decoder;

#[derive(Parser)]
struct Args {
    /// Where to write the model.
    out: std::path::PathBuf,
    /// Feature channels of the VFM that feeds it (384: DINOv2-S/14).
    #[arg(long, default_value_t = 384)]
    channels: usize,
    /// Seed of the untrained weights.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

fn main() -> std::io::Result<()> {
    let args = Args::parse();
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let bytes = Decoder::untrained(args.channels, args.seed).to_onnx();
    std::fs::write(&args.out, &bytes)?;
    println!(
        "wrote {} ({} bytes): UNTRAINED decoder, {} channels, seed {}",
        args.out.display(),
        bytes.len(),
        args.channels,
        args.seed
    );
    Ok(())
}
