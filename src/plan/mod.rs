//! Path planning in the plane of flight (the paper's section 3.1).
//!
//! - [`visibility`]: the exact shortest path under a clearance, the reference every planner
//!   is measured against.

pub mod visibility;

pub use visibility::{Obstacles, ShortestPath, scenario_shortest_path, shortest_path};
