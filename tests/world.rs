//! Scenarios, TOML and the rapier collision world (issue 2, items 3 and 4).

use drone_buildings::Error;
use drone_buildings::world::{Bounds, Building, DRONE_RADIUS_M, Scenario, World};

fn scenario_with(buildings: Vec<Building>, start: [f64; 3], target: [f64; 3]) -> drone_buildings::Result<Scenario> {
    Scenario::new("t", Bounds { min: [0.0; 3], max: [200.0, 200.0, 12.0] }, start, target, 5.0, buildings)
}

#[test]
fn toml_round_trip_is_exact() {
    for name in ["case1", "case2"] {
        let s = Scenario::builtin(name).unwrap();
        let back = Scenario::from_toml(&s.to_toml()).unwrap();
        assert_eq!(s, back);
    }
    let odd = scenario_with(vec![Building::new(0.1, 0.2, 10.300000000000001, 7.7, 33.3)], [50.0, 50.0, 0.0], [150.0, 150.0, 5.0]).unwrap();
    assert_eq!(Scenario::from_toml(&odd.to_toml()).unwrap(), odd);
}

#[test]
fn design_md_example_parses() {
    let text = r#"
name = "paper-city/case1"
bounds = { min = [0, 0, 0], max = [360, 200, 12] }   # the 12 m ceiling keeps flights between buildings
start = [10, 15, 0]
target = [250, 150, 5]
cruise_altitude = 5.0
[[building]]
footprint = [50, 20, 90, 80]
height = 40
"#;
    let s = Scenario::from_toml(text).unwrap();
    assert_eq!(s.buildings, vec![Building::new(50.0, 20.0, 90.0, 80.0, 40.0)]);
    assert_eq!(s.target, [250.0, 150.0, 5.0]);
}

#[test]
fn bad_scenarios_name_field_and_value() {
    let b = Building::new(50.0, 50.0, 80.0, 80.0, 30.0);
    let cases: Vec<(drone_buildings::Result<Scenario>, &str)> = vec![
        (scenario_with(vec![b], [f64::NAN, 10.0, 0.0], [150.0, 150.0, 5.0]), "start[0] = NaN"),
        (scenario_with(vec![Building::new(50.0, 50.0, 40.0, 80.0, 30.0)], [10.0, 10.0, 0.0], [150.0, 150.0, 5.0]), "building[0].footprint"),
        (scenario_with(vec![Building::new(50.0, 50.0, 60.0, 80.0, -3.0)], [10.0, 10.0, 0.0], [150.0, 150.0, 5.0]), "building[0].height = -3"),
        (scenario_with(vec![b], [60.0, 60.0, 0.0], [150.0, 150.0, 5.0]), "start = [60.0, 60.0, 0.0] is inside building[0]"),
        (scenario_with(vec![b], [10.0, 10.0, 0.0], [80.2, 60.0, 5.0]), "target = [80.2, 60.0, 5.0] is inside building[0]"),
        (scenario_with(vec![b], [10.0, 10.0, 0.0], [250.0, 60.0, 5.0]), "target = [250.0, 60.0, 5.0] is outside the bounds"),
    ];
    for (r, want) in cases {
        let e = r.unwrap_err();
        assert!(matches!(e, Error::Scenario(_)));
        assert!(e.to_string().contains(want), "{e} should contain {want:?}");
    }
    let unknown = Scenario::from_toml("bounds = { min = [0,0,0], max = [1,1,1] }\nstart=[0,0,0]\ntarget=[1,1,1]\ncolour = 3\n");
    let e = unknown.unwrap_err();
    assert!(matches!(e, Error::Toml(_)) && e.to_string().contains("colour"), "{e}");
    let e = Scenario::from_toml("start = [0, 0").unwrap_err();
    assert!(matches!(e, Error::Toml(_)), "{e}");
    let e = Scenario::from_toml("bounds = { min = [0,0,0], max = [9,9,9] }\nstart=[1,1,0]\ntarget=[2,2,\"x\"]\n").unwrap_err();
    assert!(e.to_string().contains("target"), "{e}");
}

#[test]
fn ray_ranges_exact_to_a_millimetre() {
    // A box whose near face is at x = 37.25; rays from (10, 50, 5) in +x and at 45 degrees.
    let s = scenario_with(vec![Building::new(37.25, 40.0, 60.0, 60.0, 30.0)], [10.0, 50.0, 0.0], [150.0, 150.0, 5.0]).unwrap();
    let w = World::new(&s, DRONE_RADIUS_M);
    let d = w.ray_distance([10.0, 50.0, 5.0], [1.0, 0.0, 0.0], 100.0);
    assert!((d - 27.25).abs() < 1e-3, "{d}");
    // Towards the corner region: hits the face y = 40 at x = 37.25 + ..., analytic distance.
    let origin = [30.0, 30.0, 5.0];
    let d = w.ray_distance(origin, [1.0, 1.0, 0.0], 100.0);
    // The ray x = 30 + t/sqrt2, y = 30 + t/sqrt2 enters the box at x = 37.25 (y = 37.25 < 40, miss)
    // or at y = 40 (x = 40, inside [37.25, 60]): t = 10 sqrt 2.
    assert!((d - 10.0 * 2f64.sqrt()).abs() < 1e-3, "{d}");
    // Over the roof: nothing.
    assert_eq!(w.ray_distance([10.0, 50.0, 31.0], [1.0, 0.0, 0.0], 100.0), 100.0);
}

#[test]
fn swept_ball_never_tunnels_up_to_20_m_per_s() {
    // A thin wall 0.1 m thick; steps of 0.01 s at 5 to 20 m/s from every offset.
    let s = scenario_with(vec![Building::new(100.0, 0.0, 100.1, 200.0, 30.0)], [10.0, 50.0, 0.0], [150.0, 150.0, 5.0]).unwrap();
    let w = World::new(&s, DRONE_RADIUS_M);
    for speed in [5.0, 10.0, 15.0, 20.0] {
        let step = speed * 0.01;
        for k in 0..50 {
            let mut x = 98.0 + k as f64 * step / 50.0;
            let mut hit = None;
            while x < 103.0 && hit.is_none() {
                hit = w.sweep_ball([x, 50.0, 5.0], [x + step, 50.0, 5.0]);
                if let Some(h) = hit {
                    let contact_x = x + h.fraction * step;
                    assert!((contact_x - (100.0 - DRONE_RADIUS_M)).abs() < 1e-3, "{contact_x}");
                }
                x += step;
            }
            assert!(hit.is_some(), "tunnelled at {speed} m/s");
        }
    }
}
