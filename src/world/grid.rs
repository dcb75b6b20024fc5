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
            let (v0, v1) = if du == 0.0 {
                (va, vb)
            } else {
                let t0 = ((lo_u - ua) / du).clamp(0.0, 1.0);
                let t1 = ((hi_u - ua) / du).clamp(0.0, 1.0);
                (va + (vb - va) * t0, va + (vb - va) * t1)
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
                        if f(id) {
                            return true;
                        }
                    }
                }
            } else {
                for r in (r0..=r1).rev() {
                    for &id in self.cell(cu, r) {
                        if f(id) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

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
