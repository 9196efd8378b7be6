//! Validation shared by every parameter struct of this crate: each bad key gets its own line, so a parameter
//! file with three mistakes is fixed in one go.

use std::fmt;

/// One parameter that failed validation.
#[derive(Debug, Clone, PartialEq)]
pub struct InvalidParam {
    pub key: &'static str,
    pub reason: String,
}

/// Every parameter of a struct that failed validation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct InvalidParams(pub Vec<InvalidParam>);

impl fmt::Display for InvalidParams {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, p) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{}: {}", p.key, p.reason)?;
        }
        Ok(())
    }
}

/// Collects failed checks; `finish` turns them into a result.
#[derive(Default)]
pub(crate) struct Checker(Vec<InvalidParam>);

impl Checker {
    pub(crate) fn check(&mut self, ok: bool, key: &'static str, reason: impl FnOnce() -> String) {
        if !ok {
            self.0.push(InvalidParam {
                key,
                reason: reason(),
            });
        }
    }

    /// `value` must be finite and inside `[lo, hi]`.
    pub(crate) fn range(&mut self, key: &'static str, value: f64, lo: f64, hi: f64) {
        self.check(value.is_finite() && (lo..=hi).contains(&value), key, || {
            format!("{value} is not in [{lo}, {hi}]")
        });
    }

    /// `value` must be finite and `> 0`.
    pub(crate) fn positive(&mut self, key: &'static str, value: f64) {
        self.check(value.is_finite() && value > 0.0, key, || {
            format!("{value} must be a finite number > 0")
        });
    }

    /// `value` must be finite and `>= 0`.
    pub(crate) fn non_negative(&mut self, key: &'static str, value: f64) {
        self.check(value.is_finite() && value >= 0.0, key, || {
            format!("{value} must be a finite number >= 0")
        });
    }

    pub(crate) fn finite(&mut self, key: &'static str, values: &[f64]) {
        self.check(values.iter().all(|v| v.is_finite()), key, || {
            format!("{values:?} must all be finite")
        });
    }

    pub(crate) fn finish(self) -> Result<(), InvalidParams> {
        if self.0.is_empty() {
            Ok(())
        } else {
            Err(InvalidParams(self.0))
        }
    }
}
