//! Units and physical constants, in one place. keel works in millimetres, kilograms and
//! kg/m³ (densities as makers know them); the simulation works in SI (m, kg, s). Every
//! conversion between the two goes through a constant here, applied in the same operation
//! wherever it appears (`x * MM_TO_M`, never `x / 1e3` in one place and `x * 1e-3` in another).

/// Standard gravity (m/s²).
pub const G: f64 = 9.81;

/// Default material density (kg/m³): PLA-like.
pub const MATERIAL_DENSITY: f64 = 1200.0;

/// Density of fresh water (kg/m³), the default fluid.
pub const WATER_DENSITY: f64 = 1000.0;

/// A density in kg/m³ times this is kg/mm³ (mass in kg of a volume in mm³).
pub const KG_M3_TO_KG_MM3: f64 = 1e-9;

/// A density in kg/m³ times this is g/mm³ (mass in grams of a volume in mm³).
pub const KG_M3_TO_G_MM3: f64 = 1e-6;

/// Kilograms to grams.
pub const KG_TO_G: f64 = 1e3;

/// Millimetres to metres.
pub const MM_TO_M: f64 = 1e-3;

/// kg·mm² to kg·m².
pub const KG_MM2_TO_KG_M2: f64 = 1e-6;
