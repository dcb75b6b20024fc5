//! The building world: scenarios and their TOML form ([`scenario`]), procedural cities
//! ([`city`]), exact 2-D geometry ([`geometry`]) and the rapier3d collision world with the
//! range sensor ([`collision`], the only place rapier's math types appear).

pub mod city;
pub mod collision;
pub mod geometry;
pub mod scenario;
pub mod seen;

pub use city::CityParams;
pub use collision::{Hit, Nearby, World};
pub use scenario::{BUILTIN_NAMES, Bounds, Building, DRONE_RADIUS_M, Scenario};
