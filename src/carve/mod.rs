//! The carving engine (paper §3, DESIGN.md §4).

pub mod dual;
pub mod lp;
pub mod objectives;
pub mod optimize;
pub mod weights;

pub use optimize::{Carver, Keep, OptimizerOptions, Step, StepSummary};
