//! A uniform grid over the flight area: the spatial index behind the plane-of-flight queries
//! (which obstacles a point or a segment may meet, which corners lie near a point). Items are
//! registered in every cell their closed bounding box touches, stored flat (one offset per
//! cell, then the item ids), so a query reads a few short contiguous runs and allocates
//! nothing. docs/scale.md gives the cell size and what it costs.

use super::geometry::Rect;

/// The most cells a grid holds (a 4,096 x 4,096 grid at the limit).
pub const MAX_GRID_CELLS: usize = 1 << 24;

/// A grid cell's side in units of the items' mean size (the larger side of their boxes):
/// measured on a tiled real town, 1 gave shorter searches than 2 or 4 (docs/scale.md).
pub const CELL_PER_ITEM_SIZE: f64 = 1.0;

/// A uniform grid of square cells over `area`, holding item ids.
#[derive(Debug, Clone)]
pub struct CellGrid {
    x0: f64,
    y0: f64,
    cell_m: f64,
    inv: f64,
    nx: usize,
    ny: usize,
    /// `items[start[c]..start[c + 1]]` are the ids in cell `c = iy * nx + ix`.
    start: Vec<u32>,
    items: Vec<u32>,
}

impl CellGrid {
    /// The cell side for items of boxes `boxes` over `area`: [`CELL_PER_ITEM_SIZE`] times their
    /// mean size
    /// (the larger side), so that a cell holds a few items wherever they stand however sparse
    /// the area is elsewhere, and no more than [`MAX_GRID_CELLS`] cells.
    pub fn cell_size(area: &Rect, boxes: &[Rect]) -> f64 {
        let w = (area.x1 - area.x0).max(1e-9);
        let h = (area.y1 - area.y0).max(1e-9);
        let floor = (w * h / MAX_GRID_CELLS as f64).sqrt() * 1.001;
        let floor = floor.max(w.max(h) / 4096.0);
        if boxes.is_empty() {
            return w.max(h).max(floor);
        }
        let mean = boxes
            .iter()
            .map(|b| (b.x1 - b.x0).max(b.y1 - b.y0))
            .sum::<f64>()
            / boxes.len() as f64;
        (CELL_PER_ITEM_SIZE * mean).max(floor)
    }

    /// [`Self::cell_size`], but never so small that the grid has more than `per_item` cells per
    /// item: a few items over a large area (the sensed pilot's seen boxes over a district,
    /// rebuilt at every replan) make a few large cells rather than millions of empty ones, which
    /// a walk over empty space would visit one by one.
    pub fn cell_size_at_most(area: &Rect, boxes: &[Rect], per_item: f64) -> f64 {
        let sparse = ((area.x1 - area.x0).max(0.0) * (area.y1 - area.y0).max(0.0)
            / (per_item * boxes.len().max(1) as f64))
            .sqrt();
        Self::cell_size(area, boxes).max(sparse)
    }

    /// A grid over `area` with cells of side `cell_m`, each item `i` registered in the cells its
    /// box `boxes[i]` touches (clamped to the area).
    pub fn new(area: &Rect, cell_m: f64, boxes: &[Rect]) -> Self {
        let w = (area.x1 - area.x0).max(0.0);
        let h = (area.y1 - area.y0).max(0.0);
        let nx = ((w / cell_m).floor() as usize + 1).clamp(1, 4097);
        let ny = ((h / cell_m).floor() as usize + 1).clamp(1, 4097);
        let mut g = CellGrid {
            x0: area.x0,
            y0: area.y0,
            cell_m,
            inv: 1.0 / cell_m,
            nx,
            ny,
            start: vec![0; nx * ny + 1],
            items: Vec::new(),
        };
        // two passes: count per cell, then fill (a counting sort, no per-cell vectors)
        for b in boxes {
            let (ix0, iy0, ix1, iy1) = g.span(b);
            for iy in iy0..=iy1 {
                for ix in ix0..=ix1 {
                    g.start[iy * nx + ix + 1] += 1;
                }
            }
        }
        for c in 0..nx * ny {
            g.start[c + 1] += g.start[c];
        }
        let mut fill = g.start.clone();
        g.items = vec![0; g.start[nx * ny] as usize];
        for (i, b) in boxes.iter().enumerate() {
            let (ix0, iy0, ix1, iy1) = g.span(b);
            for iy in iy0..=iy1 {
                for ix in ix0..=ix1 {
                    let c = iy * nx + ix;
                    g.items[fill[c] as usize] = i as u32;
                    fill[c] += 1;
                }
            }
        }
        g
    }

    /// The cell side, m.
    pub fn cell_m(&self) -> f64 {
        self.cell_m
    }

    /// Columns and rows.
    pub fn dims(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    #[inline]
    fn col(&self, x: f64) -> usize {
        let f = ((x - self.x0) * self.inv).floor();
        if f <= 0.0 {
            0
        } else {
            (f as usize).min(self.nx - 1)
        }
    }

    #[inline]
    fn row(&self, y: f64) -> usize {
        let f = ((y - self.y0) * self.inv).floor();
        if f <= 0.0 {
            0
        } else {
            (f as usize).min(self.ny - 1)
        }
    }

    /// The cell of a point (clamped to the grid).
    #[inline]
    pub fn cell_of(&self, p: [f64; 2]) -> (usize, usize) {
        (self.col(p[0]), self.row(p[1]))
    }

    /// The closed cell range a box touches.
    #[inline]
    fn span(&self, b: &Rect) -> (usize, usize, usize, usize) {
        (
            self.col(b.x0),
            self.row(b.y0),
            self.col(b.x1),
            self.row(b.y1),
        )
    }

    /// The ids in cell `(ix, iy)`.
    #[inline]
    pub fn cell(&self, ix: usize, iy: usize) -> &[u32] {
        let c = iy * self.nx + ix;
        &self.items[self.start[c] as usize..self.start[c + 1] as usize]
    }

    /// The cell's rectangle.
    #[inline]
    pub fn cell_rect(&self, ix: usize, iy: usize) -> Rect {
        let x = self.x0 + ix as f64 * self.cell_m;
        let y = self.y0 + iy as f64 * self.cell_m;
        Rect::new(x, y, x + self.cell_m, y + self.cell_m)
    }

    /// The ids near `p`: those of its cell. Every item whose box holds `p` strictly inside is
    /// among them.
    #[inline]
    pub fn at(&self, p: [f64; 2]) -> &[u32] {
        let (ix, iy) = self.cell_of(p);
        self.cell(ix, iy)
    }

    /// Calls `f` on the ids of every cell the closed segment `a b` touches, in order from `a`
    /// to `b` (column by column, and within a column row by row), until `f` returns true; then
    /// returns true. An id registered in several of those cells is seen once per cell. Every
    /// item whose box the segment meets is seen: the rows of each column are those of the
    /// segment's piece in it, widened by a billionth of a cell.
    #[inline]
    pub fn segment_any(&self, a: [f64; 2], b: [f64; 2], mut f: impl FnMut(u32) -> bool) -> bool {
        self.segment_any_from(a, b, |_, id| f(id))
    }

    /// [`CellGrid::segment_any`], with each id the parameter `t` (of `a + t (b - a)`) at which
    /// the segment's piece in the id's column starts, held a billionth of a cell early (0 for
    /// a segment within one column). The columns come in increasing `t`, and a point of the
    /// segment at `t` lies in a column whose piece starts at or before `t`: an item whose box
    /// holds that point is seen by then.
    #[inline]
    pub fn segment_any_from(
        &self,
        a: [f64; 2],
        b: [f64; 2],
        mut f: impl FnMut(f64, u32) -> bool,
    ) -> bool {
        let (ua, va) = ((a[0] - self.x0) * self.inv, (a[1] - self.y0) * self.inv);
        let (ub, vb) = ((b[0] - self.x0) * self.inv, (b[1] - self.y0) * self.inv);
        let (ca, cb) = (self.col(a[0]), self.col(b[0]));
        let step: isize = if cb >= ca { 1 } else { -1 };
        let du = ub - ua;
        let mut c = ca as isize;
        loop {
            let cu = c as usize;
            // the segment's piece in column c: u in [c, c + 1] (the whole column at the ends)
            // (the border columns also hold whatever lies beyond the area on their side)
            let cl = cu as f64;
            let lo_u = if cu == 0 {
                ua.min(ub)
            } else {
                ua.min(ub).max(cl)
            };
            let hi_u = if cu == self.nx - 1 {
                ua.max(ub)
            } else {
                ua.max(ub).min(cl + 1.0)
            };
            let (v0, v1, from) = if du == 0.0 {
                (va, vb, 0.0)
            } else {
                let t0 = ((lo_u - ua) / du).clamp(0.0, 1.0);
                let t1 = ((hi_u - ua) / du).clamp(0.0, 1.0);
                // the column's start held a billionth of a cell early, as the rows are
                // widened: in grid units a nearly vertical segment's parameter at the
                // border rounds by far more than the segment's length
                (
                    va + (vb - va) * t0,
                    va + (vb - va) * t1,
                    (t0.min(t1) - 1e-9 / du.abs()).max(0.0),
                )
            };
            let (vlo, vhi) = (v0.min(v1) - 1e-9, v0.max(v1) + 1e-9);
            let r0 = if vlo <= 0.0 {
                0
            } else {
                (vlo.floor() as usize).min(self.ny - 1)
            };
            let r1 = if vhi <= 0.0 {
                0
            } else {
                (vhi.floor() as usize).min(self.ny - 1)
            };
            if vb >= va {
                for r in r0..=r1 {
                    for &id in self.cell(cu, r) {
                        if f(from, id) {
                            return true;
                        }
                    }
                }
            } else {
                for r in (r0..=r1).rev() {
                    for &id in self.cell(cu, r) {
                        if f(from, id) {
                            return true;
                        }
                    }
                }
            }
            if cu == cb {
                return false;
            }
            c += step;
        }
    }
}

/// The most cells [`NearIndex`] makes per building.
pub const NEAR_CELLS_PER_BUILDING: f64 = 4.0;

/// The nearest building to a point, through a grid of the footprints' bounding boxes: the
/// trajectory builder's clearance check, which asks it at every few centimetres of a path, so
/// that a district's thousands of buildings cost what the few near the path cost. The answer
/// is the brute-force minimum over every building bit for bit (a minimum does not depend on
/// the order), found by walking rings of cells outward until no unseen building can be nearer.
///
/// The grid has at most `NEAR_CELLS_PER_BUILDING` (4) cells per building (a cell is at least
/// that large), so that a few buildings over a large area (the sensed pilot's seen boxes over a
/// district, rebuilt at every replan) cost a few cells, and a ring walk over empty space costs
/// no more than the brute force.
#[derive(Debug, Clone)]
pub struct NearIndex {
    grid: CellGrid,
    area: Rect,
}

impl NearIndex {
    /// The index of `scenario`'s buildings over its bounds.
    pub fn new(scenario: &super::Scenario) -> Self {
        let b = &scenario.bounds;
        let area = Rect::new(b.min[0], b.min[1], b.max[0], b.max[1]);
        let boxes: Vec<Rect> = scenario
            .buildings
            .iter()
            .map(|b| Rect::new(b.x0, b.y0, b.x1, b.y1))
            .collect();
        let cell = CellGrid::cell_size_at_most(&area, &boxes, NEAR_CELLS_PER_BUILDING);
        NearIndex {
            grid: CellGrid::new(&area, cell, &boxes),
            area,
        }
    }

    /// The distance from `p` to the nearest of `scenario`'s buildings (the one the index was
    /// made from), the solid prisms' [`super::Building::distance3`]; infinite with no building.
    pub fn min_distance3(&self, scenario: &super::Scenario, p: [f64; 3]) -> f64 {
        self.min_distance3_below(scenario, p, f64::INFINITY)
    }

    /// [`Self::min_distance3`] where it is below `cutoff`, bit for bit; where it is not, some
    /// value at least `cutoff` (the search stops at that distance, and a building whose box is
    /// farther is not measured). A running minimum over many points, with the minimum so far
    /// as the cutoff, is the same as with [`Self::min_distance3`], at the cost of the
    /// buildings within that minimum.
    pub fn min_distance3_below(&self, scenario: &super::Scenario, p: [f64; 3], cutoff: f64) -> f64 {
        // The box's distance is a lower bound of the prism's; the slack covers the rounding of
        // the two computations, far above it (distances of kilometres have ulps of 1e-12 m).
        let far = cutoff + CUTOFF_SLACK_M;
        let d = |i: u32| {
            let b = &scenario.buildings[i as usize];
            let gap = (b.x0 - p[0])
                .max(p[0] - b.x1)
                .max(b.y0 - p[1])
                .max(p[1] - b.y1);
            if gap > far {
                f64::INFINITY
            } else {
                b.distance3(p)
            }
        };
        let a = &self.area;
        if !(p[0] >= a.x0 && p[0] <= a.x1 && p[1] >= a.y0 && p[1] <= a.y1) {
            // outside the grid the rings' bound does not hold: every building
            return (0..scenario.buildings.len() as u32)
                .map(d)
                .fold(f64::INFINITY, f64::min);
        }
        let (nx, ny) = self.grid.dims();
        let (cx, cy) = self.grid.cell_of([p[0], p[1]]);
        let kmax = cx.max(nx - 1 - cx).max(cy).max(ny - 1 - cy);
        let c = self.grid.cell_m();
        let mut best = f64::INFINITY;
        for k in 0..=kmax {
            let (x0, x1) = (cx as isize - k as isize, cx as isize + k as isize);
            let (y0, y1) = (cy as isize - k as isize, cy as isize + k as isize);
            let mut visit = |x: isize, y: isize| {
                if x >= 0 && y >= 0 && (x as usize) < nx && (y as usize) < ny {
                    for &id in self.grid.cell(x as usize, y as usize) {
                        best = best.min(d(id));
                    }
                }
            };
            if k == 0 {
                visit(x0, y0);
            } else {
                for x in x0..=x1 {
                    visit(x, y0);
                    visit(x, y1);
                }
                for y in y0 + 1..y1 {
                    visit(x0, y);
                    visit(x1, y);
                }
            }
            // a building not yet seen touches only cells of ring k + 1 or beyond, at least
            // k cells from p (p lies anywhere in its own cell)
            let reach = k as f64 * c;
            if best <= reach || reach > far {
                break;
            }
        }
        best
    }
}

/// How far beyond its cutoff [`NearIndex::min_distance3_below`] still measures, m.
const CUTOFF_SLACK_M: f64 = 1e-6;

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn the_nearest_building_is_the_brute_force_minimum() {
        // boxes and polygons, on raised bases, points inside and outside the bounds and at
        // every height: the ring walk gives the minimum over every building, bit for bit
        use crate::world::{Building, Scenario};
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut buildings = Vec::new();
        for i in 0..150 {
            let x = rng.random_range(10.0..180.0);
            let y = rng.random_range(10.0..100.0);
            let (w, h) = (rng.random_range(1.0..12.0), rng.random_range(1.0..12.0));
            let top = rng.random_range(3.0..20.0);
            let base = if i % 5 == 0 { 2.0 } else { 0.0 };
            let b = if i % 3 == 0 {
                let notch = [x + w / 2.0, y + h / 3.0];
                Building::prism(
                    &[[x, y], [x + w, y], [x + w, y + h], notch, [x, y + h]],
                    base,
                    top,
                )
            } else {
                Building {
                    base_m: base,
                    ..Building::new(x, y, x + w, y + h, top)
                }
            };
            buildings.push(b);
        }
        let bounds = crate::world::Bounds {
            min: [0.0, 0.0, 0.0],
            max: [200.0, 120.0, 30.0],
        };
        let (start, target) = ([1.0, 1.0, 0.0], [199.0, 119.0, 5.0]);
        let sc = Scenario::new("near", bounds, start, target, 5.0, buildings).unwrap();
        let idx = NearIndex::new(&sc);
        for _ in 0..3000 {
            let p = [
                rng.random_range(-20.0..220.0),
                rng.random_range(-20.0..140.0),
                rng.random_range(0.0..30.0),
            ];
            let brute = sc
                .buildings
                .iter()
                .map(|b| b.distance3(p))
                .fold(f64::INFINITY, f64::min);
            assert_eq!(
                idx.min_distance3(&sc, p).to_bits(),
                brute.to_bits(),
                "at {p:?}"
            );
            // below a cutoff the same bits; at or above it, at least the cutoff
            let cutoff = rng.random_range(0.0..8.0);
            let below = idx.min_distance3_below(&sc, p, cutoff);
            if brute < cutoff {
                assert_eq!(below.to_bits(), brute.to_bits(), "at {p:?} below {cutoff}");
            } else {
                assert!(
                    below >= cutoff,
                    "at {p:?}: {below} under the cutoff {cutoff}"
                );
            }
        }
        // a running minimum along a path, the minimum so far as the cutoff, is the same
        let mut exact = f64::INFINITY;
        let mut running = f64::INFINITY;
        for i in 0..4000 {
            let t = i as f64 / 4000.0;
            let p = [5.0 + 190.0 * t, 5.0 + 110.0 * t * t, 5.0];
            exact = exact.min(idx.min_distance3(&sc, p));
            running = running.min(idx.min_distance3_below(&sc, p, running));
        }
        assert_eq!(running.to_bits(), exact.to_bits());
        // few buildings over a large area: a few large cells, the same minimum
        let far = crate::world::Bounds {
            min: [0.0, 0.0, 0.0],
            max: [20_000.0, 20_000.0, 30.0],
        };
        let few =
            Scenario::new("few", far, start, target, 5.0, sc.buildings[..3].to_vec()).unwrap();
        let idx_few = NearIndex::new(&few);
        assert!(idx_few.grid.dims().0 * idx_few.grid.dims().1 <= 16);
        for _ in 0..300 {
            let p = [
                rng.random_range(0.0..20_000.0),
                rng.random_range(0.0..20_000.0),
                5.0,
            ];
            let brute = few
                .buildings
                .iter()
                .map(|b| b.distance3(p))
                .fold(f64::INFINITY, f64::min);
            assert_eq!(idx_few.min_distance3(&few, p).to_bits(), brute.to_bits());
        }
        let empty = Scenario::new("empty", bounds, start, target, 5.0, vec![]).unwrap();
        assert_eq!(
            NearIndex::new(&empty).min_distance3(&empty, [5.0, 5.0, 5.0]),
            f64::INFINITY
        );
    }

    #[test]
    fn a_segment_sees_every_box_it_meets() {
        // against brute force: random boxes and segments, including axis-parallel ones along
        // cell borders
        let area = Rect::new(0.0, 0.0, 100.0, 60.0);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let boxes: Vec<Rect> = (0..300)
            .map(|_| {
                let x = rng.random_range(-5.0..100.0);
                let y = rng.random_range(-5.0..60.0);
                Rect::new(
                    x,
                    y,
                    x + rng.random_range(0.0..8.0),
                    y + rng.random_range(0.0..8.0),
                )
            })
            .collect();
        let g = CellGrid::new(&area, 3.0, &boxes);
        let pts = |rng: &mut ChaCha8Rng| -> [f64; 2] {
            if rng.random_bool(0.3) {
                [
                    (rng.random_range(0..34) as f64) * 3.0,
                    (rng.random_range(0..20) as f64) * 3.0,
                ]
            } else {
                [rng.random_range(0.0..100.0), rng.random_range(0.0..60.0)]
            }
        };
        for _ in 0..3000 {
            let a = pts(&mut rng);
            let mut b = pts(&mut rng);
            if rng.random_bool(0.2) {
                b[1] = a[1];
            }
            let mut seen = vec![false; boxes.len()];
            g.segment_any(a, b, |id| {
                seen[id as usize] = true;
                false
            });
            for (i, r) in boxes.iter().enumerate() {
                if r.clip_segment(a, b).is_some() {
                    assert!(seen[i], "box {i} {r:?} missed by {a:?} {b:?}");
                }
            }
        }
    }

    #[test]
    fn a_point_sees_every_box_that_holds_it() {
        let area = Rect::new(-10.0, -10.0, 10.0, 10.0);
        let boxes = vec![
            Rect::new(-1.0, -1.0, 1.0, 1.0),
            Rect::new(0.5, 0.5, 9.0, 2.0),
        ];
        let g = CellGrid::new(&area, 0.5, &boxes);
        assert!(g.at([0.0, 0.0]).contains(&0));
        assert!(g.at([0.75, 0.75]).contains(&0) && g.at([0.75, 0.75]).contains(&1));
        assert!(g.at([5.0, 5.0]).is_empty());
        // points outside the area land in the border cells
        assert_eq!(g.cell_of([-50.0, 50.0]), (0, g.dims().1 - 1));
    }
}
