//! Criterion benchmarks of the core: one physics step, one env step with 0 and 16 rays, and
//! the sensors (docs/sensors.md): one 64 x 48 depth frame, three 32-ray rings and the 16-ray
//! horizontal lidar at poses
//! along the paper city's street.

use criterion::{Criterion, criterion_group, criterion_main};
use drone_buildings::env::{Env, EnvConfig, ScenarioSource};
use drone_buildings::model::{DT_S, Params, Quadrotor};
use drone_buildings::world::Scenario;
use std::hint::black_box;

fn bench_model(c: &mut Criterion) {
    let p = Params::paper();
    let mut q = Quadrotor::new(p, [0.0, 0.0, 5.0].into());
    let tf = [p.tf_hover(); 4];
    c.bench_function("model/rk4_step", |b| {
        b.iter(|| q.step(black_box(&tf), DT_S))
    });
}

fn bench_env(c: &mut Criterion) {
    for rays in [0usize, 16] {
        let cfg = EnvConfig {
            lidar_rays: rays,
            ..Default::default()
        };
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

fn bench_sensors(c: &mut Criterion) {
    use drone_buildings::env::LidarRings;
    use drone_buildings::world::{CameraModel, DRONE_RADIUS_M, Nearby, World, yaw_rotation};
    let s = Scenario::builtin("case1").unwrap();
    let w = World::new(&s, DRONE_RADIUS_M);
    let cam = CameraModel::new(64, 48, 90.0, 0.0);
    // poses along the line from the start to the target at cruise altitude, turning
    let poses: Vec<([f64; 3], f64)> = (0..64)
        .map(|k| {
            let f = k as f64 / 64.0;
            let p = [
                s.start[0] + f * (s.target[0] - s.start[0]),
                s.start[1] + f * (s.target[1] - s.start[1]),
                s.cruise_altitude_m,
            ];
            (p, 0.4 * k as f64)
        })
        .collect();
    let mut out = vec![0f32; 64 * 48];
    let mut nearby = Nearby::default();
    let mut k = 0;
    c.bench_function("sensor/depth_64x48", |b| {
        b.iter(|| {
            let (p, yaw) = poses[k % poses.len()];
            k += 1;
            let m = cam.to_world(0.05, -0.05, yaw);
            w.depth_image(p, &m, &cam, 30.0, &mut out, &mut nearby);
            black_box(&out);
        })
    });
    // the horizontal lidar of the env (16 rays), at the same poses
    let lidar: Vec<(f64, f64)> = (0..16)
        .map(|k| (k as f64 * std::f64::consts::TAU / 16.0).sin_cos())
        .map(|(s, c)| (c, s))
        .collect();
    let mut ranges = vec![0f32; lidar.len()];
    c.bench_function("sensor/lidar_16", |b| {
        b.iter(|| {
            let (p, yaw) = poses[k % poses.len()];
            k += 1;
            w.lidar_scan(p, yaw, &lidar, 30.0, &mut ranges, &mut nearby);
            black_box(&ranges);
        })
    });
    let rings = LidarRings {
        elevations_deg: vec![-15.0, 0.0, 15.0],
        rays: 32,
        frame: drone_buildings::env::RingFrame::Heading,
    };
    let dirs = rings.directions();
    let mut out = vec![0f32; dirs.len()];
    c.bench_function("sensor/rings_3x32", |b| {
        b.iter(|| {
            let (p, yaw) = poses[k % poses.len()];
            k += 1;
            w.ring_scan(p, &yaw_rotation(yaw), &dirs, 30.0, &mut out, &mut nearby);
            black_box(&out);
        })
    });
}

criterion_group!(benches, bench_model, bench_env, bench_sensors);
criterion_main!(benches);
