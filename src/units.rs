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

/// `x` with three significant digits, and no fewer integer digits (a message's number that
/// must not round to 0: "at most 0.00412 kg/m³", not "at most 0").
pub fn sig3(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let decimals = (2.0 - x.abs().log10().floor()).clamp(0.0, 15.0) as usize;
    format!("{x:.decimals$}")
}

#[cfg(test)]
mod sig3_tests {
    #[test]
    fn three_significant_digits_and_no_fewer_integer_digits() {
        assert_eq!(super::sig3(1234.6), "1235");
        assert_eq!(super::sig3(12.345), "12.3");
        assert_eq!(super::sig3(0.0041234), "0.00412");
        assert_eq!(super::sig3(-0.5), "-0.500");
        assert_eq!(super::sig3(0.0), "0");
    }
}
