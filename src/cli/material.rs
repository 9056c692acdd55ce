//! Print materials and units: what `--material`, `--density`, `--units` and `--scale` mean,
//! and the printing assumption the mass model rests on.

use clap::{Args, ValueEnum};
use glam::{DMat3, DVec3};
use keel::error::{KeelError, Result};
use keel::mesh::TriMesh;
use keel::units::KG_TO_G;

/// A print material with its density (kg/m³) as printed solid. The values and their sources
/// are in the README's material table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Material {
    Pla,
    Petg,
    Abs,
    Asa,
    Nylon,
    Resin,
}

impl Material {
    /// Density of the solid material (kg/m³).
    pub fn density(self) -> f64 {
        match self {
            Material::Pla => 1240.0,
            Material::Petg => 1270.0,
            Material::Abs => 1040.0,
            Material::Asa => 1070.0,
            Material::Nylon => 1140.0,
            Material::Resin => 1150.0,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Material::Pla => "pla",
            Material::Petg => "petg",
            Material::Abs => "abs",
            Material::Asa => "asa",
            Material::Nylon => "nylon",
            Material::Resin => "resin",
        }
    }
}

/// Density of uncured liquid resin (kg/m³) trapped in a sealed void of a resin print.
pub const LIQUID_RESIN_DENSITY: f64 = 1100.0;

/// Default material density (kg/m³) when neither `--material` nor `--density` is given.
pub const DEFAULT_DENSITY: f64 = keel::units::MATERIAL_DENSITY;

/// `--material` or `--density`.
#[derive(Args, Clone, Debug, Default)]
pub struct MaterialArgs {
    /// Density of the printed material (kg/m³) [default: 1200]. For a part printed with
    /// less than 100 % infill, give the effective density of the solid region.
    #[arg(long, conflicts_with = "material")]
    pub density: Option<f64>,
    /// Print material, instead of --density (densities in the README).
    #[arg(long, value_enum)]
    pub material: Option<Material>,
}

/// The densest material `--density` takes (kg/m³): osmium, the densest element, is 22 590.
pub const MAX_DENSITY: f64 = 30_000.0;

impl MaterialArgs {
    /// The density in kg/m³, checked.
    pub fn density(&self) -> Result<f64> {
        let d = self.material.map(Material::density).or(self.density).unwrap_or(DEFAULT_DENSITY);
        if !(d > 0.0 && d <= MAX_DENSITY) {
            return Err(KeelError::InvalidArgument(format!(
                "--density must be positive and at most {MAX_DENSITY} kg/m³ (denser than any solid), got {d} kg/m³"
            )));
        }
        Ok(d)
    }

    /// What the mass model assumes about the print, for the summary.
    pub fn assumption(&self) -> Result<String> {
        let d = self.density()?;
        let what = match (self.material, self.density) {
            (Some(m), _) => format!("{} ({d:.0} kg/m³)", m.name()),
            (None, Some(_)) => format!("a material of {d:.0} kg/m³"),
            (None, None) => format!("a material of {d:.0} kg/m³ (the default; give --material or --density)"),
        };
        Ok(if self.material == Some(Material::Resin) {
            format!("printing assumption: the solid region cured solid in {what}, the void empty and dry")
        } else {
            format!(
                "printing assumption: the solid region printed at 100 % infill in {what}, the void sealed with no \
                 drain holes (with less infill, give the effective density with --density)"
            )
        })
    }

    /// For resin prints: what a sealed void full of uncured resin does to the result.
    /// `void_volume_mm3` is the carved void, `carved_mass_kg` and `solid_mass_kg` the masses
    /// of the carved and the solid model.
    pub fn resin_warning(&self, void_volume_mm3: f64, carved_mass_kg: f64, solid_mass_kg: f64) -> Option<String> {
        (self.material == Some(Material::Resin)).then(|| {
            let trapped = LIQUID_RESIN_DENSITY * void_volume_mm3 * keel::units::KG_M3_TO_KG_MM3;
            format!(
                "resin print: a sealed void traps uncured liquid resin. Full, it holds about {:.1} g \
                 (at {LIQUID_RESIN_DENSITY:.0} kg/m³), so the part weighs {:.1} g instead of {:.1} g, nearly \
                 the solid model's {:.1} g: the carving's effect is lost, and the trapped resin can crack the \
                 part later. Add drain holes and rinse the void; a drained void of a floating print then takes \
                 water unless the holes are sealed after draining.",
                trapped * KG_TO_G,
                (carved_mass_kg + trapped) * KG_TO_G,
                carved_mass_kg * KG_TO_G,
                solid_mass_kg * KG_TO_G
            )
        })
    }
}

/// The length unit of a model file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Unit {
    Mm,
    Cm,
    M,
    In,
}

impl Unit {
    /// Millimetres per unit.
    pub fn mm(self) -> f64 {
        match self {
            Unit::Mm => 1.0,
            Unit::Cm => 10.0,
            Unit::M => 1000.0,
            Unit::In => 25.4,
        }
    }
}

/// Smallest and largest plausible size (mm) of a model's bounding box: outside this range
/// the file is probably not in millimetres.
pub const PLAUSIBLE_SIZE_MM: (f64, f64) = (1.0, 2000.0);

/// `--units` or `--scale`.
#[derive(Args, Clone, Debug, Default)]
pub struct UnitArgs {
    /// Length unit of the model file [default: mm]; the outputs are in millimetres.
    #[arg(long, value_enum, conflicts_with = "scale")]
    pub units: Option<Unit>,
    /// Multiply the model's coordinates by this factor to get millimetres (instead of --units).
    #[arg(long)]
    pub scale: Option<f64>,
}

impl UnitArgs {
    /// Millimetres per file unit, checked.
    pub fn factor(&self) -> Result<f64> {
        let f = self.units.map(Unit::mm).or(self.scale).unwrap_or(1.0);
        if !(f > 0.0 && f.is_finite()) {
            return Err(KeelError::InvalidArgument(format!("--scale must be a positive number, got {f}")));
        }
        Ok(f)
    }

    /// Whether a unit was given at all (then no size warning is due).
    pub fn given(&self) -> bool {
        self.units.is_some() || self.scale.is_some()
    }

    /// Scales a model read from a file into millimetres.
    pub fn apply(&self, mesh: TriMesh) -> Result<TriMesh> {
        let f = self.factor()?;
        Ok(if f == 1.0 { mesh } else { mesh.transformed(DMat3::from_diagonal(DVec3::splat(f)), DVec3::ZERO) })
    }
}

/// A warning when a model read as millimetres has an implausible size, naming the likely
/// unit and the flag; `None` when the size is plausible.
pub fn size_warning(what: &str, mesh: &TriMesh) -> Option<String> {
    let size = mesh.bbox().extent().max_element();
    let (lo, hi) = PLAUSIBLE_SIZE_MM;
    if size < lo {
        let inches = size * 25.4 >= 20.0;
        Some(format!(
            "{what} is only {size:.4} mm across: it is probably in metres ({:.0} mm as metres{}); \
             give --units m{}, or --scale F",
            size * 1000.0,
            if inches { format!(", {:.0} mm as inches", size * 25.4) } else { String::new() },
            if inches { " or --units in" } else { "" }
        ))
    } else if size > hi {
        Some(format!(
            "{what} is {:.1} m across: it is probably in micrometres ({:.0} mm as micrometres) or tenths of a \
             millimetre; give --scale 0.001 (or the factor to millimetres)",
            size / 1000.0,
            size / 1000.0
        ))
    } else if size < 10.0 && size * 25.4 <= hi {
        // A few millimetres: possibly inches or centimetres; worth a word only below 10 mm.
        Some(format!(
            "{what} is only {size:.2} mm across: if it is in inches give --units in ({:.0} mm), \
             if in centimetres --units cm ({:.0} mm)",
            size * 25.4,
            size * 10.0
        ))
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use keel::mesh::shapes;

    /// A 50 × 30 × 20 mm box written in metres is flagged as metres; the same box in
    /// millimetres is not; a 3 km model is flagged too.
    #[test]
    fn implausible_sizes_name_the_likely_unit() {
        let metres = shapes::cuboid(DVec3::ZERO, DVec3::new(0.05, 0.03, 0.02));
        let w = size_warning("boat.stl", &metres).unwrap();
        assert!(w.contains("metres") && w.contains("--units m") && w.contains("50 mm"), "{w}");
        assert!(size_warning("boat.stl", &shapes::cuboid(DVec3::ZERO, DVec3::new(50.0, 30.0, 20.0))).is_none());
        let huge = shapes::cuboid(DVec3::ZERO, DVec3::new(3.0e6, 1.0, 1.0));
        assert!(size_warning("x", &huge).unwrap().contains("--scale"));
        let inches = shapes::cuboid(DVec3::ZERO, DVec3::new(2.0, 1.0, 1.0));
        assert!(size_warning("x", &inches).unwrap().contains("--units in"));
    }

    /// `--units m` scales by 1000, `--scale` by its factor; volumes scale by the cube.
    #[test]
    fn units_scale_the_model() {
        let b = shapes::cuboid(DVec3::ZERO, DVec3::new(0.05, 0.03, 0.02));
        let u = UnitArgs { units: Some(Unit::M), scale: None };
        let v = u.apply(b.clone()).unwrap().signed_volume();
        assert!((v - 30000.0).abs() < 1e-6, "{v}");
        let s = UnitArgs { units: None, scale: Some(-1.0) };
        assert!(s.apply(b).is_err());
        assert_eq!(UnitArgs { units: Some(Unit::In), scale: None }.factor().unwrap(), 25.4);
    }

    #[test]
    fn materials_give_their_density_and_resin_warns() {
        let m = MaterialArgs { density: None, material: Some(Material::Petg) };
        assert_eq!(m.density().unwrap(), 1270.0);
        assert!(m.assumption().unwrap().contains("100 % infill"));
        assert!(m.resin_warning(1000.0, 0.001, 0.002).is_none());
        let r = MaterialArgs { density: None, material: Some(Material::Resin) };
        let w = r.resin_warning(10_000.0, 0.01, 0.03).unwrap();
        assert!(w.contains("11.0 g") && w.contains("21.0 g") && w.contains("drain holes"), "{w}");
        assert_eq!(MaterialArgs::default().density().unwrap(), DEFAULT_DENSITY);
        assert!(MaterialArgs { density: Some(0.0), material: None }.density().is_err());
    }
}
