//! The control baseline's report: the flight-path equations of case1 and case2, and the six-PID
//! flights at 1, 3 and 5 m/s with hand-set, tuned (chaotic PSO, 10 x 12) and online-tuned
//! gains, every metric of docs/control.md on one line per flight.
//!
//!     cargo run --release --example control_report

use drone_buildings::baseline::*;
use drone_buildings::env::{ControllerConfig, Gains, PidForm};
use drone_buildings::world::{Scenario, scenario_shortest_path};

fn setup(case: &str, speed: f64) -> (Scenario, Trajectory) {
    let s = Scenario::builtin(case).unwrap();
    let plan = scenario_shortest_path(&s, 2.0).unwrap();
    let t = Trajectory::new(&s, &plan.waypoints, TrajectoryConfig::with_speed(speed)).unwrap();
    (s, t)
}

fn report(case: &str, speed: f64, g: &Gains, opts: &FlyOptions) -> FlightMetrics {
    let (s, t) = setup(case, speed);
    let log = fly(&s, &t, g, opts).unwrap();
    let m = log.metrics;
    println!(
        "{case} {speed} m/s: reached {} contact {:?} max_err {:.5} rms {:.6} overshoot {:.4} ss_att {:.5} roll_osc {:.4} max_roll {:.4} sat {} dTF {:.0} ({:.3} hover) E {:.0} J len {:.2} (curve {:.2}) T {:.1}s cpu {:.3}s tune {:.3}s retunes {}",
        m.reached_target,
        log.contact,
        m.max_tracking_error_m,
        m.rms_tracking_error_m,
        m.altitude_overshoot_m,
        m.steady_state_attitude_error_rad,
        m.roll_oscillation_rad,
        m.max_abs_roll_rad,
        m.saturated_steps,
        m.max_rotor_step_change,
        m.max_rotor_step_change_frac_hover,
        m.energy_j,
        m.flown_length_m,
        t.curve_length_m(),
        m.flight_time_s,
        m.cpu_s,
        m.tuning_cpu_s,
        m.retunes
    );
    m
}

fn print_report() {
    let g = Gains::hand_set();
    for case in ["case1", "case2"] {
        let (_, t) = setup(case, 1.0);
        println!(
            "{case}: corners {:?} min clearance {:.3}",
            t.corner_lengths_m(),
            t.min_clearance_m()
        );
        for e in t.equations() {
            println!(
                "  {} [{:.1}, {:.1}] s: {} (fit err {:.3} m)",
                e.name, e.t_start_s, e.t_end_s, e.text, e.max_fit_error_m
            );
        }
        for v in [1.0, 3.0, 5.0] {
            report(case, v, &g, &FlyOptions::default());
        }
    }
}

fn print_tuning_report() {
    let g0 = Gains::hand_set();
    let paper = FlyOptions {
        controller: ControllerConfig {
            form: PidForm::PaperIncremental,
            ..Default::default()
        },
        ..Default::default()
    };
    report("case1", 1.0, &g0, &paper);
    for case in ["case1", "case2"] {
        let (s, t) = setup(case, 1.0);
        let c0 = std::time::Instant::now();
        let r = tune_pid(&s, &t, 0, 10, 12, &TuneOptions::default()).unwrap();
        println!(
            "{case} tune 10x12: cost {:.3e} vs hand-set {:.3e}, {} evals, {:.2} s; history {:?}",
            r.cost,
            r.hand_set_cost,
            r.evaluations,
            c0.elapsed().as_secs_f64(),
            r.history
        );
        println!("  gains {:?}", r.gains.named());
        for v in [1.0, 3.0, 5.0] {
            println!(" tuned:");
            report(case, v, &r.gains, &FlyOptions::default());
        }
        println!(" online:");
        report(
            case,
            1.0,
            &g0,
            &FlyOptions {
                online: Some(OnlineTuning::default()),
                ..Default::default()
            },
        );
    }
}

fn main() {
    print_report();
    print_tuning_report();
}
