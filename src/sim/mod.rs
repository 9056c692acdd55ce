//! Rigid-body validation of a carved result with rapier (DESIGN.md §6).
//!
//! A result is simulated twice, as the solid model ("before") and as the carved one
//! ("after"): the same outer surface, with mass, centre of mass and full inertia tensor
//! computed from the printed meshes ([`printed`]: outer.obj and interior.obj, or hollow.stl)
//! and set explicitly ([`RigidMass`]), never derived from a collider density (the collider
//! has zero density; the body carries the explicit properties). report.json must describe
//! the same bodies to 1e-9, or validation refuses it (exit status 2). SI units inside
//! (m, kg, s), converted from the files' mm at the boundary.
//!
//! Scenarios: [`stand`] (release just above a plane with a tilt, and a search for the
//! largest recoverable tilt), [`spin`] (a top spun on a plane with friction), [`float`] (a
//! buoyancy force field from the exact immersed part of the outer surface, and the
//! quasi-static GZ test). [`validate_dir`] runs them on a result directory and writes
//! `validation.json` and `scene.json` (schemas in [`mod@validate`] and [`scene`]);
//! `validate/mujoco_check.py` rebuilds the scene in MuJoCo and compares.
//!
//! # Decisions
//!
//! **Contact shape: the convex hull of the outer surface** ([`ContactShape::Hull`]). A
//! plane touches a body only on its convex hull, so the hull is exact for contact with a
//! plane, whatever is carved inside or hollowed into the outer surface. rapier sees it as
//! parry's convex polyhedron meeting a half-space z ≤ 0, which touches through the hull face
//! turned most toward the plane, keeping at most four of that face's vertices (the first four
//! stored): a face with more (the 64-gon base of a cylinder) is then not represented
//! faithfully, and on its own the cylinder does not rest flat. So the hull's faces with
//! more than four vertices are also kept as a triangle mesh, and whenever such a face is the
//! one turned toward the plane the mesh replaces the polyhedron for that step. Both meet the
//! ground as a half-space, whose contact normal is the plane's (a mesh laid on a box, as
//! keel did before, gets the normals of the box-triangle separating axes, tilted triangle
//! normals among them, which push a spinning top's tip sideways: see `sim::world`). Rejected: the
//! hull as one triangle mesh (exact as well, but every hull triangle near the plane makes its
//! own manifold: 5 s for a 4 s spin of a top whose apex joins 1024 triangles, against 0.3 s),
//! a convex decomposition (V-HACD approximates the surface, and its parts are polyhedra with
//! the same four-vertex limit), the whole surface as a mesh (exact, with every non-hull
//! triangle too). Measured: a released body's largest recoverable tilt equals the static
//! tip-over angle to the search resolution (boxes, a 64-gon cylinder, an L shape; tests
//! `tall_box_falls_beyond_its_tip_over_angle`, `com_outside_support_falls_and_over_support_stands`,
//! `hull_contact_is_faithful_where_the_convex_polyhedron_is_not`), and MuJoCo (which collides
//! with a mesh's convex hull) finds the same, also on a tall body rocking on a rounded,
//! finely faceted rim (9.60° against 9.91°).
//!
//! **Stand theory: the hull rolled about each support edge** ([`crate::mesh::polygon::rolling_tip_angle`]).
//! The support polygon (the points within 0.5 mm of the lowest) gives the edges; the
//! predicted tip-over angle about an edge's direction is the first barrier of the centre of
//! mass's height as the convex hull rolls on the plane, past any rest within the tilt limit.
//! On a sharp edge it is atan(d / h); on a rounded rim the contact moves outwards and the
//! polygon's edge, inside the rim, says too little: a cylinder with an 8 mm fillet recovers
//! from 30.06° where the fillet's closed form says 30.19° and the polygon 26.05° (test
//! `on_a_rounded_rim_it_tips_where_the_fillet_says`); the demo's leaning figure 33.83°
//! against 33.71° (the polygon: 34.22°). The barrier is planar: tilted about one edge of a
//! rounded base, a body can roll round the rim to a weaker direction and fall there first
//! (a fall leaning within `stand::FALL_SIDE_DEG` = 45° of the edge's normal counts as over
//! it). Where such a direction has a lower pass, the row is the range from the energy floor
//! (released at rest below the tilt that puts the centre of mass as high as the lowest pass
//! within 45°, sampled every degree, it cannot fall) to the barrier: a 64-gon whose weakest
//! edge is three edges round recovers from 33.49° in [24.42°, 35.15°] (the floor's closed
//! form 24.37°; test `tipped_over_a_rounded_rim_it_falls_as_the_edge_says`). On a sharp
//! polygon the neighbours' passes, over corners, are higher and the row is one value. The
//! range is wide on rounded bases (bunny: 12.5° to 64.7° about its strongest edge); its upper
//! end keeps the check as tight as the barrier.
//!
//! **Time step: 1/1000 s with contact, 1/500 s afloat.** Convergence (test
//! `default_step_is_converged`): a top at 1.5 × its minimal rate reaches a largest tilt of
//! 4.74°, 3.33°, 2.82°, 2.68° at steps of 4, 2, 1, 0.5 ms (first order; 1 ms is within
//! 0.2° of the limit and ~6 % of the 2° initial tilt) and precesses at 5.9705 and 5.9696
//! rad/s at 1 and 0.5 ms against the Lagrange top's 5.958; the stand search gives the same
//! recoverable tilt at 1 and 0.5 ms. Afloat, the only stiffness is hydrostatic
//! (`ω·dt < 0.1` for prints), and the rest pose does not depend on the step (identical to
//! 1e-12 at 4, 2 and 1 ms), so 2 ms halves the cost of the buoyancy field.
//!
//! **Contact model.** rapier's soft contacts (static contacts at 60 Hz, so a resting body
//! sinks `g/(2π·60 Hz)² = 0.069 mm`), Coulomb friction per contact point with no "twist"
//! constraint (which would brake a top on its point: a top keeps its spin rate to 1 % over
//! 4 s), friction 0.6, no restitution, no sleeping, gyroscopic terms on, angular speed not
//! clamped. A stand run stops once the body rests fallen, a spin run half a second after
//! its tilt passes the limit: the verdict is then settled.
//!
//! **Spin against theory** ([`spin::check_theory`]). The threshold rate is found by
//! bisection at half the contact step: at 1 ms rapier's tilt creeps up and the threshold
//! comes out high (a sharp top whose Lagrange threshold is 64.6 rad/s: 69.9, 67.1, 65.7 rad/s
//! at 1, 0.5, 0.25 ms; MuJoCo with RK4 finds 64.5). The fixed-point (Lagrange) theory holds
//! for a sharp tip only. On a rounded tip the contact slides and the threshold depends on the
//! friction: the same carved top on a 4 mm ball tip has threshold 36, 67, 85, 100 rad/s at
//! μ = 0, 0.2, 0.6, 1 in rapier, and MuJoCo agrees at μ = 0.6 (82 against 85), against the
//! theory's 63; when `keel spin` takes the lowest vertex of a faceted ball tip as the contact
//! (1.2 mm off the axis) the carved top is also eccentric, and both engines put its threshold
//! near 110 rad/s. The 43 rad/s "precession" once measured on such a top was the fast
//! precession set off by the mesh-on-box contact normals (see [`world`]): with the half-space
//! ground the same top precesses at 4-6 rad/s.
//!
//! **Float damping.** Force `−b_l v` and torque `−b_a ω`, proportional to the velocities so
//! that they vanish at rest and leave the rest pose to the hydrostatics. The coefficients
//! come from the carved body in its design pose, `b = 2ζ sqrt(k m)` for the heave
//! (`k = ρ g A_wp`) and `2ζ sqrt(k_θ I)` for the slowest roll (`k_θ = m g GM_min`), ζ = 0.3,
//! and are the same for the solid body (a property of the fluid and the hull, not of the
//! mass). The quasi-static GZ test critically damps the heave instead.
//!
//! **Determinism.** Fixed steps, one thread (rapier without its `parallel` feature), no
//! randomness: the same inputs give bit-identical traces (test `runs_are_deterministic`).

pub mod body;
pub mod clipped;
pub mod float;
pub mod printed;
pub mod report;
pub mod scene;
pub mod spin;
pub mod stand;
pub mod support;
pub mod theory;
pub mod trace;
pub mod validate;
pub mod world;

pub use crate::report::Report;
pub use body::{ContactShape, RigidMass, SimBody};
pub use validate::{validate, validate_dir, Scenario, ValidateOptions, ValidationReport};
pub use world::{BodyPose, InitialState, SimParams, World};
