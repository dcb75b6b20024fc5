//! Layer 2, the building world (uses only `error`; used by `env`, `baseline` and the bindings):
//! scenarios and their TOML form, procedural cities, exact 2-D geometry, the exact shortest
//! path in the plane of flight (a visibility graph), the rapier3d collision world with the range
//! sensor (the only place rapier's math types appear), and the map of what a range sensor has
//! seen. See docs/architecture.md.

pub(crate) mod city;
pub(crate) mod collision;
pub(crate) mod geodesic;
pub(crate) mod geometry;
pub(crate) mod scenario;
pub(crate) mod seen;
pub(crate) mod shortest_path;

pub use city::{CityParams, MAX_CITY_BLOCKS, random_city};
pub use collision::{Hit, NEARBY_MARGIN_M, Nearby, SWEEP_SLACK_M, World};
pub use geodesic::{GEODESIC_CLEARANCE_M, Geodesic, point_along};
pub use geometry::{Rect, dist2, polyline_length};
pub use scenario::{BUILTIN_NAMES, Bounds, Building, DRONE_RADIUS_M, MAX_BUILDINGS, MAX_COORD_M, MAX_TOML_BYTES, PAPER_CITY, Scenario, read_toml_file};
pub use seen::{MAX_CELLS, MIN_THICKNESS_M, SeenCell, SeenMap};
pub use shortest_path::{Obstacles, ShortestPath, scenario_shortest_path, shortest_path};
