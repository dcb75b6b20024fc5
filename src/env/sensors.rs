//! The 3-D sensors' settings (docs/sensors.md): `lidar_rings` (rings of rays at stated
//! elevations, heading- or body-fixed) and `depth_camera` (a forward pinhole depth image at a
//! rate that divides `control_hz`). Both are off by default; their rows are in `ARGUMENTS`
//! (super::config), their casts in the world (`World::ring_scan`, `World::depth_image`).

use super::value::Value;
use crate::error::{Result, config_err};
use crate::world::{MAX_FOV_DEG, MAX_IMAGE_SIDE};

/// Most rings.
pub const MAX_RINGS: usize = 16;
/// Most rays per ring.
pub const MAX_RING_RAYS: usize = 360;
/// Rays per ring when `lidar_rings` does not say.
pub const DEFAULT_RING_RAYS: usize = 32;
/// Largest ring elevation (either sign), degrees.
pub const MAX_ELEVATION_DEG: f64 = 90.0;
/// Largest camera pitch (either sign), degrees.
pub const MAX_CAMERA_PITCH_DEG: f64 = 90.0;

/// The frame the rings turn with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum RingFrame {
    /// With the heading (yaw) only: elevations are from the horizontal whatever the tilt.
    Heading,
    /// With the whole attitude (roll, pitch and yaw): mounted on the body.
    Body,
}

impl RingFrame {
    pub const NAMES: [&'static str; 2] = ["heading", "body"];

    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }
}

/// `lidar_rings`: one ring of `rays` rays (ray k at azimuth 2 pi k / rays, k = 0 forward,
/// anticlockwise from above) per elevation.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LidarRings {
    /// Elevation of each ring above the frame's horizontal plane, degrees.
    pub elevations_deg: Vec<f64>,
    pub rays: usize,
    pub frame: RingFrame,
}

impl LidarRings {
    /// Values in the observation: rings times rays.
    pub fn len(&self) -> usize {
        self.elevations_deg.len() * self.rays
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The error for a setting outside what is allowed, naming it.
    pub fn validate(&self) -> Result<()> {
        let n = self.elevations_deg.len();
        if !(1..=MAX_RINGS).contains(&n) {
            return Err(config_err(format!(
                "lidar_rings has {n} elevations; allowed: 1 to {MAX_RINGS} elevations, each a finite number of degrees in [-{MAX_ELEVATION_DEG}, {MAX_ELEVATION_DEG}]"
            )));
        }
        for (i, e) in self.elevations_deg.iter().enumerate() {
            if !(e.is_finite() && e.abs() <= MAX_ELEVATION_DEG) {
                return Err(config_err(format!(
                    "lidar_rings elevation {i} = {e} deg; allowed: a finite number of degrees in [-{MAX_ELEVATION_DEG}, {MAX_ELEVATION_DEG}]"
                )));
            }
        }
        if !(1..=MAX_RING_RAYS).contains(&self.rays) {
            return Err(config_err(format!(
                "lidar_rings[\"rays\"] = {}; allowed: an integer from 1 to {MAX_RING_RAYS}",
                self.rays
            )));
        }
        Ok(())
    }

    /// Each ray's unit direction in the ring's frame (forward, left, up), ring by ring.
    pub fn directions(&self) -> Vec<[f64; 3]> {
        let mut v = Vec::with_capacity(self.len());
        for e in &self.elevations_deg {
            for k in 0..self.rays {
                let a = std::f64::consts::TAU * k as f64 / self.rays as f64;
                v.push(crate::world::ring_direction(e.to_radians(), a));
            }
        }
        v
    }
}

/// `depth_camera`: a `width` x `height` image, horizontal field of view `fov_deg`, optical
/// axis pitched up by `pitch_deg` from the body's forward axis, a new frame `hz` times a second
/// (0: every agent step), held between frames.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DepthCamera {
    pub width: usize,
    pub height: usize,
    pub fov_deg: f64,
    pub pitch_deg: f64,
    pub hz: u32,
}

impl Default for DepthCamera {
    fn default() -> Self {
        DepthCamera {
            width: 64,
            height: 48,
            fov_deg: 90.0,
            pitch_deg: 0.0,
            hz: 0,
        }
    }
}

impl DepthCamera {
    pub fn pixels(&self) -> usize {
        self.width * self.height
    }

    /// Agent steps per frame at `control_hz`.
    pub fn steps_per_frame(&self, control_hz: u32) -> u64 {
        // hz 0 (every step) gives 1
        control_hz.checked_div(self.hz).map_or(1, |q| q.max(1)) as u64
    }

    /// The error for a setting outside what is allowed, naming it.
    pub fn validate(&self, control_hz: u32) -> Result<()> {
        for (key, v) in [("width", self.width), ("height", self.height)] {
            if !(1..=MAX_IMAGE_SIDE).contains(&v) {
                return Err(config_err(format!(
                    "depth_camera[{key:?}] = {v}; allowed: an integer from 1 to {MAX_IMAGE_SIDE} pixels"
                )));
            }
        }
        if !(self.fov_deg.is_finite() && self.fov_deg > 0.0 && self.fov_deg < MAX_FOV_DEG) {
            return Err(config_err(format!(
                "depth_camera[\"fov_deg\"] = {}; allowed: a number of degrees in (0, {MAX_FOV_DEG}), both ends excluded",
                self.fov_deg
            )));
        }
        if !(self.pitch_deg.is_finite() && self.pitch_deg.abs() <= MAX_CAMERA_PITCH_DEG) {
            return Err(config_err(format!(
                "depth_camera[\"pitch_deg\"] = {}; allowed: a finite number of degrees in [-{MAX_CAMERA_PITCH_DEG}, {MAX_CAMERA_PITCH_DEG}]",
                self.pitch_deg
            )));
        }
        if self.hz != 0 && (self.hz > control_hz || !control_hz.is_multiple_of(self.hz)) {
            let d: Vec<String> = (1..=control_hz)
                .filter(|d| control_hz.is_multiple_of(*d))
                .map(|d| d.to_string())
                .collect();
            return Err(config_err(format!(
                "depth_camera[\"hz\"] = {} does not divide control_hz = {control_hz}; allowed: 0 (every agent step) or {}",
                self.hz,
                d.join(", ")
            )));
        }
        Ok(())
    }
}

/// An integer for `what` (an int, or a float with an integral value) within `0..=max`.
fn integer(what: &str, v: &Value, allowed: &str) -> Result<usize> {
    let bad = || config_err(format!("{what} = {v}; allowed: {allowed}"));
    let i = match v {
        Value::Int(i) => *i,
        Value::Float(x) if x.is_finite() && x.fract() == 0.0 && x.abs() < 1e12 => *x as i128,
        _ => return Err(bad()),
    };
    usize::try_from(i)
        .ok()
        .filter(|&u| u <= 1 << 40)
        .ok_or_else(bad)
}

fn number(what: &str, v: &Value, allowed: &str) -> Result<f64> {
    match v {
        Value::Int(i) => Ok(*i as f64),
        Value::Float(x) => Ok(*x),
        _ => Err(config_err(format!("{what} = {v}; allowed: {allowed}"))),
    }
}

/// What `lidar_rings` allows, as text.
pub fn rings_allowed() -> String {
    format!(
        "a sequence of 1 to {MAX_RINGS} elevations (degrees, each in [-{MAX_ELEVATION_DEG}, {MAX_ELEVATION_DEG}]), or a dict of elevations, rays (1 to {MAX_RING_RAYS}, default {DEFAULT_RING_RAYS}) and frame (\"heading\", the default, or \"body\"), or None"
    )
}

/// The `lidar_rings` value: a sequence of elevations, or a dict of `elevations`, `rays`, `frame`.
pub fn rings_from(v: &Value) -> Result<LidarRings> {
    let mut r = LidarRings {
        elevations_deg: Vec::new(),
        rays: DEFAULT_RING_RAYS,
        frame: RingFrame::Heading,
    };
    let elevations = |v: &Value| -> Result<Vec<f64>> {
        match v {
            Value::Vector(x) => Ok(x.clone()),
            Value::Int(_) | Value::Float(_) => Ok(vec![number("lidar_rings", v, "")?]),
            _ => Err(config_err(format!(
                "lidar_rings elevations = {v}; allowed: {}",
                rings_allowed()
            ))),
        }
    };
    match v {
        Value::Dict(d) => {
            let mut seen = false;
            for (k, x) in d {
                match k.as_str() {
                    "elevations" => {
                        r.elevations_deg = elevations(x)?;
                        seen = true;
                    }
                    "rays" => {
                        r.rays = integer(
                            "lidar_rings[\"rays\"]",
                            x,
                            &format!("an integer from 1 to {MAX_RING_RAYS}"),
                        )?
                    }
                    "frame" => {
                        r.frame = match x {
                            Value::Str(s) if s == "heading" => RingFrame::Heading,
                            Value::Str(s) if s == "body" => RingFrame::Body,
                            _ => {
                                return Err(config_err(format!(
                                    "lidar_rings[\"frame\"] = {x}; allowed: \"heading\" or \"body\""
                                )));
                            }
                        }
                    }
                    _ => {
                        return Err(config_err(format!(
                            "unknown lidar_rings key {k:?}; allowed: elevations, rays, frame"
                        )));
                    }
                }
            }
            if !seen {
                return Err(config_err(format!(
                    "lidar_rings = {v} has no \"elevations\"; allowed: {}",
                    rings_allowed()
                )));
            }
        }
        _ => r.elevations_deg = elevations(v)?,
    }
    r.validate()?;
    Ok(r)
}

/// The `depth_camera` value: a dict of `width`, `height`, `fov_deg`, `pitch_deg`, `hz` (the
/// others keep their defaults); checked against `control_hz` by [`DepthCamera::validate`].
pub fn camera_from(v: &Value) -> Result<DepthCamera> {
    let mut c = DepthCamera::default();
    let Value::Dict(d) = v else {
        return Err(config_err(format!(
            "depth_camera = {v}; allowed: a dict of width, height, fov_deg, pitch_deg, hz, or None"
        )));
    };
    let side = format!("an integer from 1 to {MAX_IMAGE_SIDE} pixels");
    for (k, x) in d {
        let what = format!("depth_camera[{k:?}]");
        match k.as_str() {
            "width" => c.width = integer(&what, x, &side)?,
            "height" => c.height = integer(&what, x, &side)?,
            "fov_deg" => c.fov_deg = number(&what, x, &format!("a number of degrees in (0, {MAX_FOV_DEG})"))?,
            "pitch_deg" => c.pitch_deg = number(&what, x, &format!("a number of degrees in [-{MAX_CAMERA_PITCH_DEG}, {MAX_CAMERA_PITCH_DEG}]"))?,
            "hz" => {
                c.hz = u32::try_from(integer(&what, x, "0 (every agent step) or an integer that divides control_hz")?)
                    .map_err(|_| config_err(format!("{what} = {x}; allowed: 0 (every agent step) or an integer that divides control_hz")))?
            }
            _ => return Err(config_err(format!("unknown depth_camera key {k:?}; allowed: width, height, fov_deg, pitch_deg, hz"))),
        }
    }
    Ok(c)
}
