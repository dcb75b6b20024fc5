//! A small software rasterizer for the 3-D views of a flight (docs/rendering.md).
//!
//! A perspective [`Camera`] (look-at, vertical field of view), flat-shaded triangles (Lambert
//! shading by the face normal under a fixed sun) with a z-buffer, and depth-tested lines,
//! written into an RGB `u8` buffer of `height x width x 3` (row-major, the top row first). The
//! static scene (the buildings' walls and roofs, boxes and polygon prisms alike, the ground and
//! its grid) is built once per scenario in [`Scene::new`]; each frame adds the drone (a body,
//! two arms and four rotors, turned by its attitude), its trail, the target, the lidar rays and
//! any other segments, such as a camera sensor's frustum ([`FrameInput`]). Nothing is allocated per frame once the buffers have grown.
//!
//! Outside the layer order (docs/architecture.md): it reads the world's scenarios and is used
//! by the bindings only.

use crate::world::{Scenario, triangulate};

/// Finest grid spacing of the ground, m.
pub const GRID_M: f64 = 10.0;
/// Most grid lines across the scene's larger side.
pub const MAX_GRID_LINES: f64 = 40.0;

/// The ground grid's spacing for a scene `span_m` across: the finest of 10, 20, 50, 100, 200,
/// ... m that draws at most [`MAX_GRID_LINES`] lines across it.
pub fn grid_spacing(span_m: f64) -> f64 {
    let mut k = GRID_M;
    loop {
        for m in [1.0, 2.0, 5.0] {
            if span_m / (k * m) <= MAX_GRID_LINES || !(k * m).is_finite() {
                return k * m;
            }
        }
        k *= 10.0;
    }
}
/// The chase camera: this far behind the drone along its heading and this high above it, m.
pub const CHASE_BACK_M: f64 = 4.5;
pub const CHASE_UP_M: f64 = 1.8;
/// Near plane distance, m.
pub const NEAR_M: f64 = 0.05;

type V3 = [f64; 3];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn scale(a: V3, k: f64) -> V3 {
    [a[0] * k, a[1] * k, a[2] * k]
}
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn norm(a: V3) -> V3 {
    let n = dot(a, a).sqrt();
    if n > 0.0 { scale(a, 1.0 / n) } else { a }
}

/// Colours (RGB).
pub const SKY_TOP: [u8; 3] = [150, 185, 225];
pub const SKY_HORIZON: [u8; 3] = [215, 228, 240];
pub const GROUND: [u8; 3] = [196, 200, 186];
pub const GRID: [u8; 3] = [150, 156, 142];
pub const BUILDING: [u8; 3] = [175, 175, 190];
pub const DRONE: [u8; 3] = [20, 60, 200];
pub const DRONE_FRONT: [u8; 3] = [220, 50, 40];
pub const ROTOR: [u8; 3] = [40, 40, 48];
pub const TRAIL: [u8; 3] = [60, 110, 230];
pub const TARGET: [u8; 3] = [214, 40, 40];
pub const RAY: [u8; 3] = [250, 150, 20];
pub const START: [u8; 3] = [40, 160, 60];
pub const SEGMENT: [u8; 3] = [170, 40, 170];

/// The direction the sun shines from (unit).
const SUN: V3 = [-0.35, -0.6, 0.72];
const AMBIENT: f64 = 0.55;

fn shade(c: [u8; 3], normal: V3) -> [u8; 3] {
    let l = norm(SUN);
    let k = AMBIENT + (1.0 - AMBIENT) * dot(norm(normal), l).max(0.0);
    [
        (c[0] as f64 * k).round().min(255.0) as u8,
        (c[1] as f64 * k).round().min(255.0) as u8,
        (c[2] as f64 * k).round().min(255.0) as u8,
    ]
}

/// The colour of a building `height_m` tall among buildings up to `hmax` m, before shading:
/// taller is darker and bluer, as in the top-down picture.
pub fn building_color(height_m: f64, hmax: f64) -> [u8; 3] {
    let t = (height_m / hmax).clamp(0.0, 1.0);
    [
        (BUILDING[0] as f64 * (1.0 - 0.3 * t)) as u8,
        (BUILDING[1] as f64 * (1.0 - 0.3 * t)) as u8,
        (BUILDING[2] as f64 * (1.0 - 0.15 * t)) as u8,
    ]
}

/// A perspective camera: at `eye`, looking at `target`, z up, with a vertical field of view.
///
/// A point `p` maps to the pixel `(w / 2 + f (p - eye).right / d, h / 2 - f (p - eye).up / d)`
/// with `d = (p - eye).forward`, `f = (h / 2) / tan(fov / 2)`, `forward` the unit vector from
/// the eye to the target, `right = forward x z` normalised and `up = right x forward`; pixel
/// `(i, j)` is the square `[i, i + 1) x [j, j + 1)`, sampled at its centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub eye: V3,
    pub target: V3,
    pub fov_y_deg: f64,
}

/// A camera's frame for a picture of `width x height` pixels.
#[derive(Debug, Clone, Copy)]
struct View {
    eye: V3,
    right: V3,
    up: V3,
    fwd: V3,
    f: f64,
    cx: f64,
    cy: f64,
}

impl View {
    fn new(c: &Camera, width: usize, height: usize) -> View {
        let fwd = norm(sub(c.target, c.eye));
        let mut right = cross(fwd, [0.0, 0.0, 1.0]);
        if dot(right, right) < 1e-12 {
            // looking straight down or up: +y is up in the picture
            right = cross(fwd, [0.0, 1.0, 0.0]);
        }
        let right = norm(right);
        let up = cross(right, fwd);
        let f = (height as f64 / 2.0) / (c.fov_y_deg.to_radians() / 2.0).tan();
        View {
            eye: c.eye,
            right,
            up,
            fwd,
            f,
            cx: width as f64 / 2.0,
            cy: height as f64 / 2.0,
        }
    }

    /// Camera coordinates (right, up, depth).
    fn camera_coords(&self, p: V3) -> V3 {
        let d = sub(p, self.eye);
        [dot(d, self.right), dot(d, self.up), dot(d, self.fwd)]
    }

    /// Screen (x, y, 1 / depth) of a point in camera coordinates in front of the near plane.
    fn project(&self, q: V3) -> [f64; 3] {
        let iz = 1.0 / q[2];
        [
            self.cx + self.f * q[0] * iz,
            self.cy - self.f * q[1] * iz,
            iz,
        ]
    }
}

/// The camera of a view: `"chase"` (behind and above the drone, along its heading) or
/// `"orbit"` (round the scene's centre, one turn per 60 s of episode time). `None` for another
/// name (`"top"` is the top-down picture drawn in Python).
pub fn view_camera(
    view: &str,
    scenario: &Scenario,
    position: V3,
    yaw: f64,
    time_s: f64,
) -> Option<Camera> {
    match view {
        "chase" => {
            let (s, c) = yaw.sin_cos();
            let (back, up, ahead) = (CHASE_BACK_M, CHASE_UP_M, 5.0);
            let eye = [
                position[0] - back * c,
                position[1] - back * s,
                position[2] + up,
            ];
            let target = [
                position[0] + ahead * c,
                position[1] + ahead * s,
                position[2],
            ];
            Some(Camera {
                eye,
                target,
                fov_y_deg: 60.0,
            })
        }
        "orbit" => {
            let b = &scenario.bounds;
            let centre = [
                (b.min[0] + b.max[0]) / 2.0,
                (b.min[1] + b.max[1]) / 2.0,
                0.0,
            ];
            let span = (b.max[0] - b.min[0]).max(b.max[1] - b.min[1]).max(10.0);
            let r = 0.75 * span;
            let a = -std::f64::consts::FRAC_PI_2 + std::f64::consts::TAU * time_s / 60.0;
            let eye = [
                centre[0] + r * a.cos(),
                centre[1] + r * a.sin(),
                0.45 * span,
            ];
            Some(Camera {
                eye,
                target: centre,
                fov_y_deg: 50.0,
            })
        }
        _ => None,
    }
}

/// A static triangle with its outward normal and shaded colour.
#[derive(Debug, Clone, Copy)]
struct Tri {
    v: [V3; 3],
    normal: V3,
    color: [u8; 3],
    /// Culled when seen from behind (closed solids).
    cull: bool,
}

/// The static part of a scenario's picture, built once.
#[derive(Debug, Clone)]
pub struct Scene {
    tris: Vec<Tri>,
    lines: Vec<(V3, V3, [u8; 3])>,
    start: V3,
}

impl Scene {
    /// The buildings (walls and roofs, a floor under a raised base), the ground and its grid.
    pub fn new(s: &Scenario) -> Scene {
        let mut tris = Vec::new();
        let hmax = s
            .buildings
            .iter()
            .map(|b| b.height_m)
            .fold(1.0_f64, f64::max);
        for b in &s.buildings {
            let v = b.vertices();
            let base = building_color(b.height_m, hmax);
            let (z0, z1) = (b.base_m, b.height_m);
            let n = v.len();
            for i in 0..n {
                let (a, c) = (v[i], v[(i + 1) % n]);
                // anticlockwise footprint: the outward normal is (dy, -dx)
                let normal = norm([c[1] - a[1], a[0] - c[0], 0.0]);
                let col = shade(base, normal);
                let (p0, p1, p2, p3) = (
                    [a[0], a[1], z0],
                    [c[0], c[1], z0],
                    [c[0], c[1], z1],
                    [a[0], a[1], z1],
                );
                tris.push(Tri {
                    v: [p0, p1, p2],
                    normal,
                    color: col,
                    cull: true,
                });
                tris.push(Tri {
                    v: [p0, p2, p3],
                    normal,
                    color: col,
                    cull: true,
                });
            }
            let roof = shade(base, [0.0, 0.0, 1.0]);
            let floor = shade(base, [0.0, 0.0, -1.0]);
            for [i, j, k] in triangulate(&v) {
                let (a, bb, c) = (v[i], v[j], v[k]);
                tris.push(Tri {
                    v: [[a[0], a[1], z1], [bb[0], bb[1], z1], [c[0], c[1], z1]],
                    normal: [0.0, 0.0, 1.0],
                    color: roof,
                    cull: true,
                });
                if z0 > 0.0 {
                    tris.push(Tri {
                        v: [[a[0], a[1], z0], [c[0], c[1], z0], [bb[0], bb[1], z0]],
                        normal: [0.0, 0.0, -1.0],
                        color: floor,
                        cull: true,
                    });
                }
            }
        }
        // the ground: far beyond the bounds, so that it meets the sky at the horizon
        let b = &s.bounds;
        let span = (b.max[0] - b.min[0]).max(b.max[1] - b.min[1]).max(10.0);
        let e = 50.0 * span;
        let (gx0, gy0, gx1, gy1) = (b.min[0] - e, b.min[1] - e, b.max[0] + e, b.max[1] + e);
        let up = [0.0, 0.0, 1.0];
        // the ground keeps its own colour
        let g = GROUND;
        tris.push(Tri {
            v: [[gx0, gy0, 0.0], [gx1, gy0, 0.0], [gx1, gy1, 0.0]],
            normal: up,
            color: g,
            cull: true,
        });
        tris.push(Tri {
            v: [[gx0, gy0, 0.0], [gx1, gy1, 0.0], [gx0, gy1, 0.0]],
            normal: up,
            color: g,
            cull: true,
        });
        let mut lines = Vec::new();
        let g = grid_spacing(span);
        let (x0, x1) = ((b.min[0] / g).floor() * g, (b.max[0] / g).ceil() * g);
        let (y0, y1) = ((b.min[1] / g).floor() * g, (b.max[1] / g).ceil() * g);
        let (nx, ny) = (
            ((x1 - x0) / g).round() as usize,
            ((y1 - y0) / g).round() as usize,
        );
        for i in 0..=nx {
            let x = x0 + i as f64 * g;
            lines.push(([x, y0, 0.0], [x, y1, 0.0], GRID));
        }
        for j in 0..=ny {
            let y = y0 + j as f64 * g;
            lines.push(([x0, y, 0.0], [x1, y, 0.0], GRID));
        }
        Scene {
            tris,
            lines,
            start: s.start,
        }
    }

    /// Number of static triangles.
    pub fn triangles(&self) -> usize {
        self.tris.len()
    }
}

/// What moves: the drone (position, Euler angles roll, pitch, yaw), its trail, the target and
/// the lidar rays' end points.
#[derive(Debug, Clone, Copy)]
pub struct FrameInput<'a> {
    pub position: V3,
    pub euler: V3,
    pub arm_m: f64,
    pub trail: &'a [V3],
    pub target: V3,
    pub rays: &'a [V3],
    /// Other lines to draw, `(from, to)` (a camera sensor's frustum, say).
    pub segments: &'a [(V3, V3)],
    /// The drone's body and trail colour ([`DRONE`] and [`TRAIL`] for a single drone).
    pub colour: [u8; 3],
    /// Other drones (a fleet's), each in its own colour.
    pub others: &'a [OtherDrone<'a>],
}

/// Another drone of the frame: drawn as the drone is (its front arm red), in its own colour,
/// with its trail and its target; an ended one without its target, its body greyed.
#[derive(Debug, Clone, Copy)]
pub struct OtherDrone<'a> {
    pub position: V3,
    pub euler: V3,
    pub target: V3,
    pub colour: [u8; 3],
    pub trail: &'a [V3],
    pub ended: bool,
}

/// Halfway from `c` to the ground's colour: an ended drone's body.
fn greyed(c: [u8; 3]) -> [u8; 3] {
    [0, 1, 2].map(|i| ((c[i] as u16 + GROUND[i] as u16) / 2) as u8)
}

/// The body-to-world rotation of Euler angles (roll, pitch, yaw), Z-Y-X as the model's.
fn rotation(e: V3) -> [V3; 3] {
    let (sp, cp) = e[0].sin_cos();
    let (st, ct) = e[1].sin_cos();
    let (ss, cs) = e[2].sin_cos();
    // columns: body x, y, z in the world
    [
        [ct * cs, ct * ss, -st],
        [sp * st * cs - cp * ss, sp * st * ss + cp * cs, sp * ct],
        [cp * st * cs + sp * ss, cp * st * ss - sp * cs, cp * ct],
    ]
}

/// A rasterizer with its z-buffer (1 / depth per pixel; 0: nothing drawn).
#[derive(Debug, Clone, Default)]
pub struct Rasterizer {
    width: usize,
    height: usize,
    zbuf: Vec<f32>,
    /// The frame's moving triangles (reused).
    dynamic: Vec<Tri>,
}

impl Rasterizer {
    pub fn new(width: usize, height: usize) -> Rasterizer {
        Rasterizer {
            width,
            height,
            zbuf: vec![0.0; width * height],
            dynamic: Vec::new(),
        }
    }

    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// Draws the scene and the frame's moving parts seen by `camera` into `out`
    /// (`height * width * 3` bytes).
    pub fn draw(&mut self, scene: &Scene, camera: &Camera, frame: &FrameInput<'_>, out: &mut [u8]) {
        assert_eq!(
            out.len(),
            self.width * self.height * 3,
            "the picture's buffer is height x width x 3"
        );
        let view = View::new(camera, self.width, self.height);
        self.clear(out);
        for t in &scene.tris {
            self.triangle(&view, t, out);
        }
        for &(a, b, c) in &scene.lines {
            self.line(&view, a, b, c, out, 2e-3);
        }
        // the start: a small green post
        self.line(
            &view,
            [scene.start[0], scene.start[1], 0.0],
            [scene.start[0], scene.start[1], 1.0],
            START,
            out,
            1e-4,
        );
        // the drone, drawn larger when far so that it stays visible (at least ~20 px across);
        // then the other drones, each as large as its own distance asks
        let size = |p: V3| {
            let dist = dot(sub(p, view.eye), view.fwd).max(NEAR_M);
            (dist * 20.0 / view.f / (2.0 * frame.arm_m.max(0.05))).max(1.0)
        };
        self.dynamic.clear();
        let body = std::iter::once((frame.position, frame.euler, frame.colour)).chain(
            frame.others.iter().map(|o| {
                let c = if o.ended { greyed(o.colour) } else { o.colour };
                (o.position, o.euler, c)
            }),
        );
        for (p, e, c) in body {
            self.build_drone(p, e, frame.arm_m, size(p), c);
        }
        let dynamic = std::mem::take(&mut self.dynamic);
        for t in &dynamic {
            let mut t = *t;
            if dot(t.normal, sub(view.eye, t.v[0])) < 0.0 {
                t.normal = scale(t.normal, -1.0);
            }
            self.triangle(&view, &t, out);
        }
        self.dynamic = dynamic;
        let trail_colour = if frame.others.is_empty() {
            TRAIL
        } else {
            frame.colour
        };
        for w in frame.trail.windows(2) {
            self.line(&view, w[0], w[1], trail_colour, out, 1e-4);
        }
        for o in frame.others {
            for w in o.trail.windows(2) {
                self.line(&view, w[0], w[1], o.colour, out, 1e-4);
            }
            if !o.ended {
                let tg = o.target;
                let dt = dot(sub(tg, view.eye), view.fwd).max(NEAR_M);
                let s = (dt * 10.0 / view.f).max(0.5);
                self.line(&view, [tg[0], tg[1], 0.0], tg, o.colour, out, 1e-4);
                for d in [[s, 0.0, 0.0], [0.0, s, 0.0]] {
                    self.line(&view, sub(tg, d), add(tg, d), o.colour, out, 1e-4);
                }
            }
        }
        for &r in frame.rays {
            self.line(&view, frame.position, r, RAY, out, 1e-4);
        }
        for &(a, b) in frame.segments {
            self.line(&view, a, b, SEGMENT, out, 1e-4);
        }
        // the target: a vertical post and a cross, sized like the drone
        let tg = frame.target;
        let dt = dot(sub(tg, view.eye), view.fwd).max(NEAR_M);
        let s = (dt * 10.0 / view.f).max(0.5);
        self.line(&view, [tg[0], tg[1], 0.0], tg, TARGET, out, 1e-4);
        for d in [[s, 0.0, 0.0], [0.0, s, 0.0], [0.0, 0.0, s]] {
            self.line(&view, sub(tg, d), add(tg, d), TARGET, out, 1e-4);
        }
        self.octahedron(&view, tg, 0.6 * s, out);
    }

    fn clear(&mut self, out: &mut [u8]) {
        self.zbuf.iter_mut().for_each(|z| *z = 0.0);
        let h = self.height.max(1);
        for (j, row) in out.chunks_exact_mut(self.width * 3).enumerate() {
            let t = j as f64 / h as f64;
            let c = [0, 1, 2].map(|i| {
                (SKY_TOP[i] as f64 + (SKY_HORIZON[i] as f64 - SKY_TOP[i] as f64) * t).round() as u8
            });
            for px in row.chunks_exact_mut(3) {
                px.copy_from_slice(&c);
            }
        }
    }

    fn octahedron(&mut self, view: &View, c: V3, r: f64, out: &mut [u8]) {
        let p = [
            add(c, [r, 0.0, 0.0]),
            add(c, [0.0, r, 0.0]),
            add(c, [-r, 0.0, 0.0]),
            add(c, [0.0, -r, 0.0]),
        ];
        for i in 0..4 {
            for z in [r, -r] {
                let apex = add(c, [0.0, 0.0, z]);
                let (a, b) = (p[i], p[(i + 1) % 4]);
                let mut normal = norm(cross(sub(b, a), sub(apex, a)));
                if dot(normal, sub(a, c)) < 0.0 {
                    normal = scale(normal, -1.0);
                }
                let t = Tri {
                    v: [a, b, apex],
                    normal,
                    color: shade(TARGET, normal),
                    cull: true,
                };
                self.triangle(view, &t, out);
            }
        }
    }

    /// The drone's triangles (world frame) into `self.dynamic`, scaled by `k` about its centre.
    /// Appends the triangles of a drone at `position` turned by `euler`, arms `arm_m * k`
    /// long, its body in `colour` (the front arm red), to the frame's dynamic triangles.
    fn build_drone(&mut self, position: V3, euler: V3, arm_m: f64, k: f64, colour: [u8; 3]) {
        let r = rotation(euler);
        let l = arm_m * k;
        let to_world = |b: V3| {
            add(
                position,
                add(add(scale(r[0], b[0]), scale(r[1], b[1])), scale(r[2], b[2])),
            )
        };
        let cuboid = |c: V3, h: V3, color: [u8; 3], out: &mut Vec<Tri>| {
            // the six faces of a box of half sizes h about c (body frame)
            for axis in 0..3 {
                for sgn in [-1.0, 1.0] {
                    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                    let mut q = [[0.0; 3]; 4];
                    for (n, (su, sv)) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
                        .into_iter()
                        .enumerate()
                    {
                        let mut p = c;
                        p[axis] += sgn * h[axis];
                        p[u] += su * h[u];
                        p[v] += sv * h[v];
                        q[n] = to_world(p);
                    }
                    let mut nb = [0.0; 3];
                    nb[axis] = sgn;
                    let normal = add(
                        add(scale(r[0], nb[0]), scale(r[1], nb[1])),
                        scale(r[2], nb[2]),
                    );
                    let col = shade(color, normal);
                    out.push(Tri {
                        v: [q[0], q[1], q[2]],
                        normal,
                        color: col,
                        cull: true,
                    });
                    out.push(Tri {
                        v: [q[0], q[2], q[3]],
                        normal,
                        color: col,
                        cull: true,
                    });
                }
            }
        };
        let mut tris = std::mem::take(&mut self.dynamic);
        let (a, t) = (0.08 * l, 0.06 * l);
        cuboid([0.0; 3], [0.25 * l, 0.25 * l, 0.12 * l], colour, &mut tris);
        // the front arm (+x) red, the others blue
        cuboid(
            [l / 2.0, 0.0, 0.0],
            [l / 2.0, a / 2.0, t / 2.0],
            DRONE_FRONT,
            &mut tris,
        );
        cuboid(
            [-l / 2.0, 0.0, 0.0],
            [l / 2.0, a / 2.0, t / 2.0],
            colour,
            &mut tris,
        );
        cuboid([0.0, 0.0, 0.0], [a / 2.0, l, t / 2.0], colour, &mut tris);
        // rotors: flat octagons at the arm ends
        let rr = 0.45 * l;
        for c in [[l, 0.0], [0.0, -l], [-l, 0.0], [0.0, l]] {
            let centre = to_world([c[0], c[1], t]);
            let up = r[2];
            for i in 0..8 {
                let a0 = std::f64::consts::TAU * i as f64 / 8.0;
                let a1 = std::f64::consts::TAU * (i + 1) as f64 / 8.0;
                let p0 = to_world([c[0] + rr * a0.cos(), c[1] + rr * a0.sin(), t]);
                let p1 = to_world([c[0] + rr * a1.cos(), c[1] + rr * a1.sin(), t]);
                tris.push(Tri {
                    v: [centre, p0, p1],
                    normal: up,
                    color: shade(ROTOR, up),
                    cull: false,
                });
            }
        }
        self.dynamic = tris;
    }

    /// One triangle: culled from behind (if `cull`), clipped at the near plane, filled with its
    /// colour where it is nearer than the z-buffer.
    fn triangle(&mut self, view: &View, t: &Tri, out: &mut [u8]) {
        if t.cull && dot(t.normal, sub(view.eye, t.v[0])) <= 0.0 {
            return;
        }
        let q = t.v.map(|p| view.camera_coords(p));
        // clip the polygon at depth NEAR_M (Sutherland-Hodgman on one plane)
        let mut poly = [[0.0; 3]; 4];
        let mut n = 0;
        for i in 0..3 {
            let (a, b) = (q[i], q[(i + 1) % 3]);
            let (ia, ib) = (a[2] >= NEAR_M, b[2] >= NEAR_M);
            if ia {
                poly[n] = a;
                n += 1;
            }
            if ia != ib {
                let s = (NEAR_M - a[2]) / (b[2] - a[2]);
                poly[n] = add(a, scale(sub(b, a), s));
                n += 1;
            }
        }
        if n < 3 {
            return;
        }
        let p = poly.map(|c| view.project(c));
        for k in 1..n - 1 {
            self.fill(p[0], p[k], p[k + 1], t.color, out);
        }
    }

    fn fill(&mut self, a: [f64; 3], b: [f64; 3], c: [f64; 3], color: [u8; 3], out: &mut [u8]) {
        let area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        if area.abs() < 1e-12 {
            return;
        }
        let (w, h) = (self.width as f64, self.height as f64);
        let xmin = a[0].min(b[0]).min(c[0]).floor().max(0.0);
        let xmax = a[0].max(b[0]).max(c[0]).ceil().min(w);
        let ymin = a[1].min(b[1]).min(c[1]).floor().max(0.0);
        let ymax = a[1].max(b[1]).max(c[1]).ceil().min(h);
        if xmin >= xmax || ymin >= ymax {
            return;
        }
        let (x0, x1, y0, y1) = (xmin as usize, xmax as usize, ymin as usize, ymax as usize);
        let inv = 1.0 / area;
        // edge functions, each linear in (x, y): e_a(x, y) is the weight of vertex a
        let edge = |p: [f64; 3], q: [f64; 3]| {
            // (q - p) x (s - p) / area as A x + B y + C
            let ea = -(q[1] - p[1]) * inv;
            let eb = (q[0] - p[0]) * inv;
            let ec = ((q[1] - p[1]) * p[0] - (q[0] - p[0]) * p[1]) * inv;
            (ea, eb, ec)
        };
        let wa = edge(b, c);
        let wb = edge(c, a);
        let wc = edge(a, b);
        let width = self.width;
        for y in y0..y1 {
            let py = y as f64 + 0.5;
            let row = y * width;
            for x in x0..x1 {
                let px = x as f64 + 0.5;
                let la = wa.0 * px + wa.1 * py + wa.2;
                let lb = wb.0 * px + wb.1 * py + wb.2;
                let lc = wc.0 * px + wc.1 * py + wc.2;
                if la < 0.0 || lb < 0.0 || lc < 0.0 {
                    continue;
                }
                let iz = (la * a[2] + lb * b[2] + lc * c[2]) as f32;
                let i = row + x;
                if iz > self.zbuf[i] {
                    self.zbuf[i] = iz;
                    out[3 * i..3 * i + 3].copy_from_slice(&color);
                }
            }
        }
    }

    /// A depth-tested line, clipped at the near plane; `bias` lets it win against a surface it
    /// lies on (a relative margin of the 1 / depth test).
    fn line(&mut self, view: &View, a: V3, b: V3, color: [u8; 3], out: &mut [u8], bias: f64) {
        let (mut qa, mut qb) = (view.camera_coords(a), view.camera_coords(b));
        if qa[2] < NEAR_M && qb[2] < NEAR_M {
            return;
        }
        if qa[2] < NEAR_M {
            qa = add(qa, scale(sub(qb, qa), (NEAR_M - qa[2]) / (qb[2] - qa[2])));
        } else if qb[2] < NEAR_M {
            qb = add(qb, scale(sub(qa, qb), (NEAR_M - qb[2]) / (qa[2] - qb[2])));
        }
        let (pa, pb) = (view.project(qa), view.project(qb));
        if !pa.iter().chain(&pb).all(|v| v.is_finite()) {
            return;
        }
        let (w, h) = (self.width as f64, self.height as f64);
        // clip the screen segment to the picture (Liang-Barsky), keeping 1 / depth linear
        let (dx, dy) = (pb[0] - pa[0], pb[1] - pa[1]);
        let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
        for (p, q) in [
            (-dx, pa[0]),
            (dx, w - 1e-6 - pa[0]),
            (-dy, pa[1]),
            (dy, h - 1e-6 - pa[1]),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    return;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
            }
        }
        if t0 > t1 {
            return;
        }
        // Xiaolin Wu's line between the clipped ends, pixel centres at integers: each step along
        // the major axis covers the two pixels nearest the line, with covers summing to one,
        // each blended in where the line is nearer than the z-buffer
        let e0 = [
            pa[0] + dx * t0 - 0.5,
            pa[1] + dy * t0 - 0.5,
            pa[2] + (pb[2] - pa[2]) * t0,
        ];
        let e1 = [
            pa[0] + dx * t1 - 0.5,
            pa[1] + dy * t1 - 0.5,
            pa[2] + (pb[2] - pa[2]) * t1,
        ];
        let steep = dy.abs() > dx.abs();
        let (maj, min) = if steep { (1, 0) } else { (0, 1) };
        let (s0, s1) = if e0[maj] <= e1[maj] {
            (e0, e1)
        } else {
            (e1, e0)
        };
        let span = s1[maj] - s0[maj];
        let k = (1.0 + bias) as f32;
        let (m0, m1) = (s0[maj].round() as i64, s1[maj].round() as i64);
        for m in m0..=m1 {
            let t = if span > 0.0 {
                ((m as f64 - s0[maj]) / span).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let q = s0[min] + (s1[min] - s0[min]) * t;
            let iz = (s0[2] + (s1[2] - s0[2]) * t) as f32;
            let lo = q.floor();
            let f = q - lo;
            for (n, cover) in [(lo as i64, 1.0 - f), (lo as i64 + 1, f)] {
                let (x, y) = if steep { (n, m) } else { (m, n) };
                if cover <= 0.0
                    || x < 0
                    || y < 0
                    || x as usize >= self.width
                    || y as usize >= self.height
                {
                    continue;
                }
                let i = y as usize * self.width + x as usize;
                if iz * k >= self.zbuf[i] {
                    let px = &mut out[3 * i..3 * i + 3];
                    for c in 0..3 {
                        let v = px[c] as f64 + (color[c] as f64 - px[c] as f64) * cover;
                        px[c] = v.round().clamp(0.0, 255.0) as u8;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{Bounds, Building};

    fn one_box() -> Scenario {
        let b = Bounds {
            min: [0.0, 0.0, 0.0],
            max: [40.0, 40.0, 20.0],
        };
        Scenario::new(
            "box",
            b,
            [2.0, 2.0, 0.0],
            [38.0, 38.0, 5.0],
            5.0,
            vec![Building::new(15.0, 15.0, 25.0, 25.0, 10.0)],
        )
        .unwrap()
    }

    #[test]
    fn box_ground_and_sky() {
        let s = one_box();
        let scene = Scene::new(&s);
        let (w, h) = (160, 120);
        let mut r = Rasterizer::new(w, h);
        let mut out = vec![0u8; w * h * 3];
        let cam = Camera {
            eye: [20.0, -20.0, 5.0],
            target: [20.0, 20.0, 5.0],
            fov_y_deg: 60.0,
        };
        let f = FrameInput {
            position: [2.0, 2.0, 1.0],
            euler: [0.0; 3],
            arm_m: 0.23,
            trail: &[],
            target: s.target,
            rays: &[],
            segments: &[],
            colour: DRONE,
            others: &[],
        };
        r.draw(&scene, &cam, &f, &mut out);
        let px = |x: usize, y: usize| {
            [
                out[3 * (y * w + x)],
                out[3 * (y * w + x) + 1],
                out[3 * (y * w + x) + 2],
            ]
        };
        // the box's front wall faces -y, straight at the camera: in the middle of the picture
        let wall = shade(building_color(10.0, 10.0), [0.0, -1.0, 0.0]);
        assert_eq!(px(w / 2, h / 2), wall);
        // the top row is sky, the bottom row ground (or grid)
        assert_eq!(px(0, 0)[2], SKY_TOP[2]);
        // (or an antialiased grid line: a blend of the two)
        let p = px(1, h - 1);
        assert!(
            (0..3).all(|i| p[i] >= GRID[i].min(GROUND[i]) && p[i] <= GRID[i].max(GROUND[i])),
            "{p:?}"
        );
    }

    #[test]
    fn other_drones_are_drawn_in_their_colour_and_greyed_when_ended() {
        let s = one_box();
        let scene = Scene::new(&s);
        let (w, h) = (120, 90);
        let mut r = Rasterizer::new(w, h);
        // looking down at open ground beside the box, an other drone straight ahead
        let cam = Camera {
            eye: [5.0, 5.0, 6.0],
            target: [5.0, 5.1, 0.0],
            fov_y_deg: 40.0,
        };
        let green = [0, 200, 0];
        let mut frame = |others: &[OtherDrone<'_>]| {
            let mut out = vec![0u8; w * h * 3];
            let f = FrameInput {
                position: [35.0, 35.0, 1.0],
                euler: [0.0; 3],
                arm_m: 0.23,
                trail: &[],
                target: s.target,
                rays: &[],
                segments: &[],
                colour: DRONE,
                others,
            };
            r.draw(&scene, &cam, &f, &mut out);
            let c = 3 * ((h / 2) * w + w / 2);
            [out[c], out[c + 1], out[c + 2]]
        };
        let alone = frame(&[]);
        let other = |ended| OtherDrone {
            position: [5.0, 5.1, 0.5],
            euler: [0.0; 3],
            target: [50.0, 50.0, 5.0],
            colour: green,
            trail: &[],
            ended,
        };
        let flying = frame(&[other(false)]);
        let ended = frame(&[other(true)]);
        // the ground alone; the other drone's body in its (shaded) colour; greyed once ended
        assert!(alone[1] < 210 && alone[0] > 150, "{alone:?}");
        assert!(
            flying[1] > 2 * flying[0] && flying[1] > 2 * flying[2],
            "{flying:?}"
        );
        assert_eq!(ended, {
            let g = greyed(green);
            let up = [0.0, 0.0, 1.0];
            shade(g, up)
        });
    }

    #[test]
    fn grid_spacing_is_round_and_bounded() {
        assert_eq!(grid_spacing(40.0), 10.0);
        assert_eq!(grid_spacing(360.0), 10.0);
        assert_eq!(grid_spacing(500.0), 20.0);
        assert_eq!(grid_spacing(1692.0), 50.0);
        assert_eq!(grid_spacing(1.0e5), 5000.0);
    }

    #[test]
    fn behind_the_camera_draws_nothing() {
        let s = one_box();
        let scene = Scene::new(&s);
        let mut r = Rasterizer::new(64, 48);
        let mut out = vec![0u8; 64 * 48 * 3];
        // above the ground, looking up: only sky
        let cam = Camera {
            eye: [20.0, 20.0, 50.0],
            target: [20.0, 21.0, 80.0],
            fov_y_deg: 40.0,
        };
        let f = FrameInput {
            position: [20.0, 20.0, 0.5],
            euler: [0.0; 3],
            arm_m: 0.23,
            trail: &[],
            target: [20.0, 20.0, 1.0],
            rays: &[],
            segments: &[],
            colour: DRONE,
            others: &[],
        };
        r.draw(&scene, &cam, &f, &mut out);
        assert!(
            out.chunks(3)
                .all(|p| p[2] >= SKY_TOP[2] && p[2] <= SKY_HORIZON[2])
        );
    }
}
