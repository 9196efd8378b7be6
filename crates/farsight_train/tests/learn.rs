//! Each method learns a synthetic problem whose answer is known: channel 0 of the features marks a few "good"
//! columns of the image. Ours and DOS must score the headings of those columns above the others (which a
//! constant output does not), LRN must light their pixels; all judged on samples the training never saw.
//! Also: the same seed gives the same weights, another seed others.

use farsight_heading::{HeadingBins, HeadingTable, Intrinsics, Mount};
use farsight_train::{Decoder, Method, Samples, TrainParams, Trained, predict, train};
use rand::{RngExt, SeedableRng, rngs::ChaCha8Rng};

const C: usize = 6;
const H: usize = 4;
const W: usize = 16;
const BINS: usize = 128;

/// A 90° camera looking straight ahead at the 16×64 heatmap: a pixel's heading depends on its column only.
fn table() -> HeadingTable {
    let camera = Intrinsics {
        fx: 32.0,
        fy: 32.0,
        cx: 31.5,
        cy: 7.5,
        width: 4 * W as u32,
        height: 4 * H as u32,
    };
    let bins = HeadingBins {
        count: BINS,
        min: -std::f64::consts::FRAC_PI_2,
        max: std::f64::consts::FRAC_PI_2,
    };
    HeadingTable::new(camera, &Mount::from_rpy(0.0, 0.0, 0.0), bins).unwrap()
}

/// The bin of each heatmap column.
fn column_bins(table: &HeadingTable) -> Vec<usize> {
    let mut bins = vec![usize::MAX; 4 * W];
    for (&p, &k) in table.pixel_indices().iter().zip(table.bin_indices()) {
        bins[p as usize % (4 * W)] = k as usize;
    }
    bins
}

/// `n` samples, each with a run of 2–3 good feature columns (one for DOS's demonstration: `width = 1`).
/// Labels: A*_k = the share of bin k's pixels in good columns; the demonstrated bin is the run's centre;
/// the image targets are the good columns' pixels.
fn problem(
    n: usize,
    seed: u64,
    widths: std::ops::RangeInclusive<usize>,
) -> (Samples, Vec<Vec<bool>>) {
    let table = table();
    let bins_of = column_bins(&table);
    let covered = table.covered_bins();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut s = Samples {
        n,
        channels: C,
        height: H,
        width: W,
        image_targets: Some(Vec::new()),
        ..Default::default()
    };
    let mut good_columns = Vec::new();
    for _ in 0..n {
        let len = rng.random_range(widths.clone());
        let start = rng.random_range(0..=W - len);
        let good: Vec<bool> = (0..W).map(|u| (start..start + len).contains(&u)).collect();
        for c in 0..C {
            for _ in 0..H {
                for &g in &good {
                    let noise = (rng.random::<f32>() - 0.5) * 0.6;
                    s.features.push(if c == 0 {
                        f32::from(u8::from(g)) + noise * 0.3
                    } else {
                        noise
                    });
                }
            }
        }
        let pixel_good: Vec<bool> = (0..4 * W).map(|j| good[j / 4]).collect();
        let (mut hits, mut all) = (vec![0.0f32; BINS], vec![0.0f32; BINS]);
        for (j, &k) in bins_of.iter().enumerate() {
            all[k] += 1.0;
            hits[k] += f32::from(u8::from(pixel_good[j]));
        }
        let a: Vec<f32> = (0..BINS)
            .map(|k| {
                if covered[k] {
                    hits[k] / all[k]
                } else {
                    f32::NAN
                }
            })
            .collect();
        let p: Vec<f32> = a
            .iter()
            .map(|&a| {
                if a.is_nan() {
                    a
                } else {
                    f32::from(u8::from(a > 0.0))
                }
            })
            .collect();
        s.heading_labels.extend(a.iter().chain(&p).chain(&a));
        let centre = 4 * start + 2 * len;
        s.demonstrated_bin.push(Some(bins_of[centre]));
        let targets = s.image_targets.as_mut().unwrap();
        for _ in 0..4 * H {
            targets.extend(pixel_good.iter().map(|&g| u8::from(g)));
        }
        good_columns.push(pixel_good);
    }
    (s, good_columns)
}

fn params() -> TrainParams {
    TrainParams {
        epochs: 8,
        batch_size: 8,
        learning_rate: 3e-3,
        hidden: [16, 8],
        threads: Some(2),
        ..Default::default()
    }
}

fn fit(method: Method, widths: std::ops::RangeInclusive<usize>) -> Trained {
    let (samples, _) = problem(240, 1, widths);
    let start = std::time::Instant::now();
    let trained = train(&samples, &table(), &method, &params(), None, &mut |_| {}).unwrap();
    let h = &trained.history;
    eprintln!(
        "{}: {:.1} s, losses {:?} → {:?}",
        method.name(),
        start.elapsed().as_secs_f32(),
        h[0],
        h.last().unwrap()
    );
    let validation = |e: &farsight_train::EpochLosses| e.validation.as_ref().unwrap().total;
    assert!(validation(h.last().unwrap()) < validation(&h[0]));
    trained
}

/// Mean A over the bins wholly inside good columns and over those wholly outside, and the share of test
/// samples whose best bin is a good one.
fn heading_separation(
    decoder: &Decoder,
    widths: std::ops::RangeInclusive<usize>,
) -> (f32, f32, f32) {
    let table = table();
    let (test, _) = problem(40, 99, widths);
    let p = predict(decoder, &test.features, C, H, W).unwrap();
    let (mut good, mut bad, mut hits) = (Vec::new(), Vec::new(), 0);
    for (i, heatmap) in p.chunks(16 * W * H).enumerate() {
        let a = table.fold(heatmap);
        let label = &test.heading_labels[i * 3 * BINS..i * 3 * BINS + BINS];
        let mut best = (f32::MIN, 0.0);
        for k in 0..BINS {
            if a[k].is_nan() {
                continue;
            }
            if label[k] == 1.0 {
                good.push(a[k]);
            } else if label[k] == 0.0 {
                bad.push(a[k]);
            }
            if a[k] > best.0 {
                best = (a[k], label[k]);
            }
        }
        hits += usize::from(best.1 > 0.0);
    }
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
    (mean(&good), mean(&bad), hits as f32 / 40.0)
}

#[test]
fn ours_scores_the_headings_of_the_good_columns_highest() {
    let trained = fit(Method::OURS, 2..=3);
    let (good, bad, hits) = heading_separation(&trained.decoder, 2..=3);
    eprintln!("ours: mean A good {good:.3}, elsewhere {bad:.3}, argmax good in {hits:.2}");
    assert!(good > 3.0 * bad, "good bins {good} vs others {bad}");
    assert!(
        hits >= 0.9,
        "the best bin is a good one in {hits} of the test samples"
    );
}

#[test]
fn dos_scores_the_demonstrated_heading_highest() {
    let trained = fit(Method::DOS, 1..=1);
    assert_eq!(trained.skipped, 0);
    let (good, bad, hits) = heading_separation(&trained.decoder, 1..=1);
    eprintln!("dos: mean A good {good:.3}, elsewhere {bad:.3}, argmax good in {hits:.2}");
    assert!(good > bad + 0.3, "good bins {good} vs others {bad}");
    assert!(
        hits >= 0.9,
        "the best bin is a good one in {hits} of the test samples"
    );

    // A constant output (the last layer's bias alone), where the old DOS loss settled, fails both.
    let mut constant = trained.decoder.clone();
    constant.convs[2].weight.fill(0.0);
    let (good, bad, hits) = heading_separation(&constant, 1..=1);
    assert!(good <= bad + 0.3 && hits < 0.9, "{good} {bad} {hits}");
}

#[test]
fn lrn_lights_the_pixels_of_the_good_columns() {
    let trained = fit(Method::LRN, 2..=3);
    let (test, good_columns) = problem(40, 99, 2..=3);
    let p = predict(&trained.decoder, &test.features, C, H, W).unwrap();
    let (mut good, mut bad) = (Vec::new(), Vec::new());
    for (heatmap, columns) in p.chunks(16 * W * H).zip(&good_columns) {
        for (j, v) in heatmap.iter().enumerate() {
            if columns[j % (4 * W)] {
                good.push(*v)
            } else {
                bad.push(*v)
            }
        }
    }
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
    let (good, bad) = (mean(&good), mean(&bad));
    eprintln!("lrn: mean p good {good:.3}, elsewhere {bad:.3}");
    assert!(good > 0.7 && bad < 0.2, "good pixels {good}, others {bad}");
}

#[test]
fn the_same_seed_gives_the_same_weights() {
    let (samples, _) = problem(40, 3, 2..=3);
    let params = TrainParams {
        epochs: 2,
        ..params()
    };
    let run = |seed| {
        let params = TrainParams {
            seed,
            ..params.clone()
        };
        train(
            &samples,
            &table(),
            &Method::OURS,
            &params,
            None,
            &mut |_| {},
        )
        .unwrap()
        .decoder
    };
    let a = run(4);
    assert_eq!(a, run(4));
    assert_ne!(a.convs, run(5).convs);
}
