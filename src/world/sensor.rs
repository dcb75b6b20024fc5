//! The drone's 3-D range sensors (docs/sensors.md): rings of lidar rays at stated elevations,
//! and a forward pinhole depth camera. Both cast exact rays, in f64, against the buildings
//! (boxes by the slab test, polygon prisms by the height slab and the exact ray-edge test of
//! [`polygon::ray_distance`]) and the ground plane z = [`GROUND_Z_M`], solid (0 from inside).
//!
//! The camera does not cast one ray per pixel against every building: per frame it takes the
//! buildings within range (the env's [`Nearby`] cache), sorts them by distance, and for each
//! one tests only the pixels inside the screen rectangle its box projects to, against the
//! pixels' current nearest depth (a z-buffer of exact distances). The ground is analytic per
//! pixel. The per-pixel directions in the camera frame are made once per configuration.

use std::cell::RefCell;

use super::collision::{Nearby, World};
use super::polygon;

/// Height of the ground plane the sensors see, m.
pub const GROUND_Z_M: f64 = 0.0;

/// Largest image side, pixels.
pub const MAX_IMAGE_SIDE: usize = 1024;
/// Field of view bounds, degrees (exclusive).
pub const MAX_FOV_DEG: f64 = 170.0;

/// A 3x3 rotation, row-major: `m[i][j]`, world = m * local.
pub type Rot = [[f64; 3]; 3];

/// Body to world: `Rz(yaw) Ry(pitch) Rx(roll)`, the rotation of the dynamics (docs/model.md:
/// the thrust along its third column).
pub fn body_rotation(roll: f64, pitch: f64, yaw: f64) -> Rot {
    let (sf, cf) = roll.sin_cos();
    let (st, ct) = pitch.sin_cos();
    let (sp, cp) = yaw.sin_cos();
    [
        [ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
        [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
        [-st, sf * ct, cf * ct],
    ]
}

/// Heading to world: `Rz(yaw)`.
pub fn yaw_rotation(yaw: f64) -> Rot {
    let (sp, cp) = yaw.sin_cos();
    [[cp, -sp, 0.0], [sp, cp, 0.0], [0.0, 0.0, 1.0]]
}

#[inline(always)]
fn apply(m: &Rot, v: [f64; 3]) -> [f64; 3] {
    [
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    ]
}

fn mul(a: &Rot, b: &Rot) -> Rot {
    let mut m = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    m
}

/// The unit direction of a ray at `elevation` and `azimuth` (rad) in its frame (x forward,
/// y left, z up).
pub fn ring_direction(elevation: f64, azimuth: f64) -> [f64; 3] {
    let (se, ce) = elevation.sin_cos();
    let (sa, ca) = azimuth.sin_cos();
    [ce * ca, ce * sa, se]
}

/// A pinhole camera's geometry: `width` x `height` pixels, horizontal field of view
/// `fov_deg`, optical axis pitched up by `pitch_deg` from the body's forward axis (negative
/// looks down), square pixels. Pixel (row i, column j) looks through its centre: row 0 at the
/// top, column 0 on the left.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraModel {
    pub width: usize,
    pub height: usize,
    pub fov_deg: f64,
    pub pitch_deg: f64,
    /// Focal length, pixels: `width / 2 / tan(fov / 2)`.
    pub focal_px: f64,
    /// Unit direction of each pixel's ray in the camera frame (forward, left, up), row-major.
    pub dirs: Vec<[f64; 3]>,
    /// Camera (forward, left, up) to body.
    pub mount: Rot,
    /// Pixel (i, j)'s ray is along (1, left[j], up[i]) in the camera frame, of length
    /// `length[i * width + j]` (f32: what the frame's inner loops read).
    left: Vec<f32>,
    up: Vec<f32>,
    length: Vec<f32>,
}

impl CameraModel {
    pub fn new(width: usize, height: usize, fov_deg: f64, pitch_deg: f64) -> Self {
        let focal_px = width as f64 / 2.0 / (fov_deg.to_radians() / 2.0).tan();
        let mut dirs = Vec::with_capacity(width * height);
        let mut length = Vec::with_capacity(width * height);
        let left: Vec<f64> = (0..width)
            .map(|j| -(j as f64 + 0.5 - width as f64 / 2.0) / focal_px)
            .collect();
        let up: Vec<f64> = (0..height)
            .map(|i| -(i as f64 + 0.5 - height as f64 / 2.0) / focal_px)
            .collect();
        for &u in &up {
            for &l in &left {
                let n = (1.0 + l * l + u * u).sqrt();
                dirs.push([1.0 / n, l / n, u / n]);
                length.push(n as f32);
            }
        }
        let (left, up) = (
            left.iter().map(|&v| v as f32).collect(),
            up.iter().map(|&v| v as f32).collect(),
        );
        let (sp, cp) = pitch_deg.to_radians().sin_cos();
        // columns: forward (cos p, 0, sin p), left (0, 1, 0), up (-sin p, 0, cos p)
        let mount = [[cp, 0.0, -sp], [0.0, 1.0, 0.0], [sp, 0.0, cp]];
        CameraModel {
            width,
            height,
            fov_deg,
            pitch_deg,
            focal_px,
            dirs,
            mount,
            left,
            up,
            length,
        }
    }

    /// Camera to world for a drone at attitude (roll, pitch, yaw).
    pub fn to_world(&self, roll: f64, pitch: f64, yaw: f64) -> Rot {
        mul(&body_rotation(roll, pitch, yaw), &self.mount)
    }

    /// The world direction of pixel `p` (row-major index) for camera-to-world `m`.
    pub fn world_direction(&self, m: &Rot, p: usize) -> [f64; 3] {
        apply(m, self.dirs[p])
    }
}

/// One building in range of a scan, relative to its origin.
#[derive(Debug, Clone, Copy)]
struct Target {
    lo: [f64; 3],
    hi: [f64; 3],
    /// Distance from the origin to the box, m.
    near: f64,
    /// Building index, when it is a polygon prism.
    polygon: Option<u32>,
}

#[derive(Default)]
struct Scratch {
    targets: Vec<Target>,
    /// Per pixel: the inverse of the world direction's components, in f32 (relative error
    /// 1e-7: micrometres at the range; docs/sensors.md).
    ix: Vec<f32>,
    iy: Vec<f32>,
    iz: Vec<f32>,
    /// Per pixel: the nearest distance so far, m (the z-buffer).
    zbuf: Vec<f32>,
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

/// Entry distance of the ray `d` (inverse `inv`) into the closed box `[lo, hi]` (relative to
/// the ray's origin) if nearer than `best`, else `best`. 0 from inside.
#[inline(always)]
fn hit_box(lo: &[f64; 3], hi: &[f64; 3], d: &[f64; 3], inv: &[f64; 3], best: f64) -> f64 {
    // plain comparisons, not f64::min / max (their NaN rules cost a blend each; no value
    // here is NaN: an axis the ray is parallel to is decided by the origin's side)
    let (mut tmin, mut tmax) = (0.0_f64, best);
    macro_rules! axis {
        ($a:expr) => {
            if d[$a] == 0.0 {
                if lo[$a] > 0.0 || hi[$a] < 0.0 {
                    return best;
                }
            } else {
                let (t0, t1) = (lo[$a] * inv[$a], hi[$a] * inv[$a]);
                let (n, f) = if t0 < t1 { (t0, t1) } else { (t1, t0) };
                tmin = if n > tmin { n } else { tmin };
                tmax = if f < tmax { f } else { tmax };
            }
        };
    }
    axis!(0);
    axis!(1);
    axis!(2);
    if tmin <= tmax && tmin < best {
        tmin
    } else {
        best
    }
}

/// The slab test of the box `[lo, hi]` (relative to the origin) on a row of pixels, from their
/// inverse directions (finite: see `depth_image`), keeping the nearer of each pixel's entry
/// distance and its z-buffer value. Branch-free, so that it is vectorised.
#[inline(always)]
fn slab_row(lo: &[f32; 3], hi: &[f32; 3], ix: &[f32], iy: &[f32], iz: &[f32], z: &mut [f32]) {
    let n = z.len();
    let (ix, iy, iz) = (&ix[..n], &iy[..n], &iz[..n]);
    for j in 0..n {
        let best = z[j];
        let (ax, bx) = (lo[0] * ix[j], hi[0] * ix[j]);
        let (ay, by) = (lo[1] * iy[j], hi[1] * iy[j]);
        let (az, bz) = (lo[2] * iz[j], hi[2] * iz[j]);
        let nx = if ax < bx { ax } else { bx };
        let fx = if ax < bx { bx } else { ax };
        let ny = if ay < by { ay } else { by };
        let fy = if ay < by { by } else { ay };
        let nz = if az < bz { az } else { bz };
        let fz = if az < bz { bz } else { az };
        let mut tmin = if nx > 0.0 { nx } else { 0.0 };
        tmin = if ny > tmin { ny } else { tmin };
        tmin = if nz > tmin { nz } else { tmin };
        let mut tmax = if fx < best { fx } else { best };
        tmax = if fy < tmax { fy } else { tmax };
        tmax = if fz < tmax { fz } else { tmax };
        z[j] = if tmin <= tmax && tmin < best {
            tmin
        } else {
            best
        };
    }
}

/// Entry distance of the ray `d` from `o` (world) into the prism over the anticlockwise
/// footprint `v` between heights `base` and `top`, if nearer than `best`: the ray's interval
/// in the height slab, then the first point of it inside the footprint (the start if it is
/// inside, else the first edge crossing, exact in 2-D).
#[inline]
fn hit_prism(v: &[[f64; 2]], base: f64, top: f64, o: &[f64; 3], d: &[f64; 3], best: f64) -> f64 {
    let (mut t0, mut t1) = (0.0_f64, best);
    if d[2] == 0.0 {
        if o[2] < base || o[2] > top {
            return best;
        }
    } else {
        let (mut a, mut b) = ((base - o[2]) / d[2], (top - o[2]) / d[2]);
        if a > b {
            std::mem::swap(&mut a, &mut b);
        }
        t0 = t0.max(a);
        t1 = t1.min(b);
    }
    if t0 > t1 {
        return best;
    }
    let p = [o[0] + d[0] * t0, o[1] + d[1] * t0];
    if polygon::contains_closed(v, p) {
        return t0.min(best);
    }
    let h = d[0].hypot(d[1]);
    if h == 0.0 {
        return best;
    }
    let span = (t1 - t0) * h;
    let s = polygon::ray_distance(v, p, false, d[0] / h, d[1] / h, span);
    if s < span {
        (t0 + s / h).min(best)
    } else {
        best
    }
}

/// Distance along the unit ray `d` from height `oz` to the ground, or `best`.
#[inline(always)]
fn hit_ground(oz: f64, d: &[f64; 3], best: f64) -> f64 {
    let h = oz - GROUND_Z_M;
    if h < 0.0 {
        return 0.0; // below the ground
    }
    if d[2] < 0.0 {
        (-h / d[2]).min(best)
    } else {
        best
    }
}

impl World {
    /// Fills `targets` with the buildings within `range_m` of `origin` (3-D distance to the
    /// box), relative to it, nearest first. False for an origin the cache cannot serve (not
    /// finite).
    fn targets_in_range(
        &self,
        origin: [f64; 3],
        range_m: f64,
        nearby: &mut Nearby,
        targets: &mut Vec<Target>,
    ) -> bool {
        targets.clear();
        if !origin.iter().all(|v| v.is_finite()) {
            return false;
        }
        let r = range_m;
        let lo = origin.map(|c| c - r);
        let hi = origin.map(|c| c + r);
        let Some(cands) = self.nearby_candidates(origin, r, &lo, &hi, nearby) else {
            return false;
        };
        for &k in cands {
            let (blo, bhi) = self.building_box(k as usize);
            let l = [blo[0] - origin[0], blo[1] - origin[1], blo[2] - origin[2]];
            let h = [bhi[0] - origin[0], bhi[1] - origin[1], bhi[2] - origin[2]];
            let mut d2 = 0.0;
            for a in 0..3 {
                let g = l[a].max(-h[a]).max(0.0);
                d2 += g * g;
            }
            if d2 > r * r {
                continue;
            }
            let polygon = self.building_polygon(k as usize).map(|_| k);
            targets.push(Target {
                lo: l,
                hi: h,
                near: d2.sqrt(),
                polygon,
            });
        }
        targets.sort_by(|a, b| a.near.total_cmp(&b.near));
        true
    }

    #[inline(always)]
    fn cast_targets(
        &self,
        targets: &[Target],
        origin: &[f64; 3],
        d: &[f64; 3],
        inv: &[f64; 3],
        mut best: f64,
    ) -> f64 {
        for t in targets {
            if t.near >= best {
                break; // sorted: no later one is nearer
            }
            best = match t.polygon {
                None => hit_box(&t.lo, &t.hi, d, inv, best),
                Some(k) => self.prism_hit(k as usize, origin, d, best, t),
            };
        }
        best
    }

    #[inline(never)]
    fn prism_hit(&self, k: usize, origin: &[f64; 3], d: &[f64; 3], best: f64, t: &Target) -> f64 {
        let inv = [1.0 / d[0], 1.0 / d[1], 1.0 / d[2]];
        if hit_box(&t.lo, &t.hi, d, &inv, best) >= best {
            return best; // its bounding box is not nearer
        }
        let v = self.building_polygon(k).expect("a polygon building");
        let (lo, hi) = self.building_box(k);
        hit_prism(v, lo[2], hi[2], origin, d, best)
    }

    /// One exact ray from `origin` along the unit `dir` (world): the distance to the nearest
    /// building or the ground, at most `range_m`. The reference the scans agree with.
    pub fn sensor_ray(
        &self,
        origin: [f64; 3],
        dir: [f64; 3],
        range_m: f64,
        nearby: &mut Nearby,
    ) -> f64 {
        SCRATCH.with_borrow_mut(|s| {
            if !self.targets_in_range(origin, range_m, nearby, &mut s.targets) {
                return range_m;
            }
            let inv = dir.map(|c| 1.0 / c);
            let best = hit_ground(origin[2], &dir, range_m);
            self.cast_targets(&s.targets, &origin, &dir, &inv, best)
        })
    }

    /// A scan of rays `dirs` (unit, in a frame that `m` turns into the world's) from `origin`:
    /// `out[k]` gets ray k's distance to the nearest building or the ground over `range_m`,
    /// in [0, 1] (1: nothing within range).
    pub fn ring_scan(
        &self,
        origin: [f64; 3],
        m: &Rot,
        dirs: &[[f64; 3]],
        range_m: f64,
        out: &mut [f32],
        nearby: &mut Nearby,
    ) {
        SCRATCH.with_borrow_mut(|s| {
            let ok = self.targets_in_range(origin, range_m, nearby, &mut s.targets)
                && m.iter().flatten().all(|v| v.is_finite());
            for (k, local) in dirs.iter().enumerate() {
                if !ok {
                    out[k] = 1.0;
                    continue;
                }
                let d = apply(m, *local);
                let inv = d.map(|c| 1.0 / c);
                let best = hit_ground(origin[2], &d, range_m);
                let best = self.cast_targets(&s.targets, &origin, &d, &inv, best);
                out[k] = ((best / range_m) as f32).clamp(0.0, 1.0);
            }
        })
    }

    /// The depth image of `cam` at `origin` with camera-to-world `m`: `out[p]` (row-major)
    /// gets pixel p's distance along its ray to the nearest building or the ground, m, at most
    /// `range_m`. Each building in range is tested only on the pixels of its box's screen
    /// rectangle (all of them for a box reaching behind the camera), nearest building first.
    pub fn depth_image(
        &self,
        origin: [f64; 3],
        m: &Rot,
        cam: &CameraModel,
        range_m: f64,
        out: &mut [f32],
        nearby: &mut Nearby,
    ) {
        let n = cam.width * cam.height;
        let r = range_m;
        SCRATCH.with_borrow_mut(|s| {
            let Scratch {
                targets,
                ix,
                iy,
                iz,
                zbuf,
            } = s;
            let ok = self.targets_in_range(origin, r, nearby, targets)
                && m.iter().flatten().all(|v| v.is_finite());
            if !ok {
                out[..n].fill(r as f32);
                return;
            }
            for v in [&mut *ix, &mut *iy, &mut *iz, &mut *zbuf] {
                v.resize(n, 0.0);
            }
            let (ix, iy, iz, zbuf) = (&mut ix[..n], &mut iy[..n], &mut iz[..n], &mut zbuf[..n]);
            // the inverse directions, row by row: pixel (i, j)'s unnormalised world direction
            // is m (1, left j, up i) = a + left j b + up i c, its length that of (1, left j,
            // up i); in f32, in loops simple enough to be vectorised. A component below 1e-30
            // (0 included) is taken as 1e-30: its inverse stays finite (the slab test needs no
            // branch for a parallel ray), and the ray moves 3e-29 m off its line over 30 m.
            let col = |k: usize| [m[0][k] as f32, m[1][k] as f32, m[2][k] as f32];
            let (a, b, c) = (col(0), col(1), col(2));
            let w = cam.width;
            for (i, &u) in cam.up.iter().enumerate() {
                let row = i * w..(i + 1) * w;
                let len = &cam.length[row.clone()];
                for (axis, out) in [
                    &mut ix[row.clone()],
                    &mut iy[row.clone()],
                    &mut iz[row.clone()],
                ]
                .into_iter()
                .enumerate()
                {
                    let base = a[axis] + u * c[axis];
                    let ba = b[axis];
                    for ((o, &l), &n) in out.iter_mut().zip(cam.left.iter()).zip(len.iter()) {
                        let d = base + l * ba;
                        let d = if d.abs() < 1e-30 {
                            if d < 0.0 { -1e-30 } else { 1e-30 }
                        } else {
                            d
                        };
                        *o = n / d;
                    }
                }
            }
            let height = (origin[2] - GROUND_Z_M) as f32;
            let rf = r as f32;
            if height < 0.0 {
                zbuf.fill(0.0); // below the ground
            } else {
                for (z, &i) in zbuf.iter_mut().zip(iz.iter()) {
                    let t = -height * i;
                    *z = if i < 0.0 && t < rf { t } else { rf };
                }
            }
            let (w, h) = (cam.width, cam.height);
            let f = cam.focal_px;
            // the camera's axes in the world: forward, left, up (columns of m)
            let ax = [
                [m[0][0], m[1][0], m[2][0]],
                [m[0][1], m[1][1], m[2][1]],
                [m[0][2], m[1][2], m[2][2]],
            ];
            for t in targets.iter() {
                let inside = (0..3).all(|a| t.lo[a] <= 0.0 && 0.0 <= t.hi[a]);
                let (mut c0, mut c1, mut r0, mut r1) = (0usize, w - 1, 0usize, h - 1);
                if !inside {
                    let (mut fmin, mut fmax) = (f64::INFINITY, f64::NEG_INFINITY);
                    let (mut umin, mut umax, mut vmin, mut vmax) = (
                        f64::INFINITY,
                        f64::NEG_INFINITY,
                        f64::INFINITY,
                        f64::NEG_INFINITY,
                    );
                    for c in 0..8 {
                        let q = [
                            if c & 1 == 0 { t.lo[0] } else { t.hi[0] },
                            if c & 2 == 0 { t.lo[1] } else { t.hi[1] },
                            if c & 4 == 0 { t.lo[2] } else { t.hi[2] },
                        ];
                        let a = q[0] * ax[0][0] + q[1] * ax[0][1] + q[2] * ax[0][2];
                        let b = q[0] * ax[1][0] + q[1] * ax[1][1] + q[2] * ax[1][2];
                        let e = q[0] * ax[2][0] + q[1] * ax[2][1] + q[2] * ax[2][2];
                        fmin = fmin.min(a);
                        fmax = fmax.max(a);
                        if a > 0.0 {
                            let (u, v) = (w as f64 / 2.0 - f * b / a, h as f64 / 2.0 - f * e / a);
                            umin = umin.min(u);
                            umax = umax.max(u);
                            vmin = vmin.min(v);
                            vmax = vmax.max(v);
                        }
                    }
                    if fmax <= 0.0 {
                        continue; // behind the camera
                    }
                    if fmin > 1e-9 * (1.0 + fmax.abs()) {
                        // every corner in front: the box's picture lies in the corners' hull;
                        // pixel j's centre is at j + 0.5, one pixel of margin for rounding
                        let lo_idx = |x: f64| ((x - 1.5).floor().max(0.0)) as usize;
                        let hi_idx = |x: f64, n: usize| -> Option<usize> {
                            let k = (x + 0.5).floor();
                            if k < 0.0 {
                                None
                            } else {
                                Some((k as usize).min(n - 1))
                            }
                        };
                        if umin > w as f64 + 1.0 || vmin > h as f64 + 1.0 {
                            continue;
                        }
                        let (Some(cm), Some(rm)) = (hi_idx(umax, w), hi_idx(vmax, h)) else {
                            continue;
                        };
                        c0 = lo_idx(umin);
                        r0 = lo_idx(vmin);
                        c1 = cm;
                        r1 = rm;
                        if c0 > c1 || r0 > r1 {
                            continue;
                        }
                    }
                }
                let near = t.near as f32;
                match t.polygon {
                    None => {
                        let lo = t.lo.map(|v| v as f32);
                        let hi = t.hi.map(|v| v as f32);
                        let _ = near;
                        for i in r0..=r1 {
                            let (a, b) = (i * w + c0, i * w + c1 + 1);
                            slab_row(&lo, &hi, &ix[a..b], &iy[a..b], &iz[a..b], &mut zbuf[a..b]);
                        }
                    }
                    Some(k) => {
                        for i in r0..=r1 {
                            let row = i * w;
                            for p in row + c0..=row + c1 {
                                let best = zbuf[p];
                                if near >= best {
                                    continue;
                                }
                                let d = apply(m, cam.dirs[p]);
                                zbuf[p] =
                                    self.prism_hit(k as usize, &origin, &d, best as f64, t) as f32;
                            }
                        }
                    }
                }
            }
            for (o, z) in out[..n].iter_mut().zip(zbuf.iter()) {
                *o = z.clamp(0.0, rf);
            }
        })
    }
}

/// Distance along the unit direction `d` from `o` to the ball of centre `c` and radius
/// `radius_m` when it is met before `best`, else `best`; 0 from inside the ball. The entry
/// root of `|o + t d - c|^2 = r^2` in its stable form (`t = c / q` beside `t = q`).
#[inline]
pub fn ray_ball(o: [f64; 3], d: [f64; 3], c: [f64; 3], radius_m: f64, best: f64) -> f64 {
    let m = [o[0] - c[0], o[1] - c[1], o[2] - c[2]];
    let b = m[0] * d[0] + m[1] * d[1] + m[2] * d[2];
    let cc = m[0] * m[0] + m[1] * m[1] + m[2] * m[2] - radius_m * radius_m;
    if cc <= 0.0 {
        return 0.0; // the origin is inside the ball
    }
    if b >= 0.0 {
        return best; // outside and pointing away
    }
    let disc = b * b - cc;
    if disc < 0.0 {
        return best;
    }
    // both roots positive: the nearer is cc / (-b + sqrt(disc)), free of cancellation
    let t = cc / (-b + disc.sqrt());
    t.min(best)
}

/// The balls within `range_m` (plus their radius) of `origin`, as an iterator.
#[inline]
fn balls_in_range<'a>(
    origin: [f64; 3],
    centres: &'a [[f64; 3]],
    reach: f64,
) -> impl Iterator<Item = &'a [f64; 3]> + 'a {
    centres.iter().filter(move |c| {
        let d2 = (0..3).map(|a| (c[a] - origin[a]).powi(2)).sum::<f64>();
        d2 <= reach * reach
    })
}

/// The other drones of a fleet in a horizontal scan ([`World::lidar_scan`]'s rays and
/// output, in [0, 1] of `range_m`): each ray's range becomes the nearer of its building hit
/// and the balls of `radius_m` at `centres`.
pub fn balls_lidar(
    origin: [f64; 3],
    yaw: f64,
    dirs: &[(f64, f64)],
    range_m: f64,
    out: &mut [f32],
    centres: &[[f64; 3]],
    radius_m: f64,
) {
    let mut turn = None;
    for c in balls_in_range(origin, centres, range_m + radius_m) {
        let (sy, cy) = *turn.get_or_insert_with(|| yaw.sin_cos());
        // ray_ball with what does not depend on the ray taken out of the loop (the rays are
        // horizontal: d_z = 0)
        let m = [origin[0] - c[0], origin[1] - c[1], origin[2] - c[2]];
        let cc = m[0] * m[0] + m[1] * m[1] + m[2] * m[2] - radius_m * radius_m;
        if cc <= 0.0 {
            out.fill(0.0); // inside the ball: every ray starts in it
            continue;
        }
        for (k, &(ca, sa)) in dirs.iter().enumerate() {
            let (dx, dy) = (cy * ca - sy * sa, sy * ca + cy * sa);
            let b = m[0] * dx + m[1] * dy;
            if b >= 0.0 {
                continue;
            }
            let disc = b * b - cc;
            if disc < 0.0 {
                continue;
            }
            let t = (cc / (-b + disc.sqrt())).min(range_m);
            out[k] = out[k].min(((t / range_m) as f32).clamp(0.0, 1.0));
        }
    }
}

/// The other drones of a fleet in a ring scan ([`World::ring_scan`]'s rays, frame `m` and
/// output).
pub fn balls_rings(
    origin: [f64; 3],
    m: &Rot,
    dirs: &[[f64; 3]],
    range_m: f64,
    out: &mut [f32],
    centres: &[[f64; 3]],
    radius_m: f64,
) {
    for c in balls_in_range(origin, centres, range_m + radius_m) {
        for (k, local) in dirs.iter().enumerate() {
            let t = ray_ball(origin, apply(m, *local), *c, radius_m, range_m);
            out[k] = out[k].min(((t / range_m) as f32).clamp(0.0, 1.0));
        }
    }
}

/// The other drones of a fleet in a depth frame ([`World::depth_image`]'s camera, frame `m`
/// and output in metres).
pub fn balls_depth(
    origin: [f64; 3],
    m: &Rot,
    cam: &CameraModel,
    range_m: f64,
    out: &mut [f32],
    centres: &[[f64; 3]],
    radius_m: f64,
) {
    for c in balls_in_range(origin, centres, range_m + radius_m) {
        for (p, o) in out.iter_mut().enumerate().take(cam.width * cam.height) {
            let t = ray_ball(origin, cam.world_direction(m, p), *c, radius_m, range_m);
            *o = o.min(t as f32);
        }
    }
}
