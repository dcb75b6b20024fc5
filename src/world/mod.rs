//! Layer 2, the building world (uses only `error`; used by `env`, `baseline` and the bindings):
//! scenarios and their TOML form, procedural cities, exact 2-D geometry (boxes and polygon
//! footprints), the exact shortest
//! path in the plane of flight (a visibility graph), the rapier3d collision world with the range
//! sensor (the only place rapier's math types appear), and the map of what a range sensor has
//! seen. See docs/architecture.md.

pub(crate) mod city;
pub(crate) mod collision;
pub(crate) mod geodesic;
pub(crate) mod geojson;
pub(crate) mod geometry;
pub(crate) mod grid;
pub(crate) mod polygon;
pub(crate) mod scenario;
pub(crate) mod seen;
pub(crate) mod sensor;
pub(crate) mod shortest_path;
pub(crate) mod visibility;

pub use city::{CityParams, MAX_CITY_BLOCKS, SHAPE_KINDS, random_city};
pub use collision::{Hit, NEARBY_MARGIN_M, Nearby, SWEEP_SLACK_M, World};
pub use geodesic::{GEODESIC_CLEARANCE_M, Geodesic, point_along};
pub use geojson::{
    EARTH_RADIUS_M, GeoJsonOptions, ImportInfo, LEVEL_HEIGHT_M, MAX_GEOJSON_BYTES, SiteOptions,
    buildings_from_geojson, geojson_missions, pick_ground_points, site_scenario,
};
pub use geometry::{Rect, dist2, polyline_length};
pub use grid::NearIndex;
pub use polygon::{
    BOUNDARY_EPS_M, ConvexPiece, GrownPolygon, contains_closed as polygon_contains,
    normalize_footprint, ray_distance as polygon_ray_distance, triangulate,
};
pub use scenario::{
    BUILTIN_NAMES, Bounds, Building, DRONE_RADIUS_M, MAX_BUILDINGS, MAX_COORD_M,
    MAX_FOOTPRINT_VERTICES, MAX_TOML_BYTES, MAX_TOTAL_VERTICES, PAPER_CITY, Scenario,
    read_toml_file, toml_missions,
};
pub use seen::{
    FREE_MOVE_M, FREE_SHRINK_CELLS, FREE_TURN_RAD, MAX_CELLS, MAX_TILES, MIN_THICKNESS_M, SeenCell,
    SeenMap, TILE,
};
pub use sensor::{
    CameraModel, GROUND_Z_M, MAX_FOV_DEG, MAX_IMAGE_SIDE, Rot, balls_depth, balls_lidar,
    balls_rings, body_rotation, ray_ball, ring_direction, yaw_rotation,
};
pub use shortest_path::{
    Obstacles, ShortestPath, reachable, scenario_reachable, scenario_shortest_path,
    shared_obstacles, shortest_path, shortest_path_reference, shortest_path_within,
};
