//! A loader's check of its start and target builds the map's obstacles; the first optimum or
//! plan on the loaded scenario takes them over instead of building them again
//! (`shared_obstacles`, docs/scale.md). One test in its own process: the slot the loaders
//! offer into is the process's.

use std::sync::Arc;

use drone_buildings::world::{
    CityParams, Obstacles, Scenario, SiteOptions, random_city, shared_obstacles, shortest_path,
    site_scenario,
};

fn ends(s: &Scenario) -> ([f64; 2], [f64; 2]) {
    ([s.start[0], s.start[1]], [s.target[0], s.target[1]])
}

/// The first procedural city from `seed` on whose straight line a footprint stands, so that
/// its check searched (and built the search's graph); the last city drawn.
fn searched_city(seed: u64) -> Arc<Scenario> {
    for k in seed..seed + 100 {
        let city = random_city(k, &CityParams::default()).unwrap();
        let (s, t) = ends(&city);
        if !Obstacles::new(&city, 2.0).unwrap().segment_free(s, t) {
            return Arc::new(city);
        }
    }
    panic!("every city from seed {seed} had a free straight line");
}

#[test]
fn the_first_query_after_loading_takes_over_the_loaders_obstacles() {
    // a procedural city: its check built the obstacles and their search graph
    let city = searched_city(11);
    let kept = shared_obstacles(&city, 2.0).unwrap();
    let (s, t) = ends(&city);
    let fresh = Obstacles::new(&city, 2.0).unwrap();
    assert!(!fresh.graph_built());
    assert!(
        kept.graph_built(),
        "the city's first query built its obstacles again"
    );
    // the same as built afresh
    assert_eq!(
        shortest_path(&kept, s, t).unwrap(),
        shortest_path(&fresh, s, t).unwrap()
    );
    // taken once: the next query shares the kept set
    assert!(Arc::ptr_eq(&kept, &shared_obstacles(&city, 2.0).unwrap()));

    // an imported map (the shipped town's footprints, ends picked by the loader)
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/python/drone_buildings/data/helsinki.toml"
    ))
    .unwrap();
    let town = Scenario::from_toml(&text).unwrap();
    let site = |seed| {
        site_scenario(
            town.buildings.clone(),
            &SiteOptions {
                seed,
                ..SiteOptions::default()
            },
        )
        .unwrap()
    };
    let loaded = Arc::new(site(3));
    // another clearance is another set, built when asked
    let other = shared_obstacles(&loaded, 1.0).unwrap();
    assert!(!other.graph_built());
    let taken = shared_obstacles(&loaded, 2.0).unwrap();
    let (s, t) = ends(&loaded);
    let fresh = Obstacles::new(&loaded, 2.0).unwrap();
    assert!(!fresh.segment_free(s, t));
    assert!(
        taken.graph_built(),
        "the import's first query built its obstacles again"
    );
    assert_eq!(
        shortest_path(&taken, s, t).unwrap(),
        shortest_path(&fresh, s, t).unwrap()
    );

    // another scenario of the same map (other ends) shares the kept set
    let again = Arc::new(site(4));
    assert!(Arc::ptr_eq(&taken, &shared_obstacles(&again, 2.0).unwrap()));

    // an offer is claimed only by its own map: another map builds its own and leaves it
    let city2 = searched_city(40);
    let turned = Arc::new(city2.turned(90.0).unwrap());
    let built = shared_obstacles(&turned, 2.0).unwrap();
    assert!(
        !built.graph_built(),
        "a map claimed another map's obstacles"
    );
    assert!(shared_obstacles(&city2, 2.0).unwrap().graph_built());
}
