//! Tables I and II, `metrics.json` and the charts, from the splits' tallies.

use image::RgbImage;
use serde_json::{Value, json};

use crate::classify::{Confusion, average_precision, roc_auc};
use crate::goal::PathOutcome;
use crate::table::{Better, Table, TableError};
use crate::tally::{MethodTally, Pooled, SplitTally, Summary};
use crate::tolerant::Tolerant;

/// How the tallies were made, for the tables' notes and `metrics.json`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Predicted positive at this fraction of the sample's largest score.
    pub threshold: f64,
    /// Heading bins matched within ± this many.
    pub tolerance_bins: usize,
    /// The far field's ground is beyond this distance from the vehicle [m].
    pub far_field_m: f64,
}

/// A row of Table I from a method's pooled pixels.
type PixelColumn = fn(&Metrics) -> Option<f64>;
/// A classification row of Table II from a method's pooled bins.
type BinColumn = fn(&Metrics, &Tolerant) -> Option<f64>;

/// Table I (image space), Table II (heading space) and every count and spread behind them.
#[derive(Debug, Clone)]
pub struct Report {
    pub image: Table,
    pub heading: Table,
    pub metrics: Value,
    settings: Settings,
}

impl Report {
    /// `models` name the columns of `splits`' method tallies, in order; `baselines` (NFE, the true frontiers)
    /// choose a heading without a decoder and are added to Table II's goal-conditioned rows.
    pub fn new(
        models: &[&str],
        baselines: &[&str],
        splits: &[(String, SplitTally)],
        settings: Settings,
    ) -> Result<Self, TableError> {
        let mut with_nfe = models.to_vec();
        with_nfe.extend(baselines);
        let mut image = Table::new("Environment", models);
        let mut heading = Table::new("Split - metric type", &with_nfe);
        let tolerance = format!("±{} bins", settings.tolerance_bins);
        let mut per_split = serde_json::Map::new();
        for (split, tally) in splits {
            let of = |f: fn(&MethodTally) -> &Pooled| -> Vec<Metrics> {
                tally.methods.iter().map(|m| Metrics::of(f(m))).collect()
            };
            let (pixels, far, bins) = (of(|m| &m.pixels), of(|m| &m.far_pixels), of(|m| &m.bins));
            for (group, metrics) in [(split.clone(), &pixels), (format!("{split} (far)"), &far)] {
                let rows: [(&str, Better, PixelColumn); 6] = [
                    ("AUROC", Better::Higher, |m| m.auroc),
                    ("AUPRC", Better::Higher, |m| m.average_precision),
                    ("F1", Better::Higher, |m| Some(m.confusion.f1())),
                    ("Precision", Better::Higher, |m| {
                        Some(m.confusion.precision())
                    }),
                    ("Recall", Better::Higher, |m| Some(m.confusion.recall())),
                    ("Base rate", Better::Neither, |m| {
                        Some(m.confusion.base_rate())
                    }),
                ];
                for (metric, better, f) in rows {
                    let values: Vec<_> = metrics.iter().map(f).collect();
                    image.push(&group, metric, better, &values)?;
                }
            }

            let group = format!("{split} - classification");
            let rows: [(String, Better, BinColumn); 8] = [
                ("F1".into(), Better::Higher, |m, _| Some(m.confusion.f1())),
                ("Precision".into(), Better::Higher, |m, _| {
                    Some(m.confusion.precision())
                }),
                ("Recall".into(), Better::Higher, |m, _| {
                    Some(m.confusion.recall())
                }),
                (format!("F1 ({tolerance})"), Better::Higher, |_, t| {
                    Some(t.f1())
                }),
                (
                    format!("Precision ({tolerance})"),
                    Better::Higher,
                    |_, t| Some(t.precision()),
                ),
                (format!("Recall ({tolerance})"), Better::Higher, |_, t| {
                    Some(t.recall())
                }),
                ("AP (bins)".into(), Better::Higher, |m, _| {
                    m.average_precision
                }),
                ("Base rate".into(), Better::Neither, |m, _| {
                    Some(m.confusion.base_rate())
                }),
            ];
            for (metric, better, f) in rows {
                let values: Vec<_> = (bins.iter().zip(&tally.methods))
                    .map(|(m, t)| f(m, &t.tolerant_bins))
                    // A baseline has no heatmap or scores of its own: no classification.
                    .chain(baselines.iter().map(|_| None))
                    .collect();
                heading.push(&group, &metric, better, &values)?;
            }
            let paired = |f: fn(&PathOutcome) -> f64| -> Vec<Option<Summary>> {
                tally
                    .paired
                    .iter()
                    .map(|p| Summary::of(&p.iter().map(f).collect::<Vec<_>>()))
                    .collect()
            };
            let (errors, mhd, regret) = (
                paired(|o| o.heading_error),
                paired(|o| o.mhd),
                paired(|o| o.regret),
            );
            let means =
                |s: &[Option<Summary>]| s.iter().map(|s| s.map(|s| s.mean)).collect::<Vec<_>>();
            let group = format!("{split} - goal-conditioned");
            heading
                .push(
                    &group,
                    "Heading error [rad]",
                    Better::Lower,
                    &means(&errors),
                )?
                .push(&group, "MHD [m]", Better::Lower, &means(&mhd))?
                .push(&group, "Regret [m]", Better::Lower, &means(&regret))?;
            // A rule that chooses among the bins in view cannot head for a goal outside the view, while NFE
            // does: the two cases apart.
            let views =
                [("goal in view", true), ("goal out of view", false)].map(|(view, wanted)| {
                    let subset = |f: fn(&PathOutcome) -> f64| -> Vec<Option<Summary>> {
                        let values = |p: &Vec<PathOutcome>| -> Vec<f64> {
                            p.iter()
                                .zip(&tally.goal_in_view)
                                .filter(|&(_, &in_view)| in_view == wanted)
                                .map(|(o, _)| f(o))
                                .collect()
                        };
                        tally
                            .paired
                            .iter()
                            .map(|p| Summary::of(&values(p)))
                            .collect()
                    };
                    let n = tally.goal_in_view.iter().filter(|&&v| v == wanted).count();
                    (view, n, subset(|o| o.heading_error), subset(|o| o.regret))
                });
            for (view, n, errors, regret) in &views {
                if *n > 0 {
                    let group = format!("{split} - {view} ({n})");
                    heading
                        .push(&group, "Heading error [rad]", Better::Lower, &means(errors))?
                        .push(&group, "Regret [m]", Better::Lower, &means(regret))?;
                }
            }

            let mut per_method = serde_json::Map::new();
            for (i, name) in with_nfe.iter().enumerate() {
                let mut entry = json!({
                    "goal_conditioned_outcomes": tally.outcomes[i],
                    "heading_error_rad": errors[i].map(summary),
                    "mhd_m": mhd[i].map(summary),
                    "regret_m": regret[i].map(summary),
                });
                for (view, _, errors, regret) in &views {
                    entry[view.replace(' ', "_")] = json!({
                        "heading_error_rad": errors[i].map(summary),
                        "regret_m": regret[i].map(summary),
                    });
                }
                if i < models.len() {
                    entry["pixels"] = pixels[i].json();
                    entry["far_pixels"] = far[i].json();
                    entry["bins"] = bins[i].json();
                    entry["tolerant_bins"] = tolerant_json(&tally.methods[i].tolerant_bins);
                }
                per_method.insert(name.to_string(), entry);
            }
            per_split.insert(
                split.clone(),
                json!({
                    "samples": tally.samples,
                    "goal_conditioned_samples": tally.goal_samples,
                    "paired_samples": tally.paired[0].len(),
                    "paired_goal_in_view": views[0].1,
                    "methods": per_method,
                }),
            );
        }
        let metrics = json!({
            "threshold": settings.threshold,
            "tolerance_bins": settings.tolerance_bins,
            "far_field_m": settings.far_field_m,
            "splits": per_split,
        });
        Ok(Self {
            image,
            heading,
            metrics,
            settings,
        })
    }

    /// `tables.md`: both tables, each with a note on how it was counted.
    pub fn markdown(&self) -> String {
        let Settings {
            threshold,
            tolerance_bins,
            far_field_m,
        } = self.settings;
        format!(
            "## Table I: image-space affordance classification\n\n{}\n\
             Non-sky heatmap pixels; (far): the ground beyond {far_field_m} m from the vehicle only. Scores \
             scaled per image by its largest over those pixels, predicted positive at {threshold} of it. Base \
             rate: the share of positive pixels (a guess's precision and AUPRC).\n\n\
             ## Table II: offline frontier estimation\n\n{}\n\
             Heading bins in view, scores scaled per sample, predicted positive at {threshold} of the largest; \
             ±{tolerance_bins} bins: a prediction (a frontier) counts as found with a frontier (a prediction) \
             that near. Goal-conditioned means are over the samples where every method and NFE have both \
             metrics (metrics.json: counts and standard errors).\n",
            self.image.to_markdown(),
            self.heading.to_markdown()
        )
    }

    /// The charts, by file name.
    pub fn charts(&self) -> Result<Vec<(&'static str, RgbImage)>, TableError> {
        let recall = format!("Recall (±{} bins)", self.settings.tolerance_bins);
        [
            (&self.image, "AUROC", "auroc.png"),
            (&self.heading, recall.as_str(), "heading_recall.png"),
            (&self.heading, "AP (bins)", "ap_bins.png"),
            (&self.heading, "Heading error [rad]", "heading_error.png"),
            (&self.heading, "MHD [m]", "mhd.png"),
        ]
        .into_iter()
        .map(|(table, metric, file)| Ok((file, table.bar_chart(metric)?)))
        .collect()
    }
}

fn summary(s: Summary) -> Value {
    json!({"mean": s.mean, "standard_error": s.standard_error, "n": s.n})
}

/// One method's pooled pixels or bins, each ranking metric computed once.
struct Metrics {
    count: usize,
    auroc: Option<f64>,
    average_precision: Option<f64>,
    confusion: Confusion,
}

impl Metrics {
    fn of(p: &Pooled) -> Self {
        Self {
            count: p.truth.len(),
            auroc: roc_auc(&p.scores, &p.truth).ok(),
            average_precision: average_precision(&p.scores, &p.truth).ok(),
            confusion: p.confusion,
        }
    }

    fn json(&self) -> Value {
        let c = self.confusion;
        json!({
            "count": self.count,
            "positives": c.true_positives + c.false_negatives,
            "base_rate": c.base_rate(),
            "auroc": self.auroc,
            "average_precision": self.average_precision,
            "f1": c.f1(),
            "precision": c.precision(),
            "recall": c.recall(),
            "confusion": {
                "tp": c.true_positives, "fp": c.false_positives, "fn": c.false_negatives, "tn": c.true_negatives,
            },
        })
    }
}

fn tolerant_json(t: &Tolerant) -> Value {
    json!({
        "f1": t.f1(),
        "precision": t.precision(),
        "recall": t.recall(),
        "matched_predictions": t.matched_predictions,
        "predictions": t.predictions,
        "recalled_truths": t.recalled_truths,
        "truths": t.truths,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mask::PixelTruth;

    const MODELS: [&str; 6] = [
        "LRN",
        "DOS",
        "Ours",
        "Ours-oracle",
        "Ours-demo",
        "Ours-prior",
    ];

    /// Two splits, six models: model m predicts the frontier bin shifted by m bins, and lights the positive
    /// pixel less with m.
    fn splits() -> Vec<(String, SplitTally)> {
        let t = |positive, far| Some(PixelTruth { positive, far });
        let mask = [None, t(true, true), t(false, true), t(false, false)];
        ["similar", "OOD"]
            .iter()
            .map(|&name| {
                let mut tally = SplitTally::new(MODELS.len(), 1);
                for (m, method) in tally.methods.iter_mut().enumerate() {
                    let mut scores = [0.1f32; 12];
                    scores[4 + m] = 1.0;
                    let frontier: Vec<bool> = (0..12).map(|b| b == 4).collect();
                    method
                        .add_headings(&scores, &[true; 12], &frontier, 0.5, 2)
                        .unwrap();
                    let heatmap = [5.0, 1.0 - 0.08 * m as f32, 0.5, 0.2];
                    method.add_image(&heatmap, &mask, 0.5).unwrap();
                }
                tally.samples = 1;
                let outcome = |e: f64| {
                    Some(PathOutcome {
                        heading_error: e,
                        mhd: 2.0 * e,
                        regret: 3.0 * e,
                    })
                };
                let all: Vec<_> = (0..=MODELS.len())
                    .map(|m| outcome(0.1 * m as f64))
                    .collect();
                tally.add_outcomes(&all, true);
                tally.add_outcomes(&all, true);
                let mut out_of_view = all.clone();
                out_of_view[0] = outcome(1.0);
                tally.add_outcomes(&out_of_view, false);
                let mut one_missing = all.clone();
                one_missing[1] = None;
                tally.add_outcomes(&one_missing, true);
                (name.to_owned(), tally)
            })
            .collect()
    }

    #[test]
    fn tables_json_and_charts_cover_every_model_and_split() {
        let settings = Settings {
            threshold: 0.5,
            tolerance_bins: 2,
            far_field_m: 20.0,
        };
        let report = Report::new(&MODELS, &["NFE"], &splits(), settings).unwrap();
        let markdown = report.markdown();
        for line in [
            "| Environment | Metric | LRN | DOS | Ours | Ours-oracle | Ours-demo | Ours-prior |",
            "| similar (far) | AUROC ↑ | **1.00** | **1.00** | **1.00** | **1.00** | **1.00** | **1.00** |",
            "|  | Base rate | 0.33 | 0.33 | 0.33 | 0.33 | 0.33 | 0.33 |",
            // Exact bins: only LRN's prediction is on the frontier; within ±2 bins LRN, DOS and Ours are.
            "| similar - classification | F1 ↑ | **1.00** | 0.00 | 0.00 | 0.00 | 0.00 | 0.00 | -- |",
            "|  | Recall (±2 bins) ↑ | **1.00** | **1.00** | **1.00** | 0.00 | 0.00 | 0.00 | -- |",
            "|  | Base rate | 0.08 | 0.08 | 0.08 | 0.08 | 0.08 | 0.08 | -- |",
            "| OOD - goal-conditioned | Heading error [rad] ↓ | 0.33 | **0.10** | 0.20 | 0.30 | 0.40 | 0.50 | 0.60 |",
            "| OOD - goal in view (2) | Heading error [rad] ↓ | **0.00** | 0.10 | 0.20 | 0.30 | 0.40 | 0.50 | 0.60 |",
            "| OOD - goal out of view (1) | Heading error [rad] ↓ | 1.00 | **0.10** | 0.20 | 0.30 | 0.40 | 0.50 | 0.60 |",
            "|  | Regret [m] ↓ | 3.00 | **0.30** | 0.60 | 0.90 | 1.20 | 1.50 | 1.80 |",
        ] {
            assert!(markdown.contains(line), "no {line:?} in\n{markdown}");
        }
        let similar = &report.metrics["splits"]["similar"];
        assert_eq!(similar["goal_conditioned_samples"], 4);
        assert_eq!(similar["paired_samples"], 3);
        assert_eq!(similar["paired_goal_in_view"], 2);
        let dos = &similar["methods"]["DOS"];
        assert_eq!(dos["goal_conditioned_outcomes"], 3);
        assert_eq!(dos["heading_error_rad"]["n"], 3);
        let lrn = &similar["methods"]["LRN"];
        assert_eq!(lrn["goal_out_of_view"]["regret_m"]["mean"], 3.0);
        assert_eq!(lrn["goal_in_view"]["regret_m"]["n"], 2);
        assert!(dos["heading_error_rad"]["standard_error"].as_f64().unwrap() < 1e-15);
        assert_eq!(dos["far_pixels"]["count"], 2);
        assert_eq!(dos["bins"]["positives"], 1);
        let nfe_mhd = similar["methods"]["NFE"]["mhd_m"]["mean"].as_f64().unwrap();
        assert!((nfe_mhd - 1.2).abs() < 1e-12, "{nfe_mhd}");
        assert!(similar["methods"]["NFE"].get("bins").is_none());
        let charts = report.charts().unwrap();
        let files: Vec<&str> = charts.iter().map(|(f, _)| *f).collect();
        assert_eq!(
            files,
            [
                "auroc.png",
                "heading_recall.png",
                "ap_bins.png",
                "heading_error.png",
                "mhd.png"
            ]
        );
    }
}
