//! The applications as a maker runs them: the feasibility checks before carving, the choice
//! of contact or target, the carving, the optimality bound, the printing-tolerance table and
//! report.json. Each takes a model (mm, z up) and options and returns the report with the
//! carving's outcome; nothing is written or printed here.

use super::bound::{self, BoundProblem};
use super::{goal, report, support, tolerance, CarveOptions, CarveOutcome};
use crate::error::{KeelError, Result};
use crate::mesh::TriMesh;
use glam::{DVec2, DVec3};
use report::{FloatBalance, FloatTargetReport, Input, Report};

/// What an application produced: report.json and the carving.
pub struct AppOutcome {
    pub report: Report,
    pub carve: CarveOutcome,
}

/// The lowest point of a mesh: the centroid of the vertices at its minimum height.
pub fn lowest_point(mesh: &TriMesh) -> DVec3 {
    let z = mesh.bbox().min.z;
    let low: Vec<DVec3> = mesh.positions.iter().copied().filter(|p| p.z <= z + 1e-9).collect();
    low.iter().copied().sum::<DVec3>() / low.len() as f64
}

/// Eq. 2 as the `carve` command runs it: the centre of mass toward `target` (mm), the
/// distances to it before and after, and the goal. `smooth` is recorded in the input.
pub fn run_carve(
    outer: &TriMesh,
    target: DVec3,
    opts: &CarveOptions,
    smooth: f64,
    mut input: Input,
) -> Result<AppOutcome> {
    opts.check_for(outer)?;
    // The centre of mass of any carving lies in the model's convex hull, so within its box.
    let bb = outer.bbox();
    if !bb.contains(target) {
        let f = |p: DVec3| format!("({:.2}, {:.2}, {:.2})", p.x, p.y, p.z);
        return Err(KeelError::Infeasible(format!(
            "the target {} mm lies outside the model's bounding box {} to {} mm: the centre of mass of any \
             carving lies inside the model; give a target within it",
            f(target),
            f(bb.min),
            f(bb.max)
        )));
    }
    let out = super::carve_to_point(outer, target, opts)?;
    input.target_com_mm = Some([target.x, target.y, target.z]);
    input.thickness_mm = Some(opts.thickness);
    input.density_kg_m3 = Some(opts.density);
    input.smooth = Some(smooth);
    let mut rep = report::base(report::App::Carve, input, &out);
    let before = (out.before.com - target).length();
    let after = (out.after.com - target).length();
    rep.after.distance_to_target_mm = Some(after);
    rep.before.distance_to_target_mm = Some(before);
    goal::carve(&rep).record(&mut rep);
    Ok(AppOutcome { report: rep, carve: out })
}

/// §4.2 as the `float` command runs it: the float target and its feasibility, the optimality
/// bound (which doubles as the pre-check: no fractional void meeting the equalities means no
/// carving can), the carving, the hydrostatics of the result, the printing-tolerance table
/// and the goal. `draft` (mm) from the lowest point, `fluid` (kg/m³); `input` is report.json's
/// `input` section as the caller knows it (the model and how it was read).
pub fn run_float(outer: &TriMesh, draft: f64, fluid: f64, opts: &CarveOptions, mut input: Input) -> Result<AppOutcome> {
    opts.check()?;
    let target = super::float_target(outer, draft, opts.density, fluid)?;
    // A solid that floats at the draft as it is needs no void, nor room for one.
    if target.target_volume < outer.signed_volume() * (1.0 - 1e-9) {
        opts.check_room(outer)?;
    }
    // The optimality bound doubles as the pre-check: no fractional void meeting the
    // equalities means no carving can (exit 3 before carving).
    let problem = BoundProblem::Float { target_volume: target.target_volume, cob: target.cob, density: opts.density };
    let bound = bound::lower_bound(outer, problem, opts.thickness, None)?;
    let out = super::float(outer, &target, opts)?;
    input.draft_mm = Some(draft);
    input.thickness_mm = Some(opts.thickness);
    input.density_kg_m3 = Some(opts.density);
    input.fluid_density_kg_m3 = Some(fluid);
    let mut rep = report::base(report::App::Float, input, &out);
    rep.target = Some(FloatTargetReport {
        displaced_volume_mm3: target.displaced_volume,
        target_volume_mm3: target.target_volume,
        cob_mm: [target.cob.x, target.cob.y, target.cob.z],
        waterline_z_mm: target.waterline_z,
    });
    for (body, mp, m) in
        [(&mut rep.before, &out.before, &out.solid_moments), (&mut rep.after, &out.after, &out.carved_moments)]
    {
        body.balance = Some(FloatBalance {
            volume_rel_error: (m.volume() - target.target_volume) / target.target_volume,
            com_cob_offset_mm: (mp.com.x - target.cob.x).hypot(mp.com.y - target.cob.y),
            com_above_cob_mm: mp.com.z - target.cob.z,
        });
    }
    // The result's hydrostatics and the tolerance table are independent: computed side by side.
    let (hydrostatics, table) = rayon::join(
        || report::float_metrics(&out.outer, &out.after, target.waterline_z, fluid),
        || tolerance::float_table(&out.outer, &out.void, opts.density, fluid),
    );
    rep.after.hydrostatics = Some(hydrostatics?);
    rep.bound = Some(bound.report(Some(out.after.com.z), outer.bbox().extent().z, None));
    rep.tolerance = Some(tolerance::float_report(&table?));
    goal::float(&rep).record(&mut rep);
    Ok(AppOutcome { report: rep, carve: out })
}

/// §4.3 as the `spin` command runs it: the contact (`given`, or the lowest point), the
/// carving, the top's figures before and after, the tip's radius of curvature, the
/// printing-tolerance table and the goal.
pub fn run_spin(outer: &TriMesh, given: Option<DVec3>, opts: &CarveOptions, mut input: Input) -> Result<AppOutcome> {
    opts.check_for(outer)?;
    if let Some(c) = given {
        check_contact(outer, c)?;
    }
    let contact = given.unwrap_or_else(|| lowest_point(outer));
    let contact_radius = given.is_none().then(|| contact_radius(outer));
    let out = super::spin(outer, contact, opts)?;
    input.contact_mm = Some([contact.x, contact.y, contact.z]);
    input.thickness_mm = Some(opts.thickness);
    input.density_kg_m3 = Some(opts.density);
    let mut rep = report::base(report::App::Spin, input, &out);
    for (body, mp, m) in
        [(&mut rep.before, &out.before, &out.solid_moments), (&mut rep.after, &out.after, &out.carved_moments)]
    {
        body.spin = Some(report::spin_metrics(m, mp, contact));
    }
    rep.contact_radius_mm = contact_radius;
    rep.tolerance = Some(tolerance::spin_report(&tolerance::spin_table(&out.outer, &out.void, opts.density, contact)));
    goal::spin(&rep).record(&mut rep);
    Ok(AppOutcome { report: rep, carve: out })
}

/// The radius of curvature of the model's lowest part (mm): a top spins on a point or a
/// rounded tip. Within a height h of the lowest point a tip of radius of curvature R offers
/// an area of about 2πRh, so R ≈ A / (2πh); a tip flatter than the centre of mass is high
/// (R > l) is a rocking bottom, not a top.
pub fn contact_radius(outer: &TriMesh) -> f64 {
    let h = 0.05;
    let (area, _) = support::polygon_area_centroid(&support::support_polygon(outer, h));
    area / (2.0 * std::f64::consts::PI * h)
}

/// Refuses, before carving, a top on a bottom flatter than the model is high (with no
/// `given` contact): no carving raises the centre of mass above the model's top, so the goal
/// (R ≤ l, [`contact_radius`]) cannot be met. The `spin` command calls it; the bench does not,
/// as it times the paper's teapot on its flat base.
pub fn check_spin_bottom(outer: &TriMesh, given: Option<DVec3>) -> Result<()> {
    if given.is_some() {
        return Ok(());
    }
    let r = contact_radius(outer);
    let height = outer.bbox().max.z - lowest_point(outer).z;
    if r > height {
        return Err(KeelError::Infeasible(format!(
            "the model rests on a bottom too flat to spin on: its lowest part curves with a radius of about \
             {r:.1} mm, more than the model's height above it, {height:.1} mm, which bounds the centre of \
             mass's height l; a top needs a radius of at most l. Give the model a tip, turn it (--up) onto \
             one, or give --contact a point under a rounded part"
        )));
    }
    Ok(())
}

/// A top rests on its contact point: `c` must lie on the model's surface and at its bottom
/// (no part of the model lower), each to 1 % of the bounding box's diagonal; otherwise an
/// invalid argument with the numbers and the lowest point.
pub fn check_contact(outer: &TriMesh, c: DVec3) -> Result<()> {
    let tol = (0.01 * outer.bbox().diagonal()).max(1e-3);
    let off = (0..outer.triangle_count())
        .map(|t| crate::mesh::distance::closest_point_on_triangle(c, outer.corners(t)).distance(c))
        .fold(f64::INFINITY, f64::min);
    let low = lowest_point(outer);
    let at = |p: DVec3| format!("({:.2}, {:.2}, {:.2}) mm", p.x, p.y, p.z);
    if !(off <= tol) {
        return Err(KeelError::InvalidArgument(format!(
            "--contact {} lies {off:.2} mm from the model's surface (at most {tol:.2} mm): give a point on it, \
             or leave --contact out for the lowest point {}",
            at(c),
            at(low)
        )));
    }
    if !(c.z - low.z <= tol) {
        return Err(KeelError::InvalidArgument(format!(
            "--contact {} is {:.2} mm above the model's lowest point {} (at most {tol:.2} mm): the top would rest \
             there, not on the contact; turn the model with --up so that the contact is at the bottom",
            at(c),
            c.z - low.z,
            at(low)
        )));
    }
    Ok(())
}

/// What the stand application settles before carving: the support, the target over it and
/// the optimality bound, with notes for the maker when there is no bound to hold the result to.
pub struct StandPlan {
    /// Height above the lowest point within which vertices touch the ground (mm).
    pub tolerance: f64,
    /// Support polygon (mm, counter-clockwise).
    pub poly: Vec<DVec2>,
    /// Where the centre of mass should stand over (mm).
    pub target: DVec2,
    /// The bound for `target`, or why there is none.
    pub bound: std::result::Result<bound::Bound, String>,
    /// Said before carving (e.g. the bound shows the target out of reach).
    pub notes: Vec<String>,
}

/// The first half of §4.4 as the `stand` command runs it: the support polygon within
/// `tolerance` (mm) of the lowest point and its feasibility, the target (`target`, or the
/// support's centroid) inside it, and the optimality bound (a target out of its reach is
/// noted, not refused).
pub fn plan_stand(outer: &TriMesh, tolerance: f64, target: Option<DVec2>, opts: &CarveOptions) -> Result<StandPlan> {
    opts.check_for(outer)?;
    support::check_contact_tolerance(tolerance)?;
    let poly = support::support_polygon(outer, tolerance);
    let (area, centroid) = support::polygon_area_centroid(&poly);
    if poly.len() < 3 || area < 1e-6 {
        return Err(KeelError::Infeasible(format!(
            "no support polygon: only {} contact point(s) within {tolerance} mm of the lowest point \
             (area {area:.3} mm²), so the model cannot stand on a plane in this pose. \
             Rotate it onto a flat base, or raise --contact-tolerance.",
            poly.len()
        )));
    }
    let target = target.unwrap_or(centroid);
    if support::inside_distance(&poly, target) <= 0.0 {
        return Err(KeelError::Infeasible(format!(
            "the target ({:.2}, {:.2}) mm lies outside the support polygon; choose a point inside it \
             (its centroid is ({:.2}, {:.2}) mm)",
            target.x, target.y, centroid.x, centroid.y
        )));
    }
    // The bound (the target's reach is the carving's own business: Step 2 keeps the closest
    // position reached, so a target no carving reaches is noted, not refused).
    let mut notes = Vec::new();
    let bound = match bound::lower_bound(outer, BoundProblem::Stand { target }, opts.thickness, None) {
        Ok(b) => Ok(b),
        Err(e @ KeelError::Infeasible(_)) => {
            notes.push(format!(
                "the optimality bound shows the target out of reach ({e}); carving for the closest \
                 position the centre of mass can take over the support instead (exit 5 unless it gets there)"
            ));
            Err(e.to_string())
        }
        // With a valid thickness and the default grid, an invalid argument is the grid's:
        // too coarse for the bound (a large model with a thin wall); the carving is unaffected.
        Err(e @ (KeelError::Solver(_) | KeelError::InvalidArgument(_))) => {
            notes.push(format!("no optimality bound: {e}"));
            Err(e.to_string())
        }
        Err(e) => return Err(e),
    };
    Ok(StandPlan { tolerance, poly, target, bound, notes })
}

/// The second half of §4.4: the carving for `plan`, the standing figures, the
/// printing-tolerance table and the goal.
pub fn run_stand(outer: &TriMesh, plan: &StandPlan, opts: &CarveOptions, mut input: Input) -> Result<AppOutcome> {
    let StandPlan { tolerance, ref poly, target, ref bound, .. } = *plan;
    let out = super::stand(outer, target, opts)?;
    input.contact_tolerance_mm = Some(tolerance);
    input.thickness_mm = Some(opts.thickness);
    input.density_kg_m3 = Some(opts.density);
    let mut rep = report::base(report::App::Stand, input, &out);
    // The hull and the base's height of the outer surface as printed.
    let base = support::Base::new(&out.outer, poly.clone());
    for (body, mp) in [(&mut rep.before, &out.before), (&mut rep.after, &out.after)] {
        body.stand = Some(report::stand_metrics(mp, &base, target));
    }
    let reached = rep.after.stand.as_ref().map_or(f64::NAN, |s| s.com_offset_mm) < 1e-3;
    rep.after.target_reached = Some(reached);
    rep.bound = Some(match bound {
        // A bound for the target holds for results that reached it.
        Ok(b) if reached => b.report(Some(out.after.com.z), outer.bbox().extent().z, None),
        Ok(b) => b.report(
            None,
            outer.bbox().extent().z,
            Some("the carving did not reach the target, so the bound (for the target) does not apply".into()),
        ),
        Err(e) => report::BoundReport { figures: None, note: Some(e.clone()) },
    });
    rep.tolerance = Some(tolerance::stand_report(&tolerance::stand_table(&out.outer, &out.void, opts.density, &base)));
    goal::stand(&rep).record(&mut rep);
    Ok(AppOutcome { report: rep, carve: out })
}
