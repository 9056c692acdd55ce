//! The crate's one spatial bucket grid: items (triangles, faces, points) filed by the
//! cubic cells (mm) their boxes overlap, for broad-phase proximity queries. Built in bulk
//! it is packed over a box; built empty its cells are hashed, so it is unbounded and
//! takes entries one by one. (Not to be
//! confused with [`super::grid::Grid`], the sampling grid of scalar fields.)

use super::geom::floor;
use super::hash::{fast_map, FastMap};
use super::TriMesh;
use glam::DVec3;
use std::sync::Mutex;

/// Points within `r` of a set of sites (a [`SpatialGrid`] of cell `r` over them).
pub(crate) struct NearSites<'a> {
    sites: &'a [DVec3],
    r: f64,
    grid: SpatialGrid,
}

impl<'a> NearSites<'a> {
    pub(crate) fn new(sites: &'a [DVec3], r: f64) -> Self {
        let mut grid = SpatialGrid::new(DVec3::ZERO, r);
        for (i, &p) in sites.iter().enumerate() {
            grid.insert(i as u32, p, p);
        }
        NearSites { sites, r, grid }
    }

    /// Whether `p` lies within `r` of a site (`buf`: scratch space for the candidates).
    pub(crate) fn contains(&self, p: DVec3, buf: &mut Vec<u32>) -> bool {
        let r = DVec3::splat(self.r);
        self.grid.query(p - r, p + r, buf);
        buf.iter().any(|&i| self.sites[i as usize].distance_squared(p) < self.r * self.r)
    }

    /// [`Self::contains`] for each of `points`, in parallel.
    pub(crate) fn contains_each(&self, points: &[DVec3]) -> Vec<bool> {
        use rayon::prelude::*;
        points.par_iter().map_init(Vec::new, |buf, &p| self.contains(p, buf)).collect()
    }
}

/// Integer coordinates of a cell.
type Cell = (i32, i32, i32);

/// A uniform bucket grid of cubic cells of side `cell` (mm) anchored at `origin` (mm):
/// cell `(i, j, k)` covers `origin + cell·[i, i+1) × [j, j+1) × [k, k+1)`. Each cell lists
/// item ids in insertion order. A grid built in bulk ([`SpatialGrid::of_triangles`]) is
/// packed over the cells of its box; one built empty ([`SpatialGrid::new`]) hashes its
/// cells and takes entries one by one, which are only added (or all cleared): its
/// queries must filter stale ones.
pub(crate) struct SpatialGrid {
    origin: DVec3,
    cell: f64,
    storage: Storage,
    /// The current query's stamp and the last stamp per item (deduplication without
    /// sorting).
    seen: Mutex<(u32, Vec<u32>)>,
}

enum Storage {
    /// Cells `[0, n)` per axis, cell `i + n₀(j + n₁k)` listing `items[start[c]..start[c + 1]]`.
    Packed {
        n: [usize; 3],
        start: Vec<u32>,
        items: Vec<u32>,
    },
    Hashed(FastMap<Cell, Vec<u32>>),
}

impl SpatialGrid {
    /// An empty grid with cells of side `cell` (mm, > 0) anchored at `origin` (mm).
    pub(crate) fn new(origin: DVec3, cell: f64) -> SpatialGrid {
        SpatialGrid { origin, cell, storage: Storage::Hashed(fast_map(0)), seen: Mutex::new((0, Vec::new())) }
    }

    /// The triangles of `mesh` filed by their boxes grown by `grow` (mm), in triangle
    /// order, packed over the cells of the mesh's box (grown by `grow` and a cell). Cells
    /// are about `cell` (mm; a non-positive or non-finite `cell` means 1/64 of the box),
    /// enlarged until there are at most 32 per triangle. Takes no further entries.
    pub(crate) fn of_triangles(mesh: &TriMesh, cell: f64, grow: f64) -> SpatialGrid {
        let bb = mesh.bbox();
        Self::packed(mesh, 0..mesh.triangles.len() as u32, (bb.min, bb.max), cell, grow)
    }

    /// [`Self::of_triangles`] for the triangles `ids` of `mesh` only (filed in that order),
    /// packed over their box.
    pub(crate) fn of_triangles_among(mesh: &TriMesh, ids: &[u32], cell: f64, grow: f64) -> SpatialGrid {
        let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        for &t in ids {
            for p in mesh.corners(t as usize) {
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
        if ids.is_empty() {
            (lo, hi) = (DVec3::ZERO, DVec3::ZERO);
        }
        Self::packed(mesh, ids.iter().copied(), (lo, hi), cell, grow)
    }

    /// The triangles `ids` filed by their boxes grown by `grow`, packed over the box
    /// `bounds` (holding them) grown by `grow` and a cell.
    fn packed(
        mesh: &TriMesh,
        ids: impl Iterator<Item = u32> + Clone,
        bounds: (DVec3, DVec3),
        cell: f64,
        grow: f64,
    ) -> SpatialGrid {
        let count = ids.clone().count();
        let origin = bounds.0 - DVec3::splat(grow + cell);
        let ext = bounds.1 + DVec3::splat(grow + cell) - origin;
        let mut cell = cell;
        if !(cell > 0.0 && cell.is_finite()) {
            cell = (ext.max_element() / 64.0).max(1e-9);
        }
        // Keep the cell count bounded (a few per triangle at most).
        let budget = (32 * count).max(64) as f64;
        while (ext.x / cell).ceil() * (ext.y / cell).ceil() * (ext.z / cell).ceil() > budget {
            cell *= 1.25;
        }
        let n = [
            (ext.x / cell).ceil() as usize + 1,
            (ext.y / cell).ceil() as usize + 1,
            (ext.z / cell).ceil() as usize + 1,
        ];
        let mut g = SpatialGrid {
            origin,
            cell,
            storage: Storage::Packed { n, start: Vec::new(), items: Vec::new() },
            seen: Mutex::new((0, Vec::new())),
        };
        // Each triangle's cells on its own, in parallel (gathered in order).
        use rayon::prelude::*;
        let list: Vec<u32> = ids.clone().collect();
        let ranges: Vec<[usize; 6]> = list
            .par_iter()
            .map(|&t| {
                let [a, b, c] = mesh.corners(t as usize);
                g.packed_range(n, a.min(b).min(c) - DVec3::splat(grow), a.max(b).max(c) + DVec3::splat(grow))
            })
            .collect();
        let mut start = vec![0u32; n[0] * n[1] * n[2] + 1];
        for r in &ranges {
            for_cells(n, r, |c| start[c + 1] += 1);
        }
        for i in 0..start.len() - 1 {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut items = vec![0; *start.last().unwrap_or(&0) as usize];
        for (&t, r) in list.iter().zip(&ranges) {
            for_cells(n, r, |c| {
                items[fill[c] as usize] = t;
                fill[c] += 1;
            });
        }
        g.storage = Storage::Packed { n, start, items };
        g
    }

    /// The cell holding point `p` (mm).
    fn cell_of(&self, p: DVec3) -> Cell {
        let q = (p - self.origin) / self.cell;
        (floor(q.x) as i32, floor(q.y) as i32, floor(q.z) as i32)
    }

    /// The packed cells `[i0, i1, j0, j1, k0, k1]` (inclusive) overlapping the box
    /// `lo..hi` (mm), clamped to the grid.
    fn packed_range(&self, n: [usize; 3], lo: DVec3, hi: DVec3) -> [usize; 6] {
        let f = |x: f64, a: usize| (((x - self.origin[a]) / self.cell).max(0.0) as usize).min(n[a] - 1);
        [f(lo.x, 0), f(hi.x, 0), f(lo.y, 1), f(hi.y, 1), f(lo.z, 2), f(hi.z, 2)]
    }

    /// Files `item` in every cell overlapping the box `lo..hi` (mm). Only for a grid
    /// built with [`SpatialGrid::new`].
    pub(crate) fn insert(&mut self, item: u32, lo: DVec3, hi: DVec3) {
        let (a, b) = (self.cell_of(lo), self.cell_of(hi));
        let Storage::Hashed(buckets) = &mut self.storage else {
            panic!("a packed spatial grid takes no entries");
        };
        for k in a.2..=b.2 {
            for j in a.1..=b.1 {
                for i in a.0..=b.0 {
                    buckets.entry((i, j, k)).or_default().push(item);
                }
            }
        }
    }

    /// Removes every entry (keeping the cells' storage).
    pub(crate) fn clear(&mut self) {
        match &mut self.storage {
            Storage::Packed { start, items, .. } => {
                start.iter_mut().for_each(|s| *s = 0);
                items.clear();
            }
            Storage::Hashed(buckets) => buckets.values_mut().for_each(Vec::clear),
        }
    }

    /// The items filed in the cell of point `p` (mm), in insertion order.
    pub(crate) fn at(&self, p: DVec3) -> &[u32] {
        match &self.storage {
            Storage::Packed { n, start, items } => {
                let r = self.packed_range(*n, p, p);
                let c = r[0] + n[0] * (r[2] + n[1] * r[4]);
                &items[start[c] as usize..start[c + 1] as usize]
            }
            Storage::Hashed(buckets) => buckets.get(&self.cell_of(p)).map_or(&[], Vec::as_slice),
        }
    }

    /// The items filed in the cells overlapping the box `lo..hi` (mm), each once: cells
    /// in z, then y, then x order, items in insertion order within a cell.
    pub(crate) fn query(&self, lo: DVec3, hi: DVec3, out: &mut Vec<u32>) {
        out.clear();
        let mut seen = self.seen.lock().unwrap_or_else(|e| e.into_inner());
        let (query, stamp) = &mut *seen;
        *query = query.wrapping_add(1);
        if *query == 0 {
            stamp.iter_mut().for_each(|s| *s = 0);
            *query = 1;
        }
        let mut take = |items: &[u32]| {
            for &f in items {
                if f as usize >= stamp.len() {
                    stamp.resize(f as usize + 1, 0);
                }
                if stamp[f as usize] != *query {
                    stamp[f as usize] = *query;
                    out.push(f);
                }
            }
        };
        match &self.storage {
            Storage::Packed { n, start, items } => {
                let r = self.packed_range(*n, lo, hi);
                for_cells(*n, &r, |c| take(&items[start[c] as usize..start[c + 1] as usize]));
            }
            Storage::Hashed(buckets) => {
                let (a, b) = (self.cell_of(lo), self.cell_of(hi));
                for k in a.2..=b.2 {
                    for j in a.1..=b.1 {
                        for i in a.0..=b.0 {
                            if let Some(items) = buckets.get(&(i, j, k)) {
                                take(items);
                            }
                        }
                    }
                }
            }
        }
    }
}

/// A set of cubic cells over a box, one flag each: boxes marked, then boxes asked whether
/// they may touch a marked one. A cheap broad phase where only a small part of a mesh is of
/// interest: asking costs a flag or a few, without filing anything. A marked box also marks
/// the cells one below it on each axis, so that a box spanning at most two cells per axis
/// (a triangle smaller than a cell) is answered from its lowest cell alone; answers may
/// therefore be true for a box up to a cell short of a marked one (never false for one that
/// touches it).
#[derive(Clone)]
pub(crate) struct CellMask {
    origin: DVec3,
    inverse: f64,
    n: [usize; 3],
    flags: Vec<bool>,
}

impl CellMask {
    /// An empty mask over the box `lo..hi` (mm) with cells of about `cell` (mm), enlarged
    /// until there are at most `budget` of them. Boxes beyond the box are clamped to it.
    pub(crate) fn new(lo: DVec3, hi: DVec3, cell: f64, budget: usize) -> CellMask {
        let ext = (hi - lo).max(DVec3::splat(1e-9));
        let mut cell = if cell > 0.0 && cell.is_finite() { cell } else { ext.max_element() / 64.0 };
        while (ext.x / cell).ceil() * (ext.y / cell).ceil() * (ext.z / cell).ceil() > budget.max(1) as f64 {
            cell *= 1.25;
        }
        let n = [
            (ext.x / cell).ceil() as usize + 1,
            (ext.y / cell).ceil() as usize + 1,
            (ext.z / cell).ceil() as usize + 1,
        ];
        CellMask { origin: lo, inverse: 1.0 / cell, n, flags: vec![false; n[0] * n[1] * n[2]] }
    }

    /// The cell of `p` (mm), clamped to the mask. A box's cells run from its low corner's
    /// to its high corner's, so a mesh's boxes can be asked from the cells of its vertices.
    #[inline]
    pub(crate) fn cell(&self, p: DVec3) -> [u32; 3] {
        let q = ((p - self.origin) * self.inverse).max(DVec3::ZERO);
        let c = |x: f64, n: usize| (x as usize).min(n - 1) as u32;
        [c(q.x, self.n[0]), c(q.y, self.n[1]), c(q.z, self.n[2])]
    }

    /// Marks every cell the box `lo..hi` (mm) overlaps, and those one below on each axis.
    pub(crate) fn mark(&mut self, lo: DVec3, hi: DVec3) {
        let (a, b) = (self.cell(lo), self.cell(hi));
        let r = [
            (a[0] as usize).saturating_sub(1),
            b[0] as usize,
            (a[1] as usize).saturating_sub(1),
            b[1] as usize,
            (a[2] as usize).saturating_sub(1),
            b[2] as usize,
        ];
        let flags = &mut self.flags;
        for_cells(self.n, &r, |c| flags[c] = true);
    }

    /// Whether the box between the cells `lo` and `hi` (inclusive, from [`Self::cell`])
    /// may touch a marked box (see the type).
    #[inline]
    pub(crate) fn touches(&self, lo: [u32; 3], hi: [u32; 3]) -> bool {
        let [nx, ny, _] = self.n;
        let at = |i: u32, j: u32, k: u32| self.flags[i as usize + nx * (j as usize + ny * k as usize)];
        if hi[0] <= lo[0] + 1 && hi[1] <= lo[1] + 1 && hi[2] <= lo[2] + 1 {
            return at(lo[0], lo[1], lo[2]);
        }
        (lo[2]..=hi[2]).any(|k| (lo[1]..=hi[1]).any(|j| (lo[0]..=hi[0]).any(|i| at(i, j, k))))
    }
}

/// Calls `f` on the packed cells of the range `r` (as [`SpatialGrid::packed_range`]), in
/// z, then y, then x order.
fn for_cells(n: [usize; 3], r: &[usize; 6], mut f: impl FnMut(usize)) {
    for k in r[4]..=r[5] {
        for j in r[2]..=r[3] {
            for i in r[0]..=r[1] {
                f(i + n[0] * (j + n[1] * k));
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

    #[test]
    fn packed_and_hashed_grids_agree() {
        let mesh = crate::mesh::shapes::icosphere(3.0, 2);
        let packed = SpatialGrid::of_triangles(&mesh, 0.7, 0.2);
        let mut hashed = SpatialGrid::new(packed.origin, packed.cell);
        for t in 0..mesh.triangles.len() {
            let [a, b, c] = mesh.corners(t);
            hashed.insert(t as u32, a.min(b).min(c) - DVec3::splat(0.2), a.max(b).max(c) + DVec3::splat(0.2));
        }
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for &p in &mesh.positions {
            assert_eq!(packed.at(p), hashed.at(p));
            packed.query(p - DVec3::splat(0.9), p, &mut x);
            hashed.query(p - DVec3::splat(0.9), p, &mut y);
            assert_eq!(x, y);
        }
    }
}
