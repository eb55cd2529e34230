//! What a tray cycle carries beyond a single part's cycle (see
//! [`SortingCell::clear_table`](crate::SortingCell::clear_table)): plain
//! data, filled in by the tray steps of `tray_cycle.rs` and read by the
//! planning and the tray loop.

use std::sync::Arc;

use crate::geometry::Pixel;
use crate::positioning::TrackingEstimator;

/// What a tray cycle knows beyond a single part's.
pub(crate) struct TrayCycle {
    /// Table positions not to choose (parts the cell gave up on), world mm.
    pub(crate) exclude: Vec<[f64; 2]>,
    /// The chosen part's tracker, once the survey has chosen one.
    pub(crate) tracker: Option<Arc<TrackingEstimator>>,
    /// Blobs of touching parts the survey could not separate, world mm.
    pub(crate) merged: Vec<[f64; 2]>,
    /// Parts the survey saw cut by a frame's edge, where the clipped piece
    /// lies, world mm.
    pub(crate) clipped: Vec<[f64; 2]>,
    /// Those of `clipped` the frame's edge still cut with the camera
    /// straight above them, world mm.
    pub(crate) never_whole: Vec<[f64; 2]>,
    /// The part's top height, measured by the eye camera (see
    /// `Cycle::measure_top_by_motion`), mm.
    pub(crate) part_top_mm: Option<f64>,
    /// The tops of the parts in the frame the height was measured in:
    /// `(centroid px, top mm)`, the part's own among them. The plan's frame
    /// is taken from the same pose, so its parts lie where these do.
    pub(crate) neighbour_tops: Vec<(Pixel, f64)>,
    /// Every part (or blob of touching parts) the survey located, in any of
    /// its views, world mm.
    pub(crate) seen: Vec<[f64; 2]>,
    /// The same parts with their reach, and their tops once measured (see
    /// `out_of_view.rs`).
    pub(crate) surveyed: Vec<SeenPart>,
}

/// A part the survey saw, as far as the cell knows it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SeenPart {
    /// Where, world mm (on the tracker's plane).
    pub(crate) at: [f64; 2],
    /// How far it reaches from there, mm.
    pub(crate) reach_mm: f64,
    /// Its top's height, mm, once measured.
    pub(crate) top_mm: Option<f64>,
    /// The cell looked at it to measure its top (whether or not it could).
    pub(crate) looked: bool,
}
