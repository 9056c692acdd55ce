//! The mass properties of what will be printed, computed from the meshes of a result
//! directory, and their agreement with `report.json` (DESIGN.md §6: the simulated body's
//! mass properties come from the printed meshes, never from the report).
//!
//! The solid body is the outer surface (`report.outer_mesh`) filled with the material; the
//! carved body is the outer surface less the void (`report.interior_mesh`, oriented like a
//! solid) or, when the directory holds no void mesh, the printable mesh `hollow.stl` (outer
//! surface and reversed void in one file). Both come back through [`crate::mesh::io`] as
//! they were written: an OBJ is exact, a binary STL holds f32 coordinates.

use super::report::{self, BodyReport, Report};
use crate::error::{KeelError, Result};
use crate::mass::{MassProperties, Moments};
use crate::mesh::TriMesh;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Largest relative difference allowed between report.json and the meshes (the report is
/// computed from the same meshes as written, so anything larger means it was edited or the
/// meshes were replaced).
pub const REPORT_TOLERANCE: f64 = 1e-9;

/// The bodies of a result as printed.
#[derive(Clone, Debug)]
pub struct PrintedBodies {
    /// Outer surface (mm), file frame.
    pub outer: TriMesh,
    /// The solid model (kg, mm, kg·mm²).
    pub solid: MassProperties,
    /// The carved model.
    pub carved: MassProperties,
    /// Where the carved body's void came from, in words ("outer.obj − interior.obj").
    pub source: String,
}

/// One compared quantity.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MassCheckRow {
    /// "before" (solid) or "after" (carved), as report.json names them.
    pub body: String,
    /// "mass_kg", "com_mm" or "inertia_com_kg_mm2".
    pub quantity: String,
    /// Relative difference: |Δm|/m; |Δc| over the outer surface's bounding-box diagonal;
    /// the largest |ΔI_ij| over the largest principal moment.
    pub relative_difference: f64,
    pub tolerance: f64,
    pub agrees: bool,
}

/// The comparison of report.json with the printed meshes, as validation.json records it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MassCheck {
    /// Meshes the simulated mass properties were computed from.
    pub source: String,
    pub rows: Vec<MassCheckRow>,
}

/// Reads the meshes of the result in `dir` described by `report` and computes the solid's
/// and the carved body's mass properties at the report's material density.
pub fn printed_bodies(dir: &Path, report: &Report) -> Result<PrintedBodies> {
    let outer = crate::mesh::io::read_mesh(&dir.join(&report.outer_mesh))?;
    let density = report::density(report);
    let solid_m = Moments::of_mesh(&outer);
    let interior = Some(&report.interior_mesh).filter(|p| !p.is_empty()).map(|p| dir.join(p)).filter(|p| p.exists());
    let (carved_m, source) = if let Some(path) = interior {
        let void = crate::mesh::io::read_void_mesh(&path)?;
        (solid_m - Moments::of_mesh(&void), format!("{} − {}", report.outer_mesh, report.interior_mesh))
    } else if dir.join("hollow.stl").exists() {
        (Moments::of_mesh(&crate::mesh::io::read_mesh(&dir.join("hollow.stl"))?), "hollow.stl".to_string())
    } else {
        return Err(KeelError::InvalidArgument(format!(
            "{}: no void mesh ({} or hollow.stl): the carved body cannot be computed from what will be printed",
            dir.display(),
            if report.interior_mesh.is_empty() { "interior.obj" } else { &report.interior_mesh }
        )));
    };
    for (m, what) in [(&solid_m, "outer surface"), (&carved_m, "carved body")] {
        if !(m.volume().is_finite() && m.volume() > 0.0) {
            return Err(KeelError::InvalidArgument(format!(
                "{}: the {what} has volume {} mm³ (the meshes are open, inside out, or the void is larger than the model)",
                dir.display(),
                m.volume()
            )));
        }
    }
    // What is printed is hollow.stl: where it sits beside the void mesh, it must be the same body.
    let hollow = dir.join("hollow.stl");
    if source != "hollow.stl" && hollow.exists() {
        let printed = MassProperties::from_moments(&Moments::of_mesh(&crate::mesh::io::read_mesh(&hollow)?), density);
        let carved = MassProperties::from_moments(&carved_m, density);
        let diag = outer.bbox().diagonal().max(f64::MIN_POSITIVE);
        let wrong: Vec<String> =
            differences_from(&carved, (printed.mass, printed.com, printed.inertia_com), "hollow.stl", diag)
                .into_iter()
                .filter(|(_, rel, _)| !(*rel <= REPORT_TOLERANCE))
                .map(|(quantity, rel, detail)| format!("{quantity}: {detail} (relative difference {rel:.3e})"))
                .collect();
        if !wrong.is_empty() {
            return Err(KeelError::InvalidArgument(format!(
                "{}: hollow.stl (what will be printed) is not the body {source}: {}; carve again, or restore the \
                 files of one result",
                dir.display(),
                wrong.join("; ")
            )));
        }
    }
    Ok(PrintedBodies {
        solid: MassProperties::from_moments(&solid_m, density),
        carved: MassProperties::from_moments(&carved_m, density),
        outer,
        source,
    })
}

/// Compares report.json's `before` and `after` with the printed bodies; an error naming
/// every difference above [`REPORT_TOLERANCE`] (exit status 2), else the rows.
pub fn check_report(printed: &PrintedBodies, report: &Report) -> Result<MassCheck> {
    let diag = printed.outer.bbox().diagonal().max(f64::MIN_POSITIVE);
    let mut rows = Vec::new();
    let mut wrong = Vec::new();
    for (name, mesh, rep) in [("before", &printed.solid, &report.before), ("after", &printed.carved, &report.after)] {
        for (quantity, rel, detail) in differences(mesh, rep, diag) {
            let agrees = rel <= REPORT_TOLERANCE;
            if !agrees {
                wrong.push(format!(
                    "{name}.{quantity}: {detail} (relative difference {rel:.3e} > {REPORT_TOLERANCE:e})"
                ));
            }
            rows.push(MassCheckRow {
                body: name.into(),
                quantity: quantity.into(),
                relative_difference: rel,
                tolerance: REPORT_TOLERANCE,
                agrees,
            });
        }
    }
    if !wrong.is_empty() {
        return Err(KeelError::InvalidArgument(format!(
            "report.json does not describe the printed meshes ({}): {}",
            printed.source,
            wrong.join("; ")
        )));
    }
    Ok(MassCheck { source: printed.source.clone(), rows })
}

/// (quantity, relative difference, what differs in words) for mass, centre and inertia.
fn differences(mesh: &MassProperties, rep: &BodyReport, diag: f64) -> [(&'static str, f64, String); 3] {
    let ri = glam::DMat3::from_cols_array_2d(&rep.inertia_com_kg_mm2).transpose();
    let other = (rep.mass_kg, glam::DVec3::from_array(rep.com_mm), ri);
    differences_from(mesh, other, "report.json", diag)
}

/// [`differences`] between `mesh` (from the meshes) and the mass, centre of mass and inertia
/// (about it) `other` that `source` gives.
fn differences_from(
    mesh: &MassProperties,
    (mass, com, inertia): (f64, glam::DVec3, glam::DMat3),
    source: &str,
    diag: f64,
) -> [(&'static str, f64, String); 3] {
    let rel_mass = (mass - mesh.mass).abs() / mesh.mass.abs();
    let rel_com = (com - mesh.com).length() / diag;
    let di = (inertia - mesh.inertia_com).to_cols_array().iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let scale = mesh.principal().0.max_element().abs().max(f64::MIN_POSITIVE);
    let nan_is_wrong = |r: f64| if r.is_nan() { f64::INFINITY } else { r };
    [
        ("mass_kg", nan_is_wrong(rel_mass), format!("{mass} kg in {source}, {} kg from the meshes", mesh.mass)),
        (
            "com_mm",
            nan_is_wrong(rel_com),
            format!("{:?} mm in {source}, {:?} mm from the meshes", com.to_array(), mesh.com.to_array()),
        ),
        (
            "inertia_com_kg_mm2",
            nan_is_wrong(di / scale),
            format!("entries differ by up to {di:.4e} kg·mm² (largest principal moment {scale:.4e})"),
        ),
    ]
}
