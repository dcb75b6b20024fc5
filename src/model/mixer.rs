//! The plus-frame moment equations (docs/model.md, replacing the paper's Eqs. 9-11) and
//! their inverse, the mixer.
//!
//! Rotor 1 at +x, 2 at -y, 3 at -x, 4 at +y; rotors 1 and 3 spin anticlockwise seen from
//! above, 2 and 4 clockwise.

use super::params::Params;

/// Total thrust (N) and body moments (roll, pitch, yaw; N m) from the four rotor commands.
#[inline]
pub fn moments(p: &Params, tf: &[f64; 4]) -> (f64, [f64; 3]) {
    let b = p.thrust_coeff;
    let thrust_n = b * (tf[0] + tf[1] + tf[2] + tf[3]);
    let tau_phi = p.arm_m * b * (tf[3] - tf[1]);
    let tau_theta = p.arm_m * b * (tf[2] - tf[0]);
    let tau_psi = p.drag_coeff * (-tf[0] + tf[1] - tf[2] + tf[3]);
    (thrust_n, [tau_phi, tau_theta, tau_psi])
}

/// The mixer: rotor commands (rad^2/s^2, unclipped) that produce total thrust `thrust_n` (N) and
/// body moments `tau` = (roll, pitch, yaw) in N m. The exact inverse of [`moments`].
#[inline]
pub fn mix(p: &Params, thrust_n: f64, tau: [f64; 3]) -> [f64; 4] {
    let b = p.thrust_coeff;
    let l = p.arm_m;
    let d = p.drag_coeff;
    let f = thrust_n / (4.0 * b);
    let r = tau[0] / (2.0 * l * b);
    let q = tau[1] / (2.0 * l * b);
    let y = tau[2] / (4.0 * d);
    [f - q - y, f - r + y, f + q - y, f + r + y]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mixer_inverts_moments() {
        let p = Params::paper();
        let tf = [41_000.0, 55_500.0, 60_250.0, 47_800.0];
        let (f, tau) = moments(&p, &tf);
        let back = mix(&p, f, tau);
        for i in 0..4 {
            assert!((back[i] - tf[i]).abs() < 1e-7 * tf[i], "{back:?} vs {tf:?}");
        }
    }

    #[test]
    fn hover_thrust_mixes_to_hover_command() {
        let p = Params::paper();
        let tf = mix(&p, p.mass_kg * p.gravity, [0.0; 3]);
        for v in tf {
            assert!((v - p.tf_hover()).abs() < 1e-9);
        }
    }
}
