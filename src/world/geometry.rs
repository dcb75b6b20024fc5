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

    /// Whether the rectangle lies clearly on one side of the line through `a` and `b` (more than
    /// a billionth of a metre from it, well beyond rounding): then no segment on that line
    /// reaches the rectangle's interior. A cheap first test for a long diagonal segment, whose
    /// bounding box overlaps many boxes its line passes by.
    #[inline]
    pub fn beside_line(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        let n = [a[1] - b[1], b[0] - a[0]];
        let c = [
            0.5 * (self.x0 + self.x1) - a[0],
            0.5 * (self.y0 + self.y1) - a[1],
        ];
        let mid = n[0] * c[0] + n[1] * c[1];
        let half = 0.5 * (n[0].abs() * (self.x1 - self.x0) + n[1].abs() * (self.y1 - self.y0));
        mid.abs() - half > 1e-9 * (n[0].abs() + n[1].abs())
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
    fn a_box_beside_a_line_is_missed_by_the_whole_line() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let (mut beside, mut through) = (0, 0);
        for _ in 0..20_000 {
            let mut v = || rng.random_range(-50.0..50.0_f64);
            let (x0, y0) = (v(), v());
            let r = Rect::new(x0, y0, x0 + v().abs(), y0 + v().abs());
            // a third of the lines through a corner of the box, where the test must not refuse
            let a = [v(), v()];
            let b = if v() < -16.0 {
                r.corners()[(v().abs() as usize) % 4]
            } else {
                [v(), v()]
            };
            let d = [b[0] - a[0], b[1] - a[1]];
            let far = [a[0] - 1e3 * d[0], a[1] - 1e3 * d[1]];
            let far2 = [b[0] + 1e3 * d[0], b[1] + 1e3 * d[1]];
            // the line meets the box's interior: its piece in the box has a middle inside
            let meets = r.clip_segment(far, far2).is_some_and(|(t0, t1)| {
                let t = 0.5 * (t0 + t1);
                let m = [
                    far[0] + (far2[0] - far[0]) * t,
                    far[1] + (far2[1] - far[1]) * t,
                ];
                t1 > t0 && m[0] > r.x0 && m[0] < r.x1 && m[1] > r.y0 && m[1] < r.y1
            });
            if r.beside_line(a, b) {
                assert!(!meets, "{r:?} {a:?} {b:?}");
                beside += 1;
            } else {
                through += 1;
            }
        }
        assert!(
            beside > 5_000 && through > 5_000,
            "{beside} beside, {through} not"
        );
    }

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
