//! The crate's one spatial bucket grid: items (triangles, faces, points) filed by the
//! cubic cells (mm) their boxes overlap, for broad-phase proximity queries. Cells are
//! hashed, so the grid is unbounded and can take entries after it is built. (Not to be
//! confused with [`super::grid::Grid`], the sampling grid of scalar fields.)

use super::hash::{fast_map, FastMap};
use super::TriMesh;
use glam::DVec3;
use std::cell::RefCell;

/// Integer coordinates of a cell.
type Cell = (i32, i32, i32);

/// A uniform bucket grid of cubic cells of side `cell` (mm) anchored at `origin` (mm):
/// cell `(i, j, k)` covers `origin + cell·[i, i+1) × [j, j+1) × [k, k+1)`. Each cell lists
/// item ids in insertion order. Entries are only added (or all cleared): queries must
/// filter stale ones.
pub(crate) struct SpatialGrid {
    origin: DVec3,
    cell: f64,
    buckets: FastMap<Cell, Vec<u32>>,
    /// The current query's stamp and the last stamp per item (deduplication without
    /// sorting).
    seen: RefCell<(u32, Vec<u32>)>,
}

impl SpatialGrid {
    /// An empty grid with cells of side `cell` (mm, > 0) anchored at `origin` (mm).
    pub(crate) fn new(origin: DVec3, cell: f64) -> SpatialGrid {
        SpatialGrid { origin, cell, buckets: fast_map(0), seen: RefCell::new((0, Vec::new())) }
    }

    /// The triangles of `mesh` filed by their boxes grown by `grow` (mm), in triangle
    /// order. Cells are about `cell` (mm; a non-positive or non-finite `cell` means 1/64
    /// of the box), enlarged until there are at most 32 per triangle over the mesh's box.
    pub(crate) fn of_triangles(mesh: &TriMesh, cell: f64, grow: f64) -> SpatialGrid {
        let bb = mesh.bbox();
        let origin = bb.min - DVec3::splat(grow + cell);
        let ext = bb.max + DVec3::splat(grow + cell) - origin;
        let mut cell = cell;
        if !(cell > 0.0 && cell.is_finite()) {
            cell = (ext.max_element() / 64.0).max(1e-9);
        }
        // Keep the cell count bounded (a few per triangle at most).
        let budget = (32 * mesh.triangles.len()).max(64) as f64;
        while (ext.x / cell).ceil() * (ext.y / cell).ceil() * (ext.z / cell).ceil() > budget {
            cell *= 1.25;
        }
        let mut g = SpatialGrid::new(origin, cell);
        g.buckets.reserve(mesh.triangles.len());
        for t in 0..mesh.triangles.len() {
            let [a, b, c] = mesh.corners(t);
            g.insert(t as u32, a.min(b).min(c) - DVec3::splat(grow), a.max(b).max(c) + DVec3::splat(grow));
        }
        g
    }

    /// The cell holding point `p` (mm).
    fn cell_of(&self, p: DVec3) -> Cell {
        let q = (p - self.origin) / self.cell;
        (q.x.floor() as i32, q.y.floor() as i32, q.z.floor() as i32)
    }

    /// Files `item` in every cell overlapping the box `lo..hi` (mm).
    pub(crate) fn insert(&mut self, item: u32, lo: DVec3, hi: DVec3) {
        let (a, b) = (self.cell_of(lo), self.cell_of(hi));
        for k in a.2..=b.2 {
            for j in a.1..=b.1 {
                for i in a.0..=b.0 {
                    self.buckets.entry((i, j, k)).or_default().push(item);
                }
            }
        }
    }

    /// Removes every entry (keeping the cells' storage).
    pub(crate) fn clear(&mut self) {
        for v in self.buckets.values_mut() {
            v.clear();
        }
    }

    /// The items filed in the cell of point `p` (mm), in insertion order.
    pub(crate) fn at(&self, p: DVec3) -> &[u32] {
        self.buckets.get(&self.cell_of(p)).map_or(&[], Vec::as_slice)
    }

    /// The items filed in the cells overlapping the box `lo..hi` (mm), each once: cells
    /// in z, then y, then x order, items in insertion order within a cell.
    pub(crate) fn query(&self, lo: DVec3, hi: DVec3, out: &mut Vec<u32>) {
        out.clear();
        let mut seen = self.seen.borrow_mut();
        let (query, stamp) = &mut *seen;
        *query = query.wrapping_add(1);
        if *query == 0 {
            stamp.iter_mut().for_each(|s| *s = 0);
            *query = 1;
        }
        let (a, b) = (self.cell_of(lo), self.cell_of(hi));
        for k in a.2..=b.2 {
            for j in a.1..=b.1 {
                for i in a.0..=b.0 {
                    let Some(items) = self.buckets.get(&(i, j, k)) else { continue };
                    for &f in items {
                        if f as usize >= stamp.len() {
                            stamp.resize(f as usize + 1, 0);
                        }
                        if stamp[f as usize] != *query {
                            stamp[f as usize] = *query;
                            out.push(f);
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boxes_are_found_from_every_cell_they_overlap_and_listed_once() {
        let mut g = SpatialGrid::new(DVec3::ZERO, 1.0);
        g.insert(7, DVec3::new(0.5, 0.5, 0.5), DVec3::new(2.5, 0.5, 0.5));
        g.insert(3, DVec3::splat(-1.5), DVec3::splat(-1.2));
        assert_eq!(g.at(DVec3::new(1.9, 0.1, 0.9)), &[7]);
        assert_eq!(g.at(DVec3::splat(-1.3)), &[3]);
        assert!(g.at(DVec3::new(0.5, 1.5, 0.5)).is_empty());
        let mut out = Vec::new();
        g.query(DVec3::splat(-2.0), DVec3::splat(3.0), &mut out);
        assert_eq!(out, vec![3, 7]);
        g.clear();
        g.query(DVec3::splat(-2.0), DVec3::splat(3.0), &mut out);
        assert!(out.is_empty());
    }
}
