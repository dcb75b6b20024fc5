//! Physical parameters (the paper's Table 1) and rotor limits.

use crate::error::{Result, config_err};

/// The thrust-to-weight ratio must be above this (the drone must lift off)...
pub const MIN_TWR: f64 = 1.0;
/// ...and at most this.
pub const MAX_TWR: f64 = 10.0;

/// Quadrotor parameters. Defaults are the paper's Table 1; `twr` is ours (docs/model.md).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Params {
    /// Mass M, kg (0.65).
    pub mass_kg: f64,
    /// Arm length l, centre to rotor, m (0.23).
    pub arm_m: f64,
    /// Thrust coefficient b: rotor thrust = b TF, N s^2 (3.13e-5).
    pub thrust_coeff: f64,
    /// Drag coefficient d: rotor drag torque = d TF, N m s^2 (7.5e-7).
    pub drag_coeff: f64,
    /// Inertia about body x, kg m^2 (7.5e-3).
    pub ixx: f64,
    /// Inertia about body y, kg m^2 (7.5e-3).
    pub iyy: f64,
    /// Inertia about body z, kg m^2 (1.3e-2).
    pub izz: f64,
    /// Rotor inertia Jr, kg m^2 (6e-5).
    pub rotor_inertia: f64,
    /// Gravity g, m/s^2 (9.81).
    pub gravity: f64,
    /// Thrust-to-weight ratio: TF_max = twr * TF_hover (2.0).
    pub twr: f64,
}

impl Default for Params {
    fn default() -> Self {
        Self::paper()
    }
}

impl Params {
    /// The paper's Table 1 with a thrust-to-weight ratio of 2.
    pub const fn paper() -> Self {
        Params {
            mass_kg: 0.65,
            arm_m: 0.23,
            thrust_coeff: 3.13e-5,
            drag_coeff: 7.5e-7,
            ixx: 7.5e-3,
            iyy: 7.5e-3,
            izz: 1.3e-2,
            rotor_inertia: 6e-5,
            gravity: 9.81,
            twr: 2.0,
        }
    }

    /// Rotor command that holds the drone in hover: M g / 4b, rad^2/s^2 (50 930 for Table 1).
    #[inline]
    pub fn tf_hover(&self) -> f64 {
        self.mass_kg * self.gravity / (4.0 * self.thrust_coeff)
    }

    /// Largest rotor command, rad^2/s^2: `twr * tf_hover`.
    #[inline]
    pub fn tf_max(&self) -> f64 {
        self.twr * self.tf_hover()
    }

    /// Checks every field is finite and positive, and that the drone can lift off (twr > 1).
    pub fn validate(&self) -> Result<()> {
        let fields = [
            ("mass_kg", self.mass_kg),
            ("arm_m", self.arm_m),
            ("thrust_coeff", self.thrust_coeff),
            ("drag_coeff", self.drag_coeff),
            ("ixx", self.ixx),
            ("iyy", self.iyy),
            ("izz", self.izz),
            ("rotor_inertia", self.rotor_inertia),
            ("gravity", self.gravity),
        ];
        for (name, v) in fields {
            if !(v.is_finite() && v > 0.0) {
                return Err(config_err(format!(
                    "{name} must be finite and > 0, got {v}"
                )));
            }
        }
        if !(self.twr.is_finite() && self.twr > MIN_TWR && self.twr <= MAX_TWR) {
            return Err(config_err(format!(
                "twr (thrust-to-weight ratio) must be in ({MIN_TWR}, {MAX_TWR}], got {}",
                self.twr
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hover_command_matches_design() {
        let p = Params::paper();
        // docs/model.md: TF_hover = M g / 4b = 50 930 rad^2/s^2, w = 225.7 rad/s.
        assert!((p.tf_hover() - 50_930.0).abs() < 1.0, "{}", p.tf_hover());
        assert!((p.tf_hover().sqrt() - 225.7).abs() < 0.05);
        assert!((p.tf_max() - 2.0 * p.tf_hover()).abs() < 1e-9);
    }

    #[test]
    fn validate_rejects_bad_values() {
        let mut p = Params::paper();
        p.mass_kg = f64::NAN;
        assert!(p.validate().unwrap_err().to_string().contains("mass_kg"));
        let mut p = Params::paper();
        p.twr = 0.9;
        assert!(p.validate().unwrap_err().to_string().contains("twr"));
        assert!(Params::paper().validate().is_ok());
    }
}
