//! Volume moments and the mass properties that follow from them (DESIGN.md §2).

pub mod moments;
pub mod properties;

pub use moments::Moments;
pub use properties::MassProperties;

/// kg/m³ to kg/mm³.
pub use crate::units::KG_M3_TO_KG_MM3;
