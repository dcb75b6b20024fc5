//! `SceneRenderer`: a thin wrapper over [`crate::render`], the rasterizer of the 3-D views.

use numpy::{
    PyArray1, PyReadonlyArray1, PyReadonlyArray2, PyReadwriteArray3, PyUntypedArrayMethods,
};
use pyo3::prelude::*;

use super::scenario::PyScenario;
use crate::error::Error;
use crate::render::{Camera, DRONE, FrameInput, OtherDrone, Rasterizer, Scene, view_camera};
use crate::world::Scenario;

/// `(eye, target, fov_y_deg)` as Python gets it.
type CameraTuple<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, f64);

/// The 3-D views of ``view_camera`` (``"top"`` is the top-down picture, drawn in Python).
const VIEWS_3D: [&str; 2] = ["chase", "orbit"];
/// Smallest and largest picture side, px.
const MIN_SIDE: usize = 16;
const MAX_SIDE: usize = 8192;

fn points(
    a: &Option<PyReadonlyArray2<'_, f64>>,
    what: &str,
    buf: &mut Vec<[f64; 3]>,
) -> PyResult<()> {
    buf.clear();
    let Some(a) = a else { return Ok(()) };
    let v = a.as_array();
    if v.ncols() != 3 {
        return Err(Error::Config(format!(
            "{what} must be an (N, 3) array of x, y, z in m; got shape {:?}",
            v.shape()
        ))
        .into());
    }
    buf.extend(v.rows().into_iter().map(|r| [r[0], r[1], r[2]]));
    Ok(())
}

fn vec3(a: &PyReadonlyArray1<'_, f64>, what: &str) -> PyResult<[f64; 3]> {
    let v = a.as_array();
    if v.len() < 3 {
        return Err(Error::Config(format!("{what} needs 3 values; got {}", v.len())).into());
    }
    Ok([v[0], v[1], v[2]])
}

/// The 3-D picture of one scenario (docs/rendering.md): its buildings, ground and grid built
/// once, then frames of the drone, its trail, the target and the lidar rays drawn into a
/// preallocated ``(height, width, 3)`` uint8 array with the GIL released.
#[pyclass(name = "SceneRenderer", module = "drone_buildings")]
pub struct PySceneRenderer {
    scenario: std::sync::Arc<Scenario>,
    scene: Scene,
    raster: Rasterizer,
    trail: Vec<[f64; 3]>,
    rays: Vec<[f64; 3]>,
    segments: Vec<([f64; 3], [f64; 3])>,
    /// The other drones' position, euler, target, colour and ended flag, and their trails.
    others: Vec<OtherPose>,
    other_trails: Vec<Vec<[f64; 3]>>,
}

/// An other drone as kept between frames: position, euler, target, colour, ended.
type OtherPose = ([f64; 3], [f64; 3], [f64; 3], [u8; 3], bool);

/// One other drone of ``draw``'s ``others``: ``(position, euler, target, colour, trail, ended)``.
type OtherArg<'py> = (
    PyReadonlyArray1<'py, f64>,
    PyReadonlyArray1<'py, f64>,
    PyReadonlyArray1<'py, f64>,
    (u8, u8, u8),
    Option<PyReadonlyArray2<'py, f64>>,
    bool,
);

#[pymethods]
impl PySceneRenderer {
    #[new]
    #[pyo3(signature = (scenario, width = 640, height = 480))]
    fn new(py: Python<'_>, scenario: &PyScenario, width: usize, height: usize) -> PyResult<Self> {
        for (name, v) in [("width", width), ("height", height)] {
            if !(MIN_SIDE..=MAX_SIDE).contains(&v) {
                return Err(Error::Config(format!(
                    "{name} = {v} must be an integer from {MIN_SIDE} to {MAX_SIDE} px"
                ))
                .into());
            }
        }
        let s = scenario.inner.clone();
        let scene = py.detach(|| Scene::new(&s));
        Ok(PySceneRenderer {
            scenario: s,
            scene,
            raster: Rasterizer::new(width, height),
            trail: Vec::new(),
            rays: Vec::new(),
            segments: Vec::new(),
            others: Vec::new(),
            other_trails: Vec::new(),
        })
    }

    /// Frame width, pixels (``draw``'s ``out`` is ``(height, width, 3)``).
    #[getter]
    fn width(&self) -> usize {
        self.raster.size().0
    }

    /// Frame height, pixels.
    #[getter]
    fn height(&self) -> usize {
        self.raster.size().1
    }

    /// Number of static triangles (buildings and ground).
    #[getter]
    fn triangles(&self) -> usize {
        self.scene.triangles()
    }

    /// The camera of a 3-D view (``"chase"`` or ``"orbit"``) for the drone at ``position`` with
    /// heading ``yaw`` (rad) at episode time ``time`` (s): ``(eye, target, fov_y_deg)``.
    #[pyo3(signature = (view, position, yaw, time = 0.0))]
    fn camera<'py>(
        &self,
        py: Python<'py>,
        view: &str,
        position: PyReadonlyArray1<'_, f64>,
        yaw: f64,
        time: f64,
    ) -> PyResult<CameraTuple<'py>> {
        let p = vec3(&position, "position")?;
        let c = view_camera(view, &self.scenario, p, yaw, time).ok_or_else(|| {
            Error::Config(format!(
                "view = {view:?}; allowed: {}",
                VIEWS_3D.map(|v| format!("{v:?}")).join(" or ")
            ))
        })?;
        Ok((
            PyArray1::from_slice(py, &c.eye),
            PyArray1::from_slice(py, &c.target),
            c.fov_y_deg,
        ))
    }

    /// Draws a frame into ``out`` (a C-contiguous ``(height, width, 3)`` uint8 array) seen from
    /// the camera ``eye`` -> ``look_at`` with vertical field of view ``fov_y_deg``: the drone at
    /// ``position`` turned by ``euler`` (roll, pitch, yaw, rad), ``arm`` m long arms, its
    /// ``trail`` ((N, 3) m), the ``target``, the lidar ``rays`` ((M, 3) end points, m) and
    /// other ``segments`` ((K, 6): x0, y0, z0, x1, y1, z1 in m; a camera sensor's frustum, say).
    /// ``colour`` ((r, g, b), 0-255) is the drone's body and, beside ``others``, its trail's.
    /// ``others`` are a fleet's other drones, each ``(position, euler, target, colour, trail,
    /// ended)``: drawn as the drone is, in its colour, with its trail ((N, 3) m or ``None``) and
    /// its target; an ended one greyed, without its target.
    #[pyo3(signature = (out, eye, look_at, fov_y_deg, position, euler, target, trail = None, rays = None, arm = 0.23, segments = None, colour = None, others = None))]
    #[allow(clippy::too_many_arguments)]
    fn draw(
        &mut self,
        py: Python<'_>,
        mut out: PyReadwriteArray3<'_, u8>,
        eye: PyReadonlyArray1<'_, f64>,
        look_at: PyReadonlyArray1<'_, f64>,
        fov_y_deg: f64,
        position: PyReadonlyArray1<'_, f64>,
        euler: PyReadonlyArray1<'_, f64>,
        target: PyReadonlyArray1<'_, f64>,
        trail: Option<PyReadonlyArray2<'_, f64>>,
        rays: Option<PyReadonlyArray2<'_, f64>>,
        arm: f64,
        segments: Option<PyReadonlyArray2<'_, f64>>,
        colour: Option<(u8, u8, u8)>,
        others: Option<Vec<OtherArg<'_>>>,
    ) -> PyResult<()> {
        let (w, h) = self.raster.size();
        if out.shape() != [h, w, 3] {
            return Err(Error::Config(format!(
                "out must be a ({h}, {w}, 3) uint8 array; got shape {:?}",
                out.shape()
            ))
            .into());
        }
        if !(fov_y_deg.is_finite() && fov_y_deg > 0.0 && fov_y_deg < 180.0) {
            return Err(Error::Config(format!(
                "fov_y_deg = {fov_y_deg} must be a number above 0 and below 180"
            ))
            .into());
        }
        let camera = Camera {
            eye: vec3(&eye, "eye")?,
            target: vec3(&look_at, "look_at")?,
            fov_y_deg,
        };
        if camera.eye == camera.target {
            return Err(Error::Config("eye and look_at must differ".into()).into());
        }
        let (position, euler, target) = (
            vec3(&position, "position")?,
            vec3(&euler, "euler")?,
            vec3(&target, "target")?,
        );
        let all = camera
            .eye
            .iter()
            .chain(&camera.target)
            .chain(&position)
            .chain(&euler)
            .chain(&target)
            .chain(std::iter::once(&arm));
        if !all.into_iter().all(|v| v.is_finite()) {
            return Err(Error::Config(
                "the camera, position, euler, target and arm must be finite".into(),
            )
            .into());
        }
        points(&trail, "trail", &mut self.trail)?;
        points(&rays, "rays", &mut self.rays)?;
        self.segments.clear();
        if let Some(sg) = &segments {
            let v = sg.as_array();
            if v.ncols() != 6 {
                return Err(Error::Config(format!("segments must be a (K, 6) array of x0, y0, z0, x1, y1, z1 in m; got shape {:?}", v.shape())).into());
            }
            self.segments.extend(
                v.rows()
                    .into_iter()
                    .map(|r| ([r[0], r[1], r[2]], [r[3], r[4], r[5]])),
            );
        }
        self.others.clear();
        let others = others.unwrap_or_default();
        self.other_trails.resize_with(others.len(), Vec::new);
        for (i, (p, e, t, c, tr, ended)) in others.iter().enumerate() {
            let what = format!("others[{i}]");
            let (p, e, t) = (
                vec3(p, &format!("{what}'s position"))?,
                vec3(e, &format!("{what}'s euler"))?,
                vec3(t, &format!("{what}'s target"))?,
            );
            if !p.iter().chain(&e).chain(&t).all(|v| v.is_finite()) {
                return Err(Error::Config(format!(
                    "{what}'s position, euler and target must be finite"
                ))
                .into());
            }
            points(tr, &format!("{what}'s trail"), &mut self.other_trails[i])?;
            self.others.push((p, e, t, [c.0, c.1, c.2], *ended));
        }
        let buf = out
            .as_slice_mut()
            .map_err(|_| Error::Config("out must be C-contiguous".into()))?;
        let (scene, raster, trail, rays, segments) = (
            &self.scene,
            &mut self.raster,
            &self.trail,
            &self.rays,
            &self.segments,
        );
        let marks: Vec<OtherDrone<'_>> = self
            .others
            .iter()
            .zip(&self.other_trails)
            .map(
                |(&(position, euler, target, colour, ended), trail)| OtherDrone {
                    position,
                    euler,
                    target,
                    colour,
                    trail,
                    ended,
                },
            )
            .collect();
        let colour = colour.map_or(DRONE, |c| [c.0, c.1, c.2]);
        py.detach(|| {
            let f = FrameInput {
                position,
                euler,
                arm_m: arm,
                trail,
                target,
                rays,
                segments,
                colour,
                others: &marks,
            };
            raster.draw(scene, &camera, &f, buf);
        });
        Ok(())
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySceneRenderer>()?;
    Ok(())
}
