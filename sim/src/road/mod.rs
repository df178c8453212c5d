//! Road networks: segments, lanes and the lane graph, sampled paths.

pub mod map;
pub mod path;
pub mod segment;

pub use map::{CentreLine, LANE_WIDTH, Lane, LaneId, LaneKind, Obstacle, RoadMap};
pub use path::{PATH_DS, Path, SpeedProfile};
pub use segment::{Segment, biarc};
