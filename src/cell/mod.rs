//! The sorting cell of thesis §8.3: find, position, plan, grasp, classify, place.

mod classify;
mod config;
mod error;
mod font;
mod geometry;
mod search;
mod sequence;

pub use classify::{Decision, classify};
pub use config::{
    BinConfig, BinsConfig, CellConfig, ClassifierConfig, Envelope, GripperConfig, MotionConfig,
    RetryConfig, SearchConfig,
};
pub use error::CellError;
pub use geometry::{
    GraspPose, Pixel, grasp_pose, nearest_equivalent, part_top_height, px_per_mm_at_plane,
};
pub use search::search_poses;
pub use sequence::{SequenceInput, compose_sequence, pick_frames, shrink_gray};
