//! The flight path, the six-PID controller and its tuning against independent results.

use drone_buildings::baseline::*;
use drone_buildings::env::{
    AttitudeController, ControllerConfig, Gains, PidForm, VelocityController,
};
use drone_buildings::model::{DT_S, Params, Quadrotor};
use drone_buildings::world::scenario_shortest_path;
use drone_buildings::world::{DRONE_RADIUS_M, Scenario};
use nalgebra::Vector3;

fn setup(case: &str, speed: f64) -> (Scenario, Trajectory) {
    let s = Scenario::builtin(case).unwrap();
    let plan = scenario_shortest_path(&s, 2.0).unwrap();
    let t = Trajectory::new(&s, &plan.waypoints, TrajectoryConfig::with_speed(speed)).unwrap();
    (s, t)
}

// ---- allocation counter (per thread, so parallel tests do not interfere) ----
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;
thread_local! { static ALLOCS: Cell<usize> = const { Cell::new(0) }; }
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;
fn allocs() -> usize {
    ALLOCS.with(|c| c.get())
}

fn airborne(pos: [f64; 3]) -> Quadrotor {
    let mut q = Quadrotor::new(Params::paper(), Vector3::from(pos));
    q.on_ground = false;
    q
}

fn hold(pos: [f64; 3]) -> Reference {
    Reference {
        pos_world: Vector3::from(pos),
        ..Default::default()
    }
}

#[test]
fn hover_holds_under_the_controller() {
    let mut q = airborne([5.0, 5.0, 5.0]);
    let mut c = Controller::new(Gains::hand_set(), ControllerConfig::default()).unwrap();
    let r = hold([5.0, 5.0, 5.0]);
    for _ in 0..1000 {
        let out = c.step(&q.state, &r);
        assert!(!out.saturated);
        q.step(&out.tf, DT_S);
    }
    assert!(
        (q.state.pos_world - r.pos_world).norm() < 1e-6,
        "{:?}",
        q.state.pos_world
    );
    let p = Params::paper();
    let out = c.step(&q.state, &r);
    for tf in out.tf {
        assert!(
            (tf - p.tf_hover()).abs() < 1e-3 * p.tf_hover(),
            "{tf} vs hover {}",
            p.tf_hover()
        );
    }
}

#[test]
fn position_step_response_settles() {
    let mut q = airborne([0.0, 0.0, 5.0]);
    let mut c = Controller::new(Gains::hand_set(), ControllerConfig::default()).unwrap();
    let r = hold([1.0, -1.0, 5.5]);
    let mut peak: f64 = 0.0;
    for _ in 0..2000 {
        let out = c.step(&q.state, &r);
        q.step(&out.tf, DT_S);
        peak = peak.max(q.state.pos_world.x);
    }
    assert!(
        (q.state.pos_world - r.pos_world).norm() < 0.01,
        "{:?}",
        q.state.pos_world
    );
    assert!(peak < 1.25, "x overshoot {peak}");
}

#[test]
fn paper_literal_form_tracks_worse() {
    let mut q = airborne([0.0, 0.0, 5.0]);
    let cfg = ControllerConfig {
        form: PidForm::PaperIncremental,
        ..Default::default()
    };
    let mut c = Controller::new(Gains::hand_set(), cfg).unwrap();
    let r = hold([0.5, 0.0, 5.0]);
    let mut err: f64 = 0.0;
    for _ in 0..500 {
        let out = c.step(&q.state, &r);
        q.step(&out.tf, DT_S);
        err = err.max((q.state.pos_world - r.pos_world).norm());
        if !q.state.is_finite() {
            break;
        }
    }
    // The default form settles this step within 0.5 m at once; Eq. 25 literal runs away.
    assert!(
        !(err < 1.0),
        "literal Eq. 25 unexpectedly stable: max error {err}"
    );
}

#[test]
fn inner_loops_are_deterministic_allocation_free_and_reset() {
    let p = Params::paper();
    let mut a = AttitudeController::new(Gains::hand_set(), ControllerConfig::default()).unwrap();
    let mut v = VelocityController::new(Gains::hand_set(), ControllerConfig::default()).unwrap();
    let run = |a: &mut AttitudeController, v: &mut VelocityController| {
        let mut q = airborne([0.0, 0.0, 5.0]);
        let mut out = Vec::with_capacity(400);
        let before = allocs();
        for k in 0..200 {
            let o = if k < 100 {
                a.step(&q.state, p.mass_kg * p.gravity, 0.05, -0.03, 0.1)
            } else {
                v.step(&q.state, [0.5, 0.2, -0.1], -0.1)
            };
            q.step(&o.tf, DT_S);
            assert!(o.tf.iter().all(|&t| (0.0..=p.tf_max()).contains(&t)));
            unsafe_push(&mut out, o.tf);
        }
        assert_eq!(allocs(), before, "the inner loops allocated");
        out
    };
    let first = run(&mut a, &mut v);
    a.reset();
    v.reset();
    let second = run(&mut a, &mut v);
    assert_eq!(first, second);
}

/// Push within capacity (no allocation).
fn unsafe_push(v: &mut Vec<[f64; 4]>, x: [f64; 4]) {
    assert!(v.len() < v.capacity());
    v.push(x);
}

#[test]
fn sampling_and_control_do_not_allocate() {
    let (_, t) = setup("case1", 1.0);
    let mut c = Controller::new(Gains::hand_set(), ControllerConfig::default()).unwrap();
    let q = airborne([10.0, 15.0, 0.5]);
    let before = allocs();
    let mut acc = 0.0;
    for k in 0..5000 {
        let r = t.sample(k as f64 * 0.07);
        acc += c.step(&q.state, &r).tf[0] + r.pos_world.x;
    }
    assert_eq!(allocs(), before);
    assert!(acc.is_finite());
}

#[test]
fn takeoff_is_z_equals_climb_rate_times_t() {
    let s = Scenario::builtin("case1").unwrap();
    let plan = scenario_shortest_path(&s, 2.0).unwrap();
    let cfg = TrajectoryConfig {
        takeoff_blend_s: 0.0,
        ..Default::default()
    };
    let t = Trajectory::new(&s, &plan.waypoints, cfg).unwrap();
    assert!((t.takeoff_duration_s() - 10.0).abs() < 1e-12);
    for k in 0..=100 {
        let tt = k as f64 * 0.1;
        let r = t.sample(tt);
        assert!(
            (r.pos_world.z - 0.5 * tt).abs() < 1e-12,
            "z({tt}) = {}",
            r.pos_world.z
        );
        assert_eq!((r.pos_world.x, r.pos_world.y), (10.0, 15.0));
    }
    // With the default blends: the slope is 0.5 m/s between them and the climb ends at rest.
    let (_, t) = setup("case1", 1.0);
    for tt in [1.5, 4.0, 9.5] {
        let r = t.sample(tt);
        assert!(
            (r.vel_world.z - 0.5).abs() < 1e-12 && (r.pos_world.z - 0.5 * (tt - 0.5)).abs() < 1e-12
        );
    }
    let top = t.sample(t.takeoff_duration_s());
    assert!((top.pos_world.z - 5.0).abs() < 1e-12 && top.vel_world.norm() < 1e-12);
    let eq = t.equations();
    assert_eq!(eq[0].name, "Region I");
    assert_eq!(eq[0].coeffs[1], 0.5);
}

#[test]
fn trajectory_is_c2_at_joins_and_consistent() {
    for (case, v) in [("case1", 1.0), ("case2", 3.0)] {
        let (s, t) = setup(case, v);
        let joins = t.join_times_s();
        assert!(joins.len() >= 2 * (t.waypoints().len() - 2));
        let h = 1e-6;
        for &tj in &joins {
            let (a, b) = (t.sample(tj - h), t.sample(tj + h));
            assert!(
                (a.pos_world - b.pos_world).norm() < 1e-4,
                "{case} position jump at {tj}"
            );
            assert!(
                (a.vel_world - b.vel_world).norm() < 1e-4,
                "{case} velocity jump at {tj}"
            );
            assert!(
                (a.acc_world - b.acc_world).norm() < 1e-3,
                "{case} acceleration jump at {tj}: {:?} {:?}",
                a.acc_world,
                b.acc_world
            );
        }
        // Velocity and acceleration are the derivatives of position and velocity.
        let hd = 1e-4;
        for k in 1..400 {
            let tt = k as f64 * t.duration_s() / 400.0;
            let (a, m, b) = (t.sample(tt - hd), t.sample(tt), t.sample(tt + hd));
            let vn = (b.pos_world - a.pos_world) / (2.0 * hd);
            let an = (b.vel_world - a.vel_world) / (2.0 * hd);
            assert!(
                (vn - m.vel_world).norm() < 1e-5,
                "{case} t={tt}: {vn:?} vs {:?}",
                m.vel_world
            );
            assert!(
                (an - m.acc_world).norm() < 1e-3,
                "{case} t={tt}: {an:?} vs {:?}",
                m.acc_world
            );
            assert!(m.vel_world.norm() <= v + 1e-9);
        }
        // Ends at the target at rest.
        let e = t.sample(t.duration_s());
        assert!(
            (e.pos_world - Vector3::from(s.target)).norm() < 1e-9 && e.vel_world.norm() < 1e-12
        );
        let eqs = t.equations();
        assert_eq!(eqs.len(), t.waypoints().len());
        assert!(
            eqs[1..]
                .iter()
                .all(|r| r.coeffs.len() == 4 && r.text.contains("Z_d = 5"))
        );
    }
}

#[test]
fn corridor_clears_every_building_by_the_margin() {
    let margin = 0.5;
    for case in ["case1", "case2"] {
        let (s, t) = setup(case, 1.0);
        // Independent check with rapier: sweep a ball of radius + margin along the samples.
        let world = drone_buildings::world::World::new(&s, DRONE_RADIUS_M + margin);
        let n = 20_000;
        let mut prev = t.sample(0.0).pos_world;
        for k in 1..=n {
            let p = t.sample(t.duration_s() * k as f64 / n as f64).pos_world;
            assert!(
                world
                    .sweep_ball([prev.x, prev.y, prev.z], [p.x, p.y, p.z])
                    .is_none(),
                "{case}: corridor hit at {p:?}"
            );
            for b in &s.buildings {
                assert!(b.distance3([p.x, p.y, p.z]) >= DRONE_RADIUS_M + margin);
            }
            prev = p;
        }
        assert!(t.min_clearance_m() >= DRONE_RADIUS_M + margin);
    }
}

#[test]
fn long_corner_blends_are_repaired_and_unsafe_plans_refused() {
    let s = Scenario::builtin("case1").unwrap();
    let plan = scenario_shortest_path(&s, 1.0).unwrap();
    let cfg = TrajectoryConfig {
        corner_length_m: 40.0,
        margin_m: 0.6,
        ..Default::default()
    };
    let t = Trajectory::new(&s, &plan.waypoints, cfg).unwrap();
    assert!(
        t.corner_lengths_m().iter().any(|&l| l < 40.0 * 0.71),
        "{:?}",
        t.corner_lengths_m()
    );
    assert!(t.min_clearance_m() >= DRONE_RADIUS_M + 0.6);
    // A straight line from start to target crosses buildings: refused.
    let straight = [[s.start[0], s.start[1]], [s.target[0], s.target[1]]];
    assert!(Trajectory::new(&s, &straight, TrajectoryConfig::default()).is_err());
    // Waypoints that do not start at the start: refused.
    assert!(
        Trajectory::new(
            &s,
            &[[0.0, 0.0], [s.target[0], s.target[1]]],
            TrajectoryConfig::default()
        )
        .is_err()
    );
}

fn check_targets(case: &str, speed: f64, max_err: f64) -> FlightMetrics {
    let (s, t) = setup(case, speed);
    // (examples/control_report.rs prints these metrics as a report)
    let m = fly(&s, &t, &Gains::hand_set(), &FlyOptions::default())
        .unwrap()
        .metrics;
    assert!(m.reached_target && !m.contact, "{case} {speed} m/s: {m:?}");
    assert!(
        m.max_tracking_error_m <= max_err,
        "{case} {speed} m/s: max error {}",
        m.max_tracking_error_m
    );
    m
}

#[test]
fn targets_at_1_mps_case1_and_case2() {
    for case in ["case1", "case2"] {
        let m = check_targets(case, 1.0, 0.02);
        assert!(m.altitude_overshoot_m <= 0.02, "{m:?}");
        assert!(
            m.roll_oscillation_rad <= 0.025 && m.max_abs_roll_rad <= 0.025,
            "{m:?}"
        );
        assert_eq!(m.saturated_steps, 0);
        assert!(m.energy_j > 0.0 && m.flown_length_m > 305.0);
    }
}

#[test]
fn targets_at_3_and_5_mps() {
    for case in ["case1", "case2"] {
        check_targets(case, 3.0, 0.10);
        check_targets(case, 5.0, 0.20);
    }
}

#[test]
fn tuning_is_deterministic_and_beats_hand_set() {
    let (s, t) = setup("case2", 3.0);
    let opts = TuneOptions {
        window_s: Some((0.0, 30.0)),
        ..Default::default()
    };
    // 8 iterations x 10 particles; with seeds 0, 1, 2 it beats the hand-set gains, with seed 3
    // it does not at this budget (the hand-set gains are already close to the optimum).
    let a = tune_pid(&s, &t, 1, 8, 10, &opts).unwrap();
    let b = tune_pid(&s, &t, 1, 8, 10, &opts).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.evaluations, 80);
    for (i, (lo, hi)) in Gains::table6_bounds().iter().enumerate() {
        let g = a.gains.to_array()[i];
        assert!(*lo <= g && g <= *hi, "{} = {g}", Gains::NAMES[i]);
    }
    println!(
        "tuned cost {:.4e} vs hand-set {:.4e}",
        a.cost, a.hand_set_cost
    );
    assert!(
        a.cost < a.hand_set_cost,
        "tuned {} vs hand-set {}",
        a.cost,
        a.hand_set_cost
    );
}

#[test]
fn online_tuning_costs_less_cpu_than_flight_time() {
    let (s, t) = setup("case2", 5.0);
    let opts = FlyOptions {
        online: Some(OnlineTuning::default()),
        record: false,
        ..Default::default()
    };
    let log = fly(&s, &t, &Gains::hand_set(), &opts).unwrap();
    let m = log.metrics;
    assert!(m.reached_target && m.retunes > 10, "{m:?}");
    assert!(
        m.cpu_s < m.flight_time_s,
        "cpu {} s for {} s of flight",
        m.cpu_s,
        m.flight_time_s
    );
    assert!(m.max_tracking_error_m <= 0.20);
}

/// Velocity set-points lift a drone off the ground even when it is heavier and weaker than the
/// nominal one the controller assumes (randomize=0.1 draws such drones): on the ground the
/// drone cannot tilt, the roll and pitch loops saturate, and the vertical integrator must
/// still build the missing thrust (it froze with them once, and the drone never left the
/// ground).
#[test]
fn velocity_set_points_lift_a_heavier_weaker_drone_off_the_ground() {
    for (mass, thrust) in [(1.0, 1.0), (1.1, 0.9), (1.15, 0.85)] {
        let mut p = Params::paper();
        p.mass_kg *= mass;
        p.thrust_coeff *= thrust;
        let mut q = Quadrotor::new(p, Vector3::new(0.0, 0.0, 0.0));
        let mut c =
            VelocityController::new(Gains::hand_set(), ControllerConfig::default()).unwrap();
        for _ in 0..400 {
            let out = c.step(&q.state, [3.5, 3.5, 0.6], 0.0);
            q.step(&out.tf, DT_S);
        }
        let s = &q.state;
        assert!(
            s.pos_world.z > 0.5 && s.vel_world.z > 0.2,
            "mass x{mass}, thrust x{thrust}: {:?} {:?}",
            s.pos_world,
            s.vel_world
        );
        assert!(
            s.vel_world.x > 1.0 && s.vel_world.y > 1.0,
            "mass x{mass}, thrust x{thrust}: {:?}",
            s.vel_world
        );
    }
}
