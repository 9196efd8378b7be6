//! farsight_eval against scikit-learn and a brute-force NumPy MHD (tests/peers/metrics_reference.py), on seeded
//! random arrays (continuous scores and scores with many ties) and hand cases, and the heading bins of many
//! samples pooled after scaling each to its largest score. The largest differences are printed
//! (`cargo test -p farsight_eval -- --nocapture`).

use farsight_eval::{Confusion, MethodTally, average_precision, modified_hausdorff, roc_auc};
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use serde_json::{Value, json};

const TOLERANCE: f64 = 1e-12;

type Points = Vec<[f64; 2]>;

struct Case {
    scores: Vec<f64>,
    truth: Vec<bool>,
    pred: Vec<bool>,
}

impl Case {
    fn new(scores: Vec<f64>, truth: Vec<bool>) -> Self {
        let pred = scores.iter().map(|&s| s >= 0.5).collect();
        Self {
            scores,
            truth,
            pred,
        }
    }
}

/// `n` samples, positives at `prevalence`, scores that lean towards the truth, rounded to `levels` values in
/// [0, 1] (few levels: many ties) or continuous (`levels` = 0).
fn random_case(rng: &mut ChaCha8Rng, n: usize, prevalence: f64, levels: u32) -> Case {
    let truth: Vec<bool> = (0..n).map(|_| rng.random::<f64>() < prevalence).collect();
    let scores = truth
        .iter()
        .map(|&t| {
            let s = (0.7 * rng.random::<f64>() + if t { 0.3 } else { 0.0 }).min(1.0);
            if levels == 0 {
                s
            } else {
                (s * f64::from(levels)).round() / f64::from(levels)
            }
        })
        .collect();
    Case::new(scores, truth)
}

fn hand_cases() -> Vec<Case> {
    let t = true;
    let f = false;
    vec![
        // Perfect, reversed, all tied.
        Case::new(vec![0.9, 0.8, 0.2, 0.1], vec![t, t, f, f]),
        Case::new(vec![0.9, 0.8, 0.2, 0.1], vec![f, f, t, t]),
        Case::new(vec![0.5; 6], vec![t, f, f, t, f, f]),
        // Ties across classes at one threshold, negative and large scores, −0.0 tied with 0.0.
        Case::new(vec![0.3, 0.3, 0.7, 0.1, 0.7], vec![t, f, f, t, t]),
        Case::new(
            vec![-2.0, 1e9, -1e-3, 0.0, -0.0, 3.5],
            vec![f, t, f, t, f, t],
        ),
        // One positive; one negative; all one class (AUROC undefined; AP undefined without positives).
        Case::new(vec![0.1, 0.4, 0.35, 0.8], vec![f, f, t, f]),
        Case::new(vec![0.1, 0.4, 0.35, 0.8], vec![t, t, f, t]),
        Case::new(vec![0.2, 0.6, 0.6], vec![t, t, t]),
        Case::new(vec![0.2, 0.6, 0.6], vec![f, f, f]),
        // Nothing predicted positive: precision's zero division.
        Case::new(vec![0.1, 0.2, 0.3], vec![t, f, t]),
    ]
}

fn peer(request: &Value) -> Value {
    let reply = farsight_testkit::peer_exchange(
        "metrics_reference.py",
        &[],
        request.to_string().as_bytes(),
    );
    serde_json::from_slice(&reply).unwrap()
}

/// Checks an undefined metric against scikit-learn's null, a defined one against its value; returns the
/// difference.
fn compare<E: std::fmt::Debug>(name: &str, ours: Result<f64, E>, theirs: &Value) -> f64 {
    match (ours, theirs.as_f64()) {
        (Ok(a), Some(b)) => {
            assert!(
                (a - b).abs() <= TOLERANCE,
                "{name}: {a} vs scikit-learn {b}"
            );
            (a - b).abs()
        }
        (Err(_), None) => 0.0,
        (ours, _) => panic!("{name}: {ours:?} vs scikit-learn {theirs}"),
    }
}

#[test]
fn classification_equals_scikit_learn() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut cases = hand_cases();
    let hand = cases.len();
    for (n, prevalence, levels) in [
        (2000, 0.1, 0),
        (2000, 0.1, 4),
        (1500, 0.4, 10),
        (777, 0.03, 3),
        (50, 0.5, 2),
        (3000, 0.2, 100),
        (13, 0.3, 0),
        (400, 0.9, 5),
    ] {
        cases.push(random_case(&mut rng, n, prevalence, levels));
    }
    // The split of a table: its samples pooled, against the sum of their confusions.
    let pooled = hand..cases.len();
    let all = Case {
        scores: cases[pooled.clone()]
            .iter()
            .flat_map(|c| c.scores.clone())
            .collect(),
        truth: cases[pooled.clone()]
            .iter()
            .flat_map(|c| c.truth.clone())
            .collect(),
        pred: cases[pooled.clone()]
            .iter()
            .flat_map(|c| c.pred.clone())
            .collect(),
    };
    let summed: Confusion = cases[pooled]
        .iter()
        .map(|c| Confusion::from(&c.pred, &c.truth).unwrap())
        .sum();
    cases.push(all);

    let request = json!({
        "classification": cases.iter().map(|c| json!({
            "scores": c.scores, "truth": c.truth, "pred": c.pred,
        })).collect::<Vec<_>>(),
    });
    let reply = peer(&request);
    let reference = reply["classification"].as_array().unwrap();
    assert_eq!(reference.len(), cases.len());
    let mut worst = [0.0f64; 3];
    for (i, (case, theirs)) in cases.iter().zip(reference).enumerate() {
        worst[0] = worst[0].max(compare(
            &format!("case {i} AUROC"),
            roc_auc(&case.scores, &case.truth),
            &theirs["roc_auc"],
        ));
        worst[1] = worst[1].max(compare(
            &format!("case {i} AP"),
            average_precision(&case.scores, &case.truth),
            &theirs["average_precision"],
        ));
        let confusion = Confusion::from(&case.pred, &case.truth).unwrap();
        for (name, value) in [
            ("precision", confusion.precision()),
            ("recall", confusion.recall()),
            ("f1", confusion.f1()),
        ] {
            worst[2] = worst[2].max(compare(
                &format!("case {i} {name}"),
                Ok::<_, ()>(value),
                &theirs[name],
            ));
        }
        if i + 1 == cases.len() {
            assert_eq!(
                confusion, summed,
                "pooled counts are the sum of the samples'"
            );
        }
    }
    println!(
        "largest difference from scikit-learn: AUROC {:.1e}, AP {:.1e}, precision/recall/F1 {:.1e}",
        worst[0], worst[1], worst[2]
    );
}

#[test]
fn mhd_equals_brute_force_numpy() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut cases: Vec<(Points, Points)> = vec![
        (vec![[0.0, 0.0]], vec![[3.0, 4.0]]),
        (vec![[0.0, 0.0], [0.0, 0.0], [1.0, 0.0]], vec![[0.0, 1.0]]),
    ];
    // Random walks like traced paths (half-metre steps) and scattered point clouds, of unequal lengths.
    let walk = |rng: &mut ChaCha8Rng, n: usize| {
        let mut p = [rng.random::<f64>() * 10.0, rng.random::<f64>() * 10.0];
        (0..n)
            .map(|_| {
                let a = rng.random::<f64>() * std::f64::consts::TAU;
                p = [p[0] + 0.5 * a.cos(), p[1] + 0.5 * a.sin()];
                p
            })
            .collect::<Points>()
    };
    for (n, m) in [(60, 45), (1, 30), (200, 180), (7, 7)] {
        let (a, b) = (walk(&mut rng, n), walk(&mut rng, m));
        cases.push((a, b));
        let cloud = |rng: &mut ChaCha8Rng, k: usize| {
            (0..k)
                .map(|_| [rng.random::<f64>() * 50.0 - 25.0, rng.random::<f64>() * 5.0])
                .collect::<Vec<_>>()
        };
        let (a, b) = (cloud(&mut rng, n), cloud(&mut rng, m));
        cases.push((a, b));
    }
    let request = json!({
        "mhd": cases.iter().map(|(a, b)| json!({"a": a, "b": b})).collect::<Vec<_>>(),
    });
    let reply = peer(&request);
    let reference = reply["mhd"].as_array().unwrap();
    assert_eq!(reference.len(), cases.len());
    let mut worst = 0.0f64;
    for (i, ((a, b), theirs)) in cases.iter().zip(reference).enumerate() {
        worst = worst.max(compare(
            &format!("MHD case {i}"),
            modified_hausdorff(a, b),
            theirs,
        ));
    }
    println!("largest difference from the NumPy MHD: {worst:.1e}");
}

/// Heading bins of samples with their own scales (eight decades, one sample all zero), fields of view and unknown
/// bins, pooled by [`MethodTally`]: its pooled arrays are each sample's valid scores over their largest, and AP,
/// AUROC and the cut's precision, recall and F1 on them are scikit-learn's.
#[test]
fn bins_pooled_per_sample_scaled_equal_scikit_learn() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let (bins, threshold) = (128, 0.5);
    let mut tally = MethodTally::default();
    let (mut expected_scores, mut expected_truth) = (Vec::new(), Vec::new());
    for sample in 0..60 {
        let scale = 10f32.powf(rng.random::<f32>() * 8.0 - 4.0);
        let first = rng.random_range(0..40);
        let visible: Vec<bool> = (0..bins)
            .map(|b| (first..first + 70).contains(&b))
            .collect();
        let frontier: Vec<bool> = (0..bins).map(|_| rng.random::<f64>() < 0.05).collect();
        let scores: Vec<f32> = (0..bins)
            .map(|b| match rng.random_range(0..20) {
                0 => f32::NAN,
                _ if sample == 0 => 0.0,
                // Leaning towards the frontiers, in ten levels: ties within and across samples.
                _ => {
                    let s = 0.7 * rng.random::<f32>() + if frontier[b] { 0.3 } else { 0.0 };
                    scale * (s * 10.0).round() / 10.0
                }
            })
            .collect();
        tally
            .add_headings(&scores, &visible, &frontier, threshold, 2)
            .unwrap();
        let valid: Vec<usize> = (0..bins)
            .filter(|&b| visible[b] && scores[b].is_finite())
            .collect();
        let top = valid
            .iter()
            .map(|&b| f64::from(scores[b]))
            .fold(0.0, f64::max);
        for &b in &valid {
            let s = f64::from(scores[b]);
            expected_scores.push(if top > 0.0 { s / top } else { 0.0 });
            expected_truth.push(frontier[b]);
        }
    }
    assert_eq!(tally.bins.scores, expected_scores);
    assert_eq!(tally.bins.truth, expected_truth);
    let pred: Vec<bool> = expected_scores.iter().map(|&s| s >= threshold).collect();
    let request = json!({
        "classification": [{"scores": expected_scores, "truth": expected_truth, "pred": pred}],
    });
    let theirs = &peer(&request)["classification"][0];
    let ap = compare(
        "pooled AP",
        average_precision(&tally.bins.scores, &tally.bins.truth),
        &theirs["average_precision"],
    );
    compare(
        "pooled AUROC",
        roc_auc(&tally.bins.scores, &tally.bins.truth),
        &theirs["roc_auc"],
    );
    let c = tally.bins.confusion;
    for (name, value) in [
        ("precision", c.precision()),
        ("recall", c.recall()),
        ("f1", c.f1()),
    ] {
        compare(name, Ok::<_, ()>(value), &theirs[name]);
    }
    println!(
        "pooled bins: {} of {} positive, AP {:.3} (difference from scikit-learn {ap:.1e})",
        c.true_positives + c.false_negatives,
        expected_truth.len(),
        average_precision(&tally.bins.scores, &tally.bins.truth).unwrap()
    );
}
