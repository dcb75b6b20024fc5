//! The env's observation writers: the state or egocentric vector with its lidar ranges and
//! rings, and the depth image, written in place into the buffers made at construction (nothing
//! is allocated per step).

use super::Env;
use crate::env::config::EnvConfig;
use crate::env::observation::{ObservationKind, ObservationLayout, STATE_LEN, write_egocentric};
use crate::env::sensors::RingFrame;
use crate::world::{
    DRONE_RADIUS_M, Nearby, World, balls_depth, balls_lidar, balls_rings, body_rotation,
    yaw_rotation,
};

impl Env {
    /// Observation: the slices of [`ObservationLayout`] (position, target minus position,
    /// velocity, Euler angles wrapped to [-pi, pi), Euler rates, then the lidar ranges over the
    /// sensor range).
    pub(super) fn write_observation(&mut self) {
        if self.cfg.observation != ObservationKind::State {
            return self.write_egocentric();
        }
        let s = &self.drone.state;
        let o = &mut self.obs;
        ObservationLayout::write_state(o, s, &self.scenario.target);
        if !self.rays.lidar.is_empty() {
            let ranges = self.cfg.observation_layout().ranges();
            self.world.lidar_scan(
                s.pos_world.into(),
                s.euler.z,
                &self.rays.lidar,
                self.cfg.lidar_range_m,
                &mut o[ranges.clone()],
                &mut self.nearby,
            );
            if !self.others.is_empty() {
                balls_lidar(
                    s.pos_world.into(),
                    s.euler.z,
                    &self.rays.lidar,
                    self.cfg.lidar_range_m,
                    &mut o[ranges],
                    &self.others,
                    DRONE_RADIUS_M,
                );
            }
        }
        if !self.rays.rings.is_empty() {
            let r = self.cfg.observation_layout().rings_range();
            Self::scan_rings(
                &self.world,
                &self.cfg,
                s,
                &self.rays.rings,
                &mut o[r],
                &mut self.nearby,
                &self.others,
            );
        }
        if let Some(r) = self.realism.as_mut() {
            r.noise(o);
        }
        ObservationLayout::clip_state(o);
        self.write_depth();
    }

    /// The rings' ranges into `out`, turned with the heading or the whole attitude.
    #[inline]
    pub(super) fn scan_rings(
        world: &World,
        cfg: &EnvConfig,
        s: &crate::model::State,
        dirs: &[[f64; 3]],
        out: &mut [f32],
        nearby: &mut Nearby,
        others: &[[f64; 3]],
    ) {
        let frame = cfg
            .lidar_rings
            .as_ref()
            .map_or(RingFrame::Heading, |r| r.frame);
        let m = match frame {
            RingFrame::Heading => yaw_rotation(s.euler.z),
            RingFrame::Body => body_rotation(s.euler.x, s.euler.y, s.euler.z),
        };
        world.ring_scan(s.pos_world.into(), &m, dirs, cfg.lidar_range_m, out, nearby);
        if !others.is_empty() {
            balls_rings(
                s.pos_world.into(),
                &m,
                dirs,
                cfg.lidar_range_m,
                out,
                others,
                DRONE_RADIUS_M,
            );
        }
    }

    /// A new depth frame when one is due (at reset and every `control_hz / hz` agent steps;
    /// held in between), from the true pose.
    pub(super) fn write_depth(&mut self) {
        let (Some(cam), Some(frame)) = (self.rays.camera.as_ref(), self.frame.as_deref_mut())
        else {
            return;
        };
        let every = self
            .cfg
            .depth_camera
            .map_or(1, |c| c.steps_per_frame(self.cfg.control_hz));
        if !self.steps.is_multiple_of(every) {
            return;
        }
        let s = &self.drone.state;
        let m = cam.to_world(s.euler.x, s.euler.y, s.euler.z);
        let r = self.cfg.lidar_range_m;
        self.world.depth_image(
            s.pos_world.into(),
            &m,
            cam,
            r,
            &mut frame.metres,
            &mut self.nearby,
        );
        if !self.others.is_empty() {
            balls_depth(
                s.pos_world.into(),
                &m,
                cam,
                r,
                &mut frame.metres,
                &self.others,
                DRONE_RADIUS_M,
            );
        }
        self.quantize_depth();
    }

    /// The observed image from the frame's distances: 255 * distance / range, rounded.
    pub(super) fn quantize_depth(&mut self) {
        let k = (255.0 / self.cfg.lidar_range_m) as f32;
        let Some(f) = self.frame.as_deref_mut() else {
            return;
        };
        for (q, &d) in f.image.iter_mut().zip(f.metres.iter()) {
            *q = (d * k).round().clamp(0.0, 255.0) as u8;
        }
    }

    /// The egocentric observation: the state one (with its noise) into the scratch buffer, the
    /// seen map updated from it (as the sensed baseline updates its map from its observation),
    /// then [`write_egocentric`].
    pub(super) fn write_egocentric(&mut self) {
        let s = &self.drone.state;
        let o = &mut self.scratch;
        ObservationLayout::write_state(o, s, &self.scenario.target);
        let n = self.rays.lidar.len();
        if n > 0 {
            self.world.lidar_scan(
                s.pos_world.into(),
                s.euler.z,
                &self.rays.lidar,
                self.cfg.lidar_range_m,
                &mut o[STATE_LEN..STATE_LEN + n],
                &mut self.nearby,
            );
            if !self.others.is_empty() {
                balls_lidar(
                    s.pos_world.into(),
                    s.euler.z,
                    &self.rays.lidar,
                    self.cfg.lidar_range_m,
                    &mut o[STATE_LEN..STATE_LEN + n],
                    &self.others,
                    DRONE_RADIUS_M,
                );
            }
        }
        let nr = self.rays.rings.len();
        if nr > 0 {
            Self::scan_rings(
                &self.world,
                &self.cfg,
                s,
                &self.rays.rings,
                &mut o[STATE_LEN + n..STATE_LEN + n + nr],
                &mut self.nearby,
                &self.others,
            );
        }
        if let Some(r) = self.realism.as_mut() {
            r.noise(o);
        }
        ObservationLayout::clip_state(o);
        if let Some(m) = self.seen.as_mut() {
            m.observe_hits(
                [o[0] as f64, o[1] as f64, o[2] as f64],
                o[11] as f64,
                &o[STATE_LEN..STATE_LEN + n],
            );
        }
        let b = &self.scenario.bounds;
        let sides = [b.min[0], b.min[1], b.max[0], b.max[1]];
        write_egocentric(
            &mut self.obs,
            &self.scratch,
            n + nr,
            b.max[2],
            self.seen.as_deref(),
            self.cfg.seen_patch,
            sides,
            self.cfg.lidar_range_m,
        );
        self.write_depth();
    }
}
