//! Exact 2-D geometry of polygon footprints (docs/scenarios.md, "Polygon buildings"): checking
//! and normalising a footprint, point and segment tests, the horizontal ray against a polygon,
//! ear-clipping triangulation (the convex pieces of the collision world), and the footprint
//! grown by the clearance as a union of convex pieces for the planners.
//!
//! Plain f64, no rapier. A footprint is stored anticlockwise, without a closing vertex.

use super::geometry::{Rect, dist2};
use std::cell::RefCell;
use std::cmp::Ordering;

/// [`GrownPolygon::length_inside`]'s parameter intervals and edge parameters.
type LengthScratch = (Vec<(f64, f64)>, Vec<f64>);

thread_local! {
    /// [`GrownPolygon::length_inside`]'s scratch, kept between calls.
    static LENGTH_SCRATCH: RefCell<LengthScratch> =
        const { RefCell::new((Vec::new(), Vec::new())) };
}

/// The total length of the union of the parameter intervals `iv` (sorted here by their
/// starts); 0 for none.
fn union_length(iv: &mut [(f64, f64)]) -> f64 {
    if iv.is_empty() {
        return 0.0;
    }
    iv.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut total = 0.0;
    let (mut s, mut e) = iv[0];
    for &(x0, x1) in &iv[1..] {
        if x0 > e {
            total += e - s;
            s = x0;
            e = x1;
        } else {
            e = e.max(x1);
        }
    }
    total += e - s;
    total
}

/// At most this many vertices in one footprint.
pub const MAX_FOOTPRINT_VERTICES: usize = 4096;

/// Points closer than this to a grown piece's boundary count as on it (m): the nodes of the
/// visibility graph lie on the boundary, computed by other arithmetic than the pieces' edges.
pub const BOUNDARY_EPS_M: f64 = 1e-7;

/// How far outside an edge's ends (as a fraction of the edge) a crossing still counts in
/// [`GrownPolygon`]'s footprint test: a segment through a vertex must split there.
const EDGE_PARAM_TOL: f64 = 1e-9;

#[inline]
fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

#[inline]
fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

/// Twice the signed area (positive anticlockwise).
pub fn signed_area2(v: &[[f64; 2]]) -> f64 {
    let n = v.len();
    let mut s = 0.0;
    for i in 0..n {
        s += cross(v[i], v[(i + 1) % n]);
    }
    s
}

/// The bounding box of the vertices.
pub fn bbox(v: &[[f64; 2]]) -> Rect {
    let mut r = Rect::new(
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    );
    for p in v {
        r.x0 = r.x0.min(p[0]);
        r.y0 = r.y0.min(p[1]);
        r.x1 = r.x1.max(p[0]);
        r.y1 = r.y1.max(p[1]);
    }
    r
}

/// Orientation of `c` against the line `a b`: > 0 left, < 0 right, 0 on it (exact sign of the
/// f64 expression).
#[inline]
fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    cross(sub(b, a), sub(c, a))
}

#[inline]
fn on_segment(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> bool {
    p[0] >= a[0].min(b[0])
        && p[0] <= a[0].max(b[0])
        && p[1] >= a[1].min(b[1])
        && p[1] <= a[1].max(b[1])
}

/// Whether the closed segments `a b` and `c d` share a point.
fn segments_touch(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let (o1, o2, o3, o4) = (
        orient(a, b, c),
        orient(a, b, d),
        orient(c, d, a),
        orient(c, d, b),
    );
    if ((o1 > 0.0 && o2 < 0.0) || (o1 < 0.0 && o2 > 0.0))
        && ((o3 > 0.0 && o4 < 0.0) || (o3 < 0.0 && o4 > 0.0))
    {
        return true;
    }
    (o1 == 0.0 && on_segment(a, b, c))
        || (o2 == 0.0 && on_segment(a, b, d))
        || (o3 == 0.0 && on_segment(c, d, a))
        || (o4 == 0.0 && on_segment(c, d, b))
}

/// Checks a footprint and returns it anticlockwise, without a closing vertex and without
/// repeated consecutive vertices; the error says what is wrong (fewer than 3 vertices, too
/// many, non-finite or too large, zero area, self-intersecting).
pub fn normalize_footprint(
    raw: &[[f64; 2]],
    max_coord_m: f64,
) -> std::result::Result<Vec<[f64; 2]>, String> {
    if raw.len() > MAX_FOOTPRINT_VERTICES + 1 {
        return Err(format!(
            "has {} vertices; at most {MAX_FOOTPRINT_VERTICES} are allowed",
            raw.len()
        ));
    }
    for (i, p) in raw.iter().enumerate() {
        if !(p[0].is_finite() && p[1].is_finite())
            || p[0].abs() > max_coord_m
            || p[1].abs() > max_coord_m
        {
            return Err(format!(
                "vertex {i} = {p:?} must be finite with magnitude at most {max_coord_m:e} m"
            ));
        }
    }
    let mut v: Vec<[f64; 2]> = Vec::with_capacity(raw.len());
    for p in raw {
        if v.last() != Some(p) {
            v.push(*p);
        }
    }
    while v.len() > 1 && v.first() == v.last() {
        v.pop();
    }
    if v.len() < 3 {
        return Err(format!(
            "has {} distinct vertices; a footprint needs at least 3",
            v.len()
        ));
    }
    if v.len() > MAX_FOOTPRINT_VERTICES {
        return Err(format!(
            "has {} vertices; at most {MAX_FOOTPRINT_VERTICES} are allowed",
            v.len()
        ));
    }
    let a2 = signed_area2(&v);
    let b = bbox(&v);
    let scale = (b.x1 - b.x0).max(b.y1 - b.y0);
    let far = (1..v.len())
        .max_by(|&i, &j| dist2(v[0], v[i]).total_cmp(&dist2(v[0], v[j])))
        .unwrap_or(1);
    let collinear = v.iter().all(|&p| orient(v[0], v[far], p) == 0.0);
    let zero = collinear || !(a2.abs() > 1e-12 * scale * scale) || a2.abs() < 1e-6;
    if collinear {
        return Err("has zero area (its vertices are collinear or coincide)".to_string());
    }
    if let Some((i, j)) = self_intersection(&v) {
        return Err(format!(
            "is self-intersecting: edge {i} ({:?} -> {:?}) meets edge {j} ({:?} -> {:?}); a footprint must be a simple polygon",
            v[i],
            v[(i + 1) % v.len()],
            v[j],
            v[(j + 1) % v.len()]
        ));
    }
    if zero {
        return Err(format!(
            "has zero area ({} m^2; at least 5e-7 m^2 is needed)",
            a2.abs() / 2.0
        ));
    }
    if a2 < 0.0 {
        v.reverse();
    }
    Ok(v)
}

/// The first pair of edges of the closed polygon that touch other than at their shared vertex
/// (a sweep over the edges sorted by their smallest x), or `None` for a simple polygon.
fn self_intersection(v: &[[f64; 2]]) -> Option<(usize, usize)> {
    let n = v.len();
    let mut order: Vec<(f64, f64, usize)> = (0..n)
        .map(|i| {
            let (a, b) = (v[i], v[(i + 1) % n]);
            (a[0].min(b[0]), a[0].max(b[0]), i)
        })
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.2.cmp(&b.2)));
    for (k, &(_, xmax, i)) in order.iter().enumerate() {
        let (a, b) = (v[i], v[(i + 1) % n]);
        for &(xmin_j, _, j) in &order[k + 1..] {
            if xmin_j > xmax {
                break;
            }
            let (c, d) = (v[j], v[(j + 1) % n]);
            let adjacent_next = (i + 1) % n == j;
            let adjacent_prev = (j + 1) % n == i;
            if adjacent_next || adjacent_prev {
                // adjacent edges share one vertex; they may not fold back onto each other
                let (p, q, r) = if adjacent_next { (a, b, d) } else { (c, d, b) };
                let o = orient(p, q, r);
                if o == 0.0 {
                    let e = sub(q, p);
                    let f = sub(r, q);
                    if e[0] * f[0] + e[1] * f[1] < 0.0 {
                        return Some((i.min(j), i.max(j)));
                    }
                }
                continue;
            }
            if segments_touch(a, b, c, d) {
                return Some((i.min(j), i.max(j)));
            }
        }
    }
    None
}

/// Whether `p` is inside the closed polygon (boundary included).
pub fn contains_closed(v: &[[f64; 2]], p: [f64; 2]) -> bool {
    let n = v.len();
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (v[i], v[(i + 1) % n]);
        if orient(a, b, p) == 0.0 && on_segment(a, b, p) {
            return true;
        }
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if p[0] < x {
                inside = !inside;
            }
        }
    }
    inside
}

/// Distance from `p` to the polygon's boundary, m.
pub fn boundary_distance(v: &[[f64; 2]], p: [f64; 2]) -> f64 {
    let n = v.len();
    let mut best = f64::INFINITY;
    for i in 0..n {
        best = best.min(segment_point_distance(v[i], v[(i + 1) % n], p));
    }
    best
}

/// Distance from `p` to the solid polygon (0 inside), m.
pub fn distance(v: &[[f64; 2]], p: [f64; 2]) -> f64 {
    if contains_closed(v, p) {
        0.0
    } else {
        boundary_distance(v, p)
    }
}

/// The nearest point of segment `a b` to `p`.
#[inline]
pub fn segment_closest(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> [f64; 2] {
    let e = sub(b, a);
    let l2 = e[0] * e[0] + e[1] * e[1];
    let t = if l2 > 0.0 {
        (((p[0] - a[0]) * e[0] + (p[1] - a[1]) * e[1]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    [a[0] + e[0] * t, a[1] + e[1] * t]
}

#[inline]
fn segment_point_distance(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> f64 {
    dist2(segment_closest(a, b, p), p)
}

/// Distance along the horizontal ray from `o` along the unit direction `(dx, dy)` to the
/// closed polygon, or `max_m` when it is farther; 0 when `o` is inside (`inside`, computed once
/// per scan by the caller). The exact ray-segment test on every edge, in f64.
#[inline]
pub fn ray_distance(
    v: &[[f64; 2]],
    o: [f64; 2],
    inside: bool,
    dx: f64,
    dy: f64,
    max_m: f64,
) -> f64 {
    if inside {
        return 0.0;
    }
    let n = v.len();
    let d = [dx, dy];
    let mut best = max_m;
    let mut a = sub(v[n - 1], o);
    for q in v {
        let b = sub(*q, o);
        let e = sub(b, a);
        let den = cross(d, e);
        if den != 0.0 {
            let t = cross(a, e) / den;
            let s = cross(a, d) / den;
            if t >= 0.0 && t < best && (0.0..=1.0).contains(&s) {
                best = t;
            }
        } else if cross(a, d) == 0.0 {
            // along the edge's line: the nearer end in front of the ray
            for t in [a[0] * dx + a[1] * dy, b[0] * dx + b[1] * dy] {
                if t >= 0.0 && t < best {
                    best = t;
                }
            }
        }
        a = b;
    }
    best
}

/// Whether an anticlockwise polygon turns left (or goes straight) at every vertex.
pub fn convex(v: &[[f64; 2]]) -> bool {
    let n = v.len();
    (0..n).all(|i| {
        let (a, b, c) = (v[i], v[(i + 1) % n], v[(i + 2) % n]);
        cross([b[0] - a[0], b[1] - a[1]], [c[0] - b[0], c[1] - b[1]]) >= 0.0
    })
}

/// A few convex polygons (anticlockwise) inside the anticlockwise simple polygon `v`: its
/// ear-clipping triangles, each merged into one of the last four parts across a shared edge
/// while that part stays convex. Exact: the parts' union is the polygon, and they meet only
/// along shared edges.
pub fn convex_parts(v: &[[f64; 2]]) -> Vec<Vec<usize>> {
    let mut parts: Vec<Vec<usize>> = Vec::new();
    // whether `part` with `r` inserted after its `j`-th index turns left at every corner:
    // `convex` of that polygon, computed in place
    let turns_left_with = |part: &[usize], j: usize, r: usize| {
        let m = part.len() + 1;
        let at = |k: usize| {
            let k = k % m;
            v[match k.cmp(&(j + 1)) {
                Ordering::Less => part[k],
                Ordering::Equal => r,
                Ordering::Greater => part[k - 1],
            }]
        };
        (0..m).all(|i| {
            let (a, b, c) = (at(i), at(i + 1), at(i + 2));
            cross([b[0] - a[0], b[1] - a[1]], [c[0] - b[0], c[1] - b[1]]) >= 0.0
        })
    };
    'tri: for t in triangulate(v) {
        for part in parts.iter_mut().rev().take(4) {
            for i in 0..3 {
                let (p, q, r) = (t[i], t[(i + 1) % 3], t[(i + 2) % 3]);
                let m = part.len();
                if let Some(j) = (0..m).find(|&j| part[j] == q && part[(j + 1) % m] == p)
                    && turns_left_with(part, j, r)
                {
                    part.insert(j + 1, r);
                    continue 'tri;
                }
            }
        }
        parts.push(t.to_vec());
    }
    parts
}

/// Triangles of an ear-clipping triangulation of the anticlockwise simple polygon, as vertex
/// indices (n - 2 of them). Every triangle is anticlockwise with positive area.
pub fn triangulate(v: &[[f64; 2]]) -> Vec<[usize; 3]> {
    let n = v.len();
    let mut idx: Vec<usize> = (0..n).collect();
    let mut tris = Vec::with_capacity(n.saturating_sub(2));
    let mut guard = 0usize;
    let mut i = 0usize;
    while idx.len() > 3 {
        let m = idx.len();
        let (ia, ib, ic) = (idx[(i + m - 1) % m], idx[i % m], idx[(i + 1) % m]);
        let (a, b, c) = (v[ia], v[ib], v[ic]);
        let convex = orient(a, b, c) > 0.0;
        let ear = convex
            && idx.iter().all(|&k| {
                if k == ia || k == ib || k == ic {
                    return true;
                }
                let p = v[k];
                // no other vertex inside or on the candidate ear
                !(orient(a, b, p) >= 0.0 && orient(b, c, p) >= 0.0 && orient(c, a, p) >= 0.0)
            });
        if ear {
            tris.push([ia, ib, ic]);
            idx.remove(i % m);
            guard = 0;
            if i >= idx.len() {
                i = 0;
            }
        } else {
            i = (i + 1) % m;
            guard += 1;
            if guard > 2 * m {
                // only collinear or rounding-degenerate ears remain: clip a collinear vertex
                // (a zero-area sliver) and go on
                let (ia, ib, ic) = (idx[(i + m - 1) % m], idx[i % m], idx[(i + 1) % m]);
                if orient(v[ia], v[ib], v[ic]) > 0.0 {
                    tris.push([ia, ib, ic]);
                }
                idx.remove(i % m);
                guard = 0;
                if i >= idx.len() {
                    i = 0;
                }
            }
        }
    }
    if idx.len() == 3 && orient(v[idx[0]], v[idx[1]], v[idx[2]]) > 0.0 {
        tris.push([idx[0], idx[1], idx[2]]);
    }
    tris
}

/// At most this many points, [`convex_hull`] works in buffers on the stack (the grown
/// footprints' edge rectangles and corner caps: most of a district's hulls).
const SMALL_HULL: usize = 8;

/// Anticlockwise convex hull (Andrew's monotone chain), collinear points dropped.
pub fn convex_hull(points: &[[f64; 2]]) -> Vec<[f64; 2]> {
    if points.len() <= SMALL_HULL {
        let mut p = [[0.0; 2]; SMALL_HULL];
        let mut h = [[0.0; 2]; 2 * SMALL_HULL];
        p[..points.len()].copy_from_slice(points);
        let k = hull_into(&mut p[..points.len()], &mut h);
        return h[..k].to_vec();
    }
    let mut p: Vec<[f64; 2]> = points.to_vec();
    let mut h = vec![[0.0; 2]; 2 * p.len()];
    let k = hull_into(&mut p, &mut h);
    h.truncate(k);
    h
}

/// [`convex_hull`] of `p` (sorted in place) written to `h` (at least twice `p`'s length):
/// the number of its points.
fn hull_into(p: &mut [[f64; 2]], h: &mut [[f64; 2]]) -> usize {
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    // the first of each run of equal points, as `Vec::dedup` keeps it
    let mut m = 0;
    for i in 0..p.len() {
        if m == 0 || p[i] != p[m - 1] {
            p[m] = p[i];
            m += 1;
        }
    }
    if m < 3 {
        h[..m].copy_from_slice(&p[..m]);
        return m;
    }
    // the lower chain left to right, then the upper one right to left (from `start`), each
    // point popping those it leaves on its right; each chain's last point is the other's first
    let mut len = 0;
    for upper in [false, true] {
        let start = if upper { len } else { 0 };
        for i in 0..m {
            let q = if upper { p[m - 1 - i] } else { p[i] };
            while len >= start + 2 && orient(h[len - 2], h[len - 1], q) <= 0.0 {
                len -= 1;
            }
            h[len] = q;
            len += 1;
        }
        len -= 1;
    }
    len
}

/// At most this many vertices in a [`ConvexPiece`]: an edge's rectangle has four, a corner's
/// cap at most six.
pub const MAX_PIECE_VERTICES: usize = 6;

/// A convex polygon (anticlockwise) with its bounding box: one piece of a grown footprint.
/// Held inline (no allocation of its own): a district's grown footprints are hundreds of
/// thousands of pieces, built whenever the planners meet a new clearance.
#[derive(Debug, Clone, PartialEq)]
pub struct ConvexPiece {
    vertices: [[f64; 2]; MAX_PIECE_VERTICES],
    /// Unit outward normal and offset of each edge: inside is `n . p < off`.
    planes: [([f64; 2], f64); MAX_PIECE_VERTICES],
    len: usize,
    pub bbox: Rect,
}

impl ConvexPiece {
    /// The piece of the anticlockwise convex vertices (at most [`MAX_PIECE_VERTICES`]).
    pub(crate) fn new(vertices: &[[f64; 2]]) -> Self {
        let n = vertices.len();
        assert!(
            n <= MAX_PIECE_VERTICES,
            "a convex piece has at most {MAX_PIECE_VERTICES} vertices, got {n}"
        );
        let mut piece = ConvexPiece {
            vertices: [[0.0; 2]; MAX_PIECE_VERTICES],
            planes: [([0.0; 2], 0.0); MAX_PIECE_VERTICES],
            len: n,
            bbox: bbox(vertices),
        };
        piece.vertices[..n].copy_from_slice(vertices);
        for i in 0..n {
            let (a, b) = (vertices[i], vertices[(i + 1) % n]);
            let e = sub(b, a);
            let l = e[0].hypot(e[1]);
            let nn = [e[1] / l, -e[0] / l];
            piece.planes[i] = (nn, nn[0] * a[0] + nn[1] * a[1]);
        }
        piece
    }

    /// The vertices, anticlockwise.
    #[inline]
    pub fn vertices(&self) -> &[[f64; 2]] {
        &self.vertices[..self.len]
    }

    #[inline]
    fn planes(&self) -> &[([f64; 2], f64)] {
        &self.planes[..self.len]
    }

    /// Inside by more than [`BOUNDARY_EPS_M`].
    #[inline]
    pub fn contains_strict(&self, p: [f64; 2]) -> bool {
        self.planes()
            .iter()
            .all(|(n, off)| n[0] * p[0] + n[1] * p[1] < off - BOUNDARY_EPS_M)
    }

    /// The parameter interval of segment `a + t (b - a)`, `t` in [0, 1], inside the piece shrunk
    /// by [`BOUNDARY_EPS_M`] (Cyrus-Beck), or `None`; an interval of positive length means the
    /// segment passes through the open interior.
    #[inline]
    pub fn clip_strict(&self, a: [f64; 2], b: [f64; 2]) -> Option<(f64, f64)> {
        let d = sub(b, a);
        let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
        for (n, off) in self.planes() {
            // n . (a + t d) < off - eps
            let num = off - BOUNDARY_EPS_M - (n[0] * a[0] + n[1] * a[1]);
            let den = n[0] * d[0] + n[1] * d[1];
            if den == 0.0 {
                if num <= 0.0 {
                    return None;
                }
            } else {
                let t = num / den;
                if den > 0.0 {
                    t1 = t1.min(t);
                } else {
                    t0 = t0.max(t);
                }
                if t0 >= t1 {
                    return None;
                }
            }
        }
        Some((t0, t1))
    }

    /// Whether the segment passes through the open interior (see [`ConvexPiece::clip_strict`]);
    /// a segment of zero length crosses when its point is inside.
    #[inline]
    pub fn segment_crosses(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        if a == b {
            return self.contains_strict(a);
        }
        self.clip_strict(a, b).is_some()
    }
}

/// A footprint grown by the clearance `c`, the union of
/// - one rectangle per edge: the points within `c` of the edge's line that project onto the
///   edge (on both sides of it), and
/// - one convex cap per convex corner, closing the gap between its two edges' rectangles: a
///   mitred corner (the two offset edges meet) when the edges turn by at most 90 degrees, else
///   a bevel tangent to the circle of radius `c` at the corner (two nodes, each `c tan(a / 4)`
///   beyond the offset edges' ends, for a turn of `a`).
///
/// For a box this is exactly the box grown by `c` on each side (the paper city's clearance). A
/// concave corner needs no cap: its two rectangles overlap, and the offset edges meet in a mitre.
/// The footprint's interior farther than `c` from its edges is not a piece: a segment between
/// points outside the union cannot reach it without crossing a rectangle.
#[derive(Debug, Clone, PartialEq)]
pub struct GrownPolygon {
    /// The footprint, anticlockwise.
    pub footprint: Vec<[f64; 2]>,
    pub pieces: Vec<ConvexPiece>,
    /// The convex corners of the grown outline (mitre points and bevel pairs), anticlockwise:
    /// the only places a shortest path bends.
    pub corners: Vec<[f64; 2]>,
    /// For each corner, the unit directions from it along the grown outline's two edges that
    /// meet there (back, then forward): the obstacle lies between them. The exact planner keeps
    /// only the visibility edges tangent to this wedge.
    pub corner_edges: Vec<[[f64; 2]; 2]>,
    /// Anticlockwise convex hull of `corners`; holds the whole grown footprint.
    pub hull: Vec<[f64; 2]>,
    pub bbox: Rect,
}

impl GrownPolygon {
    /// Grows the anticlockwise footprint `v` by `c` >= 0.
    pub fn new(v: &[[f64; 2]], c: f64) -> Self {
        let n = v.len();
        // each edge's unit direction, once
        let dirs: Vec<[f64; 2]> = (0..n)
            .map(|i| {
                let e = sub(v[(i + 1) % n], v[i]);
                let l = e[0].hypot(e[1]);
                [e[0] / l, e[1] / l]
            })
            .collect();
        let dir = |i: usize| dirs[i];
        // a rectangle per edge and a cap per convex corner, allocated once
        let convex_corners = (0..n)
            .filter(|&i| cross(dir((i + n - 1) % n), dir(i)) > 0.0)
            .count();
        let mut pieces = Vec::with_capacity(if c > 0.0 { n + convex_corners } else { 0 });
        let mut corners = Vec::with_capacity(n);
        let mut corner_edges = Vec::with_capacity(n);
        let normal = |d: [f64; 2]| [d[1], -d[0]]; // outward for an anticlockwise polygon
        for i in 0..n {
            let (a, b) = (v[i], v[(i + 1) % n]);
            let d = dir(i);
            let nn = normal(d);
            if c > 0.0 {
                let off = |p: [f64; 2], s: f64| [p[0] + nn[0] * c * s, p[1] + nn[1] * c * s];
                let mut rect = [off(a, -1.0), off(b, -1.0), off(b, 1.0), off(a, 1.0)];
                let mut hull = [[0.0; 2]; 8];
                let k = hull_into(&mut rect, &mut hull);
                pieces.push(ConvexPiece::new(&hull[..k]));
            }
        }
        for i in 0..n {
            let p = v[i];
            let d1 = dir((i + n - 1) % n);
            let d2 = dir(i);
            let turn = cross(d1, d2);
            let cosang = d1[0] * d2[0] + d1[1] * d2[1];
            if turn <= 0.0 {
                // a concave or straight corner: no node (a straight one when c = 0 neither)
                continue;
            }
            let (n1, n2) = (normal(d1), normal(d2));
            let back = [-d1[0], -d1[1]];
            if c == 0.0 {
                corners.push(p);
                corner_edges.push([back, d2]);
                continue;
            }
            let at = |q: [f64; 2], m: [f64; 2], s: f64| [q[0] + m[0] * s, q[1] + m[1] * s];
            // at most six points: on the stack
            let mut cap = [[0.0; 2]; 6];
            let mut caps = 4;
            cap[..4].copy_from_slice(&[at(p, n1, c), at(p, n2, c), at(p, n1, -c), at(p, n2, -c)]);
            if cosang >= -1e-12 {
                // turn <= 90 degrees: mitre, the offset edges' intersection
                let k = c / (1.0 + n1[0] * n2[0] + n1[1] * n2[1]);
                let m = [p[0] + (n1[0] + n2[0]) * k, p[1] + (n1[1] + n2[1]) * k];
                corners.push(m);
                corner_edges.push([back, d2]);
                cap[caps] = m;
                caps += 1;
            } else {
                let alpha = turn.atan2(cosang);
                let t = c * (alpha / 4.0).tan();
                let b1 = at(at(p, n1, c), d1, t);
                let b2 = at(at(p, n2, c), d2, -t);
                let e = sub(b2, b1);
                let l = e[0].hypot(e[1]);
                let e = if l > 0.0 { [e[0] / l, e[1] / l] } else { d2 };
                corners.push(b1);
                corners.push(b2);
                corner_edges.push([back, e]);
                corner_edges.push([[-e[0], -e[1]], d2]);
                cap[caps] = b1;
                cap[caps + 1] = b2;
                caps += 2;
            }
            let mut hull = [[0.0; 2]; 12];
            let k = hull_into(&mut cap[..caps], &mut hull);
            pieces.push(ConvexPiece::new(&hull[..k]));
        }
        let hull = convex_hull(&corners);
        let mut bb = bbox(v);
        for pc in &pieces {
            bb.x0 = bb.x0.min(pc.bbox.x0);
            bb.y0 = bb.y0.min(pc.bbox.y0);
            bb.x1 = bb.x1.max(pc.bbox.x1);
            bb.y1 = bb.y1.max(pc.bbox.y1);
        }
        GrownPolygon {
            footprint: v.to_vec(),
            pieces,
            corners,
            corner_edges,
            hull,
            bbox: bb,
        }
    }

    /// Whether `p` is strictly inside the grown footprint (inside a piece by more than
    /// [`BOUNDARY_EPS_M`], or inside the footprint itself).
    #[inline]
    pub fn contains_strict(&self, p: [f64; 2]) -> bool {
        let b = &self.bbox;
        if p[0] <= b.x0 || p[0] >= b.x1 || p[1] <= b.y0 || p[1] >= b.y1 {
            return false;
        }
        self.pieces.iter().any(|pc| {
            let q = &pc.bbox;
            p[0] > q.x0 && p[0] < q.x1 && p[1] > q.y0 && p[1] < q.y1 && pc.contains_strict(p)
        }) || (contains_closed(&self.footprint, p)
            && boundary_distance(&self.footprint, p) > BOUNDARY_EPS_M)
    }

    /// Whether the segment passes through the grown footprint's open interior. Both ends are
    /// expected outside it (the callers test them with [`GrownPolygon::contains_strict`]).
    #[inline]
    pub fn segment_crosses(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        let bb = &self.bbox;
        if a[0].max(b[0]) <= bb.x0
            || a[0].min(b[0]) >= bb.x1
            || a[1].max(b[1]) <= bb.y0
            || a[1].min(b[1]) >= bb.y1
        {
            return false;
        }
        if bb.beside_line(a, b) {
            return false;
        }
        for pc in &self.pieces {
            let q = &pc.bbox;
            if a[0].max(b[0]) <= q.x0
                || a[0].min(b[0]) >= q.x1
                || a[1].max(b[1]) <= q.y0
                || a[1].min(b[1]) >= q.y1
                || q.beside_line(a, b)
            {
                continue;
            }
            if pc.segment_crosses(a, b) {
                return true;
            }
        }
        self.pieces.is_empty() && self.footprint_crosses(a, b)
    }

    /// With no clearance (no pieces): whether the segment passes through the footprint's open
    /// interior: it crosses an edge properly, or a piece of it between boundary points lies
    /// inside.
    fn footprint_crosses(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        let mut ts = Vec::new();
        self.footprint_params(a, b, &mut ts);
        ts.windows(2).any(|w| {
            let t = 0.5 * (w[0] + w[1]);
            let m = [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t];
            w[1] > w[0]
                && contains_closed(&self.footprint, m)
                && boundary_distance(&self.footprint, m) > BOUNDARY_EPS_M
        })
    }

    /// 0, 1 and the parameters where segment `a b` meets the footprint's edges (within
    /// [`EDGE_PARAM_TOL`] of an edge's ends), sorted, in `ts` (cleared first).
    fn footprint_params(&self, a: [f64; 2], b: [f64; 2], ts: &mut Vec<f64>) {
        let v = &self.footprint;
        let n = v.len();
        let d = sub(b, a);
        ts.clear();
        ts.extend([0.0, 1.0]);
        for i in 0..n {
            let (p, q) = (v[i], v[(i + 1) % n]);
            let e = sub(q, p);
            let den = cross(d, e);
            let w = sub(p, a);
            if den != 0.0 {
                let t = cross(w, e) / den;
                let s = cross(w, d) / den;
                // an edge met at its vertex may give an `s` a rounding outside [0, 1]: the
                // parameter is kept (one more split point only adds a middle to test)
                if (0.0..=1.0).contains(&t) && (-EDGE_PARAM_TOL..=1.0 + EDGE_PARAM_TOL).contains(&s)
                {
                    ts.push(t);
                }
            } else if cross(w, d) == 0.0 {
                let l2 = d[0] * d[0] + d[1] * d[1];
                if l2 > 0.0 {
                    for r in [p, q] {
                        let t = ((r[0] - a[0]) * d[0] + (r[1] - a[1]) * d[1]) / l2;
                        if (0.0..=1.0).contains(&t) {
                            ts.push(t);
                        }
                    }
                }
            }
        }
        ts.sort_by(f64::total_cmp);
    }

    /// Length of segment `a b` inside the grown footprint, m: the union of its intervals in the
    /// pieces and in the footprint itself.
    pub fn length_inside(&self, a: [f64; 2], b: [f64; 2]) -> f64 {
        let bb = &self.bbox;
        if a[0].max(b[0]) <= bb.x0
            || a[0].min(b[0]) >= bb.x1
            || a[1].max(b[1]) <= bb.y0
            || a[1].min(b[1]) >= bb.y1
            || bb.beside_line(a, b)
        {
            return 0.0;
        }
        // the intervals and the edge parameters in this thread's scratch vectors: the
        // metaheuristics' cost calls this for every polygon near every leg
        LENGTH_SCRATCH.with_borrow_mut(|(iv, ts)| {
            iv.clear();
            iv.extend(self.pieces.iter().filter_map(|pc| pc.clip_strict(a, b)));
            self.footprint_params(a, b, ts);
            for w in ts.windows(2) {
                let t = 0.5 * (w[0] + w[1]);
                let m = [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t];
                if w[1] > w[0] && contains_closed(&self.footprint, m) {
                    iv.push((w[0], w[1]));
                }
            }
            union_length(iv) * dist2(a, b)
        })
    }

    /// The first parameter `t` in [0, 1] at which segment `a b` enters the grown footprint, if it
    /// crosses it.
    pub fn entry(&self, a: [f64; 2], b: [f64; 2]) -> Option<f64> {
        if !self.segment_crosses(a, b) {
            return None;
        }
        let mut t = f64::INFINITY;
        for pc in &self.pieces {
            if let Some((t0, _)) = pc.clip_strict(a, b) {
                t = t.min(t0);
            }
        }
        Some(if t.is_finite() { t } else { 0.0 })
    }

    /// The grown corner nearest to `p`.
    pub fn nearest_corner(&self, p: [f64; 2]) -> [f64; 2] {
        let mut best = self.corners[0];
        for &c in &self.corners {
            if dist2(c, p) < dist2(best, p) {
                best = c;
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// The hull as it was written before it worked on the stack: the sorted points in a
    /// vector, deduplicated, the chains pushed and popped.
    fn hull_reference(points: &[[f64; 2]]) -> Vec<[f64; 2]> {
        let mut p: Vec<[f64; 2]> = points.to_vec();
        p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
        p.dedup();
        if p.len() < 3 {
            return p;
        }
        let mut h: Vec<[f64; 2]> = Vec::new();
        let chain = |h: &mut Vec<[f64; 2]>, q: [f64; 2], start: usize| {
            while h.len() >= start + 2 && orient(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                h.pop();
            }
            h.push(q);
        };
        for &q in &p {
            chain(&mut h, q, 0);
        }
        h.pop();
        let start = h.len();
        for &q in p.iter().rev() {
            chain(&mut h, q, start);
        }
        h.pop();
        h
    }

    #[test]
    fn hull_is_the_reference_bit_for_bit() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for case in 0..20_000 {
            let n = 1 + case % 14;
            // a coarse lattice for duplicates and collinear points, signed zeros included
            let pts: Vec<[f64; 2]> = (0..n)
                .map(|_| {
                    let mut q = |k: u32| {
                        if case % 2 == 0 {
                            let v = rng.random_range(0..k) as f64 - 1.0;
                            if v == 0.0 && rng.random_bool(0.5) {
                                -0.0
                            } else {
                                v
                            }
                        } else {
                            rng.random_range(-1e3..1e3)
                        }
                    };
                    [q(3), q(3)]
                })
                .collect();
            let (got, want) = (convex_hull(&pts), hull_reference(&pts));
            let bits = |v: &[[f64; 2]]| -> Vec<[u64; 2]> {
                v.iter().map(|p| [p[0].to_bits(), p[1].to_bits()]).collect()
            };
            assert_eq!(bits(&got), bits(&want), "{pts:?}");
        }
    }

    #[test]
    fn convex_parts_keep_the_merge_of_cloned_parts() {
        // the parts as they were found before the merge test worked in place: each candidate
        // cloned with the vertex inserted, then tested for convexity
        let reference = |v: &[[f64; 2]]| {
            let mut parts: Vec<Vec<usize>> = Vec::new();
            let turns_left =
                |part: &[usize]| convex(&part.iter().map(|&i| v[i]).collect::<Vec<_>>());
            'tri: for t in triangulate(v) {
                for part in parts.iter_mut().rev().take(4) {
                    for i in 0..3 {
                        let (p, q, r) = (t[i], t[(i + 1) % 3], t[(i + 2) % 3]);
                        let m = part.len();
                        if let Some(j) = (0..m).find(|&j| part[j] == q && part[(j + 1) % m] == p) {
                            let mut grown = part.clone();
                            grown.insert(j + 1, r);
                            if turns_left(&grown) {
                                *part = grown;
                                continue 'tri;
                            }
                        }
                    }
                }
                parts.push(t.to_vec());
            }
            parts
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut concave = 0;
        for _ in 0..2_000 {
            // a star-shaped polygon: random radii at increasing angles (anticlockwise, simple)
            let n = rng.random_range(4..24);
            let v: Vec<[f64; 2]> = (0..n)
                .map(|k| {
                    let a =
                        std::f64::consts::TAU * (k as f64 + rng.random_range(0.0..0.8)) / n as f64;
                    let r = rng.random_range(5.0..40.0);
                    [r * a.cos(), r * a.sin()]
                })
                .collect();
            concave += usize::from(!convex(&v));
            assert_eq!(convex_parts(&v), reference(&v), "{v:?}");
        }
        assert!(concave > 1_000, "{concave} concave polygons");
    }

    #[test]
    fn grown_box_is_the_grown_rect() {
        let v = [[0.0, 0.0], [10.0, 0.0], [10.0, 5.0], [0.0, 5.0]];
        let g = GrownPolygon::new(&v, 2.0);
        let mut c = g.corners.clone();
        c.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
        let want = [[-2.0, -2.0], [-2.0, 7.0], [12.0, -2.0], [12.0, 7.0]];
        for (a, b) in c.iter().zip(want) {
            assert!(dist2(*a, b) < 1e-12, "{c:?}");
        }
        assert!(g.contains_strict([5.0, 2.5]));
        assert!(g.contains_strict([-1.9, 6.9]));
        assert!(!g.contains_strict([-2.0, 3.0]));
        assert!(!g.segment_crosses([-2.0, -2.0], [12.0, -2.0])); // along the grown edge
        assert!(g.segment_crosses([-3.0, 3.0], [13.0, 3.0]));
        assert!((g.length_inside([-3.0, 3.0], [13.0, 3.0]) - 14.0).abs() < 1e-6);
    }

    #[test]
    fn normalise_and_refuse() {
        let cw = [[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
        let v = normalize_footprint(&cw, 1e6).unwrap();
        assert_eq!(v.len(), 4);
        assert!(signed_area2(&v) > 0.0);
        assert!(
            normalize_footprint(&[[0.0, 0.0], [1.0, 1.0]], 1e6)
                .unwrap_err()
                .contains("at least 3")
        );
        assert!(
            normalize_footprint(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]], 1e6)
                .unwrap_err()
                .contains("zero area")
        );
        let bow = [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]];
        assert!(
            normalize_footprint(&bow, 1e6)
                .unwrap_err()
                .contains("self-intersecting")
        );
        assert!(
            normalize_footprint(&[[0.0, 0.0], [f64::NAN, 1.0], [2.0, 0.0]], 1e6)
                .unwrap_err()
                .contains("finite")
        );
    }

    #[test]
    fn triangulation_covers_the_area() {
        let l = [
            [0.0, 0.0],
            [10.0, 0.0],
            [10.0, 3.0],
            [3.0, 3.0],
            [3.0, 10.0],
            [0.0, 10.0],
        ];
        let t = triangulate(&l);
        assert_eq!(t.len(), 4);
        let area: f64 = t
            .iter()
            .map(|t| signed_area2(&[l[t[0]], l[t[1]], l[t[2]]]))
            .sum();
        assert!((area - signed_area2(&l)).abs() < 1e-9);
    }

    #[test]
    fn ray_into_a_concave_polygon() {
        let l = [
            [0.0, 0.0],
            [10.0, 0.0],
            [10.0, 3.0],
            [3.0, 3.0],
            [3.0, 10.0],
            [0.0, 10.0],
        ];
        // from (8, 8) towards -x: misses the arm of the L above y = 3 until x = 3
        let d = ray_distance(&l, [8.0, 8.0], false, -1.0, 0.0, 100.0);
        assert!((d - 5.0).abs() < 1e-12);
        let d = ray_distance(&l, [8.0, 8.0], false, 0.0, -1.0, 100.0);
        assert!((d - 5.0).abs() < 1e-12);
        assert_eq!(ray_distance(&l, [8.0, 8.0], false, 1.0, 0.0, 100.0), 100.0);
    }
}
