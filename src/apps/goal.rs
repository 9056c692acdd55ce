//! Whether a carving run reached what was asked: the criteria of each application, each
//! with the value reached and its limit, and what to try when one is missed. This is what
//! `report.json`'s `goal_met` and `goal` say, and what decides exit status 5.
//!
//! The criteria (README, "Goal status"):
//! - carve: the centre of mass within [`CARVE_DISTANCE_MM`] of the target;
//! - float: volume within [`FLOAT_VOLUME_REL`] of the target volume (weight = buoyancy), centre
//!   of mass within [`FLOAT_COM_COB_MM`] of the vertical through the centre of buoyancy,
//!   `GM_min > 0`, and the free-floating pose within [`FLOAT_LEVEL_DEG`] of level in heel and trim;
//! - stand: the centre of mass within [`STAND_OFFSET_MM`] of the target, strictly inside the support,
//!   and a positive tip-over angle (the convex hull does not roll off its base from upright);
//! - spin: the centre of mass within [`SPIN_AXIS_OFFSET_MM`] of the spin axis, the largest
//!   principal axis within [`SPIN_TILT_DEG`] of z, and (for the default contact) a tip no flatter
//!   than the centre of mass is high.

use super::report::{CriterionReport, GoalReport, Report};

/// carve: largest distance (mm) from the centre of mass to the target.
pub const CARVE_DISTANCE_MM: f64 = 0.01;
/// float: largest relative error of the carved volume against the target volume.
pub const FLOAT_VOLUME_REL: f64 = 1e-6;
/// float: largest horizontal offset (mm) of the centre of mass from the centre of buoyancy.
pub const FLOAT_COM_COB_MM: f64 = 1e-3;
/// float: largest heel or trim (degrees) of the free-floating pose.
pub const FLOAT_LEVEL_DEG: f64 = 0.5;
/// stand: largest horizontal offset (mm) of the centre of mass from the target.
pub const STAND_OFFSET_MM: f64 = 1e-3;
/// spin: largest offset (mm) of the centre of mass from the spin axis.
pub const SPIN_AXIS_OFFSET_MM: f64 = 0.01;
/// spin: largest angle (degrees) between the largest principal axis and z.
pub const SPIN_TILT_DEG: f64 = 0.1;

/// One criterion: `quantity` must satisfy `reached <relation> limit`.
#[derive(Clone, Debug)]
pub struct Criterion {
    pub quantity: &'static str,
    /// `"<="`, `"<"` or `">"`.
    pub relation: &'static str,
    pub limit: f64,
    pub reached: f64,
    /// What to try when this criterion is missed.
    pub advice: &'static str,
}

impl Criterion {
    fn new(quantity: &'static str, relation: &'static str, limit: f64, reached: f64, advice: &'static str) -> Self {
        Criterion { quantity, relation, limit, reached, advice }
    }

    /// Whether the criterion holds (NaN never does).
    pub fn met(&self) -> bool {
        match self.relation {
            "<=" => self.reached <= self.limit,
            "<" => self.reached < self.limit,
            _ => self.reached > self.limit,
        }
    }

    /// How far the reached value is from the limit, positive when it is missed.
    pub fn miss(&self) -> f64 {
        match self.relation {
            ">" => self.limit - self.reached,
            _ => self.reached - self.limit,
        }
    }
}

/// What was asked of a run and what it reached.
#[derive(Clone, Debug)]
pub struct Goal {
    pub asked: String,
    pub criteria: Vec<Criterion>,
}

impl Goal {
    pub fn met(&self) -> bool {
        self.criteria.iter().all(Criterion::met)
    }

    /// The `goal` object of report.json.
    pub fn to_report(&self) -> GoalReport {
        let criteria = self
            .criteria
            .iter()
            .map(|c| CriterionReport {
                quantity: c.quantity.into(),
                asked: format!("{} {}", c.relation, c.limit),
                limit: c.limit,
                reached: finite(c.reached),
                miss: finite(c.miss()),
                met: c.met(),
            })
            .collect();
        GoalReport {
            asked: self.asked.clone(),
            met: self.met(),
            criteria,
            missed: self.missed_text(),
            what_to_try: self.advice().into_iter().map(String::from).collect(),
        }
    }

    /// "quantity = value (asked < limit)" for each missed criterion, or `None`.
    pub fn missed_text(&self) -> Option<String> {
        let missed: Vec<String> = self
            .criteria
            .iter()
            .filter(|c| !c.met())
            .map(|c| format!("{} = {} (asked {} {})", c.quantity, short(c.reached), c.relation, short(c.limit)))
            .collect();
        (!missed.is_empty()).then(|| missed.join(", "))
    }

    /// The advice of the missed criteria, without repeats.
    pub fn advice(&self) -> Vec<&'static str> {
        let mut out: Vec<&'static str> = Vec::new();
        for c in self.criteria.iter().filter(|c| !c.met()) {
            if !out.contains(&c.advice) {
                out.push(c.advice);
            }
        }
        out
    }

    /// One sentence for the summary when the goal is missed, `None` when it is met.
    pub fn not_met_text(&self) -> Option<String> {
        let missed = self.missed_text()?;
        Some(format!("GOAL NOT MET: {missed}. Try: {}", self.advice().join("; ")))
    }

    /// Writes `goal_met` and `goal` into a report.
    pub fn record(&self, rep: &mut Report) {
        rep.goal_met = self.met();
        rep.goal = self.to_report();
    }
}

/// `x` as report.json holds a number: `None` (null) when it is not finite.
pub fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

fn short(x: f64) -> String {
    if x == 0.0 || (1e-3..1e4).contains(&x.abs()) {
        format!("{x:.4}").trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{x:.3e}")
    }
}

/// A number as report.json gives it back: NaN for a missing or non-finite value.
pub fn num(v: Option<f64>) -> f64 {
    v.filter(|x| x.is_finite()).unwrap_or(f64::NAN)
}

/// [`num`] of a value that is always present.
fn fin(x: f64) -> f64 {
    num(Some(x))
}

const UPRIGHT: &str = "a deeper draft (--draft) or a thinner wall (--thickness) to bring the centre of mass \
                       down, or turn the model (--up) so that it floats on a broader side";
const THINNER: &str = "a thinner wall (--thickness) leaves more room to move mass";

/// carve: the centre of mass onto the target.
pub fn carve(rep: &Report) -> Goal {
    let t = rep.input.target_com_mm.map_or([f64::NAN; 3], |t| t.map(fin));
    Goal {
        asked: format!("centre of mass at ({:.3}, {:.3}, {:.3}) mm", t[0], t[1], t[2]),
        criteria: vec![Criterion::new(
            "distance_to_target_mm",
            "<=",
            CARVE_DISTANCE_MM,
            num(rep.after.distance_to_target_mm),
            "a target nearer the solid's centre of mass (carving only removes material, so the centre of \
             mass can move only away from where the void goes), or a thinner wall (--thickness)",
        )],
    }
}

/// float: level at the requested waterline, stable.
pub fn float(rep: &Report) -> Goal {
    let a = &rep.after;
    let h = a.hydrostatics.as_ref();
    let eq = h.map(|h| &h.equilibrium);
    let level = num(eq.map(|e| e.heel_deg)).abs().max(num(eq.map(|e| e.trim_deg)).abs());
    let balance = a.balance.as_ref();
    Goal {
        asked: format!(
            "float level at a draft of {:.3} mm, centre of mass over the centre of buoyancy, stable",
            num(rep.input.draft_mm)
        ),
        criteria: vec![
            Criterion::new(
                "volume_rel_error",
                "<=",
                FLOAT_VOLUME_REL,
                num(balance.map(|b| b.volume_rel_error)).abs(),
                "a deeper draft (--draft) if the print is too heavy, a shallower one if it is too light; \
                 a thinner wall (--thickness) lets more material go",
            ),
            Criterion::new(
                "com_cob_offset_mm",
                "<=",
                FLOAT_COM_COB_MM,
                num(balance.map(|b| b.com_cob_offset_mm)),
                THINNER,
            ),
            Criterion::new("gm_min_mm", ">", 0.0, num(h.map(|h| h.gm_mm.min)), UPRIGHT),
            Criterion::new("free_floating_heel_or_trim_deg", "<", FLOAT_LEVEL_DEG, level, UPRIGHT),
        ],
    }
}

/// stand: the centre of mass over the target, inside the support.
pub fn stand(rep: &Report) -> Goal {
    let a = rep.after.stand.as_ref();
    let t = a.map_or([f64::NAN; 2], |a| a.target_mm.map(fin));
    let inside = if a.map(|a| a.com_inside_support) == Some(true) { 1.0 } else { 0.0 };
    Goal {
        asked: format!(
            "centre of mass over ({:.3}, {:.3}) mm, inside the support polygon, as low as possible",
            t[0], t[1]
        ),
        criteria: vec![
            Criterion::new(
                "com_offset_mm",
                "<=",
                STAND_OFFSET_MM,
                num(a.map(|a| a.com_offset_mm)),
                "a thinner wall (--thickness), a finer void (--void-vertices: a coarse one cannot follow \
                 the wall into the thinner parts, and moves less mass), a target nearer the solid's centre \
                 of mass (--target), a larger base (--contact-tolerance), or turn the model onto a broader \
                 base (--up)",
            ),
            Criterion::new(
                "com_inside_support",
                ">",
                0.5,
                inside,
                "turn the model onto a broader base (--up) or raise --contact-tolerance",
            ),
            Criterion::new(
                "tip_over_angle_deg",
                ">",
                0.0,
                num(a.map(|a| a.tip_over_angle_deg)),
                "the body rolls off its base from upright (its convex hull is lowest beyond the centre of mass): \
                 turn the model onto a flatter base (--up), or a target farther from the low side (--target)",
            ),
        ],
    }
}

/// spin: balanced on its axis, broad side horizontal.
pub fn spin(rep: &Report) -> Goal {
    let a = rep.after.spin.as_ref();
    let c = rep.input.contact_mm.map_or([f64::NAN; 3], |c| c.map(fin));
    let mut criteria = vec![
        Criterion::new(
            "com_axis_offset_mm",
            "<",
            SPIN_AXIS_OFFSET_MM,
            num(a.map(|a| a.com_axis_offset_mm)),
            "another contact point (--contact) under the centre of mass, or a thinner wall (--thickness)",
        ),
        Criterion::new(
            "axis_tilt_deg",
            "<",
            SPIN_TILT_DEG,
            num(a.map(|a| a.axis_tilt_deg)),
            "turn the model (--up) so that its broad side is horizontal, or a thinner wall (--thickness)",
        ),
    ];
    if let Some(radius) = rep.contact_radius_mm.and_then(finite) {
        criteria.push(Criterion::new(
            "contact_radius_over_com_height",
            "<=",
            1.0,
            radius / num(a.map(|a| a.com_height_mm)),
            "give the model a tip, or --contact a point under a rounded part",
        ));
    }
    Goal {
        asked: format!(
            "a top spinning on ({:.3}, {:.3}, {:.3}) mm about z: centre of mass on the axis, largest principal axis vertical",
            c[0], c[1], c[2]
        ),
        criteria,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::apps::report::{EquilibriumReport, FloatBalance, FloatHydrostatics, GmReport, StandMetrics};

    /// A report that reached everything meets its goal; one that misses a criterion names it
    /// with its value and limit, and says what to try.
    #[test]
    fn float_goal_names_what_was_missed() {
        let mut rep = Report::default();
        rep.input.draft_mm = Some(12.0);
        rep.after.balance =
            Some(FloatBalance { volume_rel_error: 1e-9, com_cob_offset_mm: 1e-5, com_above_cob_mm: 0.0 });
        rep.after.hydrostatics = Some(FloatHydrostatics {
            gm_mm: GmReport { min: 3.0, ..Default::default() },
            equilibrium: EquilibriumReport { heel_deg: 0.01, trim_deg: -0.02, ..Default::default() },
            ..Default::default()
        });
        let g = float(&rep);
        assert!(g.met() && g.not_met_text().is_none() && g.advice().is_empty());
        rep.after.hydrostatics.as_mut().unwrap().gm_mm.min = -1.5;
        let g = float(&rep);
        assert!(!g.met());
        let text = g.not_met_text().unwrap();
        assert!(text.contains("gm_min_mm = -1.5 (asked > 0)") && text.contains("--draft"), "{text}");
        let j = g.to_report();
        assert!(!j.met);
        assert_eq!(j.criteria[2].miss, Some(1.5));
    }

    /// Missing numbers (NaN) never count as met.
    #[test]
    fn missing_values_are_not_met() {
        let g = spin(&Report::default());
        assert!(!g.met());
        assert_eq!(g.to_report().criteria[0].reached, None);
        let mut rep = Report::default();
        rep.after.stand = Some(StandMetrics { com_offset_mm: 0.0, com_inside_support: true, ..Default::default() });
        let g = stand(&rep);
        assert!(!g.met(), "a tip-over angle of 0 is not standing");
        rep.after.stand.as_mut().unwrap().tip_over_angle_deg = 4.0;
        assert!(stand(&rep).met());
        rep.after.stand.as_mut().unwrap().tip_over_angle_deg = f64::NAN;
        assert!(!stand(&rep).met());
        rep.after.stand.as_mut().unwrap().tip_over_angle_deg = -0.2;
        let text = stand(&rep).not_met_text().unwrap();
        assert!(text.contains("tip_over_angle_deg = -0.2") && text.contains("rolls off"), "{text}");
    }
}
