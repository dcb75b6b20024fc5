//! One quintic polynomial for the baselines' references: the full pilot's corner blends (in the
//! blend's parameter `u` in [0, 1], per plane axis) and the sensed pilot's in-flight transitions
//! (in time, per axis of space) are both a degree-5 polynomial per axis fixed by its value and
//! first two derivatives at both ends, evaluated by Horner with its two derivatives.
//!
//! The two constructors are kept apart, though [`Quintic::hermite`] is [`Quintic::between`]
//! with zero end accelerations over a unit interval: each writes its coefficients as the
//! trajectories recorded in the golden tests were computed, and the two groupings of the same
//! sums round differently. A test checks that they agree to rounding.

/// `N` polynomials of degree 5, `c[k][j]` the coefficient of `u^j` on axis `k`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Quintic<const N: usize> {
    pub c: [[f64; 6]; N],
}

impl<const N: usize> Quintic<N> {
    /// The C2 quintic from `(p0, v0, a0)` at 0 to `(p1, v1, a1)` at `t`, per axis (the sensed
    /// pilot's transition from its reference onto a new trajectory).
    pub fn between(
        (p0, v0, a0): ([f64; N], [f64; N], [f64; N]),
        (p1, v1, a1): ([f64; N], [f64; N], [f64; N]),
        t: f64,
    ) -> Self {
        let mut c = [[0.0; 6]; N];
        let (t2, t3, t4, t5) = (t * t, t * t * t, t * t * t * t, t * t * t * t * t);
        for k in 0..N {
            let h = p1[k] - p0[k] - v0[k] * t - 0.5 * a0[k] * t2;
            let hv = v1[k] - v0[k] - a0[k] * t;
            let ha = a1[k] - a0[k];
            c[k] = [
                p0[k],
                v0[k],
                0.5 * a0[k],
                (10.0 * h - 4.0 * hv * t + 0.5 * ha * t2) / t3,
                (-15.0 * h + 7.0 * hv * t - ha * t2) / t4,
                (6.0 * h - 3.0 * hv * t + 0.5 * ha * t2) / t5,
            ];
        }
        Quintic { c }
    }

    /// The Hermite quintic on `u` in [0, 1] from `(p0, v0)` to `(p1, v1)` with zero second
    /// derivative at both ends (the full pilot's corner blend).
    pub fn hermite(p0: [f64; N], v0: [f64; N], p1: [f64; N], v1: [f64; N]) -> Self {
        let mut c = [[0.0; 6]; N];
        for k in 0..N {
            let dp = p1[k] - p0[k];
            c[k] = [
                p0[k],
                v0[k],
                0.0,
                10.0 * dp - 6.0 * v0[k] - 4.0 * v1[k],
                -15.0 * dp + 8.0 * v0[k] + 7.0 * v1[k],
                6.0 * dp - 3.0 * v0[k] - 3.0 * v1[k],
            ];
        }
        Quintic { c }
    }

    /// Value, first and second derivative at `u`.
    #[inline]
    pub fn eval(&self, u: f64) -> ([f64; N], [f64; N], [f64; N]) {
        let mut p = [0.0; N];
        let mut d1 = [0.0; N];
        let mut d2 = [0.0; N];
        for k in 0..N {
            let c = &self.c[k];
            p[k] = c[0] + u * (c[1] + u * (c[2] + u * (c[3] + u * (c[4] + u * c[5]))));
            d1[k] = c[1] + u * (2.0 * c[2] + u * (3.0 * c[3] + u * (4.0 * c[4] + u * 5.0 * c[5])));
            d2[k] = 2.0 * c[2] + u * (6.0 * c[3] + u * (12.0 * c[4] + u * 20.0 * c[5]));
        }
        (p, d1, d2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn between_meets_both_ends_exactly_to_rounding() {
        let a = ([1.0, -2.0, 3.0], [0.5, 0.0, -1.0], [0.1, 0.2, 0.0]);
        let b = ([4.0, 1.0, 3.5], [0.0, 2.0, 0.0], [0.0, -0.3, 0.4]);
        let t = 2.5;
        let q = Quintic::between(a, b, t);
        let (p0, v0, a0) = q.eval(0.0);
        let (p1, v1, a1) = q.eval(t);
        for k in 0..3 {
            assert_eq!((p0[k], v0[k], a0[k]), (a.0[k], a.1[k], a.2[k]));
            assert!((p1[k] - b.0[k]).abs() < 1e-12, "{k}");
            assert!((v1[k] - b.1[k]).abs() < 1e-12, "{k}");
            assert!((a1[k] - b.2[k]).abs() < 1e-12, "{k}");
        }
    }

    #[test]
    fn hermite_is_between_with_zero_end_accelerations() {
        let (p0, v0, p1, v1) = ([0.0, 1.0], [8.0, 0.0], [4.0, 4.0], [0.0, 8.0]);
        let h = Quintic::hermite(p0, v0, p1, v1);
        let b = Quintic::between((p0, v0, [0.0; 2]), (p1, v1, [0.0; 2]), 1.0);
        for k in 0..2 {
            for j in 0..6 {
                assert!((h.c[k][j] - b.c[k][j]).abs() < 1e-12, "{k} {j}");
            }
        }
        let (_, _, a1) = h.eval(1.0);
        assert!(a1.iter().all(|a| a.abs() < 1e-12));
    }
}
