//! Time series recorded during a run, downsampled to a fixed rate.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Sampled time series: sample times and named columns of the same length.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Trace {
    /// Sample times (s).
    #[serde(deserialize_with = "crate::report::nan::vec")]
    pub t_s: Vec<f64>,
    /// Columns by name; the name carries the unit (`tilt_deg`, `com_height_mm`).
    #[serde(flatten, deserialize_with = "columns")]
    pub series: BTreeMap<String, Vec<f64>>,
}

/// Trace columns, `null` (a NaN written to JSON) read as NaN.
fn columns<'de, D: serde::Deserializer<'de>>(d: D) -> Result<BTreeMap<String, Vec<f64>>, D::Error> {
    let raw = BTreeMap::<String, Vec<Option<f64>>>::deserialize(d)?;
    Ok(raw.into_iter().map(|(k, v)| (k, v.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect())).collect())
}

impl Trace {
    /// Appends one sample.
    pub fn push(&mut self, t: f64, values: &[(&str, f64)]) {
        self.t_s.push(t);
        for (name, v) in values {
            self.series.entry((*name).to_string()).or_default().push(*v);
        }
    }

    /// The column `name` (empty if absent).
    pub fn column(&self, name: &str) -> &[f64] {
        self.series.get(name).map(|v| v.as_slice()).unwrap_or(&[])
    }
}

/// Steps between samples for a sampling rate `hz` at time step `dt` (at least 1).
pub fn stride(dt: f64, hz: f64) -> usize {
    ((1.0 / (hz * dt)).round() as usize).max(1)
}

/// Rounds for JSON output (keeps files small; traces are for plots, metrics keep full precision).
pub fn round_to(v: f64, digits: i32) -> f64 {
    let s = 10f64.powi(digits);
    (v * s).round() / s
}
