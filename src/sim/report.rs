//! Reading the `report.json` of a result directory for the validation: the one
//! [`Report`] type the applications write, checked for what the simulation needs.

use crate::error::{KeelError, Result};
pub use crate::report::{App, BodyReport, Report};
use std::path::Path;

/// Reads and parses `path`.
pub fn read(path: &Path) -> Result<Report> {
    let text = std::fs::read_to_string(path).map_err(|source| KeelError::Io { path: path.to_path_buf(), source })?;
    parse(&text).map_err(|e| match e {
        KeelError::Parse { reason, .. } => KeelError::Parse { path: path.to_path_buf(), reason },
        e => e,
    })
}

/// Parses the JSON text of a report and checks its densities.
pub fn parse(text: &str) -> Result<Report> {
    let r: Report = serde_json::from_str(text)
        .map_err(|e| KeelError::Parse { path: "report.json".into(), reason: e.to_string() })?;
    let pos = |v: Option<f64>, what: &str| match v {
        Some(v) if v.is_finite() && v > 0.0 => Ok(()),
        Some(v) => Err(KeelError::InvalidArgument(format!("report.json: {what} must be positive, got {v}"))),
        None => Err(KeelError::InvalidArgument(format!("report.json: {what} is missing"))),
    };
    pos(r.input.density_kg_m3, "input.density_kg_m3")?;
    if r.input.fluid_density_kg_m3.is_some() {
        pos(r.input.fluid_density_kg_m3, "input.fluid_density_kg_m3")?;
    }
    if r.input.thickness_mm.is_some() {
        pos(r.input.thickness_mm, "input.thickness_mm")?;
    }
    if let Some(t) = r.input.contact_tolerance_mm {
        if !(t >= 0.0 && t.is_finite()) {
            return Err(KeelError::InvalidArgument(format!(
                "report.json: input.contact_tolerance_mm must be ≥ 0, got {t}"
            )));
        }
    }
    Ok(r)
}

/// The material density (kg/m³), checked by [`parse`].
pub fn density(r: &Report) -> f64 {
    r.input.density_kg_m3.unwrap_or(f64::NAN)
}

/// The fluid density (kg/m³): water unless the report gives one.
pub fn fluid_density(r: &Report) -> f64 {
    r.input.fluid_density_kg_m3.unwrap_or(crate::units::WATER_DENSITY)
}

/// stand: the application's tip-over angle of a body (°), if it gave one.
pub fn tip_over_angle_deg(b: &BodyReport) -> Option<f64> {
    b.stand.as_ref().map(|s| s.tip_over_angle_deg)
}

/// spin: the application's minimal spin rate of a body (rad/s), if it gave one.
pub fn min_spin_rate_rad_s(b: &BodyReport) -> Option<f64> {
    b.spin.as_ref().map(|s| s.min_spin_rate_rad_s)
}

/// float: the design waterline (mm), if the report has one.
pub fn waterline_z_mm(r: &Report) -> Option<f64> {
    r.target.as_ref().map(|t| t.waterline_z_mm)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::{Input, StandMetrics};

    fn stand() -> String {
        let body = |z: f64, tip: f64| BodyReport {
            mass_kg: 0.1,
            com_mm: [1.0, 2.0, z],
            inertia_com_kg_mm2: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            stand: Some(StandMetrics { tip_over_angle_deg: tip, ..Default::default() }),
            ..Default::default()
        };
        let r = Report {
            app: App::Stand,
            outer_mesh: "outer.obj".into(),
            interior_mesh: "interior.obj".into(),
            input: Input {
                density_kg_m3: Some(1200.0),
                fluid_density_kg_m3: Some(1000.0),
                contact_tolerance_mm: Some(0.5),
                ..Default::default()
            },
            before: body(3.0, 12.5),
            after: body(2.0, 20.0),
            ..Default::default()
        };
        serde_json::to_string_pretty(&r).unwrap()
    }

    #[test]
    fn parses_the_application_keys() {
        let r = parse(&stand()).unwrap();
        assert_eq!(r.app, App::Stand);
        assert_eq!(tip_over_angle_deg(&r.after), Some(20.0));
        assert_eq!(r.before.com_mm, [1.0, 2.0, 3.0]);
        assert_eq!(waterline_z_mm(&r), None);
        assert_eq!(r.input.contact_mm, None);
        assert_eq!(min_spin_rate_rad_s(&r.after), None);
    }

    #[test]
    fn rejects_bad_reports_with_the_reason() {
        let text = stand();
        assert!(matches!(parse("{"), Err(KeelError::Parse { .. })));
        let bad_app = text.replace("\"stand\"", "\"sail\"");
        assert!(matches!(parse(&bad_app), Err(KeelError::Parse { .. })));
        let bad_density = text.replace("\"density_kg_m3\": 1200.0", "\"density_kg_m3\": -1.0");
        assert_ne!(bad_density, text);
        let e = parse(&bad_density).unwrap_err();
        assert!(e.to_string().contains("density_kg_m3"), "{e}");
        let bad_tolerance = text.replace("\"contact_tolerance_mm\": 0.5", "\"contact_tolerance_mm\": -1.0");
        assert_ne!(bad_tolerance, text);
        let e = parse(&bad_tolerance).unwrap_err();
        assert!(matches!(e, KeelError::InvalidArgument(_)) && e.to_string().contains("contact_tolerance_mm"), "{e}");
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        v["input"]["thickness_mm"] = serde_json::json!(0.0);
        let e = parse(&v.to_string()).unwrap_err();
        assert!(e.to_string().contains("input.thickness_mm must be positive"), "{e}");
        let missing = text.replacen("\"mass_kg\": 0.1,", "", 1);
        assert_ne!(missing, text);
        assert!(matches!(parse(&missing), Err(KeelError::Parse { .. })));
    }
}
