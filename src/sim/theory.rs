//! A simulated quantity against the value a theory predicts without the simulator
//! (DESIGN.md §6: `predicted`, `measured`, `tolerance`, `agrees`), and the margin a
//! verdict is given at.

use serde::{Deserialize, Serialize};

/// One prediction and what the simulation measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TheoryCheck {
    /// What is compared, with its unit in the name (`threshold_rate_rad_s`).
    pub quantity: String,
    /// The value of the theory (closed form or a computation that does not simulate).
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub predicted: f64,
    /// The value the simulation gives.
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub measured: f64,
    /// Largest |measured − predicted| that counts as agreement, in the quantity's unit.
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub tolerance: f64,
    pub agrees: bool,
    /// When the theory gives a range rather than a value: its lower end (the upper is
    /// `predicted`), and the row agrees when `measured` lies within `tolerance` of the range.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lower_bound: Option<f64>,
    /// The theory, and why the tolerance is what it is, in words.
    pub theory: String,
    /// Why the theory does not describe this body, when it does not (then the row is
    /// recorded for information and `agrees` does not enter the verdict).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub not_applicable: Option<String>,
}

impl TheoryCheck {
    /// A check with an absolute tolerance.
    pub fn new(
        quantity: &str,
        predicted: f64,
        measured: f64,
        tolerance: f64,
        theory: impl Into<String>,
    ) -> TheoryCheck {
        let agrees = miss(measured, None, predicted).abs() <= tolerance;
        TheoryCheck {
            quantity: quantity.into(),
            predicted,
            measured,
            tolerance,
            agrees,
            lower_bound: None,
            theory: theory.into(),
            not_applicable: None,
        }
    }

    /// A check against the range [`lower`, `predicted`] with an absolute tolerance; a range
    /// that is one value (`lower` ≥ `predicted`) is [`TheoryCheck::new`]'s check.
    pub fn within(
        quantity: &str,
        lower: f64,
        predicted: f64,
        measured: f64,
        tolerance: f64,
        theory: impl Into<String>,
    ) -> TheoryCheck {
        let mut c = Self::new(quantity, predicted, measured, tolerance, theory);
        if lower < predicted {
            c.lower_bound = Some(lower);
            c.agrees = miss(measured, c.lower_bound, predicted).abs() <= tolerance;
        }
        c
    }

    /// Marks the row as outside the theory's assumptions, for the reason given.
    pub fn outside_theory(mut self, reason: Option<String>) -> TheoryCheck {
        self.not_applicable = reason;
        self
    }

    /// Whether the row agrees, or lies outside its theory's assumptions.
    pub fn holds(&self) -> bool {
        self.agrees || self.not_applicable.is_some()
    }

    /// A check with a tolerance relative to |predicted|.
    pub fn relative(
        quantity: &str,
        predicted: f64,
        measured: f64,
        relative: f64,
        theory: impl Into<String>,
    ) -> TheoryCheck {
        Self::new(quantity, predicted, measured, relative * predicted.abs(), theory)
    }
}

/// How far `measured` lies outside [`lower`, `predicted`] (signed: negative below; 0 inside),
/// or from `predicted` when there is no lower end.
pub fn miss(measured: f64, lower: Option<f64>, predicted: f64) -> f64 {
    match lower {
        Some(l) if measured < l => measured - l,
        Some(_) => (measured - predicted).max(0.0),
        None => measured - predicted,
    }
}

/// The margin a scenario's verdict is given at: the body passes when `value` is at least
/// `required`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Margin {
    /// What the margin measures, with its unit (`rate_over_threshold`, `tip_over_angle_deg`).
    pub name: String,
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub value: f64,
    #[serde(deserialize_with = "crate::report::nan::f64")]
    pub required: f64,
    pub passed: bool,
    /// Why the margin is what it is, when the scenario's own choice sets it (a spin rate
    /// chosen from the minimal rates passes the carved top's margin by construction: the
    /// simulation is then the check, not the margin).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

impl Margin {
    pub fn new(name: &str, value: f64, required: f64) -> Margin {
        Margin { name: name.into(), value, required, passed: value >= required, note: None }
    }
}
