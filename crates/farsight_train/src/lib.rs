//! Training the affordance decoder f^A_θ (paper section IV-D) on the CPU, with burn's Flex backend and its
//! autodiff. The decoder is `farsight_decoder`'s graph (1×1 conv, ReLU, ×2, 3×3 conv, ReLU, ×2, 1×1 conv),
//! initialised from its seeded weights, and comes back as a [`Decoder`] whose ONNX file `affordance_head` runs.
//!
//! Three methods, as in the paper's comparison:
//! - [`Method::Ours`]: the heatmap is folded into heading scores A_k by eq. 8 over the node's own
//!   [`HeadingTable`], and compared with the frontier labels A*_k by eq. 9 (EMD of the normalised scores plus
//!   λ_reg·Σ|A_k|), over the bins the camera covers and the label knows.
//! - [`Method::Dos`]: demonstration only: MSE against a Gaussian around the demonstrated bin over the covered
//!   bins, plus a hinge that ranks the demonstrated bin above the bins further than a few bins away.
//! - [`Method::Lrn`]: image-space binary cross-entropy against 0/1 heatmap targets.
//!
//! AdamW, seeded init, split and shuffling (the same seed and thread count give the same weights), whole
//! drives held out for validation, and the best-validation decoder kept (and checkpointed each epoch where
//! asked). Each epoch's losses are logged with their parts (ours: EMD and regulariser).

mod heading;
mod loss;
mod model;
mod plot;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::time::Instant;

use burn::module::Module;
use burn::optim::{AdamWConfig, GradientsParams};
use burn::tensor::{Device, Tensor, TensorData};
pub use farsight_decoder::Decoder;
use farsight_decoder::{HIDDEN, LayerError, Training, UPSAMPLE};
use farsight_heading::HeadingTable;
use rand::{SeedableRng, rngs::ChaCha8Rng, seq::SliceRandom};

use heading::Fold;
use model::Net;
pub use plot::loss_curve_png;

/// Training samples in memory: VFM features with their labels.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Samples {
    /// n·channels·height·width values, CHW per sample (a FeatureMap's layout).
    pub features: Vec<f32>,
    pub n: usize,
    pub channels: usize,
    pub height: usize,
    pub width: usize,
    /// n·3·K values, per sample A*_k, P_k, C*_k (`labels.npy` of `farsight label`), NaN outside the camera's
    /// view. Ours reads A*.
    pub heading_labels: Vec<f32>,
    /// The heading bin of each sample's demonstrated frontier, if any (DOS).
    pub demonstrated_bin: Vec<Option<usize>>,
    /// n·4h·4w heatmap targets, 0 or 1, row-major (LRN).
    pub image_targets: Option<Vec<u8>>,
    /// The drive (its bag's path) of each sample, or empty where unknown: validation holds out whole drives,
    /// as frames 0.5 s apart in one drive are near-copies of each other.
    pub drive: Vec<String>,
}

/// The loss to train with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Eq. 9: EMD between the normalised A and A*, plus `lambda_reg`·Σ|A_k|.
    Ours { lambda_reg: f32 },
    /// Demonstration only: MSE to exp(−(k − d)²/2σ²) around the demonstrated bin d (σ = `sigma_bins`) plus
    /// `rank_weight` times the mean hinge max(0, `margin` − (A_d − A_k)) over the bins k more than
    /// `exclude_bins` from d. A one-hot target and a hinge against every bin ask the decoder to single out d
    /// from neighbours 1.4° away, which its few-bin resolution cannot, and leave a constant output optimal.
    Dos {
        rank_weight: f32,
        margin: f32,
        sigma_bins: f32,
        exclude_bins: usize,
    },
    /// Image-space binary cross-entropy, positives weighted by `pos_weight`.
    Lrn { pos_weight: f32 },
}

impl Method {
    /// The paper gives no λ_reg. The EMD term is at most √K/K² (7e-4 for K = 128) while Σ|A_k| is ~20 over a
    /// 46° view, so 1e-6 keeps the regulariser a small fraction of the loss.
    pub const OURS: Self = Self::Ours { lambda_reg: 1e-6 };
    pub const DOS: Self = Self::Dos {
        rank_weight: 1.0,
        margin: 0.1,
        sigma_bins: 3.0,
        exclude_bins: 3,
    };
    pub const LRN: Self = Self::Lrn { pos_weight: 1.0 };

    /// `ours`, `dos` or `lrn`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Ours { .. } => "ours",
            Self::Dos { .. } => "dos",
            Self::Lrn { .. } => "lrn",
        }
    }

    /// The name with its settings, as the model's metadata records it.
    pub fn describe(&self) -> String {
        match *self {
            Self::Ours { lambda_reg } => format!("ours (EMD, eq. 9, lambda_reg = {lambda_reg})"),
            Self::Dos {
                rank_weight,
                margin,
                sigma_bins,
                exclude_bins,
            } => format!(
                "dos (MSE + rank, rank_weight = {rank_weight}, margin = {margin}, sigma_bins = {sigma_bins}, exclude_bins = {exclude_bins})"
            ),
            Self::Lrn { pos_weight } => format!("lrn (image BCE, pos_weight = {pos_weight})"),
        }
    }

    fn validate(&self) -> Result<(), TrainError> {
        let at_least_zero = |name, v: f32| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(param(name, v, "a finite value >= 0"))
            }
        };
        match *self {
            Self::Ours { lambda_reg } => at_least_zero("lambda_reg", lambda_reg),
            Self::Dos {
                rank_weight,
                margin,
                sigma_bins,
                ..
            } => at_least_zero("rank_weight", rank_weight)
                .and(at_least_zero("margin", margin))
                .and(if sigma_bins.is_finite() && sigma_bins > 0.0 {
                    Ok(())
                } else {
                    Err(param("sigma_bins", sigma_bins, "a finite value > 0"))
                }),
            Self::Lrn { pos_weight } if pos_weight.is_finite() && pos_weight > 0.0 => Ok(()),
            Self::Lrn { pos_weight } => Err(param("pos_weight", pos_weight, "a finite value > 0")),
        }
    }
}

/// Optimiser and schedule.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainParams {
    pub epochs: usize,
    pub batch_size: usize,
    pub learning_rate: f64,
    /// AdamW's decoupled weight decay.
    pub weight_decay: f32,
    /// Seeds the initial weights, the validation split and the shuffling.
    pub seed: u64,
    /// Share of the samples held out for validation, in [0, 1): whole drives adding up to about that many.
    pub validation_fraction: f32,
    /// Threads of the tensor kernels; `None` uses rayon's global pool (all cores).
    pub threads: Option<usize>,
    /// Hidden widths of the decoder, [64, 32] as shipped.
    pub hidden: [usize; 2],
    /// What the samples are (a dataset path), recorded in the model's metadata.
    pub dataset: String,
}

/// 20 epochs keep a 3000-sample DINOv2-S/14 dataset within 30 minutes on a 2-core CPU (`benches/step.rs`:
/// ~23 s per epoch per 1000 samples at batch 8, measured beside other builds).
impl Default for TrainParams {
    fn default() -> Self {
        Self {
            epochs: 20,
            batch_size: 8,
            learning_rate: 1e-3,
            weight_decay: 1e-4,
            seed: 0,
            validation_fraction: 0.1,
            threads: None,
            hidden: HIDDEN,
            dataset: String::new(),
        }
    }
}

/// A mean loss and its parts by name (ours: `emd`, `regulariser`; DOS: `mse`, `rank`; LRN: `bce`), which add
/// up to it. As JSON: `{"total": .., "emd": .., ..}`.
#[derive(Debug, Clone, PartialEq)]
pub struct Losses {
    pub total: f32,
    pub parts: Vec<(&'static str, f32)>,
}

impl serde::Serialize for Losses {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = serializer.serialize_map(Some(1 + self.parts.len()))?;
        map.serialize_entry("total", &self.total)?;
        for (name, value) in &self.parts {
            map.serialize_entry(name, value)?;
        }
        map.end()
    }
}

/// Mean losses of one epoch (1-based), over its training and validation samples.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct EpochLosses {
    pub epoch: usize,
    pub train: Losses,
    /// `None` without a validation split.
    pub validation: Option<Losses>,
    /// Wall time of the epoch, validation included.
    pub seconds: f32,
}

/// What [`train`] reports while it runs.
#[derive(Debug, Clone, PartialEq)]
pub enum Progress {
    /// One optimiser step done (batches counted from 1).
    Batch {
        epoch: usize,
        batch: usize,
        batches: usize,
        loss: f32,
    },
    Epoch(EpochLosses),
}

/// A trained decoder and how it got there.
#[derive(Debug, Clone, PartialEq)]
pub struct Trained {
    /// The weights of the epoch with the lowest validation loss (training loss without a validation split),
    /// with [`Decoder::training`] saying how they were trained.
    pub decoder: Decoder,
    pub history: Vec<EpochLosses>,
    /// Samples left out of training and validation: DOS skips those without a demonstrated bin in view.
    pub skipped: usize,
    /// The drives held out for validation, or `None` where fewer than two drives were known and the
    /// validation samples are a random share of the frames.
    pub validation_drives: Option<Vec<String>>,
}

/// Why training (or prediction) cannot run, naming what is wrong.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    #[error("no samples to train on")]
    NoSamples,
    #[error("features of {channels} channels at {height}x{width}: each must be at least 1")]
    EmptyShape {
        channels: usize,
        height: usize,
        width: usize,
    },
    #[error("{what}: {got} values, expected {expected}")]
    Length {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("features of sample {sample} hold a non-finite value ({value}) at index {index}")]
    NonFiniteFeature {
        sample: usize,
        index: usize,
        value: f32,
    },
    #[error(
        "heading label A* of sample {sample}, bin {bin} is {value}: expected a finite value >= 0, or NaN outside the view"
    )]
    Label {
        sample: usize,
        bin: usize,
        value: f32,
    },
    #[error("image target of sample {sample}, pixel {pixel} is {value}: expected 0 or 1")]
    ImageTarget {
        sample: usize,
        pixel: usize,
        value: u8,
    },
    #[error("LRN trains on image targets, and the samples have none")]
    NoImageTargets,
    #[error("demonstrated bin {bin} of sample {sample}: there are {bins} bins")]
    DemonstratedBin {
        sample: usize,
        bin: usize,
        bins: usize,
    },
    #[error(
        "the heading table is for a {table_width}x{table_height} heatmap, the decoder makes {width}x{height} from {UPSAMPLE}x the features"
    )]
    TableSize {
        table_width: u32,
        table_height: u32,
        width: usize,
        height: usize,
    },
    #[error("the heading table covers no bin: the camera sees none of the headings")]
    NoCoveredBin,
    #[error("features have {features} channels, the decoder takes {decoder}")]
    Channels { features: usize, decoder: usize },
    #[error("{name} = {value}: expected {expected}")]
    Param {
        name: &'static str,
        value: String,
        expected: &'static str,
    },
    #[error(
        "no sample left to train on: {usable} usable ({skipped} skipped), {held_out} held out for validation"
    )]
    NoTrainingSamples {
        usable: usize,
        skipped: usize,
        held_out: usize,
    },
    #[error("the loss became {loss} at epoch {epoch}, batch {batch}: lower the learning rate")]
    Diverged {
        epoch: usize,
        batch: usize,
        loss: f32,
    },
    #[error("the trained weights do not make a decoder: {0}")]
    Layers(#[from] LayerError),
    #[error("thread pool of {threads} threads: {source}")]
    Threads {
        threads: usize,
        source: rayon::ThreadPoolBuildError,
    },
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: {source}", path.display())]
    Image {
        path: PathBuf,
        source: image::ImageError,
    },
}

fn param(name: &'static str, value: impl ToString, expected: &'static str) -> TrainError {
    TrainError::Param {
        name,
        value: value.to_string(),
        expected,
    }
}

/// Trains f^A_θ on `samples` with `method`. With `checkpoints`, each epoch writes `checkpoint.json` (the
/// losses so far and the best epoch) there, and `best.onnx` whenever the validation loss improves.
pub fn train(
    samples: &Samples,
    table: &HeadingTable,
    method: &Method,
    params: &TrainParams,
    checkpoints: Option<&Path>,
    progress: &mut (dyn FnMut(Progress) + Send),
) -> Result<Trained, TrainError> {
    validate(samples, table, method, params)?;
    let Some(threads) = params.threads else {
        return run(samples, table, method, params, checkpoints, progress);
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|source| TrainError::Threads { threads, source })?;
    pool.install(|| run(samples, table, method, params, checkpoints, progress))
}

/// Heatmap probabilities sigmoid(f^A_θ(x)) of `features` (n·channels·height·width, CHW per sample): n·4h·4w
/// values, row-major per sample, as `affordance_head` computes them (and [`HeadingTable::fold`] takes them).
pub fn predict(
    decoder: &Decoder,
    features: &[f32],
    channels: usize,
    height: usize,
    width: usize,
) -> Result<Vec<f32>, TrainError> {
    let mut p = logits(decoder, features, channels, height, width)?;
    for v in &mut p {
        *v = 1.0 / (1.0 + (-*v).exp());
    }
    Ok(p)
}

/// The decoder's logits f^A_θ(x) (what its ONNX graph outputs), evaluated by burn; layout as [`predict`].
pub fn logits(
    decoder: &Decoder,
    features: &[f32],
    channels: usize,
    height: usize,
    width: usize,
) -> Result<Vec<f32>, TrainError> {
    if channels != decoder.channels {
        return Err(TrainError::Channels {
            features: channels,
            decoder: decoder.channels,
        });
    }
    let per_sample = channels * height * width;
    if per_sample == 0 {
        return Err(TrainError::EmptyShape {
            channels,
            height,
            width,
        });
    }
    if features.is_empty() || !features.len().is_multiple_of(per_sample) {
        return Err(TrainError::Length {
            what: "features",
            expected: per_sample * (features.len() / per_sample).max(1),
            got: features.len(),
        });
    }
    check_features(features, per_sample)?;
    let device = Device::flex();
    let net = Net::new(decoder, &device);
    let mut out = Vec::with_capacity(features.len() / channels * UPSAMPLE * UPSAMPLE);
    for chunk in features.chunks(16 * per_sample) {
        let n = chunk.len() / per_sample;
        let x = tensor(chunk.to_vec(), [n, channels, height, width], &device);
        out.extend(model::values(net.forward(x)));
    }
    Ok(out)
}

fn check_features(features: &[f32], per_sample: usize) -> Result<(), TrainError> {
    match features.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(TrainError::NonFiniteFeature {
            sample: i / per_sample,
            index: i % per_sample,
            value: features[i],
        }),
        None => Ok(()),
    }
}

fn validate(
    s: &Samples,
    table: &HeadingTable,
    method: &Method,
    params: &TrainParams,
) -> Result<(), TrainError> {
    if s.n == 0 {
        return Err(TrainError::NoSamples);
    }
    if s.channels == 0 || s.height == 0 || s.width == 0 {
        return Err(TrainError::EmptyShape {
            channels: s.channels,
            height: s.height,
            width: s.width,
        });
    }
    let length = |what, expected, got| {
        if expected == got {
            Ok(())
        } else {
            Err(TrainError::Length {
                what,
                expected,
                got,
            })
        }
    };
    let per_sample = s.channels * s.height * s.width;
    length("features", s.n * per_sample, s.features.len())?;
    check_features(&s.features, per_sample)?;
    if !s.drive.is_empty() {
        length("drives", s.n, s.drive.len())?;
    }
    let camera = table.camera();
    let (width, height) = (UPSAMPLE * s.width, UPSAMPLE * s.height);
    if (camera.width as usize, camera.height as usize) != (width, height) {
        return Err(TrainError::TableSize {
            table_width: camera.width,
            table_height: camera.height,
            width,
            height,
        });
    }
    let covered: Vec<usize> = (table.covered_bins().iter().enumerate())
        .filter_map(|(k, &c)| c.then_some(k))
        .collect();
    let (Some(&first), Some(&last)) = (covered.first(), covered.last()) else {
        return Err(TrainError::NoCoveredBin);
    };
    let bins = table.bins().count;
    method.validate()?;
    match method {
        Method::Ours { .. } => {
            length("heading labels", s.n * 3 * bins, s.heading_labels.len())?;
            for (i, label) in s.heading_labels.chunks(3 * bins).enumerate() {
                if let Some(k) = label[..bins]
                    .iter()
                    .position(|&a| !(a.is_nan() || (a.is_finite() && a >= 0.0)))
                {
                    return Err(TrainError::Label {
                        sample: i,
                        bin: k,
                        value: label[k],
                    });
                }
            }
        }
        Method::Dos { exclude_bins, .. } => {
            length("demonstrated bins", s.n, s.demonstrated_bin.len())?;
            for (sample, bin) in s.demonstrated_bin.iter().enumerate() {
                if let Some(bin) = *bin
                    && bin >= bins
                {
                    return Err(TrainError::DemonstratedBin { sample, bin, bins });
                }
            }
            // Otherwise the hinge of a sample demonstrated there would rank d against nothing.
            if covered
                .iter()
                .any(|&d| (d - first).max(last - d) <= *exclude_bins)
            {
                return Err(param(
                    "exclude_bins",
                    exclude_bins,
                    "a value that leaves each bin in view a rival further away",
                ));
            }
        }
        Method::Lrn { .. } => {
            let targets = s.image_targets.as_ref().ok_or(TrainError::NoImageTargets)?;
            let pixels = width * height;
            length("image targets", s.n * pixels, targets.len())?;
            if let Some(i) = targets.iter().position(|&t| t > 1) {
                return Err(TrainError::ImageTarget {
                    sample: i / pixels,
                    pixel: i % pixels,
                    value: targets[i],
                });
            }
        }
    }
    let p = params;
    if p.epochs == 0 {
        return Err(param("epochs", p.epochs, "at least 1"));
    }
    if p.batch_size == 0 {
        return Err(param("batch_size", p.batch_size, "at least 1"));
    }
    if !(p.learning_rate.is_finite() && p.learning_rate > 0.0) {
        return Err(param(
            "learning_rate",
            p.learning_rate,
            "a finite value > 0",
        ));
    }
    if !(p.weight_decay.is_finite() && p.weight_decay >= 0.0) {
        return Err(param("weight_decay", p.weight_decay, "a finite value >= 0"));
    }
    if !(0.0..1.0).contains(&p.validation_fraction) {
        return Err(param(
            "validation_fraction",
            p.validation_fraction,
            "a value in [0, 1)",
        ));
    }
    if p.threads == Some(0) {
        return Err(param("threads", 0, "at least 1"));
    }
    if p.hidden.contains(&0) {
        return Err(param("hidden", format!("{:?}", p.hidden), "widths >= 1"));
    }
    Ok(())
}

/// Per-sample targets of the method, flattened on the host: rows of K bins or of P heatmap pixels.
enum Targets {
    Ours {
        /// A* with NaN → 0, the valid-bin mask (covered and labelled), and whether A* sums above 0.
        labels: Vec<f32>,
        mask: Vec<f32>,
        has_frontier: Vec<f32>,
        lambda_reg: f32,
    },
    Dos {
        /// The Gaussian target, the one-hot demonstrated bin, the rivals of the hinge, the covered bins.
        target: Vec<f32>,
        demonstrated: Vec<f32>,
        rivals: Vec<f32>,
        mask: Vec<f32>,
        rank_weight: f32,
        margin: f32,
    },
    Lrn {
        targets: Vec<f32>,
        pos_weight: f32,
    },
}

/// The samples, their targets and the sizes every batch needs.
struct Task<'a> {
    samples: &'a Samples,
    targets: Targets,
    bins: usize,
    pixels: usize,
}

impl<'a> Task<'a> {
    /// The targets, and the samples the method can use (DOS: those with a demonstrated bin the camera covers).
    fn new(samples: &'a Samples, table: &HeadingTable, method: &Method) -> (Self, Vec<usize>) {
        let covered = table.covered_bins();
        let bins = covered.len();
        let pixels = UPSAMPLE * UPSAMPLE * samples.height * samples.width;
        let all: Vec<usize> = (0..samples.n).collect();
        let (targets, usable) = match *method {
            Method::Ours { lambda_reg } => {
                let mut labels = Vec::with_capacity(samples.n * bins);
                let mut mask = Vec::with_capacity(samples.n * bins);
                let mut has_frontier = Vec::with_capacity(samples.n);
                for label in samples.heading_labels.chunks(3 * bins) {
                    let mut sum = 0.0;
                    for (&a, &c) in label[..bins].iter().zip(&covered) {
                        let valid = c && !a.is_nan();
                        let a = if valid { a } else { 0.0 };
                        sum += a;
                        labels.push(a);
                        mask.push(f32::from(u8::from(valid)));
                    }
                    has_frontier.push(f32::from(u8::from(sum > 0.0)));
                }
                let targets = Targets::Ours {
                    labels,
                    mask,
                    has_frontier,
                    lambda_reg,
                };
                (targets, all)
            }
            Method::Dos {
                rank_weight,
                margin,
                sigma_bins,
                exclude_bins,
            } => {
                let row: Vec<f32> = covered.iter().map(|&c| f32::from(u8::from(c))).collect();
                let (mut target, mut rivals) =
                    (vec![0.0; samples.n * bins], vec![0.0; samples.n * bins]);
                let mut demonstrated = vec![0.0; samples.n * bins];
                let mut usable = Vec::new();
                for (i, bin) in samples.demonstrated_bin.iter().enumerate() {
                    if let Some(k) = *bin
                        && covered[k]
                    {
                        let (t, r) = loss::dos_rows(k, &covered, sigma_bins, exclude_bins);
                        target[i * bins..(i + 1) * bins].copy_from_slice(&t);
                        rivals[i * bins..(i + 1) * bins].copy_from_slice(&r);
                        demonstrated[i * bins + k] = 1.0;
                        usable.push(i);
                    }
                }
                let targets = Targets::Dos {
                    target,
                    demonstrated,
                    rivals,
                    mask: row.repeat(samples.n),
                    rank_weight,
                    margin,
                };
                (targets, usable)
            }
            Method::Lrn { pos_weight } => {
                let targets = samples
                    .image_targets
                    .iter()
                    .flatten()
                    .map(|&t| f32::from(t))
                    .collect();
                (
                    Targets::Lrn {
                        targets,
                        pos_weight,
                    },
                    all,
                )
            }
        };
        let task = Self {
            samples,
            targets,
            bins,
            pixels,
        };
        (task, usable)
    }

    /// The parts of the batch mean loss of `batch` (sample indices) through `net`, on `fold`'s device.
    fn loss(&self, net: &Net, fold: &Fold, batch: &[usize], device: &Device) -> loss::Parts {
        let s = self.samples;
        let per_sample = s.channels * s.height * s.width;
        let b = batch.len();
        let x = tensor(
            rows(&s.features, per_sample, batch),
            [b, s.channels, s.height, s.width],
            device,
        );
        let logits = net.forward(x);
        let k = self.bins;
        let rows2 =
            |data: &[f32], width: usize| tensor(rows(data, width, batch), [b, width], device);
        match &self.targets {
            Targets::Ours {
                labels,
                mask,
                has_frontier,
                lambda_reg,
            } => loss::emd(
                fold.scores(logits),
                rows2(labels, k),
                rows2(mask, k),
                rows2(has_frontier, 1),
                *lambda_reg,
            ),
            Targets::Dos {
                target,
                demonstrated,
                rivals,
                mask,
                rank_weight,
                margin,
            } => loss::dos(
                fold.scores(logits),
                rows2(target, k),
                rows2(demonstrated, k),
                rows2(rivals, k),
                rows2(mask, k),
                *rank_weight,
                *margin,
            ),
            Targets::Lrn {
                targets,
                pos_weight,
            } => loss::bce(
                logits.reshape([b, self.pixels]),
                rows2(targets, self.pixels),
                *pos_weight,
            ),
        }
    }
}

fn rows(data: &[f32], width: usize, indices: &[usize]) -> Vec<f32> {
    indices
        .iter()
        .flat_map(|&i| &data[i * width..(i + 1) * width])
        .copied()
        .collect()
}

fn tensor<const D: usize>(values: Vec<f32>, shape: [usize; D], device: &Device) -> Tensor<D> {
    Tensor::from_data(TensorData::new(values, shape), device)
}

fn run(
    samples: &Samples,
    table: &HeadingTable,
    method: &Method,
    params: &TrainParams,
    checkpoints: Option<&Path>,
    progress: &mut (dyn FnMut(Progress) + Send),
) -> Result<Trained, TrainError> {
    let (task, usable) = Task::new(samples, table, method);
    let skipped = samples.n - usable.len();
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let Split {
        mut training,
        validation,
        drives: validation_drives,
    } = split(samples, usable, params.validation_fraction, &mut rng);
    if training.is_empty() {
        // Then every usable sample is held out.
        return Err(TrainError::NoTrainingSamples {
            usable: validation.len(),
            skipped,
            held_out: validation.len(),
        });
    }
    if let Some(dir) = checkpoints {
        std::fs::create_dir_all(dir).map_err(|source| TrainError::Io {
            path: dir.to_owned(),
            source,
        })?;
    }

    let plain = Device::flex();
    let device = plain.clone().autodiff();
    let initial = Decoder::seeded(samples.channels, params.hidden, params.seed);
    let mut net = Net::new(&initial, &device);
    let (fold, plain_fold) = (Fold::new(table, &device), Fold::new(table, &plain));
    // PyTorch's ε: the losses are small (eq. 9's EMD is at most √K/K²), and burn's default 1e-5 would swamp
    // their gradients' second moments.
    let mut optimizer = AdamWConfig::new()
        .with_weight_decay(params.weight_decay)
        .with_epsilon(1e-8)
        .init();
    let batches = training.len().div_ceil(params.batch_size);
    let mut history: Vec<EpochLosses> = Vec::with_capacity(params.epochs);
    let mut best: Option<(f32, Decoder)> = None;
    let train_samples = training.len();
    let training_record = |epochs: usize, losses: &EpochLosses| Training {
        method: method.describe(),
        epochs,
        best_epoch: losses.epoch,
        dataset: params.dataset.clone(),
        train_samples,
        validation_samples: validation.len(),
        train_loss: losses.train.total,
        validation_loss: losses.validation.as_ref().map(|v| v.total),
    };
    for epoch in 1..=params.epochs {
        let start = Instant::now();
        training.shuffle(&mut rng);
        let mut sums = Sums::default();
        for (i, batch) in training.chunks(params.batch_size).enumerate() {
            let parts = task.loss(&net, &fold, batch, &device);
            let values = values(&parts);
            let value: f32 = values.iter().map(|(_, v)| v).sum();
            if !value.is_finite() {
                return Err(TrainError::Diverged {
                    epoch,
                    batch: i + 1,
                    loss: value,
                });
            }
            let grads = GradientsParams::from_grads(loss::total(parts).backward(), &net);
            net = optimizer.step(params.learning_rate, net, grads);
            sums.add(&values, batch.len());
            progress(Progress::Batch {
                epoch,
                batch: i + 1,
                batches,
                loss: value,
            });
        }
        let eval = net.valid();
        let validation_loss = (!validation.is_empty()).then(|| {
            let mut sums = Sums::default();
            for batch in validation.chunks(params.batch_size) {
                let parts = task.loss(&eval, &plain_fold, batch, &plain);
                sums.add(&values(&parts), batch.len());
            }
            sums.mean()
        });
        let losses = EpochLosses {
            epoch,
            train: sums.mean(),
            validation: validation_loss,
            seconds: start.elapsed().as_secs_f32(),
        };
        progress(Progress::Epoch(losses.clone()));
        let score = losses.validation.as_ref().unwrap_or(&losses.train).total;
        if best.as_ref().is_none_or(|(b, _)| score < *b) {
            let decoder = eval.to_decoder(params.seed, Some(training_record(epoch, &losses)))?;
            if let Some(dir) = checkpoints {
                write_atomic(&dir.join("best.onnx"), &decoder.to_onnx())?;
            }
            best = Some((score, decoder));
        }
        history.push(losses);
        if let Some(dir) = checkpoints {
            let best_epoch = best.as_ref().and_then(|(_, d)| d.training.as_ref());
            let json = serde_json::json!({
                "method": method.describe(),
                "dataset": params.dataset,
                "epoch": epoch,
                "epochs": params.epochs,
                "best_epoch": best_epoch.map(|t| t.best_epoch),
                "train_samples": train_samples,
                "validation_samples": validation.len(),
                "skipped": skipped,
                "validation_drives": validation_drives,
                "history": history,
            });
            write_atomic(
                &dir.join("checkpoint.json"),
                serde_json::to_string_pretty(&json)
                    .expect("JSON of numbers and strings")
                    .as_bytes(),
            )?;
        }
    }
    let (_, mut decoder) = best.expect("at least one epoch ran");
    if let Some(t) = decoder.training.as_mut() {
        t.epochs = params.epochs;
    }
    Ok(Trained {
        decoder,
        history,
        skipped,
        validation_drives,
    })
}

/// The parts' values of a loss.
fn values(parts: &loss::Parts) -> Vec<(&'static str, f32)> {
    (parts.iter())
        .map(|(name, t)| (*name, t.clone().into_scalar()))
        .collect()
}

/// Batch losses summed by part, each weighted by its batch's size, for an epoch's means.
#[derive(Default)]
struct Sums {
    samples: usize,
    parts: Vec<(&'static str, f64)>,
}

impl Sums {
    fn add(&mut self, parts: &[(&'static str, f32)], batch: usize) {
        if self.parts.is_empty() {
            self.parts = parts.iter().map(|&(name, _)| (name, 0.0)).collect();
        }
        for ((_, sum), (_, v)) in self.parts.iter_mut().zip(parts) {
            *sum += f64::from(*v) * batch as f64;
        }
        self.samples += batch;
    }

    fn mean(&self) -> Losses {
        let parts: Vec<_> = (self.parts.iter())
            .map(|&(name, sum)| (name, (sum / self.samples as f64) as f32))
            .collect();
        Losses {
            total: parts.iter().map(|(_, v)| v).sum(),
            parts,
        }
    }
}

/// The training and validation samples, and the drives held out (see [`split`]).
struct Split {
    training: Vec<usize>,
    validation: Vec<usize>,
    drives: Option<Vec<String>>,
}

/// Holds out whole drives, a seeded choice whose `usable` samples add up to about `fraction` of them: at
/// least one drive where `fraction` > 0, never all. Frames of one drive are near-copies, so a random split of
/// frames would validate on the training data. With fewer than two drives: a random share of the samples.
fn split(samples: &Samples, mut usable: Vec<usize>, fraction: f32, rng: &mut ChaCha8Rng) -> Split {
    let mut sizes = BTreeMap::<&str, usize>::new();
    if !samples.drive.is_empty() {
        for &i in &usable {
            *sizes.entry(samples.drive[i].as_str()).or_default() += 1;
        }
    }
    let wanted = usable.len() as f32 * fraction;
    if sizes.len() < 2 {
        usable.shuffle(rng);
        let held_out = (wanted.round() as usize).min(usable.len().saturating_sub(1));
        let training = usable.split_off(held_out);
        return Split {
            training,
            validation: usable,
            drives: None,
        };
    }
    let mut drives: Vec<(&str, usize)> = sizes.into_iter().collect();
    drives.shuffle(rng);
    // The first drive, then each that brings the count nearer the wanted one; the last is kept for training.
    let (mut held, mut count) = (BTreeSet::new(), 0);
    for &(drive, size) in &drives[..drives.len() - 1] {
        let nearer = ((count + size) as f32 - wanted).abs() < (count as f32 - wanted).abs();
        if fraction > 0.0 && (held.is_empty() || nearer) {
            held.insert(drive);
            count += size;
        }
    }
    let (validation, training) =
        (usable.into_iter()).partition(|&i| held.contains(samples.drive[i].as_str()));
    Split {
        training,
        validation,
        drives: Some(held.into_iter().map(str::to_owned).collect()),
    }
}

/// Writes through a temporary file and a rename, so an interrupted run leaves the previous checkpoint whole.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), TrainError> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes)
        .and_then(|()| std::fs::rename(&tmp, path))
        .map_err(|source| TrainError::Io {
            path: path.to_owned(),
            source,
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use farsight_heading::{HeadingBins, Intrinsics, Mount};
    use rand::{RngExt, SeedableRng, rngs::ChaCha8Rng};

    /// Three samples of 3×4 features with 3 channels (a 12×16 heatmap), a 90° camera over 16 bins.
    fn tiny() -> (Samples, HeadingTable) {
        let camera = Intrinsics {
            fx: 8.0,
            fy: 8.0,
            cx: 7.5,
            cy: 5.5,
            width: 16,
            height: 12,
        };
        let bins = HeadingBins {
            count: 16,
            min: -std::f64::consts::FRAC_PI_2,
            max: std::f64::consts::FRAC_PI_2,
        };
        let table = HeadingTable::new(camera, &Mount::from_rpy(0.0, 0.1, 0.05), bins).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let n = 3;
        let mut labels = vec![f32::NAN; n * 3 * 16];
        for (i, label) in labels.chunks_mut(3 * 16).enumerate() {
            for (k, covered) in table.covered_bins().into_iter().enumerate() {
                if covered {
                    label[k] = if (k + i) % 3 == 0 { rng.random() } else { 0.0 };
                }
            }
        }
        let samples = Samples {
            features: (0..n * 3 * 12)
                .map(|_| rng.random::<f32>() * 2.0 - 1.0)
                .collect(),
            n,
            channels: 3,
            height: 3,
            width: 4,
            heading_labels: labels,
            demonstrated_bin: vec![Some(7), Some(9), Some(8)],
            image_targets: Some((0..n * 192).map(|i| u8::from(i % 7 == 0)).collect()),
            drive: Vec::new(),
        };
        (samples, table)
    }

    fn flat(d: &Decoder) -> Vec<f32> {
        d.convs
            .iter()
            .flat_map(|c| c.weight.iter().chain(&c.bias))
            .copied()
            .collect()
    }

    fn unflat(d: &Decoder, values: &[f32]) -> Decoder {
        let mut d = d.clone();
        let mut at = 0;
        for c in &mut d.convs {
            for v in c.weight.iter_mut().chain(c.bias.iter_mut()) {
                *v = values[at];
                at += 1;
            }
        }
        d
    }

    #[test]
    fn validation_holds_out_whole_drives_adding_up_to_about_its_share() {
        // Six drives of 30, 20, 20, 10, 10 and 10 samples, their frames interleaved.
        let sizes = [30, 20, 20, 10, 10, 10];
        let mut drive: Vec<String> = (sizes.iter().enumerate())
            .flat_map(|(d, &n)| vec![format!("drive{d}.bag"); n])
            .collect();
        drive.shuffle(&mut ChaCha8Rng::seed_from_u64(1));
        let samples = Samples {
            n: 100,
            drive,
            ..Default::default()
        };
        let drives_of = |ix: &[usize]| -> BTreeSet<String> {
            ix.iter().map(|&i| samples.drive[i].clone()).collect()
        };
        let mut choices = BTreeSet::new();
        for seed in 0..20 {
            let s = split(
                &samples,
                (0..100).collect(),
                0.2,
                &mut ChaCha8Rng::seed_from_u64(seed),
            );
            let held = drives_of(&s.validation);
            assert!(
                held.is_disjoint(&drives_of(&s.training)),
                "seed {seed}: {held:?}"
            );
            assert_eq!(s.drives.unwrap().into_iter().collect::<BTreeSet<_>>(), held);
            assert_eq!(s.training.len() + s.validation.len(), 100);
            // 20 wanted; whole drives of 10 to 30 get within one drive of it.
            assert!(
                (10..=30).contains(&s.validation.len()),
                "seed {seed}: {}",
                s.validation.len()
            );
            choices.insert(held);
        }
        assert!(
            choices.len() > 3,
            "the seed chooses the drives: {choices:?}"
        );
        // With no share to hold out, no drive is; two drives of which one is wanted: one each side.
        let s = split(
            &samples,
            (0..100).collect(),
            0.0,
            &mut ChaCha8Rng::seed_from_u64(0),
        );
        assert_eq!((s.training.len(), s.drives), (100, Some(Vec::new())));
        let two = Samples {
            n: 4,
            drive: ["a", "a", "b", "b"].map(String::from).to_vec(),
            ..Default::default()
        };
        let s = split(
            &two,
            (0..4).collect(),
            0.9,
            &mut ChaCha8Rng::seed_from_u64(0),
        );
        assert_eq!((s.training.len(), s.validation.len()), (2, 2));

        // One drive, or none known: a random share of the frames, and no drive named.
        for drive in [vec!["a".to_owned(); 10], Vec::new()] {
            let one = Samples {
                n: 10,
                drive,
                ..Default::default()
            };
            let s = split(
                &one,
                (0..10).collect(),
                0.3,
                &mut ChaCha8Rng::seed_from_u64(0),
            );
            assert_eq!(
                (s.training.len(), s.validation.len(), s.drives),
                (7, 3, None)
            );
        }
    }

    #[test]
    fn autodiff_gradients_of_each_loss_equal_finite_differences() {
        let (samples, table) = tiny();
        let batch = [0, 1, 2];
        let decoder = Decoder::seeded(3, [4, 3], 7);
        let w0 = flat(&decoder);
        let plain = Device::flex();
        let plain_fold = Fold::new(&table, &plain);
        for method in [
            Method::Ours { lambda_reg: 1e-3 },
            // tiny() has 8 bins in view: w = 1 leaves rivals. σ only shapes the constant target; a narrow one
            // keeps the gradient well above the f32 rounding of the loss.
            Method::Dos {
                rank_weight: 0.7,
                margin: 0.3,
                sigma_bins: 0.5,
                exclude_bins: 1,
            },
            Method::Lrn { pos_weight: 4.0 },
        ] {
            let (task, _) = Task::new(&samples, &table, &method);
            let device = Device::flex().autodiff();
            let net = Net::new(&decoder, &device);
            let parts = task.loss(&net, &Fold::new(&table, &device), &batch, &device);
            let grads = loss::total(parts).backward();
            let grad =
                |p: &burn::module::Param<Tensor<4>>| model::values(p.val().grad(&grads).unwrap());
            let grad1 =
                |p: &burn::module::Param<Tensor<1>>| model::values(p.val().grad(&grads).unwrap());
            let mut g = Vec::new();
            for layer in [&net.conv0, &net.conv1, &net.conv2] {
                g.extend(grad(&layer.weight));
                g.extend(grad1(&layer.bias));
            }
            assert_eq!(g.len(), w0.len());
            let loss_at = |w: &[f32]| -> f64 {
                let net = Net::new(&unflat(&decoder, w), &plain);
                let parts = task.loss(&net, &plain_fold, &batch, &plain);
                f64::from(loss::total(parts).into_scalar::<f32>())
            };
            let central = |direction: &[f64], h: f64| {
                let shifted = |sign: f64| -> Vec<f32> {
                    w0.iter()
                        .zip(direction)
                        .map(|(w, d)| (f64::from(*w) + sign * h * d) as f32)
                        .collect()
                };
                (loss_at(&shifted(1.0)) - loss_at(&shifted(-1.0))) / (2.0 * h)
            };
            let name = method.name();
            // ReLU kinks within a step of h make finite differences of single hidden-layer parameters
            // unreliable; along random directions through all parameters at once they average out...
            let mut rng = ChaCha8Rng::seed_from_u64(5);
            for _ in 0..3 {
                let v: Vec<f64> = (0..w0.len()).map(|_| rng.random::<f64>() - 0.5).collect();
                let along: f64 = g.iter().zip(&v).map(|(g, v)| f64::from(*g) * v).sum();
                let fd = central(&v, 1e-3);
                assert!(along.abs() > 1e-6, "{name}: a gradient to check ({along})");
                assert!(
                    (fd - along).abs() <= 0.02 * along.abs(),
                    "{name}: directional derivative {along} vs finite difference {fd}"
                );
            }
            // ...and the logits are linear in the last layer's parameters, so each of those is checked alone,
            // with a step large enough that f32 rounding (~1e-7 of the loss) does not swamp the difference.
            for i in w0.len() - 4..w0.len() {
                let mut e = vec![0.0; w0.len()];
                e[i] = 1.0;
                let fd = central(&e, 1e-2);
                let ad = f64::from(g[i]);
                assert!(
                    (fd - ad).abs() <= 2e-3 * ad.abs(),
                    "{name}: parameter {i}: autodiff {ad} vs finite difference {fd}"
                );
            }
        }
    }
}
