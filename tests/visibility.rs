//! The exact planner reproduces docs/scenarios.md's table of optimal path lengths.

use drone_buildings::world::Scenario;
use drone_buildings::world::scenario_shortest_path;

#[test]
fn paper_city_optima_match_design_table() {
    let table = [
        (
            "case1",
            [(0.0, 300.77), (1.0, 304.89), (2.0, 309.80), (3.0, 315.48)],
        ),
        (
            "case2",
            [(0.0, 330.10), (1.0, 333.02), (2.0, 336.47), (3.0, 340.43)],
        ),
    ];
    for (case, rows) in table {
        let s = Scenario::builtin(case).unwrap();
        for (c, want) in rows {
            let got = scenario_shortest_path(&s, c).unwrap();
            assert!(
                (got.length_m - want).abs() <= 0.005,
                "{case} clearance {c}: got {:.4} m, docs/scenarios.md says {want}",
                got.length_m
            );
            assert!(got.length_m >= s.straight_line_m());
        }
    }
}
