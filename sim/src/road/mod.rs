//! Road networks: segments, lanes and the lane graph, sampled paths.

pub mod map;
pub mod path;
/// The drivable area as a fixed raster the BEV samples.
pub(crate) mod raster;
pub mod segment;

pub use map::{CentreLine, LANE_WIDTH, Lane, LaneId, LaneKind, Obstacle, RoadMap};
pub use path::{PATH_DS, Path, SpeedProfile};
pub use segment::{Segment, biarc};
