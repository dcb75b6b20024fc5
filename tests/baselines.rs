//! The baselines of the core's table (`BASELINES`) built by name and flown through the env as an
//! agent is: each reaches the target of both paper cases without a contact, the same seed
//! gives the same flight bit for bit, and bad options are refused before anything is built.

use drone_buildings::Error;
use drone_buildings::baseline::{BASELINES, baseline_kind, build_baseline};
use drone_buildings::env::Env;
use drone_buildings::env::action::rotor_action;
use drone_buildings::env::{EnvConfig, ScenarioSource, Value};
use drone_buildings::world::Scenario;

/// Flies `kind` on `case` from reset seed 0; the actions and the final outcome.
fn fly(kind: &str, case: &str, options: &[(String, Value)]) -> (Vec<[f32; 4]>, bool, bool) {
    let mut env = Env::new(
        EnvConfig::default(),
        ScenarioSource::fixed(Scenario::builtin(case).unwrap()),
    )
    .unwrap();
    env.reset(Some(0)).unwrap();
    let mut pilot = build_baseline(kind, &env, options).unwrap();
    let tf_max = env.config().params.tf_max();
    let mut actions = Vec::new();
    loop {
        let out = pilot.act(env.observation()).unwrap();
        let a = rotor_action(&out.tf, tf_max);
        actions.push(a);
        let o = env.step(&a).unwrap();
        if o.terminated || o.truncated {
            let m = pilot
                .finish(env.observation(), o.collision.is_some())
                .unwrap();
            assert_eq!(m.contact, o.collision.is_some());
            return (actions, o.is_success, o.collision.is_some());
        }
    }
}

#[test]
fn every_kind_reaches_both_targets_and_repeats_itself() {
    let fast = [("speed".to_string(), Value::Float(5.0))];
    for kind in BASELINES {
        for case in ["case1", "case2"] {
            let (a, success, contact) = fly(kind.name, case, &fast);
            assert!(success && !contact, "{} on {case}", kind.name);
            let (b, _, _) = fly(kind.name, case, &fast);
            assert_eq!(
                a, b,
                "{} on {case}: the same seed, another flight",
                kind.name
            );
        }
    }
}

#[test]
fn options_are_the_kinds_own() {
    let env = Env::new(
        EnvConfig::default(),
        ScenarioSource::fixed(Scenario::builtin("case1").unwrap()),
    )
    .unwrap();
    for (kind, opts, want) in [
        (
            "apf",
            vec![],
            "unknown baseline \"apf\"; allowed: pid, sensed",
        ),
        (
            "pid",
            vec![("sped", Value::Int(5))],
            "unknown option \"sped\" of baseline \"pid\"; allowed: algorithm, speed, seed",
        ),
        (
            "pid",
            vec![("speed", Value::Str("fast".into()))],
            "option speed = \"fast\" of baseline \"pid\" must be a finite number",
        ),
        (
            "sensed",
            vec![("speed", Value::Float(25.0))],
            "speed = 25 must be in (0, 20] m/s",
        ),
        (
            "sensed",
            vec![("algorithm", Value::Str("astar".into()))],
            "astar",
        ),
    ] {
        let given: Vec<(String, Value)> =
            opts.into_iter().map(|(k, v)| (k.to_string(), v)).collect();
        let e = build_baseline(kind, &env, &given).unwrap_err();
        assert!(matches!(e, Error::Config(_)), "{kind} {given:?}: {e:?}");
        assert!(e.to_string().contains(want), "{kind} {given:?}: {e}");
    }
    // every declared option's default is one its kind takes
    for kind in BASELINES {
        assert!(baseline_kind(kind.name).is_ok());
        let mut env = Env::new(
            EnvConfig::default(),
            ScenarioSource::fixed(Scenario::builtin("case2").unwrap()),
        )
        .unwrap();
        env.reset(Some(1)).unwrap();
        assert!(
            build_baseline(kind.name, &env, &[]).is_ok(),
            "{}",
            kind.name
        );
    }
}
