//! What the range sensor has seen: a deterministic occupancy grid over the flight area, filled
//! from the horizontal lidar ranges and the drone's own state, and the planning obstacles it
//! implies (docs/sensed.md, the "sensed" knowledge of the baseline).
//!
//! - Grid: square cells of `cell_m` over the bounds' footprint, with the origin shifted by half
//!   a cell (faces on whole metres fall mid-cell), stored sparse: in tiles of
//!   [`TILE`] x [`TILE`] cells, a tile made when a hit or a seen-free cell first falls in it.
//!   Memory is one `u32` per tile of the area (the tile table), then one `u32` and one bit per
//!   cell of the tiles seen, plus one box per occupied cell: it follows what the lidar has
//!   seen, not the area, so a district keeps the cells asked for (at most [`MAX_TILES`]
//!   tiles over the area, [`MAX_CELLS`] cells; a larger area gets larger cells). An unmade
//!   tile reads as unseen: not occupied, not free.
//! - A ray `k` of `n` points at `yaw + 2 pi k / n` in the horizontal plane; a reading below 1
//!   (the range over `range_m`) is a hit at `pos + reading * range_m * dir`, which marks the
//!   cell holding it occupied. Each occupied cell also keeps the bounding box of its hit points,
//!   so the obstacles lie on the seen faces rather than on the cell edges. A reading of 1 (no
//!   hit) marks nothing: unseen space is free, and nothing is ever cleared.
//! - Obstacles: occupied cells merged into rectangles (runs along x, then runs with the same
//!   span stacked along y), each the union of its cells' hit boxes, at least `MIN_THICKNESS_M`
//!   thick. [`SeenMap::scenario`] turns them into a synthetic [`Scenario`] (buildings taller than
//!   the flight volume) so the planners and the trajectory builder work unchanged.
//! - Seen free: each scan marks free the cells whose centre lies in one triangle per pair of
//!   neighbouring rays, from the drone's position out to both hits when both rays hit, else
//!   out to the shorter ray's length (a ray that hit nothing proves only its own line free),
//!   pulled in toward the position by [`FREE_SHRINK_CELLS`] cells, less the disk on the
//!   triangle's far side: a building's corner between the two rays can reach into the triangle
//!   through that side unseen, but a right angle (or wider) no deeper than that circle. The cell
//!   the drone is in is free too (it is there). A cell is seen free once some scan has covered
//!   it; nothing is cleared. This is what the sensed
//!   pilot's speed governor may brake into (docs/sensed.md). A corner sharper than a right
//!   angle can reach deeper; the lidar's later scans, closer, narrow the gap. A scan is marked
//!   only after the drone has moved [`FREE_MOVE_M`] or turned since the last one it marked (the
//!   same scan from the same place marks the same cells), and needs at least 3 rays.

use super::geometry::Rect;
use super::scenario::{Bounds, Building, DRONE_RADIUS_M, Scenario};
use crate::error::{Error, Result};

/// Side of a storage tile, cells.
pub const TILE: usize = 64;
const TILE_CELLS: usize = TILE * TILE;
/// Largest number of tiles over the area (the tile table's entries); a larger area gets
/// coarser cells.
pub const MAX_TILES: usize = 1 << 22;
/// Largest number of grid cells over the area: [`MAX_TILES`] full tiles.
pub const MAX_CELLS: usize = MAX_TILES * TILE_CELLS;
/// Smallest side of an obstacle rectangle, m (a face seen edge-on is a line of hits).
pub const MIN_THICKNESS_M: f64 = 0.02;
const EMPTY: u32 = u32::MAX;
/// How far each scan polygon is pulled in toward the drone before marking cells free, in cells
/// (a cell whose centre is inside the pulled-in polygon lies inside the scan's own polygon up
/// to its corners).
pub const FREE_SHRINK_CELLS: f64 = 0.75;
/// A new scan is marked free only after the drone moved this far (or turned by
/// [`FREE_TURN_RAD`]) since the last marked scan, m.
pub const FREE_MOVE_M: f64 = 0.2;
/// See [`FREE_MOVE_M`], rad.
pub const FREE_TURN_RAD: f64 = 0.02;

/// The hit box of one occupied cell.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SeenCell {
    pub ix: usize,
    pub iy: usize,
    /// Bounding box of the hit points in the cell, m.
    pub hits: Rect,
}

/// The occupancy grid of what the lidar has seen.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct SeenMap {
    bounds: Bounds,
    origin: [f64; 2],
    cell_m: f64,
    nx: usize,
    ny: usize,
    /// Tiles along x and y.
    tx: usize,
    ty: usize,
    /// Per tile (row-major), its index into `occ` / `free` in tile units, [`EMPTY`] if unmade.
    tile_of: Vec<u32>,
    /// The made tiles' cells (row-major within a tile): the index into `cells` of an
    /// occupied cell, else [`EMPTY`].
    occ: Vec<u32>,
    cells: Vec<SeenCell>,
    range_m: f64,
    dirs: Vec<(f64, f64)>,
    /// Cells new or whose hit box grew in the last `observe`, indices into `cells`.
    changed: Vec<u32>,
    hits: u64,
    /// Seen-free cells of the made tiles, one bit each ([`TILE_CELLS`] / 64 words per tile,
    /// in `occ`'s order).
    free: Vec<u64>,
    free_count: usize,
    /// Position and yaw of the last scan marked free.
    last_free: Option<([f64; 2], f64)>,
    /// Scratch: per ray of one scan, its direction, pulled-in length and 1 if it hit.
    #[serde(skip)]
    ends: Vec<[f64; 4]>,
}

impl SeenMap {
    /// An empty map over `bounds` for a lidar of `rays` horizontal rays of `range_m`, cells of
    /// `cell_m` (grown if the area would need more than [`MAX_CELLS`]).
    pub fn new(bounds: Bounds, rays: usize, range_m: f64, cell_m: f64) -> Result<Self> {
        if !(cell_m.is_finite() && cell_m > 0.0 && cell_m <= 100.0) {
            return Err(Error::Config(format!(
                "cell size must be in (0, 100] m, got {cell_m}"
            )));
        }
        if !(range_m.is_finite() && range_m > 0.0) {
            return Err(Error::Config(format!(
                "lidar range must be a finite number > 0 m, got {range_m}"
            )));
        }
        if rays > 4096 {
            return Err(Error::Config(format!(
                "at most 4096 lidar rays, got {rays}"
            )));
        }
        for i in 0..3 {
            if !(bounds.min[i].is_finite()
                && bounds.max[i].is_finite()
                && bounds.max[i] > bounds.min[i])
            {
                return Err(Error::Config(format!(
                    "bounds must be finite with max > min, got {bounds:?}"
                )));
            }
        }
        let (w, h) = (bounds.max[0] - bounds.min[0], bounds.max[1] - bounds.min[1]);
        let mut cell = cell_m;
        let tiles = |cell: f64| {
            (((w / cell).ceil() + 1.0) / TILE as f64).ceil()
                * (((h / cell).ceil() + 1.0) / TILE as f64).ceil()
        };
        while tiles(cell) > MAX_TILES as f64 {
            cell *= 2.0;
        }
        let nx = (w / cell).ceil() as usize + 1;
        let ny = (h / cell).ceil() as usize + 1;
        let (tx, ty) = (nx.div_ceil(TILE), ny.div_ceil(TILE));
        let dirs = (0..rays)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / rays as f64;
                (a.cos(), a.sin())
            })
            .collect();
        Ok(SeenMap {
            bounds,
            origin: [bounds.min[0] - cell / 2.0, bounds.min[1] - cell / 2.0],
            cell_m: cell,
            nx,
            ny,
            tx,
            ty,
            tile_of: vec![EMPTY; tx * ty],
            occ: Vec::new(),
            cells: Vec::new(),
            range_m,
            dirs,
            changed: Vec::new(),
            hits: 0,
            free: Vec::new(),
            free_count: 0,
            last_free: None,
            ends: Vec::with_capacity(rays),
        })
    }

    /// The made tile holding cell (ix, iy) (inside the grid), and the cell's index in it.
    #[inline(always)]
    fn tile(&self, ix: usize, iy: usize) -> Option<(usize, usize)> {
        let t = self.tile_of[(iy / TILE) * self.tx + ix / TILE];
        (t != EMPTY).then(|| (t as usize, (iy % TILE) * TILE + ix % TILE))
    }

    /// The tile holding cell (ix, iy) (inside the grid), made if need be; the cell's index in
    /// it.
    #[inline(always)]
    fn tile_mut(&mut self, ix: usize, iy: usize) -> (usize, usize) {
        let slot = (iy / TILE) * self.tx + ix / TILE;
        let mut t = self.tile_of[slot];
        if t == EMPTY {
            t = (self.occ.len() / TILE_CELLS) as u32;
            self.tile_of[slot] = t;
            self.occ.resize(self.occ.len() + TILE_CELLS, EMPTY);
            self.free.resize(self.free.len() + TILE_CELLS / 64, 0);
        }
        (t as usize, (iy % TILE) * TILE + ix % TILE)
    }

    /// The index into `cells` of occupied cell (ix, iy) (inside the grid), else [`EMPTY`].
    #[inline(always)]
    fn occ_at(&self, ix: usize, iy: usize) -> u32 {
        match self.tile(ix, iy) {
            Some((t, c)) => self.occ[t * TILE_CELLS + c],
            None => EMPTY,
        }
    }

    /// Marks cell (ix, iy) (inside the grid) seen free; whether it was not yet.
    #[inline(always)]
    fn set_free(&mut self, ix: usize, iy: usize) -> bool {
        let (t, c) = self.tile_mut(ix, iy);
        let (w, bit) = (t * (TILE_CELLS / 64) + c / 64, 1u64 << (c % 64));
        let new = self.free[w] & bit == 0;
        self.free[w] |= bit;
        new
    }

    /// Tiles made so far.
    pub fn tiles_made(&self) -> usize {
        self.occ.len() / TILE_CELLS
    }

    /// Whether the cell holding `p` has been seen free (false outside the grid).
    #[inline]
    pub fn is_free(&self, p: [f64; 2]) -> bool {
        match self.cell_of(p) {
            Some((ix, iy)) => self.free_cell(ix, iy),
            None => false,
        }
    }

    /// Marks the cell holding `p` occupied with the whole cell as its box, as if a hit had
    /// filled it (for space the pilot gave up waiting to see: it plans around it); false if
    /// outside the grid or already occupied.
    pub fn block(&mut self, p: [f64; 2]) -> bool {
        let Some((ix, iy)) = self.cell_of(p) else {
            return false;
        };
        if self.occ_at(ix, iy) != EMPTY {
            return false;
        }
        let x0 = self.origin[0] + ix as f64 * self.cell_m;
        let y0 = self.origin[1] + iy as f64 * self.cell_m;
        let (t, c) = self.tile_mut(ix, iy);
        self.occ[t * TILE_CELLS + c] = self.cells.len() as u32;
        self.changed.clear();
        self.changed.push(self.cells.len() as u32);
        self.cells.push(SeenCell {
            ix,
            iy,
            hits: Rect {
                x0,
                y0,
                x1: x0 + self.cell_m,
                y1: y0 + self.cell_m,
            },
        });
        true
    }

    /// Whether cell (ix, iy) has been seen free.
    #[inline]
    pub fn free_cell(&self, ix: usize, iy: usize) -> bool {
        if ix >= self.nx || iy >= self.ny {
            return false;
        }
        self.tile(ix, iy)
            .is_some_and(|(t, c)| self.free[t * (TILE_CELLS / 64) + c / 64] >> (c % 64) & 1 == 1)
    }

    /// Number of cells seen free so far.
    pub fn free_count(&self) -> usize {
        self.free_count
    }

    /// Marks free the cells of one scan's polygon, pulled in by [`FREE_SHRINK_CELLS`] cells
    /// (see the module's notes); returns the number of cells newly marked. Skipped (0) when the
    /// drone has not moved [`FREE_MOVE_M`] or turned [`FREE_TURN_RAD`] since the last marked
    /// scan, or with fewer than 3 rays.
    pub fn mark_free(&mut self, pos: [f64; 3], yaw: f64, ranges: &[f32]) -> usize {
        let n = ranges.len().min(self.dirs.len());
        if n < 3 || !(pos.iter().all(|v| v.is_finite()) && yaw.is_finite()) {
            return 0;
        }
        let p = [pos[0], pos[1]];
        if let Some((q, y)) = self.last_free {
            let turned = (yaw - y).sin().abs() > FREE_TURN_RAD.sin() || (yaw - y).cos() < 0.0;
            if (p[0] - q[0]).hypot(p[1] - q[1]) < FREE_MOVE_M && !turned {
                return 0;
            }
        }
        self.last_free = Some((p, yaw));
        let shrink = FREE_SHRINK_CELLS * self.cell_m;
        let (sy, cy) = yaw.sin_cos();
        let mut ends = std::mem::take(&mut self.ends);
        ends.clear();
        for (&(c, s), &v) in self.dirs.iter().zip(&ranges[..n]) {
            let v = if v.is_finite() {
                (v as f64).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let d = (v * self.range_m - shrink).max(0.0);
            // the ray's direction, its pulled-in length, and whether it hit something
            ends.push([
                cy * c - sy * s,
                sy * c + cy * s,
                d,
                if v < 1.0 { 1.0 } else { 0.0 },
            ]);
        }
        let mut added = 0;
        // the drone's own cell: it is there, without contact
        if let Some((ix, iy)) = self.cell_of(p)
            && self.set_free(ix, iy)
        {
            self.free_count += 1;
            added += 1;
        }
        for k in 0..n {
            let (u, w) = (ends[k], ends[(k + 1) % n]);
            // Both rays hit: the triangle reaches the two hits. Otherwise only as far as the
            // shorter ray (a corner beside a ray that hit nothing could reach anywhere past it).
            let (du, dw) = if u[3] == 1.0 && w[3] == 1.0 {
                (u[2], w[2])
            } else {
                (u[2].min(w[2]), u[2].min(w[2]))
            };
            let a = [p[0] + du * u[0], p[1] + du * u[1]];
            let b = [p[0] + dw * w[0], p[1] + dw * w[1]];
            // A building's corner between the two rays can still reach into the triangle through
            // its far side, but a right angle no deeper than the circle on that side (it sees
            // the side at a right angle or more), so that disk is left out.
            let m = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
            let r = (a[0] - b[0]).hypot(a[1] - b[1]) / 2.0;
            added += self.fill_triangle(p, a, b, Some((m, r * r)));
        }
        self.ends = ends;
        added
    }

    /// Marks free every cell whose centre lies in the closed triangle `a b c` and outside the
    /// disk `(centre, radius^2)` if any; returns the number newly marked.
    fn fill_triangle(
        &mut self,
        a: [f64; 2],
        b: [f64; 2],
        c: [f64; 2],
        out: Option<([f64; 2], f64)>,
    ) -> usize {
        let cell = self.cell_m;
        let (ox, oy) = (self.origin[0], self.origin[1]);
        let ylo = a[1].min(b[1]).min(c[1]);
        let yhi = a[1].max(b[1]).max(c[1]);
        // rows whose centre y = oy + (iy + 0.5) cell lies in [ylo, yhi]
        let iy0 = ((ylo - oy) / cell - 0.5).ceil().max(0.0);
        let iy1 = ((yhi - oy) / cell - 0.5).floor().min(self.ny as f64 - 1.0);
        if !(iy0 <= iy1) {
            return 0;
        }
        let mut added = 0;
        for iy in iy0 as usize..=iy1 as usize {
            let y = oy + (iy as f64 + 0.5) * cell;
            let (mut xl, mut xr) = (f64::INFINITY, f64::NEG_INFINITY);
            for (u, v) in [(a, b), (b, c), (c, a)] {
                let (y0, y1) = (u[1].min(v[1]), u[1].max(v[1]));
                if y < y0 || y > y1 {
                    continue;
                }
                if v[1] == u[1] {
                    xl = xl.min(u[0].min(v[0]));
                    xr = xr.max(u[0].max(v[0]));
                } else {
                    let x = u[0] + (y - u[1]) * (v[0] - u[0]) / (v[1] - u[1]);
                    xl = xl.min(x);
                    xr = xr.max(x);
                }
            }
            if !(xl <= xr) {
                continue;
            }
            let ix0 = ((xl - ox) / cell - 0.5).ceil().max(0.0);
            let ix1 = ((xr - ox) / cell - 0.5).floor().min(self.nx as f64 - 1.0);
            if !(ix0 <= ix1) {
                continue;
            }
            for ix in ix0 as usize..=ix1 as usize {
                if let Some((m, r2)) = out {
                    let x = ox + (ix as f64 + 0.5) * cell;
                    if (x - m[0]).powi(2) + (y - m[1]).powi(2) < r2 {
                        continue;
                    }
                }
                if self.set_free(ix, iy) {
                    added += 1;
                }
            }
        }
        self.free_count += added;
        added
    }

    /// Cell side, m.
    pub fn cell_m(&self) -> f64 {
        self.cell_m
    }

    /// Grid size (cells along x, along y).
    pub fn shape(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    pub fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    /// Lower-left corner of cell (0, 0), m.
    pub fn origin(&self) -> [f64; 2] {
        self.origin
    }

    /// Hit points recorded so far.
    pub fn hits(&self) -> u64 {
        self.hits
    }

    /// The cell holding `p`, if inside the grid.
    pub fn cell_of(&self, p: [f64; 2]) -> Option<(usize, usize)> {
        let fx = ((p[0] - self.origin[0]) / self.cell_m).floor();
        let fy = ((p[1] - self.origin[1]) / self.cell_m).floor();
        if fx < 0.0
            || fy < 0.0
            || fx >= self.nx as f64
            || fy >= self.ny as f64
            || !fx.is_finite()
            || !fy.is_finite()
        {
            return None;
        }
        Some((fx as usize, fy as usize))
    }

    /// Whether cell (ix, iy) is occupied.
    pub fn occupied(&self, ix: usize, iy: usize) -> bool {
        ix < self.nx && iy < self.ny && self.occ_at(ix, iy) != EMPTY
    }

    /// Whether `p` lies in an occupied cell; a point outside the grid counts as occupied (the
    /// bounds are walls).
    pub fn occupied_at(&self, p: [f64; 2]) -> bool {
        match self.cell_of(p) {
            Some((ix, iy)) => self.occ_at(ix, iy) != EMPTY,
            None => true,
        }
    }

    /// Whether the map's parts agree with each other (grid size, cell indices, directions): what
    /// a map read back from bytes must satisfy before it is used.
    pub fn consistent(&self) -> bool {
        let made = self.occ.len() / TILE_CELLS;
        self.tx == self.nx.div_ceil(TILE)
            && self.ty == self.ny.div_ceil(TILE)
            && self.tile_of.len() == self.tx * self.ty
            && self.occ.len().is_multiple_of(TILE_CELLS)
            && self.free.len() == made * (TILE_CELLS / 64)
            && self
                .tile_of
                .iter()
                .all(|&t| t == EMPTY || (t as usize) < made)
            && self.tile_of.iter().filter(|&&t| t != EMPTY).count() == made
            && self.cell_m.is_finite()
            && self.cell_m > 0.0
            && self.range_m.is_finite()
            && self.range_m > 0.0
            && self
                .occ
                .iter()
                .all(|&g| g == EMPTY || (g as usize) < self.cells.len())
            && self.cells.iter().enumerate().all(|(i, c)| {
                c.ix < self.nx && c.iy < self.ny && self.occ_at(c.ix, c.iy) == i as u32
            })
            && self
                .changed
                .iter()
                .all(|&c| (c as usize) < self.cells.len())
            && self.free_count <= made * TILE_CELLS
    }

    /// Bytes held on the heap (tile table, tiles, cells, directions).
    pub fn memory_bytes(&self) -> usize {
        self.tile_of.capacity() * 4
            + self.occ.capacity() * 4
            + self.cells.capacity() * std::mem::size_of::<SeenCell>()
            + self.dirs.capacity() * 16
            + self.changed.capacity() * 4
            + self.free.capacity() * 8
            + self.ends.capacity() * 32
    }

    /// The occupied cells, in the order they were first seen.
    pub fn cells(&self) -> &[SeenCell] {
        &self.cells
    }

    /// Cells new, or whose hit box grew, in the last [`SeenMap::observe`].
    pub fn changed(&self) -> impl Iterator<Item = &SeenCell> + '_ {
        self.changed.iter().map(|&i| &self.cells[i as usize])
    }

    /// The hit points of one scan: ray `k` at `yaw + 2 pi k / n` from `pos`, `ranges` over the
    /// range (1 = no hit). Ranges that are not finite are ignored.
    pub fn hit_points<'a>(
        &'a self,
        pos: [f64; 3],
        yaw: f64,
        ranges: &'a [f32],
    ) -> impl Iterator<Item = [f64; 2]> + 'a {
        let (sy, cy) = yaw.sin_cos();
        let r = self.range_m;
        self.dirs
            .iter()
            .zip(ranges)
            .filter_map(move |(&(c, s), &v)| {
                if !(v.is_finite() && (0.0..1.0).contains(&v)) {
                    return None;
                }
                let d = v as f64 * r;
                Some([
                    pos[0] + d * (cy * c - sy * s),
                    pos[1] + d * (sy * c + cy * s),
                ])
            })
    }

    /// Adds one scan from `pos` with heading `yaw` (its hits, and its polygon to the seen-free
    /// cells, [`SeenMap::mark_free`]); returns the number of cells that are new or whose hit
    /// box grew (listed by [`SeenMap::changed`]).
    pub fn observe(&mut self, pos: [f64; 3], yaw: f64, ranges: &[f32]) -> usize {
        let n = self.observe_hits(pos, yaw, ranges);
        self.mark_free(pos, yaw, ranges);
        n
    }

    /// The hits of one scan only (what [`SeenMap::observe`] adds but the seen-free cells);
    /// returns as `observe` does.
    pub fn observe_hits(&mut self, pos: [f64; 3], yaw: f64, ranges: &[f32]) -> usize {
        self.changed.clear();
        if !(pos.iter().all(|v| v.is_finite()) && yaw.is_finite()) {
            return 0;
        }
        let n = ranges.len().min(self.dirs.len());
        let (sy, cy) = yaw.sin_cos();
        // the points of `hit_points`, computed in place (no allocation per scan)
        for k in 0..n {
            let v = ranges[k];
            if !(v.is_finite() && (0.0..1.0).contains(&v)) {
                continue;
            }
            let (c, s) = self.dirs[k];
            let d = v as f64 * self.range_m;
            let p = [
                pos[0] + d * (cy * c - sy * s),
                pos[1] + d * (sy * c + cy * s),
            ];
            self.hits += 1;
            let Some((ix, iy)) = self.cell_of(p) else {
                continue;
            };
            let (t, c) = self.tile_mut(ix, iy);
            let idx = self.occ[t * TILE_CELLS + c];
            if idx == EMPTY {
                self.occ[t * TILE_CELLS + c] = self.cells.len() as u32;
                self.changed.push(self.cells.len() as u32);
                self.cells.push(SeenCell {
                    ix,
                    iy,
                    hits: Rect {
                        x0: p[0],
                        y0: p[1],
                        x1: p[0],
                        y1: p[1],
                    },
                });
            } else {
                let h = &mut self.cells[idx as usize].hits;
                if p[0] < h.x0 || p[0] > h.x1 || p[1] < h.y0 || p[1] > h.y1 {
                    h.x0 = h.x0.min(p[0]);
                    h.y0 = h.y0.min(p[1]);
                    h.x1 = h.x1.max(p[0]);
                    h.y1 = h.y1.max(p[1]);
                    if !self.changed.contains(&idx) {
                        self.changed.push(idx);
                    }
                }
            }
        }
        self.changed.len()
    }

    /// The seen obstacles: occupied cells merged into rectangles (runs along x, then equal runs
    /// stacked along y), each the union of its cells' hit boxes, at least
    /// [`MIN_THICKNESS_M`] thick. Deterministic.
    pub fn rects(&self) -> Vec<Rect> {
        // (ix0, ix1, box) of the runs open from the previous row.
        let mut open: Vec<(usize, usize, Rect)> = Vec::new();
        let mut out = Vec::new();
        let mut row: Vec<(usize, usize, Rect)> = Vec::new();
        let mut made: Vec<usize> = Vec::new();
        for iy in 0..self.ny {
            row.clear();
            if iy % TILE == 0 {
                // the made tiles of this row of tiles, left to right
                made.clear();
                let r = (iy / TILE) * self.tx;
                made.extend((0..self.tx).filter(|&t| self.tile_of[r + t] != EMPTY));
            }
            if made.is_empty() && open.is_empty() {
                continue;
            }
            // the occupied cells of the row, left to right, merged into runs: an unmade tile
            // holds none
            let mut run: Option<(usize, usize, Rect)> = None;
            for &t in &made {
                let tile = self.tile_of[(iy / TILE) * self.tx + t] as usize;
                let cells = &self.occ[tile * TILE_CELLS + (iy % TILE) * TILE..][..TILE];
                for (lx, &g) in cells.iter().enumerate() {
                    let ix = t * TILE + lx;
                    if ix >= self.nx || g == EMPTY {
                        continue;
                    }
                    let h = self.cells[g as usize].hits;
                    run = match run {
                        Some((a, z, b)) if z + 1 == ix => Some((a, ix, union(b, h))),
                        Some(done) => {
                            row.push(done);
                            Some((ix, ix, h))
                        }
                        None => Some((ix, ix, h)),
                    };
                }
            }
            row.extend(run);
            // Extend the open runs with the same span; close the others.
            let mut next = Vec::with_capacity(row.len());
            let mut oi = 0;
            for &(a, z, b) in &row {
                while oi < open.len() && open[oi].0 < a {
                    out.push(open[oi].2);
                    oi += 1;
                }
                if oi < open.len() && open[oi].0 == a && open[oi].1 == z {
                    next.push((a, z, union(open[oi].2, b)));
                    oi += 1;
                } else {
                    next.push((a, z, b));
                }
            }
            out.extend(open[oi..].iter().map(|o| o.2));
            open = next;
        }
        out.extend(open.iter().map(|o| o.2));
        out.into_iter().map(thicken).collect()
    }

    /// A synthetic scenario for planning: the flight volume, `start`, `target` and cruise
    /// altitude of the mission, and one building per seen rectangle, taller than the volume.
    /// Rectangles closer to `start` or `target` than the drone's radius are left out (the
    /// scenario would be invalid; they can only come from hits inside that radius).
    pub fn scenario(
        &self,
        name: &str,
        start: [f64; 3],
        target: [f64; 3],
        cruise_altitude_m: f64,
    ) -> Result<Scenario> {
        self.scenario_and_left_out(name, start, target, cruise_altitude_m)
            .map(|(s, _)| s)
    }

    /// [`SeenMap::scenario`], and the buildings it left out (those closer to `start` or
    /// `target` than the drone's radius).
    pub fn scenario_and_left_out(
        &self,
        name: &str,
        start: [f64; 3],
        target: [f64; 3],
        cruise_altitude_m: f64,
    ) -> Result<(Scenario, Vec<Building>)> {
        let height = self.bounds.max[2] + 10.0;
        let (buildings, left_out): (Vec<Building>, Vec<Building>) = self
            .rects()
            .into_iter()
            .map(|r| Building::new(r.x0, r.y0, r.x1, r.y1, height))
            .partition(|b| {
                b.distance3(start) >= DRONE_RADIUS_M * 1.01
                    && b.distance3(target) >= DRONE_RADIUS_M * 1.01
            });
        let s = Scenario::new(
            name,
            self.bounds,
            start,
            target,
            cruise_altitude_m,
            buildings,
        )?;
        Ok((s, left_out))
    }
}

fn union(a: Rect, b: Rect) -> Rect {
    Rect {
        x0: a.x0.min(b.x0),
        y0: a.y0.min(b.y0),
        x1: a.x1.max(b.x1),
        y1: a.y1.max(b.y1),
    }
}

fn thicken(mut r: Rect) -> Rect {
    for (lo, hi) in [(&mut r.x0, &mut r.x1), (&mut r.y0, &mut r.y1)] {
        let w = *hi - *lo;
        if w < MIN_THICKNESS_M {
            let e = (MIN_THICKNESS_M - w) / 2.0;
            *lo -= e;
            *hi += e;
        }
    }
    r
}
