//! Exact 2-D geometry in the plane of flight: axis-aligned boxes (footprints grown by a
//! clearance) and segments against them. Plain f64, no rapier; the planners and the
//! scenario checks share it.

/// An axis-aligned rectangle `[x0, x1] x [y0, y1]`, m.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Rect {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

impl Rect {
    pub const fn new(x0: f64, y0: f64, x1: f64, y1: f64) -> Self {
        Rect { x0, y0, x1, y1 }
    }

    /// The rectangle grown by `c` on each side (docs/scenarios.md: `x0-c .. x1+c`).
    #[inline]
    pub fn grown(&self, c: f64) -> Rect {
        Rect::new(self.x0 - c, self.y0 - c, self.x1 + c, self.y1 + c)
    }

    /// Strictly inside (the boundary is outside): a path may run along a grown edge.
    #[inline]
    pub fn contains_strict(&self, p: [f64; 2]) -> bool {
        p[0] > self.x0 && p[0] < self.x1 && p[1] > self.y0 && p[1] < self.y1
    }

    /// Euclidean distance from `p` to the rectangle (0 inside).
    #[inline]
    pub fn distance(&self, p: [f64; 2]) -> f64 {
        let dx = (self.x0 - p[0]).max(p[0] - self.x1).max(0.0);
        let dy = (self.y0 - p[1]).max(p[1] - self.y1).max(0.0);
        dx.hypot(dy)
    }

    /// The four corners, anticlockwise from (x0, y0).
    pub fn corners(&self) -> [[f64; 2]; 4] {
        [
            [self.x0, self.y0],
            [self.x1, self.y0],
            [self.x1, self.y1],
            [self.x0, self.y1],
        ]
    }

    /// The parameter interval `[t0, t1]` of segment `a + t (b - a)`, `t` in `[0, 1]`, that lies
    /// inside the closed rectangle (Liang-Barsky clipping), or `None`.
    #[inline]
    pub fn clip_segment(&self, a: [f64; 2], b: [f64; 2]) -> Option<(f64, f64)> {
        let d = [b[0] - a[0], b[1] - a[1]];
        let mut t0 = 0.0_f64;
        let mut t1 = 1.0_f64;
        for (p, q) in [
            (-d[0], a[0] - self.x0),
            (d[0], self.x1 - a[0]),
            (-d[1], a[1] - self.y0),
            (d[1], self.y1 - a[1]),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    return None;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    if r > t1 {
                        return None;
                    }
                    t0 = t0.max(r);
                } else {
                    if r < t0 {
                        return None;
                    }
                    t1 = t1.min(r);
                }
            }
        }
        Some((t0, t1))
    }

    /// Length (m) of the segment `a b` that lies strictly inside the rectangle. Zero for a
    /// segment that only touches the boundary or runs along an edge.
    #[inline]
    pub fn length_inside(&self, a: [f64; 2], b: [f64; 2]) -> f64 {
        match self.clip_segment(a, b) {
            Some((t0, t1)) if t1 > t0 => {
                let mid = [
                    a[0] + (b[0] - a[0]) * 0.5 * (t0 + t1),
                    a[1] + (b[1] - a[1]) * 0.5 * (t0 + t1),
                ];
                if self.contains_strict(mid) {
                    (t1 - t0) * (b[0] - a[0]).hypot(b[1] - a[1])
                } else {
                    0.0 // along an edge
                }
            }
            _ => 0.0,
        }
    }

    /// Whether the segment `a b` passes through the open interior (touching the boundary or
    /// running along an edge is allowed): the middle of its piece in the closed box lies
    /// inside by more than `SEGMENT_MARGIN_M` (1e-9 m). A segment that meets the box in one point
    /// only touches it; that point, rebuilt from the clip's parameter, may round to just
    /// inside (a segment ending at a corner), so it is not tested.
    #[inline]
    pub fn segment_crosses(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        match self.clip_segment(a, b) {
            Some((t0, t1)) if t1 > t0 => {
                let tm = 0.5 * (t0 + t1);
                let mid = [a[0] + (b[0] - a[0]) * tm, a[1] + (b[1] - a[1]) * tm];
                let e = SEGMENT_MARGIN_M;
                mid[0] > self.x0 + e
                    && mid[0] < self.x1 - e
                    && mid[1] > self.y0 + e
                    && mid[1] < self.y1 - e
            }
            _ => false,
        }
    }
}

/// How far inside a box the middle of a segment's piece in it must lie for
/// [`Rect::segment_crosses`] to call the segment crossing, m: a piece that grazes the boundary
/// within rounding (a segment from a corner along a face, rebuilt a few ulps inside) is a
/// touch.
pub const SEGMENT_MARGIN_M: f64 = 1e-9;

/// Euclidean distance between two points.
#[inline]
pub fn dist2(a: [f64; 2], b: [f64; 2]) -> f64 {
    (b[0] - a[0]).hypot(b[1] - a[1])
}

/// Length of a polyline.
pub fn polyline_length(points: &[[f64; 2]]) -> f64 {
    points.windows(2).map(|w| dist2(w[0], w[1])).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clip_and_inside_length() {
        let r = Rect::new(0.0, 0.0, 10.0, 10.0);
        // A horizontal segment through the middle: 10 m inside.
        assert!((r.length_inside([-5.0, 5.0], [15.0, 5.0]) - 10.0).abs() < 1e-12);
        // A diagonal corner to corner: 10 sqrt 2.
        assert!((r.length_inside([-1.0, -1.0], [11.0, 11.0]) - 200f64.sqrt()).abs() < 1e-12);
        // Along the edge: no length inside, no crossing.
        assert_eq!(r.length_inside([-5.0, 10.0], [15.0, 10.0]), 0.0);
        assert!(!r.segment_crosses([-5.0, 10.0], [15.0, 10.0]));
        // Through a corner only.
        assert!(!r.segment_crosses([-1.0, 1.0], [1.0, -1.0]));
        // Outside.
        assert!(!r.segment_crosses([-5.0, 11.0], [15.0, 11.0]));
        assert!(r.segment_crosses([5.0, 5.0], [5.0, 6.0]));
        assert!(r.segment_crosses([5.0, 5.0], [5.0, 5.0]));
    }

    #[test]
    fn distance_and_growth() {
        let r = Rect::new(0.0, 0.0, 10.0, 10.0);
        assert_eq!(r.distance([5.0, 5.0]), 0.0);
        assert!((r.distance([13.0, 14.0]) - 5.0).abs() < 1e-12);
        let g = r.grown(2.0);
        assert_eq!(g, Rect::new(-2.0, -2.0, 12.0, 12.0));
    }
}
