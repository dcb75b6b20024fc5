//! Criterion benchmarks of the core: one physics step, one env step with 0 and 16 rays.

use criterion::{Criterion, criterion_group, criterion_main};
use drone_buildings::env::{EnvConfig, Env, ScenarioSource};
use drone_buildings::model::{DT_S, Params, Quadrotor};
use drone_buildings::world::Scenario;
use std::hint::black_box;

fn bench_model(c: &mut Criterion) {
    let p = Params::paper();
    let mut q = Quadrotor::new(p, [0.0, 0.0, 5.0].into());
    let tf = [p.tf_hover(); 4];
    c.bench_function("model/rk4_step", |b| b.iter(|| q.step(black_box(&tf), DT_S)));
}

fn bench_env(c: &mut Criterion) {
    for rays in [0usize, 16] {
        let cfg = EnvConfig { lidar_rays: rays, ..Default::default() };
        let src = ScenarioSource::fixed(Scenario::builtin("case1").unwrap());
        let mut env = Env::new(cfg, src).unwrap();
        env.reset(Some(0)).unwrap();
        let action = [0.05f32, 0.05, 0.05, 0.05];
        c.bench_function(&format!("env/step/lidar{rays}"), |b| {
            b.iter(|| {
                let out = env.step(black_box(&action)).unwrap();
                if out.terminated || out.truncated {
                    env.reset(Some(0)).unwrap();
                }
            })
        });
    }
}

criterion_group!(benches, bench_model, bench_env);
criterion_main!(benches);
