//! Distance to the outer surface: the wall-thickness field φ of the paper's Eq. 21-22.

use crate::error::{KeelError, MeshDefect, Result};
use crate::mesh::TriMesh;
use glam::DVec3;
use parry3d_f64::query::PointQueryWithLocation;
use parry3d_f64::shape::{TriMesh as ParryTriMesh, TriMeshFlags, TrianglePointLocation};

/// φ and ∇φ at a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallSample {
    /// Signed distance to the outer surface (mm): positive inside the model.
    pub phi: f64,
    /// Unit gradient of φ: the unit vector from the closest surface point to the query
    /// point for points inside, its opposite for points outside; in both cases it
    /// points into the model's interior, away from the wall (Eq. 22's ∇φ).
    pub grad: DVec3,
    /// Closest point on the outer surface (mm).
    pub closest: DVec3,
}

impl WallSample {
    /// A sample that only bounds φ from below by `phi` (mm): no gradient (zero) and no
    /// closest point (infinitely far).
    pub fn below(phi: f64) -> WallSample {
        WallSample { phi, grad: DVec3::ZERO, closest: DVec3::INFINITY }
    }
}

/// Where a face of the void comes closest to the outer surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaceWall {
    /// Smallest distance from any point of the face to the outer surface (mm), exact.
    pub dist: f64,
    /// The point of the face where it is attained (mm).
    pub on_face: DVec3,
    /// The closest point of the outer surface to it (mm).
    pub on_outer: DVec3,
}

/// A face's closest approach ranked by its squared distance (the box gaps it competes with
/// are squared: no square root per box).
struct Squared(FaceWall);

impl parry3d_f64::partitioning::BvhLeafCost for Squared {
    fn cost(&self) -> f64 {
        self.0.dist * self.0.dist
    }
}

/// The model's outer surface with a bounding-volume hierarchy for distance queries.
/// φ is the exact distance to the triangle mesh; its sign comes from the angle-
/// weighted pseudo-normals (Bærentzen & Aanæs), robust on edges and vertices.
pub struct OuterSurface {
    mesh: ParryTriMesh,
    source: TriMesh,
    /// Each triangle's corners and unit normal, for the face-wall tests.
    faces: Vec<OuterFace>,
}

/// A triangle of the outer surface as [`OuterSurface::face_wall`] tests it.
struct OuterFace {
    corners: [DVec3; 3],
    normal: DVec3,
}

impl OuterSurface {
    /// Builds the query structure for a closed, outward-oriented mesh.
    /// Errors: `InvalidMesh` for an empty mesh or non-finite coordinates.
    pub fn new(outer: &TriMesh) -> Result<Self> {
        let bad = |defect| KeelError::InvalidMesh { what: "outer surface".into(), defect };
        if outer.triangles.is_empty() {
            return Err(bad(MeshDefect::Empty));
        }
        let nonfinite = outer.positions.iter().filter(|p| !p.is_finite()).count();
        if nonfinite > 0 {
            return Err(bad(MeshDefect::NonFiniteCoordinates { count: nonfinite }));
        }
        let nv = outer.positions.len();
        let oob: Vec<&[u32; 3]> = outer.triangles.iter().filter(|t| t.iter().any(|&v| v as usize >= nv)).collect();
        if !oob.is_empty() {
            let max_index = oob.iter().flat_map(|t| t.iter()).map(|&v| v as u64).max().unwrap_or(0);
            return Err(bad(MeshDefect::IndexOutOfRange { count: oob.len(), max_index, vertices: nv }));
        }
        let mesh = ParryTriMesh::with_flags(outer.positions.clone(), outer.triangles.clone(), TriMeshFlags::ORIENTED)
            .map_err(|e| KeelError::InvalidMesh {
            what: format!("outer surface ({e})"),
            defect: MeshDefect::Empty,
        })?;
        let faces = (0..outer.triangles.len())
            .map(|t| {
                let c = outer.corners(t);
                OuterFace { corners: c, normal: crate::mesh::distance::unit_normal(&c) }
            })
            .collect();
        Ok(OuterSurface { mesh, source: outer.clone(), faces })
    }

    /// The mesh this was built from.
    pub fn mesh(&self) -> &TriMesh {
        &self.source
    }

    /// φ, ∇φ and the closest point at `p` (mm). About a microsecond per query on a
    /// mesh of a few thousand vertices.
    pub fn wall(&self, p: DVec3) -> WallSample {
        // No candidate only for a point that is not finite: as parry answers then.
        let (proj, tri, loc) = self.project_within(p, f64::INFINITY).unwrap_or((
            parry3d_f64::query::PointProjection::new(false, p),
            0,
            TrianglePointLocation::OnVertex(0),
        ));
        self.sample(p, proj, tri, loc)
    }

    /// [`Self::wall`] if the outer surface is within `max_dist` (mm) of `p`, else
    /// `None`; the same sample, found faster when the bound is tight (the search
    /// skips every part of the surface farther away).
    pub fn wall_within(&self, p: DVec3, max_dist: f64) -> Option<WallSample> {
        let (proj, tri, loc) = self.project_within(p, max_dist)?;
        Some(self.sample(p, proj, tri, loc))
    }

    /// The closest point of the surface to `p` if nearer than `max_dist` (mm), with the
    /// triangle and the feature of it where it lies, and whether `p` is inside by the
    /// feature's pseudo-normal: what parry's `project_local_point_and_get_location_with_max_dist`
    /// answers, the search ranked by squared distances (no square root per box).
    fn project_within(
        &self,
        p: DVec3,
        max_dist: f64,
    ) -> Option<(parry3d_f64::query::PointProjection, u32, TrianglePointLocation)> {
        // Nothing is nearer than a bound of zero or less (squared, it would not bound).
        if !(max_dist > 0.0) {
            return None;
        }
        let gap2 = |lo: DVec3, hi: DVec3| (lo - p).max(p - hi).max(DVec3::ZERO).length_squared();
        let (tri, (_, (mut proj, loc))) = self.mesh.bvh().find_best(
            max_dist * max_dist,
            |node, _| gap2(node.mins(), node.maxs()),
            |i, _| {
                let (proj, loc) = self.mesh.triangle(i).project_local_point_and_get_location(p, false);
                Some(((proj.point - p).length_squared(), (proj, loc)))
            },
        )?;
        // Inside when behind the feature's outward pseudo-normal, as parry decides.
        proj.is_inside = (p - proj.point).dot(self.pseudo_normal(tri, loc)) <= 0.0;
        proj.subshape = tri;
        Some((proj, tri, loc))
    }

    fn sample(
        &self,
        p: DVec3,
        proj: parry3d_f64::query::PointProjection,
        tri: u32,
        loc: TrianglePointLocation,
    ) -> WallSample {
        let closest = proj.point;
        let d = p.distance(closest);
        let phi = if proj.is_inside { d } else { -d };
        let scale = 1e-9 * (1.0 + p.abs().max_element());
        let grad = if d > scale {
            let u = (p - closest) / d;
            if proj.is_inside {
                u
            } else {
                -u
            }
        } else {
            // On the surface: the inward pseudo-normal of the feature hit.
            -self.pseudo_normal(tri, loc)
        };
        WallSample { phi, grad, closest }
    }

    /// The smallest distance between triangle `t` and the outer surface, if it is below
    /// `max_dist` (mm): every outer triangle whose bounding box comes within `max_dist` of
    /// the face's is tested with the exact triangle–triangle distance
    /// ([`crate::mesh::distance::triangle_triangle`]). `None` when the whole face is at least
    /// `max_dist` from the surface.
    pub fn face_wall(&self, t: [DVec3; 3], max_dist: f64) -> Option<FaceWall> {
        self.face_wall_above(t, [f64::NEG_INFINITY; 3], max_dist)
    }

    /// [`Self::face_wall`] given `floors`, a lower bound of each corner's distance to the
    /// outer surface (its φ, exact or bounded from below): a corner can then come closest only
    /// where its floor is below `max_dist`, and the search does not try the others.
    pub fn face_wall_above(&self, t: [DVec3; 3], floors: [f64; 3], max_dist: f64) -> Option<FaceWall> {
        // Nothing is nearer than a bound of zero or less (squared, it would not bound).
        if !(max_dist > 0.0) {
            return None;
        }
        let lo = t[0].min(t[1]).min(t[2]);
        let hi = t[0].max(t[1]).max(t[2]);
        let nt = crate::mesh::distance::unit_normal(&t);
        // The distance between the face's box and another bounds the distance of anything in
        // them from below: the search visits the nearer subtree first and skips every box no
        // closer than the best distance found so far. The search ranks by squared distances
        // (no square root per box); the triangle test takes the best distance itself, kept
        // beside it.
        let gap2 = |blo: DVec3, bhi: DVec3| (blo - hi).max(lo - bhi).max(DVec3::ZERO).length_squared();
        let best = std::cell::Cell::new(max_dist);
        self.mesh
            .bvh()
            .find_best(
                max_dist * max_dist,
                |node, _| gap2(node.mins(), node.maxs()),
                |i, bound2| {
                    let f = &self.faces[i as usize];
                    let (dist, on_face, on_outer) = crate::mesh::distance::triangle_triangle_within_normals(
                        t,
                        nt,
                        floors,
                        f.corners,
                        f.normal,
                        best.get(),
                    )?;
                    (dist * dist < bound2).then(|| {
                        best.set(dist);
                        Squared(FaceWall { dist, on_face, on_outer })
                    })
                },
            )
            .map(|(_, fw)| fw.0)
    }

    /// [`Self::wall`] at every point.
    pub fn wall_all(&self, points: &[DVec3]) -> Vec<WallSample> {
        use rayon::prelude::*;
        points.par_iter().map(|&p| self.wall(p)).collect()
    }

    /// Outward unit pseudo-normal of the feature `loc` of triangle `tri`.
    fn pseudo_normal(&self, tri: u32, loc: TrianglePointLocation) -> DVec3 {
        let face = self.mesh.triangle(tri).normal().unwrap_or(DVec3::Z);
        let Some(pn) = self.mesh.pseudo_normals_if_oriented() else { return face };
        let n = match loc {
            TrianglePointLocation::OnEdge(i, _) => pn.edges_pseudo_normal.get(tri as usize).map(|e| e[i as usize]),
            TrianglePointLocation::OnVertex(i) => {
                let v = self.mesh.indices()[tri as usize][i as usize];
                pn.vertices_pseudo_normal.get(v as usize).copied()
            }
            _ => None,
        };
        n.and_then(|n| n.try_normalize()).unwrap_or(face)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;
    use std::time::Instant;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Closed form for an axis-aligned box [-a, a]: inside, φ = min distance to the
    /// faces and ∇φ the inward normal of the nearest face; outside, φ = −|p − clamp(p)|
    /// and ∇φ points from p to its clamp. Sampled at random points in and around it,
    /// including the edge and corner regions outside.
    #[test]
    fn box_closed_form() {
        let a = DVec3::new(20.0, 15.0, 10.0);
        let outer = OuterSurface::new(&shapes::subdivided_cuboid(-a, a, 4)).unwrap();
        let mut seed = 1u64;
        for _ in 0..4000 {
            let p = DVec3::new(lcg(&mut seed), lcg(&mut seed), lcg(&mut seed)) * 2.0 - DVec3::ONE;
            let p = p * (a + DVec3::splat(6.0));
            let s = outer.wall(p);
            let inside = p.abs().cmplt(a).all();
            if inside {
                let gaps = a - p.abs();
                let phi = gaps.min_element();
                assert!((s.phi - phi).abs() < 1e-9, "{p}: {} vs {phi}", s.phi);
                // Skip points equidistant from two faces (φ not differentiable there).
                let mut g = gaps.to_array();
                g.sort_by(f64::total_cmp);
                if g[1] - g[0] > 1e-6 {
                    let axis = (0..3).find(|&k| gaps[k] == phi).unwrap();
                    let mut n = DVec3::ZERO;
                    n[axis] = -p[axis].signum();
                    assert!((s.grad - n).length() < 1e-9, "{p}: grad {} vs {n}", s.grad);
                }
            } else {
                let q = p.clamp(-a, a);
                let d = p.distance(q);
                if d < 1e-9 {
                    continue;
                }
                assert!((s.phi + d).abs() < 1e-9, "{p}: {} vs {}", s.phi, -d);
                assert!((s.grad - (q - p) / d).length() < 1e-9);
                assert!((s.closest - q).length() < 1e-9);
            }
        }
    }

    /// Sphere of radius R: φ = R − |p| up to the tessellation, ∇φ = −p/|p|; and ∇φ
    /// agrees with central differences of φ on a smooth model (an ellipsoid).
    #[test]
    fn sphere_closed_form_and_finite_differences() {
        let r = 30.0;
        let sphere = shapes::icosphere(r, 5);
        let outer = OuterSurface::new(&sphere).unwrap();
        // Tessellation error: largest sagitta of the level-5 icosphere.
        let sag = (0..sphere.triangles.len())
            .map(|t| {
                let [a, b, c] = sphere.corners(t);
                r - ((a + b + c) / 3.0).length()
            })
            .fold(0.0, f64::max);
        let mut seed = 9u64;
        for _ in 0..2000 {
            let dir = DVec3::new(lcg(&mut seed) - 0.5, lcg(&mut seed) - 0.5, lcg(&mut seed) - 0.5).normalize();
            let rho = 2.0 + lcg(&mut seed) * 36.0;
            let p = dir * rho;
            let s = outer.wall(p);
            assert!((s.phi - (r - rho)).abs() <= sag + 1e-9, "{} vs {}", s.phi, r - rho);
            assert!(s.grad.dot(-dir) > 0.995, "grad {} vs {}", s.grad, -dir);
        }
        let ell = OuterSurface::new(&shapes::ellipsoid(DVec3::new(30.0, 20.0, 12.0), 5)).unwrap();
        let hh = 1e-4;
        let mut checked = 0;
        for _ in 0..500 {
            let p = (DVec3::new(lcg(&mut seed), lcg(&mut seed), lcg(&mut seed)) * 2.0 - DVec3::ONE)
                * DVec3::new(34.0, 24.0, 16.0);
            let s = ell.wall(p);
            if s.phi.abs() < 0.05 {
                continue;
            }
            let fd = DVec3::new(
                ell.wall(p + DVec3::X * hh).phi - ell.wall(p - DVec3::X * hh).phi,
                ell.wall(p + DVec3::Y * hh).phi - ell.wall(p - DVec3::Y * hh).phi,
                ell.wall(p + DVec3::Z * hh).phi - ell.wall(p - DVec3::Z * hh).phi,
            ) / (2.0 * hh);
            // Near the medial axis φ has a kink; skip points where the differences see it.
            if (fd.length() - 1.0).abs() > 1e-3 {
                continue;
            }
            assert!((fd - s.grad).length() < 1e-4, "{p}: fd {fd} vs grad {}", s.grad);
            checked += 1;
        }
        assert!(checked > 300, "only {checked} points checked");
    }

    /// On the surface the gradient is the inward normal.
    #[test]
    fn on_surface_gradient() {
        let a = DVec3::new(2.0, 3.0, 4.0);
        let outer = OuterSurface::new(&shapes::cuboid(-a, a)).unwrap();
        let s = outer.wall(DVec3::new(2.0, 0.5, 0.7));
        assert!(s.phi.abs() < 1e-12);
        assert!((s.grad - DVec3::new(-1.0, 0.0, 0.0)).length() < 1e-9);
    }

    /// The best-first face search finds the distance a scan of every outer triangle with the
    /// plain triangle–triangle distance finds, below the bound and only there: faces of an
    /// offset torus (concave and convex seen from the void), and faces placed at random.
    #[test]
    fn face_wall_is_the_smallest_distance_to_any_outer_triangle() {
        let torus = shapes::torus(40.0, 15.0, 48, 24);
        let outer = OuterSurface::new(&torus).unwrap();
        let brute = |t: [DVec3; 3]| {
            (0..torus.triangles.len())
                .map(|k| crate::mesh::distance::triangle_triangle(t, torus.corners(k)).0)
                .fold(f64::INFINITY, f64::min)
        };
        let void = shapes::torus(40.0, 13.5, 60, 30);
        let mut seed = 11u64;
        let mut faces: Vec<[DVec3; 3]> = (0..void.triangles.len()).step_by(7).map(|k| void.corners(k)).collect();
        for _ in 0..200 {
            let c = (DVec3::new(lcg(&mut seed), lcg(&mut seed), lcg(&mut seed)) * 2.0 - DVec3::ONE)
                * DVec3::new(56.0, 56.0, 16.0);
            let mut corner = || c + (DVec3::new(lcg(&mut seed), lcg(&mut seed), lcg(&mut seed)) - 0.5) * 4.0;
            faces.push([corner(), corner(), corner()]);
        }
        let (mut found, mut missed) = (0, 0);
        for t in faces {
            let d = brute(t);
            // The corners' own distances, exact, as the floors of the search that skips them.
            let floors = t.map(|p| outer.wall(p).phi.abs());
            for bound in [0.5 * d, d * (1.0 + 1e-9) + 1e-12, 2.0 * d + 0.1] {
                for fw in [outer.face_wall(t, bound), outer.face_wall_above(t, floors, bound)] {
                    match fw {
                        Some(fw) => {
                            found += 1;
                            assert!(d < bound, "found {} at or beyond the bound {bound}", fw.dist);
                            assert!((fw.dist - d).abs() <= 1e-9 * (1.0 + d), "{} against the scan's {d}", fw.dist);
                            assert!((fw.on_face.distance(fw.on_outer) - fw.dist).abs() < 1e-9);
                        }
                        None => {
                            missed += 1;
                            assert!(d >= bound * (1.0 - 1e-12), "nothing found below {bound}, the scan finds {d}");
                        }
                    }
                }
            }
        }
        assert!(found > 600 && missed > 300, "found {found}, missed {missed}");
    }

    /// The search ranked by squared distances answers as parry's own point projection: the same
    /// closest point (to rounding: a point on an edge may be found from either triangle), the
    /// same side, and nothing where parry finds nothing within the bound. Points in and around
    /// a torus, unbounded and with random bounds.
    #[test]
    fn projection_agrees_with_parrys() {
        let torus = shapes::torus(40.0, 15.0, 48, 24);
        let outer = OuterSurface::new(&torus).unwrap();
        let mut seed = 5u64;
        let (mut found, mut missed) = (0, 0);
        for _ in 0..5000 {
            let p =
                DVec3::new(lcg(&mut seed) * 120.0 - 60.0, lcg(&mut seed) * 120.0 - 60.0, lcg(&mut seed) * 40.0 - 20.0);
            let bound = lcg(&mut seed) * 10.0;
            let (theirs, _) = outer.mesh.project_local_point_and_get_location(p, false);
            let (ours, _, _) = outer.project_within(p, f64::INFINITY).unwrap();
            assert!(ours.point.distance(theirs.point) < 1e-12, "{p}: {} against parry's {}", ours.point, theirs.point);
            assert_eq!(ours.is_inside, theirs.is_inside, "{p}");
            let theirs = outer.mesh.project_local_point_and_get_location_with_max_dist(p, false, bound);
            match (outer.project_within(p, bound), theirs) {
                (Some((ours, _, _)), Some((theirs, _))) => {
                    found += 1;
                    assert!(ours.point.distance(theirs.point) < 1e-12 && ours.is_inside == theirs.is_inside, "{p}");
                }
                (None, None) => missed += 1,
                (ours, theirs) => {
                    panic!("{p}, bound {bound}: found {} against parry's {}", ours.is_some(), theirs.is_some())
                }
            }
        }
        assert!(found > 500 && missed > 500, "found {found}, missed {missed}");
    }

    /// Timing: distance queries on a 6 000-vertex torus (printed; run with --nocapture).
    #[test]
    #[ignore = "a timing, not a check (`keel bench` times whole carvings); run with --ignored --nocapture"]
    fn query_speed() {
        let torus = shapes::torus(40.0, 15.0, 100, 60);
        assert_eq!(torus.positions.len(), 6000);
        let outer = OuterSurface::new(&torus).unwrap();
        let mut seed = 3u64;
        let pts: Vec<DVec3> = (0..20000)
            .map(|_| {
                (DVec3::new(lcg(&mut seed), lcg(&mut seed), lcg(&mut seed)) * 2.0 - DVec3::ONE)
                    * DVec3::new(56.0, 56.0, 16.0)
            })
            .collect();
        let t = Instant::now();
        let s = outer.wall_all(&pts);
        let us = t.elapsed().as_secs_f64() * 1e6 / pts.len() as f64;
        // Near-surface points (what the tracker queries): vertices of an offset torus.
        let near: Vec<DVec3> = shapes::torus(40.0, 13.5, 100, 60).positions;
        let t = Instant::now();
        let s2 = outer.wall_all(&near);
        let us_near = t.elapsed().as_secs_f64() * 1e6 / near.len() as f64;
        eprintln!("wall query on a 6000-vertex torus: {us:.2} µs (random points), {us_near:.2} µs (1.5 mm inside)");
        assert!(s.iter().all(|w| w.phi.is_finite()));
        assert!(s2.iter().all(|w| (w.phi - 1.5).abs() < 0.05));
        // Face queries as the wall pass makes them: every face of a void at the wall, bounded
        // by its lowest vertex's distance.
        let void = shapes::torus(40.0, 13.5, 120, 72);
        let phi: Vec<f64> = outer.wall_all(&void.positions).iter().map(|w| w.phi).collect();
        let t = Instant::now();
        let reps = 5;
        let mut found = 0;
        for _ in 0..reps {
            for (k, ids) in void.triangles.iter().enumerate() {
                let lo = ids.iter().map(|&v| phi[v as usize]).fold(f64::INFINITY, f64::min);
                found += outer.face_wall(void.corners(k), lo).is_some() as usize;
            }
        }
        let us_face = t.elapsed().as_secs_f64() * 1e6 / (reps * void.triangles.len()) as f64;
        eprintln!(
            "face query (one core): {us_face:.2} µs, {found} of {} closer than their vertices",
            reps * void.triangles.len()
        );
    }
}
