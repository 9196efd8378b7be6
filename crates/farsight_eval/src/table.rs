//! Tables of metrics by method, as the paper's: Markdown with the best value of each row in bold, metric rows
//! grouped by split (Table I's environments, Table II's metric types).

/// Which way a metric improves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Better {
    Higher,
    Lower,
    /// A reference, not a score (such as a base rate): no arrow, nothing bold.
    Neither,
}

impl Better {
    /// The arrow after the metric's name ("" for [`Better::Neither`]).
    pub(crate) fn arrow(self) -> &'static str {
        match self {
            Self::Higher => " ↑",
            Self::Lower => " ↓",
            Self::Neither => "",
        }
    }
}

/// Why a table row or chart cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableError {
    #[error("row {metric:?} has {got} values for {expected} methods")]
    RowLength {
        metric: String,
        expected: usize,
        got: usize,
    },
    #[error("the table has no row of metric {0:?}")]
    NoSuchMetric(String),
}

/// Metric rows × method columns.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    group_header: String,
    pub(crate) methods: Vec<String>,
    pub(crate) rows: Vec<Row>,
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Row {
    pub(crate) group: String,
    pub(crate) metric: String,
    pub(crate) better: Better,
    /// One per method; `None` where a method has no value (printed "--").
    pub(crate) values: Vec<Option<f64>>,
    /// Empty, or one per method: printed after its value as "± spread".
    pub(crate) spreads: Vec<Option<f64>>,
}

impl Table {
    /// An empty table with one column per method; `group_header` heads the first column (e.g. "Environment").
    pub fn new(group_header: &str, methods: &[&str]) -> Self {
        Self {
            group_header: group_header.to_owned(),
            methods: methods.iter().map(|&m| m.to_owned()).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends the row of `metric` in `group` (a split), one value per method.
    pub fn push(
        &mut self,
        group: &str,
        metric: &str,
        better: Better,
        values: &[Option<f64>],
    ) -> Result<&mut Self, TableError> {
        if values.len() != self.methods.len() {
            return Err(TableError::RowLength {
                metric: metric.to_owned(),
                expected: self.methods.len(),
                got: values.len(),
            });
        }
        self.rows.push(Row {
            group: group.to_owned(),
            metric: metric.to_owned(),
            better,
            values: values.to_vec(),
            spreads: Vec::new(),
        });
        Ok(self)
    }

    /// As [`Table::push`], each value printed with its spread (e.g. a standard deviation over seeds) as
    /// "value ± spread"; the best is chosen by value alone.
    pub fn push_with_spread(
        &mut self,
        group: &str,
        metric: &str,
        better: Better,
        values: &[Option<f64>],
        spreads: &[Option<f64>],
    ) -> Result<&mut Self, TableError> {
        if spreads.len() != self.methods.len() {
            return Err(TableError::RowLength {
                metric: metric.to_owned(),
                expected: self.methods.len(),
                got: spreads.len(),
            });
        }
        self.push(group, metric, better, values)?;
        if let Some(row) = self.rows.last_mut() {
            row.spreads = spreads.to_vec();
        }
        Ok(self)
    }

    /// The table in Markdown: values to 2 decimals, "--" where missing, the best printed value of each row in
    /// bold (all of them on a tie; NaN is never best; none of a [`Better::Neither`] row), the group named on its
    /// first row only.
    pub fn to_markdown(&self) -> String {
        let line = |cells: Vec<String>| format!("| {} |\n", cells.join(" | "));
        let mut header = vec![escape(&self.group_header), "Metric".to_owned()];
        header.extend(self.methods.iter().map(|m| escape(m)));
        let mut out = line(header);
        let mut rule = vec!["---".to_owned(); 2];
        rule.extend(self.methods.iter().map(|_| "---:".to_owned()));
        out += &line(rule);
        for (i, row) in self.rows.iter().enumerate() {
            let first_of_group = i == 0 || self.rows[i - 1].group != row.group;
            let group = if first_of_group {
                escape(&row.group)
            } else {
                String::new()
            };
            let mut cells = vec![
                group,
                format!("{}{}", escape(&row.metric), row.better.arrow()),
            ];
            // Compared as printed, so that values which print alike are bold alike.
            let printed: Vec<Option<String>> = row
                .values
                .iter()
                .map(|v| v.map(|v| format!("{v:.2}")))
                .collect();
            let shown = |s: &String| s.parse::<f64>().ok().filter(|v| !v.is_nan());
            let best = printed
                .iter()
                .flatten()
                .filter_map(shown)
                .reduce(|a, b| match row.better {
                    Better::Higher => a.max(b),
                    Better::Lower | Better::Neither => a.min(b),
                })
                .filter(|_| row.better != Better::Neither);
            cells.extend(printed.iter().enumerate().map(|(m, p)| {
                let spread = match row.spreads.get(m) {
                    Some(Some(spread)) => format!(" ± {spread:.2}"),
                    _ => String::new(),
                };
                match p {
                    None => "--".to_owned(),
                    Some(s) if shown(s).is_some() && shown(s) == best => {
                        format!("**{s}**{spread}")
                    }
                    Some(s) => format!("{s}{spread}"),
                }
            }));
            out += &line(cells);
        }
        out
    }
}

fn escape(text: &str) -> String {
    text.replace('|', "\\|")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table II of the paper, from its numbers.
    fn table_ii() -> Table {
        let mut table = Table::new("Metric Type", &["LRN", "DOS", "Ours", "NFE"]);
        let c = "Classification";
        let g = "Goal-Conditioned";
        table
            .push(
                c,
                "F1",
                Better::Higher,
                &[Some(0.13), Some(0.12), Some(0.15), None],
            )
            .unwrap()
            .push(
                c,
                "Precision",
                Better::Higher,
                &[Some(0.09), Some(0.11), Some(0.09), None],
            )
            .unwrap()
            .push(
                c,
                "Recall",
                Better::Higher,
                &[Some(0.47), Some(0.26), Some(0.76), None],
            )
            .unwrap()
            .push(
                g,
                "Heading Error",
                Better::Lower,
                &[Some(0.28), Some(0.56), Some(0.22), Some(0.40)],
            )
            .unwrap()
            .push(
                g,
                "MHD",
                Better::Lower,
                &[Some(4.04), Some(8.9), Some(3.76), Some(5.5)],
            )
            .unwrap();
        table
    }

    #[test]
    fn markdown_matches_the_papers_table_ii() {
        let expected = "\
| Metric Type | Metric | LRN | DOS | Ours | NFE |
| --- | --- | ---: | ---: | ---: | ---: |
| Classification | F1 ↑ | 0.13 | 0.12 | **0.15** | -- |
|  | Precision ↑ | 0.09 | **0.11** | 0.09 | -- |
|  | Recall ↑ | 0.47 | 0.26 | **0.76** | -- |
| Goal-Conditioned | Heading Error ↓ | 0.28 | 0.56 | **0.22** | 0.40 |
|  | MHD ↓ | 4.04 | 8.90 | **3.76** | 5.50 |
";
        assert_eq!(table_ii().to_markdown(), expected);
    }

    #[test]
    fn ties_as_printed_are_all_bold_and_nan_never_is() {
        let mut table = Table::new("Split", &["A", "B", "C"]);
        table
            .push(
                "x|y",
                "AUROC",
                Better::Higher,
                &[Some(0.691), Some(0.694), Some(f64::NAN)],
            )
            .unwrap();
        assert!(
            table
                .to_markdown()
                .ends_with("| x\\|y | AUROC ↑ | **0.69** | **0.69** | NaN |\n")
        );
        table
            .push("x|y", "Base rate", Better::Neither, &[Some(0.1); 3])
            .unwrap();
        assert!(
            table
                .to_markdown()
                .ends_with("| Base rate | 0.10 | 0.10 | 0.10 |\n")
        );
        assert_eq!(
            table.push("x", "F1", Better::Higher, &[None]).map(|_| ()),
            Err(TableError::RowLength {
                metric: "F1".into(),
                expected: 3,
                got: 1
            })
        );
    }
}
