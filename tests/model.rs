//! The quadrotor model against independent results: analytic motion under
//! constant thrust, hover, free fall, the frame's signs, and moment steps.

use drone_buildings::model::{DT_S, Params, Quadrotor, State, derivative, mix, moments};
use nalgebra::Vector3;

fn hover(p: &Params) -> [f64; 4] {
    [p.tf_hover(); 4]
}

fn fly(q: &mut Quadrotor, tf: [f64; 4], seconds: f64) {
    let n = (seconds / DT_S).round() as usize;
    for _ in 0..n {
        q.step(&tf, DT_S);
    }
}

#[test]
fn climb_at_1_1_hover_follows_half_a_t_squared() {
    // z'' = 1.1 g - g = 0.981 m/s^2 from rest: z = 0.4905 t^2.
    let p = Params::paper();
    let mut q = Quadrotor::new(p, Vector3::new(10.0, 15.0, 0.0));
    assert!(q.on_ground);
    let tf = [1.1 * p.tf_hover(); 4];
    for k in 1..=100 {
        q.step(&tf, DT_S);
        let t = k as f64 * DT_S;
        assert!(
            (q.state.pos_world.z - 0.4905 * t * t).abs() < 1e-6,
            "t = {t}: z = {}",
            q.state.pos_world.z
        );
    }
    assert!((q.state.pos_world.z - 0.4905).abs() < 1e-6);
    assert_eq!(q.state.pos_world.x, 10.0);
    assert_eq!(q.state.pos_world.y, 15.0);
}

#[test]
fn hover_holds_altitude_for_ten_seconds() {
    let p = Params::paper();
    let mut q = Quadrotor::new(p, Vector3::new(0.0, 0.0, 5.0));
    fly(&mut q, hover(&p), 10.0);
    assert!(
        (q.state.pos_world.z - 5.0).abs() < 1e-3,
        "drift {}",
        q.state.pos_world.z - 5.0
    );
    assert!(q.state.pos_world.xy().norm() < 1e-9);
}

#[test]
fn resting_on_ground_at_hover_thrust_stays_put() {
    let p = Params::paper();
    let mut q = Quadrotor::new(p, Vector3::new(1.0, 2.0, 0.0));
    fly(&mut q, [0.99 * p.tf_hover(); 4], 2.0);
    assert_eq!(q.state.pos_world, Vector3::new(1.0, 2.0, 0.0));
    assert!(q.on_ground);
}

#[test]
fn free_fall_from_ten_metres() {
    let p = Params::paper();
    let mut q = Quadrotor::new(p, Vector3::new(0.0, 0.0, 10.0));
    let t_impact = (2.0 * 10.0 / p.gravity).sqrt();
    let mut k = 0;
    loop {
        let touched = q.step(&[0.0; 4], DT_S);
        k += 1;
        let t = k as f64 * DT_S;
        if touched {
            assert!(
                t >= t_impact && t < t_impact + DT_S,
                "impact at {t}, expected {t_impact}"
            );
            assert_eq!(q.state.pos_world.z, 0.0);
            assert!(q.on_ground);
            break;
        }
        let want = 10.0 - p.gravity * t * t / 2.0;
        assert!((q.state.pos_world.z - want).abs() < 1e-9, "t = {t}");
        assert!(k < 1000);
    }
}

/// Raise one rotor by 2 % for 0.3 s from hover in the air; returns the state.
fn perturb(rotor: usize) -> State {
    let p = Params::paper();
    let mut q = Quadrotor::new(p, Vector3::new(0.0, 0.0, 5.0));
    let mut tf = hover(&p);
    tf[rotor] *= 1.02;
    fly(&mut q, tf, 0.3);
    q.state
}

#[test]
fn each_rotor_tilts_and_moves_as_the_plus_frame_says() {
    // Rotor 1 (+x) up: pitch moment l b (TF3 - TF1) < 0, theta < 0, x'' ~ stheta U1 < 0.
    // The other tilt stays two orders smaller (only the gyroscopic term couples them).
    let s = perturb(0);
    assert!(
        s.euler.y < 0.0 && s.vel_world.x < 0.0 && s.euler.x.abs() < 1e-2 * s.euler.y.abs(),
        "{s:?}"
    );
    // Rotor 3 (-x) up: theta > 0, moves +x.
    let s = perturb(2);
    assert!(
        s.euler.y > 0.0 && s.vel_world.x > 0.0 && s.euler.x.abs() < 1e-2 * s.euler.y.abs(),
        "{s:?}"
    );
    // Rotor 4 (+y) up: roll moment l b (TF4 - TF2) > 0, phi > 0, y'' ~ -sphi U1 < 0.
    let s = perturb(3);
    assert!(
        s.euler.x > 0.0 && s.vel_world.y < 0.0 && s.euler.y.abs() < 1e-2 * s.euler.x.abs(),
        "{s:?}"
    );
    // Rotor 2 (-y) up: phi < 0, moves +y.
    let s = perturb(1);
    assert!(
        s.euler.x < 0.0 && s.vel_world.y > 0.0 && s.euler.y.abs() < 1e-2 * s.euler.x.abs(),
        "{s:?}"
    );
    // A single rotor also yaws: 1 and 3 (anticlockwise) make a negative yaw moment.
    assert!(perturb(0).euler.z < 0.0 && perturb(3).euler.z > 0.0);
}

#[test]
fn clockwise_rotors_faster_yaw_anticlockwise() {
    // Rotors 2 and 4 spin clockwise; speeding them up (1 and 3 slowed to keep thrust) makes a
    // positive yaw moment d (-TF1 + TF2 - TF3 + TF4): psi grows (anticlockwise from above).
    let p = Params::paper();
    let mut q = Quadrotor::new(p, Vector3::new(0.0, 0.0, 5.0));
    let h = p.tf_hover();
    let tf = [0.98 * h, 1.02 * h, 0.98 * h, 1.02 * h];
    fly(&mut q, tf, 0.5);
    assert!(q.state.euler.z > 0.0 && q.state.euler_rates.z > 0.0);
    assert!(q.state.euler.x.abs() < 1e-12 && q.state.euler.y.abs() < 1e-12);
    // ... and the reverse imbalance yaws clockwise.
    let mut q = Quadrotor::new(p, Vector3::new(0.0, 0.0, 5.0));
    fly(&mut q, [1.02 * h, 0.98 * h, 1.02 * h, 0.98 * h], 0.5);
    assert!(q.state.euler.z < 0.0);
}

#[test]
fn moment_steps_give_tau_over_inertia() {
    let p = Params::paper();
    let weight = p.mass_kg * p.gravity;
    let s = State::at_rest(Vector3::new(0.0, 0.0, 5.0));
    for (axis, tau, inertia) in [(0, 0.05, p.ixx), (1, -0.03, p.iyy), (2, 0.004, p.izz)] {
        let mut t = [0.0; 3];
        t[axis] = tau;
        let tf = mix(&p, weight, t);
        let (f, back) = moments(&p, &tf);
        assert!((f - weight).abs() < 1e-9 && (back[axis] - tau).abs() < 1e-12);
        let d = derivative(&p, &s, &tf);
        let want = tau / inertia;
        assert!(
            (d.euler_rates[axis] - want).abs() < 1e-9 * want.abs(),
            "axis {axis}"
        );
        for other in (0..3).filter(|&o| o != axis) {
            assert_eq!(d.euler_rates[other], 0.0);
        }
        // Integrated over one step from rest: rate = tau / I * dt (no coupling at zero rates
        // on a single axis).
        let mut q = Quadrotor::new(p, Vector3::new(0.0, 0.0, 5.0));
        q.step(&tf, DT_S);
        assert!((q.state.euler_rates[axis] - want * DT_S).abs() < 1e-6 * (want * DT_S).abs());
    }
}

#[test]
fn a_tilted_drone_lands_level_and_lifts_off_straight() {
    // the ground rights the drone: a fall that ends in contact leaves it at rest, roll and pitch
    // zero, yaw kept; it then lifts off vertically instead of flying off along its old tilt
    let p = Params::paper();
    let mut q = Quadrotor::new(p, Vector3::new(3.0, 4.0, 0.6));
    q.on_ground = false;
    q.state.euler = Vector3::new(-0.88, 0.3, 1.2);
    let mut touched = false;
    for _ in 0..200 {
        if q.step(&[0.0; 4], DT_S) {
            touched = true;
            break;
        }
    }
    assert!(touched && q.on_ground);
    let s = q.state;
    assert_eq!((s.euler.x, s.euler.y), (0.0, 0.0), "{s:?}");
    assert!((s.euler.z - 1.2).abs() < 1e-12, "yaw kept: {}", s.euler.z);
    assert_eq!(
        (s.vel_world.norm(), s.euler_rates.norm(), s.pos_world.z),
        (0.0, 0.0, 0.0)
    );
    let (x, y) = (s.pos_world.x, s.pos_world.y);
    let up = hover(&p).map(|t| 1.1 * t);
    for _ in 0..100 {
        q.step(&up, DT_S);
    }
    assert!(
        q.state.pos_world.z > 0.04,
        "lifted off: z = {}",
        q.state.pos_world.z
    );
    assert!((q.state.pos_world.x - x).abs() < 1e-12 && (q.state.pos_world.y - y).abs() < 1e-12);
}
