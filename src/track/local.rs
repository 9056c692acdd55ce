//! Topology changes confined to the neighbourhood of their sites.
//!
//! A global re-extraction (see `contacts.rs`) rebuilds the whole void from the grid and
//! re-meshes all of it, which costs as much as the void is large however small the
//! change. Here the implicit function is sampled on sub-grids around the sites only (one
//! per cluster of sites, so that sites far apart do not sample all the space between),
//! and the void is rebuilt from three pieces:
//! - the kept part K: the faces of the current void farther than `R + δ` from every site;
//! - the patch P: the faces of the new isosurface within `R` of a site (new topology; the
//!   isosurface is extracted inside balls round the sites, [`RAW_MARGIN`] edge lengths beyond
//!   `R`, and closed by their boundary);
//! - a band of triangles zipping each boundary loop of K to the matching loop of P
//!   (two closed polylines about δ apart on the same surface).
//!
//! The result is accepted only if it is a closed, consistently oriented 2-manifold
//! (the same check as for a model); the caller then re-meshes, enforces the wall and
//! looks for contacts, and falls back to the global re-extraction when anything is left
//! that the invariants forbid. Where a loop finds no partner (a thin part of the old void or
//! of the new crosses the band: a neck the new function no longer resolves, or one it
//! makes), the loop's points join the sites and the change is tried again over the grown
//! regions, up to [`UNPAIRED_ROUNDS`] times; a change that still cannot be stitched, or whose
//! regions grow too large, is left to the global one.

use super::*;
use crate::mesh::halfedge::{HalfEdgeId, HalfEdgeMesh, VertexId};
use crate::mesh::hash::{fast_map, FastMap};
use crate::mesh::spatial::NearSites;

/// Radius of the patch around each site, in target edge lengths, beyond the forcing's push.
const PATCH_RADIUS: f64 = 2.0;
/// Width δ of the zipped band between the patch and the kept part, in target edge lengths.
const BAND_WIDTH: f64 = 1.25;
/// Rounds of growing (patch) or shrinking (kept part) a face selection to make its
/// boundary a set of simple loops.
const CLEAN_ROUNDS: usize = 8;

/// Rounds of growing a local change's sites by the boundary loops that did not pair (see
/// [`Stitch::Unpaired`]; one point per cell of 2L) before it is left to the global change.
const UNPAIRED_ROUNDS: usize = 2;

/// How far beyond the patch's radius a local change's new surface is extracted and re-meshed,
/// in target edge lengths (the patch's faces reach 3/4 of one beyond it): what lies farther only
/// closes the surface and is thrown away, and its caps fall outside the re-meshing's guard (which
/// reaches as far). Inscribing the balls in the regions instead (about 5.1 L beyond the patch)
/// re-meshed 5-12 times the patch's faces; on the six bench carvings and the 16 000-vertex bunny
/// stand, the iterations with a topology change then took 2-37 % longer (median 16 %, scaled by
/// the plain iterations' speed in the same run), with 14 global changes instead of 10.
const RAW_MARGIN: f64 = 2.0;

/// How far a local change's region reaches beyond the kept part's radius round each site, in
/// grid steps: a margin, then the sub-grid's padding.
const REGION_MARGIN: f64 = 2.0;
const REGION_PAD: usize = 4;

/// At each point of `sub`, how far inside the union of the balls of radius `r` (mm) round
/// `centres` it lies (mm; negative outside), never below `−floor`.
fn inside_balls(sub: &Grid, centres: &[DVec3], r: f64, floor: f64) -> Vec<f64> {
    // The squared distance to the nearest centre, at the points within `reach` of one: the
    // depth r − d is then taken once per point (the nearest centre gives the largest, and
    // rounding keeps that order), and a point no nearer than `reach` to any stays at −floor.
    let reach = r + floor;
    // Rows are visited within the ball grown by a spacing, for the same rounding.
    let grown = reach + sub.h;
    let mut d2 = vec![f64::INFINITY; sub.len()];
    // The points within `w` of `x` along an axis, one spacing wider each way than rounding
    // could need (a point taken beyond `reach` lowers nothing).
    let range =
        |x: f64, w: f64, a: usize| sub.range(a, x - w - sub.h, x + w + sub.h).map_or(0..0, |(lo, hi)| lo..hi + 1);
    for &c in centres {
        for k in range(c.z, reach, 2) {
            let dz = sub.point(0, 0, k).z - c.z;
            for j in range(c.y, reach, 1) {
                let dy = sub.point(0, j, 0).y - c.y;
                // Only the row's points inside the grown ball: none when its line misses it.
                let s = grown * grown - dy * dy - dz * dz;
                if s < 0.0 {
                    continue;
                }
                for i in range(c.x, s.sqrt(), 0) {
                    let idx = sub.index(i, j, k);
                    d2[idx] = d2[idx].min(sub.point(i, j, k).distance_squared(c));
                }
            }
        }
    }
    d2.into_iter().map(|d2| (r - d2.sqrt()).max(-floor)).collect()
}

/// What stitching the kept part to the patch came to.
enum Stitch {
    /// A closed, oriented 2-manifold.
    Made(TriMesh),
    /// Some boundary loops found no partner about δ away on the other side (a thin part of
    /// the old void or of the new crosses the band): the points of those loops, to join the
    /// sites so that the patch reaches past them.
    Unpaired(Vec<DVec3>),
    /// Anything else: the change is not made locally.
    Failed,
}

/// A local topology change, or why it was not made (it then needs the global one).
pub(super) enum Local<T> {
    Made(T),
    /// Its regions would not be well below the whole void's box. A wider patch has wider
    /// regions: it is not tried.
    TooWide,
    /// Nothing to change (no void or no sites), or the patch and the kept part did not make a
    /// closed, oriented 2-manifold, even after the sites grew by the loops that did not pair.
    Failed,
}

#[cfg(test)]
impl<T> Local<T> {
    /// The change, if made.
    pub(super) fn made(self) -> Option<T> {
        match self {
            Local::Made(t) => Some(t),
            _ => None,
        }
    }
}

/// Boundary half-edges `(from, to)` of the selected faces of `mesh` (their neighbour across
/// the edge, by the half-edge structure `he` of `mesh`, is not selected), as oriented by the
/// selected face.
fn boundary_edges(mesh: &TriMesh, he: &HalfEdgeMesh, sel: &[bool]) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for (t, tri) in mesh.triangles.iter().enumerate() {
        if !sel[t] {
            continue;
        }
        for k in 0..3 {
            // Half-edge 3t + k runs from corner k to corner k + 1 of triangle t.
            let across = he.face[he.twin[HalfEdgeId((3 * t + k) as u32)]];
            if !sel[across.idx()] {
                out.push((tri[k], tri[(k + 1) % 3]));
            }
        }
    }
    out
}

/// Makes the boundary of the selection a set of simple loops: at a vertex with more than
/// one outgoing boundary edge (two fans meeting at a point) every face around it is
/// selected (`grow`) or deselected. Returns false if that does not settle.
fn clean_selection(mesh: &TriMesh, he: &HalfEdgeMesh, sel: &mut [bool], grow: bool) -> bool {
    let mut ring = Vec::new();
    for _ in 0..CLEAN_ROUNDS {
        let mut outgoing: FastMap<u32, u32> = fast_map(64);
        for (a, _) in boundary_edges(mesh, he, sel) {
            *outgoing.entry(a).or_default() += 1;
        }
        let mut bad: Vec<u32> = outgoing.into_iter().filter(|&(_, c)| c > 1).map(|(v, _)| v).collect();
        if bad.is_empty() {
            return true;
        }
        bad.sort_unstable();
        for v in bad {
            he.ring(VertexId(v), &mut ring);
            for &h in &ring {
                sel[he.face[h].idx()] = grow;
            }
        }
    }
    false
}

/// The boundary loops of a cleaned selection, each as the vertex sequence along its
/// half-edges.
fn loops(edges: &[(u32, u32)]) -> Option<Vec<Vec<u32>>> {
    let mut next: FastMap<u32, u32> = fast_map(edges.len());
    for &(a, b) in edges {
        if next.insert(a, b).is_some() {
            return None;
        }
    }
    let mut starts: Vec<u32> = next.keys().copied().collect();
    starts.sort_unstable();
    let mut seen: FastMap<u32, ()> = fast_map(edges.len());
    let mut out = Vec::new();
    for s in starts {
        if seen.contains_key(&s) {
            continue;
        }
        let mut lp = vec![s];
        seen.insert(s, ());
        let mut v = *next.get(&s)?;
        while v != s {
            if seen.insert(v, ()).is_some() || lp.len() > edges.len() {
                return None;
            }
            lp.push(v);
            v = *next.get(&v)?;
        }
        out.push(lp);
    }
    Some(out)
}

/// Triangles joining loop `a` (traversed along the kept part's boundary half-edges) to
/// loop `b` (along the patch's), so that every triangle uses the twins of those
/// half-edges: the union is closed and consistently oriented. Advances, at each step,
/// along the loop whose next diagonal is shorter.
fn zip(a: &[u32], b: &[u32], pos: &[DVec3]) -> Vec<[u32; 3]> {
    let rb: Vec<u32> = b.iter().rev().copied().collect();
    let (na, nb) = (a.len(), rb.len());
    let p = |v: u32| pos[v as usize];
    let j0 = (0..nb)
        .min_by(|&x, &y| p(rb[x]).distance_squared(p(a[0])).total_cmp(&p(rb[y]).distance_squared(p(a[0]))))
        .unwrap_or(0);
    let av = |i: usize| a[i % na];
    let bv = |j: usize| rb[(j0 + j) % nb];
    let (mut i, mut j) = (0, 0);
    let mut out = Vec::with_capacity(na + nb);
    while i < na || j < nb {
        let advance_a = if i == na {
            false
        } else if j == nb {
            true
        } else {
            p(av(i + 1)).distance_squared(p(bv(j))) <= p(av(i)).distance_squared(p(bv(j + 1)))
        };
        if advance_a {
            out.push([av(i + 1), av(i), bv(j)]);
            i += 1;
        } else {
            out.push([bv(j), bv(j + 1), av(i)]);
            j += 1;
        }
    }
    out
}

/// The vector area of a closed polyline, ½ Σ p_i × p_{i+1} (mm²): its normal is the way
/// the loop turns.
fn vector_area(lp: &[u32], pos: &[DVec3]) -> DVec3 {
    let n = lp.len();
    (0..n).map(|i| pos[lp[i] as usize].cross(pos[lp[(i + 1) % n] as usize])).sum::<DVec3>() * 0.5
}

/// Mean distance from the vertices of loop `a` to the nearest vertex of loop `b` (mm).
fn loop_distance(a: &[u32], b: &[u32], pos: &[DVec3]) -> f64 {
    let s: f64 = a
        .iter()
        .map(|&u| b.iter().map(|&w| pos[u as usize].distance_squared(pos[w as usize])).fold(f64::INFINITY, f64::min))
        .map(f64::sqrt)
        .sum();
    s / a.len().max(1) as f64
}

/// The vertices of `void` inside one of `regions` where the region's implicit function
/// (`fields`, trilinear between its grid points) is farther than `tolerance` (mm) from zero:
/// the old surface is not where the new one is. One per cell of size `spacing` (mm), the
/// first in vertex order.
fn changed_surface(
    void: &TriMesh,
    regions: &[(Grid, [usize; 3])],
    fields: &[Vec<f64>],
    tolerance: f64,
    spacing: f64,
) -> Vec<DVec3> {
    let off_level = void.positions.iter().copied().filter(|&p| {
        regions
            .iter()
            .zip(fields)
            .any(|((sub, _), field)| sub.interpolate(field, p).is_some_and(|v| v.abs() > tolerance))
    });
    one_per_cell(off_level, spacing)
}

/// One of `points` per cell of size `spacing` (mm), the first in order.
fn one_per_cell(points: impl Iterator<Item = DVec3>, spacing: f64) -> Vec<DVec3> {
    let mut cells: FastMap<[i64; 3], ()> = fast_map(64);
    points
        .filter(|p| {
            let c = (*p / spacing).floor();
            cells.insert([c.x as i64, c.y as i64, c.z as i64], ()).is_none()
        })
        .collect()
}

impl Tracker {
    /// The radius of a local change's patch around each site (mm): [`PATCH_RADIUS`] target
    /// edges times `scale`, beyond the forcing's largest push.
    pub(super) fn patch_radius(&self, forcing: &[(DVec3, f64)], scale: f64) -> f64 {
        let push = forcing.iter().map(|f| f.1.abs()).fold(0.0, f64::max);
        scale * PATCH_RADIUS * self.params.target_edge + push
    }

    /// The void with its topology changed near `sites` only (see the module comment), the
    /// implicit function forced by `forcing` as in [`Tracker::reextract`]; not re-meshed.
    /// `scale` widens the patch (1 for [`PATCH_RADIUS`]). [`Local::TooWide`] or
    /// [`Local::Failed`] when the change cannot be made locally (it then needs the global one).
    ///
    /// The sites grow first by the old surface the new function has moved off its zero level
    /// by more than h/2 ([`changed_surface`]: eroded, dilated or thinned away beyond the
    /// patch), which would otherwise be kept. (Surface engulfed by another part of the void,
    /// where the function is small on both sides, is not found so: its loops then do not pair,
    /// and the sites grow by them, see [`Stitch::Unpaired`].) Returns the mesh with the sites
    /// it was made for.
    pub(super) fn reextract_local(
        &self,
        void: &TriMesh,
        sites: &[DVec3],
        forcing: &[(DVec3, f64)],
        scale: f64,
    ) -> Result<Local<(TriMesh, Vec<DVec3>)>> {
        if void.is_empty() || sites.is_empty() {
            return Ok(Local::Failed);
        }
        // The regions of a change at `sites` and the new implicit function on each. The
        // function depends on the region alone (not on the sites): a region sampled before is
        // taken as it was.
        type Sampled = (Vec<(Grid, [usize; 3])>, Vec<Vec<f64>>);
        let sample = |sites: &[DVec3], before: Option<Sampled>| -> Option<Sampled> {
            let regions = self.change_regions(void, sites, forcing, scale)?;
            let (old_regions, old_fields) = before.unwrap_or_default();
            let fields = regions
                .iter()
                .map(|(sub, off)| match old_regions.iter().position(|r| r.0 == *sub && r.1 == *off) {
                    Some(k) => old_fields[k].clone(),
                    None => self.implicit(sub, *off, void, forcing),
                })
                .collect();
            Some((regions, fields))
        };
        let cell = 2.0 * self.params.target_edge;
        let mut sites = sites.to_vec();
        let Some(mut sampled) = sample(&sites, None) else { return Ok(Local::TooWide) };
        let mut buf = Vec::new();
        // Old surface off the new level beyond the patch joins the sites once per sampling of
        // new regions: at first, and after each growth by loops that did not pair.
        let (mut rounds, mut look) = (0, true);
        loop {
            let mut extra = Vec::new();
            if std::mem::take(&mut look) {
                let near = NearSites::new(&sites, self.patch_radius(forcing, scale));
                extra = changed_surface(void, &sampled.0, &sampled.1, 0.5 * self.h(), cell);
                extra.retain(|&p| !near.contains(p, &mut buf));
            }
            if extra.is_empty() {
                match self.stitch(void, &sites, forcing, scale, &sampled.0, &sampled.1)? {
                    Stitch::Made(m) => return Ok(Local::Made((m, sites))),
                    Stitch::Failed => return Ok(Local::Failed),
                    Stitch::Unpaired(_) if rounds == UNPAIRED_ROUNDS => return Ok(Local::Failed),
                    Stitch::Unpaired(points) => {
                        (rounds, look) = (rounds + 1, true);
                        extra = one_per_cell(points.into_iter(), cell);
                    }
                }
            }
            // The regions grown by what joins the sites, sampled again (what they had is kept).
            sites.extend(extra);
            let Some(again) = sample(&sites, Some(sampled)) else { return Ok(Local::TooWide) };
            sampled = again;
        }
    }

    /// The sub-grids a local change at `sites` samples: one per cluster of sites, or `None`
    /// when they would not be well below the whole void's box.
    fn change_regions(
        &self,
        void: &TriMesh,
        sites: &[DVec3],
        forcing: &[(DVec3, f64)],
        scale: f64,
    ) -> Option<Vec<(Grid, [usize; 3])>> {
        let r_kept = self.patch_radius(forcing, scale) + BAND_WIDTH * self.params.target_edge;
        // One region per cluster of sites: each site's box, boxes that come near each other
        // merged into their bounding box, so that sites far apart do not sample all between.
        let margin = DVec3::splat(r_kept + REGION_MARGIN * self.h());
        let gap = DVec3::splat(6.0 * self.h()); // beyond the sub-grids' padding
        let mut boxes: Vec<crate::mesh::Aabb> =
            sites.iter().map(|&s| crate::mesh::Aabb { min: s - margin, max: s + margin }).collect();
        'merge: loop {
            for i in 0..boxes.len() {
                for j in i + 1..boxes.len() {
                    let (a, b) = (boxes[i], boxes[j]);
                    if (a.min - gap).cmple(b.max).all() && (b.min - gap).cmple(a.max).all() {
                        boxes[i] = crate::mesh::Aabb { min: a.min.min(b.min), max: a.max.max(b.max) };
                        boxes.swap_remove(j);
                        continue 'merge;
                    }
                }
            }
            break;
        }
        let mut regions = Vec::with_capacity(boxes.len());
        for b in &boxes {
            regions.push(self.grid.sub_grid(*b, REGION_PAD)?);
        }
        // Only worth it when the regions are well below the whole void's box.
        let whole = void.bbox();
        let vol = |b: crate::mesh::Aabb| b.extent().x * b.extent().y * b.extent().z;
        let region: f64 = regions.iter().map(|(sub, _)| sub.n.iter().map(|&n| n as f64 * sub.h).product::<f64>()).sum();
        (region <= 0.5 * vol(whole)).then_some(regions)
    }

    /// The void rebuilt from the kept part, the patch of the new surface over `regions`
    /// (whose implicit functions are `fields`) and the bands zipping them (the module
    /// comment); `None` when they do not make a closed, oriented 2-manifold.
    fn stitch(
        &self,
        void: &TriMesh,
        sites: &[DVec3],
        forcing: &[(DVec3, f64)],
        scale: f64,
        regions: &[(Grid, [usize; 3])],
        fields: &[Vec<f64>],
    ) -> Result<Stitch> {
        let l = self.params.target_edge;
        let r_patch = self.patch_radius(forcing, scale);
        let r_kept = r_patch + BAND_WIDTH * l;
        // The new surface over each region, closed by the region's boundary, re-meshed to L on
        // its own (cheap: the regions are small), so the patch meets the kept part at its
        // resolution.
        // It is extracted inside balls round the sites only, [`RAW_MARGIN`] beyond the patch: the
        // corners of a box, the space between sites strung out along a crossing, and what lies
        // beyond the patch's reach, are neither meshed nor re-meshed. The sites are taken one per
        // grid cell, the radius grown by the cell's diagonal, so that the balls of those left out
        // lie inside the grown balls of those taken.
        let h = self.h();
        let centres = one_per_cell(sites.iter().copied(), h);
        let ball = r_patch + RAW_MARGIN * l + h * 3f64.sqrt();
        let mut raw = TriMesh::default();
        for ((sub, _), field) in regions.iter().zip(fields) {
            let depth = inside_balls(sub, &centres, ball, 2.0 * h);
            let cut: Vec<f64> = field.iter().zip(depth).map(|(&f, d)| f.min(d)).collect();
            raw.append(&isosurface::extract(sub, &cut)?);
        }
        if raw.is_empty() {
            return Ok(Stitch::Failed);
        }
        let opts = RemeshOptions {
            iterations: self.params.extraction_remesh_iterations,
            min_component_volume: 0.0,
            remove_inverted: false,
            // Beyond the patch the surface only closes the balls (its caps meet the void at right
            // angles, which would mark most vertices thin): it is thrown away, so it is re-meshed
            // unguarded. What is kept is checked for crossings
            // after the stitch.
            guard_within: Some((sites.to_vec(), r_patch + 2.0 * l)),
            ..RemeshOptions::new(l)
        };
        let (iso, _) = remesh(&raw, &opts)?;

        // The patch: new faces within r_patch of a site, grown to simple loops.
        let within = NearSites::new(sites, r_patch).contains_each(&iso.positions);
        let mut buf = Vec::new();
        let mut in_patch: Vec<bool> = iso.triangles.iter().map(|t| t.iter().all(|&v| within[v as usize])).collect();
        let Ok(he_iso) = HalfEdgeMesh::from_trimesh(&iso) else { return Ok(Stitch::Failed) };
        if !clean_selection(&iso, &he_iso, &mut in_patch, true) {
            return Ok(Stitch::Failed);
        }
        // The kept part: old faces beyond r_kept, shrunk to simple loops.
        let near = NearSites::new(sites, r_kept).contains_each(&void.positions);
        let mut kept: Vec<bool> = void.triangles.iter().map(|t| t.iter().all(|&v| !near[v as usize])).collect();
        let Ok(he_void) = HalfEdgeMesh::from_trimesh(void) else { return Ok(Stitch::Failed) };
        if !clean_selection(void, &he_void, &mut kept, false) {
            return Ok(Stitch::Failed);
        }
        // A patch face that reaches past the kept part's boundary would overlap it.
        let reach = NearSites::new(sites, r_patch + 0.75 * l);
        if iso
            .triangles
            .iter()
            .zip(&in_patch)
            .any(|(t, &s)| s && t.iter().any(|&v| !reach.contains(iso.positions[v as usize], &mut buf)))
        {
            return Ok(Stitch::Failed);
        }

        // One vertex array: the void's, then the isosurface's.
        let base = void.positions.len() as u32;
        let mut pos = void.positions.clone();
        pos.extend_from_slice(&iso.positions);
        let Some(kept_loops) = loops(&boundary_edges(void, &he_void, &kept)) else { return Ok(Stitch::Failed) };
        let Some(patch_loops) = loops(&boundary_edges(&iso, &he_iso, &in_patch)) else { return Ok(Stitch::Failed) };
        let patch_loops: Vec<Vec<u32>> =
            patch_loops.into_iter().map(|lp| lp.into_iter().map(|v| v + base).collect()).collect();
        // Pair the loops, closest first; each must have its partner about δ away.
        let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
        // A kept loop and its patch loop turn the same way round the band (the patch's loop
        // runs backwards along it); a loop of a sheet facing the other way never pairs.
        for (i, a) in kept_loops.iter().enumerate() {
            let turn = vector_area(a, &pos);
            for (j, b) in patch_loops.iter().enumerate() {
                if turn.dot(vector_area(b, &pos)) >= 0.0 {
                    continue;
                }
                pairs.push((loop_distance(a, b, &pos).max(loop_distance(b, a, &pos)), i, j));
            }
        }
        pairs.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
        let (mut used_a, mut used_b) = (vec![false; kept_loops.len()], vec![false; patch_loops.len()]);
        let mut band = Vec::new();
        let mut paired = 0;
        for (d, i, j) in pairs {
            // (Sorted: every pair after one too far apart is too.)
            if d > 2.5 * BAND_WIDTH * l {
                break;
            }
            if used_a[i] || used_b[j] {
                continue;
            }
            used_a[i] = true;
            used_b[j] = true;
            paired += 1;
            band.extend(zip(&kept_loops[i], &patch_loops[j], &pos));
        }
        if paired != kept_loops.len() || paired != patch_loops.len() {
            // Where a thin part of the old void, or of the new, crosses the band, its loop has
            // no partner on the other side: the patch must reach past it.
            let lone = |loops: &[Vec<u32>], used: &[bool]| -> Vec<DVec3> {
                loops
                    .iter()
                    .zip(used)
                    .filter(|(_, &u)| !u)
                    .flat_map(|(lp, _)| lp.iter().map(|&v| pos[v as usize]))
                    .collect()
            };
            let mut points = lone(&kept_loops, &used_a);
            points.extend(lone(&patch_loops, &used_b));
            return Ok(Stitch::Unpaired(points));
        }
        let mut out = TriMesh { positions: pos, triangles: Vec::new() };
        out.triangles.extend(void.triangles.iter().zip(&kept).filter(|(_, &k)| k).map(|(t, _)| *t));
        out.triangles.extend(iso.triangles.iter().zip(&in_patch).filter(|(_, &k)| k).map(|(t, _)| t.map(|v| v + base)));
        out.triangles.extend(band);
        out.remove_unused_vertices();
        if out.is_empty() || check::check_topology(&out).is_err() {
            return Ok(Stitch::Failed);
        }
        Ok(Stitch::Made(out))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;

    /// An unforced local change of the void of a sphere of radius 20 (wall 2, L = 1.5) at
    /// `sites`: the stitched mesh is closed, oriented and free of intersections, and after the
    /// re-meshing and the wall it meets every invariant, with the volume kept to a tenth of a
    /// grid step times the patches' area (a disc of radius r_kept = (2 + 1.25)·1.5 mm each).
    fn check_unforced_change(tr: &Tracker, void: &TriMesh, sites: &[DVec3]) {
        let (stitched, grown) = tr.reextract_local(void, sites, &[], 1.0).unwrap().made().expect("a local change");
        // Unforced, the new function has the old surface at its zero level: no site is added.
        assert_eq!(grown, sites, "an unforced change grew its sites");
        check::check_topology(&stitched).unwrap();
        assert!(intersect::self_intersections(&stitched).is_empty());
        let mut stats = AdvanceStats::default();
        let mut out = tr.local_change(void, &[], sites, 1.0, &mut stats).unwrap().made().expect("a local change").0;
        assert!(tr.enforce_wall(&mut out, &mut stats).unwrap().is_empty());
        tr.check_invariants(&out).unwrap();
        let r = (PATCH_RADIUS + BAND_WIDTH) * 1.5;
        let area = sites.len() as f64 * std::f64::consts::PI * r * r;
        let (v0, v1) = (void.signed_volume(), out.signed_volume());
        eprintln!(
            "local change at {} site(s): {} → {} vertices, volume {v0:.2} → {v1:.2} ({:.3} mm over {area:.0} mm²)",
            sites.len(),
            void.vertex_count(),
            out.vertex_count(),
            (v1 - v0) / area
        );
        assert!((v1 - v0).abs() < 0.1 * tr.h() * area, "volume {v0} → {v1}");
    }

    fn sphere_void() -> (Tracker, TriMesh) {
        let outer = shapes::icosphere(20.0, 4);
        let tr = Tracker::new(&outer, TrackParams { min_wall: 2.0, target_edge: 1.5, ..Default::default() }).unwrap();
        let void = tr.initial_void().unwrap();
        (tr, void)
    }

    /// The old surface off the new function's zero level: a sphere void of radius 18 against
    /// the signed distance to itself (none off it) and to a sphere 1.5h larger, sampled on a
    /// sub-grid (every vertex off it, one kept per cell of 2L).
    #[test]
    fn changed_surface_finds_the_old_surface_off_the_new_level() {
        let (tr, void) = sphere_void();
        let h = tr.h();
        let (sub, off) = tr.grid.sub_grid(void.bbox(), 2).unwrap();
        let same = grid::clamped_signed_distance(&sub, &void, 3.0 * h);
        let regions = [(sub.clone(), off)];
        assert!(changed_surface(&void, &regions, &[same], 0.5 * h, 3.0).is_empty());
        let mut grown = void.clone();
        grown.positions.iter_mut().for_each(|p| *p *= 1.0 + 1.5 * h / 18.0);
        let larger = grid::clamped_signed_distance(&sub, &grown, 3.0 * h);
        let found = changed_surface(&void, &regions, &[larger], 0.5 * h, 3.0);
        let cells: std::collections::HashSet<[i64; 3]> = void
            .positions
            .iter()
            .map(|p| {
                let c = (*p / 3.0).floor();
                [c.x as i64, c.y as i64, c.z as i64]
            })
            .collect();
        assert_eq!(found.len(), cells.len());
    }

    /// Two balls of void joined by a neck thinner than the grid resolves (radius 0.3 h), the
    /// change made where the neck leaves the lower ball: the new function has no neck, so the
    /// kept part's loop round the neck, where the neck crosses the band, has no partner in the
    /// patch. The sites grow by that loop until the patch takes in the whole neck; the void
    /// then comes apart into two closed balls, and everything beyond the patch is kept.
    #[test]
    fn a_thin_neck_across_the_band_grows_the_patch_past_it() {
        let outer = shapes::icosphere(60.0, 4);
        let tr = Tracker::new(&outer, TrackParams { min_wall: 2.0, target_edge: 1.5, ..Default::default() }).unwrap();
        let h = tr.h();
        let mut void = shapes::dumbbell(14.0, 0.3 * h, 10.0, 64);
        void.positions.iter_mut().for_each(|p| p.z -= 33.0);
        let (void, _) = remesh(&void, &RemeshOptions { iterations: 6, ..RemeshOptions::new(1.5) }).unwrap();
        check::check_topology(&void).unwrap();
        let components = |m: &TriMesh| crate::mesh::topology::components(m).len();
        assert_eq!(components(&void), 1);
        // Where the neck leaves the lower ball.
        let site = void.positions.iter().copied().filter(|p| p.z < 0.0).max_by(|a, b| a.z.total_cmp(&b.z)).unwrap();
        // Over the site's own region, the kept loop round the neck has no partner.
        let regions = tr.change_regions(&void, &[site], &[], 1.0).unwrap();
        let fields: Vec<Vec<f64>> = regions.iter().map(|(sub, off)| tr.implicit(sub, *off, &void, &[])).collect();
        let first = tr.stitch(&void, &[site], &[], 1.0, &regions, &fields).unwrap();
        assert!(matches!(first, Stitch::Unpaired(_)), "the neck's loop should find no partner");
        let (stitched, grown) = tr.reextract_local(&void, &[site], &[], 1.0).unwrap().made().expect("a local change");
        check::check_topology(&stitched).unwrap();
        assert!(intersect::self_intersections(&stitched).is_empty());
        assert!(grown.len() > 1, "the sites grew");
        assert_eq!(components(&stitched), 2, "the neck is gone");
        // Beyond the grown patch and its band (and the cleaning of the kept part's boundary, a
        // ring of faces more), the old vertices are kept where they were.
        let bits = |p: &DVec3| crate::mesh::hash::position_bits(*p);
        let kept: std::collections::HashSet<[u64; 3]> = stitched.positions.iter().map(bits).collect();
        let far = NearSites::new(&grown, tr.patch_radius(&[], 1.0) + BAND_WIDTH * 1.5 + 2.0 * 1.5);
        let mut buf = Vec::new();
        let beyond: Vec<&DVec3> = void.positions.iter().filter(|&&p| !far.contains(p, &mut buf)).collect();
        assert!(beyond.len() > void.vertex_count() / 2, "{} of {} beyond", beyond.len(), void.vertex_count());
        assert!(beyond.iter().all(|p| kept.contains(&bits(p))), "an old vertex beyond the patch moved");
    }

    /// The depth in a union of balls, against a scan of every centre at every point: the
    /// largest `r − |p − c|`, and the floor wherever that is lower.
    #[test]
    fn depth_in_balls_is_the_largest_over_the_centres() {
        let grid =
            Grid::covering(crate::mesh::Aabb { min: DVec3::splat(-10.0), max: DVec3::splat(10.0) }, 0.7, 1).unwrap();
        let centres = [DVec3::new(-3.0, 1.0, 2.0), DVec3::new(4.5, -2.0, 0.3), DVec3::new(9.0, 9.0, -9.5)];
        let (r, floor) = (4.0, 1.5);
        let depth = inside_balls(&grid, &centres, r, floor);
        let (mut inside, mut floored) = (0, 0);
        for (idx, &d) in depth.iter().enumerate() {
            let p = grid.point_of(idx);
            let want = centres.iter().map(|&c| r - p.distance(c)).fold(-floor, f64::max);
            assert!((d - want).abs() < 1e-12, "at {p}: {d} against {want}");
            inside += (d > 0.0) as usize;
            floored += (d == -floor) as usize;
        }
        assert!(inside > 100 && floored > 1000, "{inside} inside, {floored} at the floor");
    }

    /// With no forcing, a local change at a point of a smooth void rebuilds the same void.
    #[test]
    fn unforced_local_change_keeps_the_void() {
        let (tr, void) = sphere_void();
        check_unforced_change(&tr, &void, &[void.positions[0]]);
    }

    /// Two sites on opposite sides of the void: one box around both would hold the whole
    /// void (and be refused as not local), so the change is made over one region per site.
    #[test]
    fn sites_far_apart_change_locally_in_two_regions() {
        let (tr, void) = sphere_void();
        let a = void.positions[0];
        let b = void
            .positions
            .iter()
            .copied()
            .max_by(|p, q| p.distance_squared(a).total_cmp(&q.distance_squared(a)))
            .unwrap();
        assert!(a.distance(b) > 30.0);
        check_unforced_change(&tr, &void, &[a, b]);
    }
}
