//! The `report.json` a carving application writes into its result directory, as read
//! by the validation (lengths in mm, masses in kg, inertia in kg·mm²).

use crate::error::{KeelError, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The application that produced a result directory.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum App {
    Float,
    Spin,
    Stand,
    Carve,
}

/// The parts of `report.json` the validation reads; other keys are ignored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ResultReport {
    pub app: App,
    /// Outer surface in the pose the application used (mm), relative to the directory.
    pub outer_mesh: String,
    /// Void surface (mm), relative to the directory (not needed by the simulation:
    /// the mass properties below already account for it).
    #[serde(default)]
    pub interior_mesh: Option<String>,
    pub input: ReportInput,
    /// The solid (uncarved) model.
    pub before: ReportBody,
    /// The carved model.
    pub after: ReportBody,
    #[serde(default)]
    pub target: ReportTarget,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ReportInput {
    /// Material density (kg/m³).
    pub density_kg_m3: f64,
    /// Fluid density (kg/m³).
    #[serde(default = "default_fluid")]
    pub fluid_density_kg_m3: f64,
    /// Immersion depth below the waterline, from the lowest point (mm) (float only).
    #[serde(default)]
    pub draft_mm: Option<f64>,
    /// Contact point of a top (mm) (spin only; default: the lowest point).
    #[serde(default)]
    pub contact_mm: Option<[f64; 3]>,
    /// Height above the lowest point within which vertices touch the ground (stand, mm).
    #[serde(default)]
    pub contact_tolerance_mm: Option<f64>,
}

fn default_fluid() -> f64 {
    crate::units::WATER_DENSITY
}

/// Mass properties and derived figures of one body, in file units.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReportBody {
    /// Mass (kg).
    pub mass_kg: f64,
    /// Centre of mass (mm).
    pub com_mm: [f64; 3],
    /// Inertia tensor about the centre of mass (kg·mm²), rows.
    pub inertia_com_kg_mm2: [[f64; 3]; 3],
    /// Stand: smallest tilt about a support edge that brings the centre of mass over it (°).
    #[serde(default)]
    pub tip_over_angle_deg: Option<f64>,
    /// Spin: minimal spin rate of a sleeping top (rad/s).
    #[serde(default)]
    pub min_spin_rate_rad_s: Option<f64>,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ReportTarget {
    /// Float: design waterline (mm).
    #[serde(default)]
    pub waterline_z_mm: Option<f64>,
}

impl ResultReport {
    /// Reads and parses `path`.
    pub fn read(path: &Path) -> Result<ResultReport> {
        let text =
            std::fs::read_to_string(path).map_err(|source| KeelError::Io { path: path.to_path_buf(), source })?;
        Self::parse(&text).map_err(|e| match e {
            KeelError::Parse { reason, .. } => KeelError::Parse { path: path.to_path_buf(), reason },
            e => e,
        })
    }

    /// Parses the JSON text of a report.
    pub fn parse(text: &str) -> Result<ResultReport> {
        let r: ResultReport = serde_json::from_str(text)
            .map_err(|e| KeelError::Parse { path: "report.json".into(), reason: e.to_string() })?;
        let pos = |v: f64, what: &str| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(KeelError::InvalidArgument(format!("report.json: {what} must be positive, got {v}")))
            }
        };
        pos(r.input.density_kg_m3, "input.density_kg_m3")?;
        pos(r.input.fluid_density_kg_m3, "input.fluid_density_kg_m3")?;
        Ok(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const STAND: &str = r#"{"app": "stand", "outer_mesh": "outer.obj", "interior_mesh": "interior.obj",
        "input": {"density_kg_m3": 1200, "fluid_density_kg_m3": 1000},
        "before": {"mass_kg": 0.1, "com_mm": [1, 2, 3], "inertia_com_kg_mm2": [[1,0,0],[0,1,0],[0,0,1]], "tip_over_angle_deg": 12.5},
        "after": {"mass_kg": 0.05, "com_mm": [1, 2, 2], "inertia_com_kg_mm2": [[1,0,0],[0,1,0],[0,0,1]], "tip_over_angle_deg": 20.0},
        "target": {}, "extra": {"ignored": true}}"#;

    #[test]
    fn parses_the_application_keys_and_ignores_the_rest() {
        let r = ResultReport::parse(STAND).unwrap();
        assert_eq!(r.app, App::Stand);
        assert_eq!(r.after.tip_over_angle_deg, Some(20.0));
        assert_eq!(r.before.com_mm, [1.0, 2.0, 3.0]);
        assert_eq!(r.target.waterline_z_mm, None);
        assert_eq!(r.input.contact_mm, None);
    }

    #[test]
    fn rejects_bad_reports_with_the_reason() {
        assert!(matches!(ResultReport::parse("{"), Err(KeelError::Parse { .. })));
        let bad_app = STAND.replace("\"stand\"", "\"sail\"");
        assert!(matches!(ResultReport::parse(&bad_app), Err(KeelError::Parse { .. })));
        let bad_density = STAND.replace("\"density_kg_m3\": 1200", "\"density_kg_m3\": -1");
        let e = ResultReport::parse(&bad_density).unwrap_err();
        assert!(e.to_string().contains("density_kg_m3"), "{e}");
        let missing = STAND.replace("\"mass_kg\": 0.05,", "");
        assert!(matches!(ResultReport::parse(&missing), Err(KeelError::Parse { .. })));
    }
}
