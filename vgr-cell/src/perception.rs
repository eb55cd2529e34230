//! What the cell sees: the target in the eye view, the image state for the
//! positioner, and — at the grasp height — the measurements, the roundness
//! and the grasp plan.

use image::GrayImage;
use vgr_grasp::{Gripper, Obstacles, PlanReport, plan_grasp, plan_grasp_among};
use vgr_kinematics::WorldPose;
use vgr_vision::{
    PartsConfig, VisionError, boundary_image, fill_holes, find_parts, find_target, label_blobs,
    measure_side_gap,
};

use crate::positioning::TrackingEstimator;

use crate::config::{CellConfig, VisionConfig};
use crate::error::Error;
use crate::geometry::{Pixel, part_top_height, px_per_mm_at_plane};
use crate::record::PartMeasurement;

/// The part as one eye-camera frame shows it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Look {
    /// Centroid, px.
    pub centroid: Pixel,
    /// Area, px.
    pub area_px: u64,
    /// Compactness p²/(4πA) of the blob as seen (holes not filled).
    pub compactness: f64,
    /// Major-axis angle in the image, rad.
    pub orientation: f64,
    /// The blob touches the image border (it may be clipped).
    pub touches_border: bool,
}

/// Finds the part in an eye-camera frame: `Ok(None)` when nothing passes the
/// target filter, `Err` only for an unusable image or configuration.
pub fn look(image: &GrayImage, config: &VisionConfig) -> Result<Option<Look>, VisionError> {
    match find_target(image, &config.target) {
        Ok(t) => Ok(Some(Look {
            centroid: t.blob.centroid,
            area_px: t.blob.area,
            compactness: t.blob.compactness(),
            orientation: t.blob.orientation,
            touches_border: t.blob.touches_border,
        })),
        Err(VisionError::NoTarget { .. }) => Ok(None),
        Err(e) => Err(e),
    }
}

/// Compactness p²/(4πA) (Eq. 43) of the largest blob of a mask after its
/// holes are filled: the roundness of the part's outline, whatever is inside
/// it. `None` for an empty mask.
pub fn compactness_of_mask(mask: &GrayImage) -> Option<f64> {
    let filled = fill_holes(mask);
    label_blobs(&filled)
        .blobs
        .iter()
        .max_by_key(|b| b.area)
        .map(|b| b.compactness())
}

/// The [`PartsConfig`] that finds parts as the cell's target finder does:
/// its polarity, threshold level and filter.
pub(crate) fn parts_config(vision: &VisionConfig) -> PartsConfig {
    PartsConfig {
        polarity: vision.target.polarity,
        level: vision.target.level,
        filter: vision.target.filter,
        ..PartsConfig::default()
    }
}

/// A tracker of the part at `at` (world mm) that finds parts and measures
/// the side gap as the cell's vision does.
pub(crate) fn tracker(config: &CellConfig, at: [f64; 2]) -> TrackingEstimator {
    let mut tracker = TrackingEstimator::new(at, config.eye_camera);
    tracker.parts = parts_config(&config.vision);
    tracker.side = config.vision.side;
    tracker
}

/// Everything in `image` the target finder's threshold calls part, except
/// the pixels of `part`: the neighbours, whatever their size.
fn foreground_except(image: &GrayImage, vision: &VisionConfig, part: &GrayImage) -> GrayImage {
    let level = match vision.target.level {
        vgr_vision::ThresholdLevel::Fixed(t) => t,
        vgr_vision::ThresholdLevel::Otsu => vgr_vision::otsu_level(image),
    };
    let polarity = vision.target.polarity;
    GrayImage::from_fn(image.width(), image.height(), |x, y| {
        let own = part.get_pixel_checked(x, y).is_some_and(|p| p[0] != 0);
        let fg = polarity.is_part(image.get_pixel(x, y)[0], level);
        image::Luma([if fg && !own { 255 } else { 0 }])
    })
}

/// Everything measured and planned at the grasp height.
#[derive(Debug, Clone)]
pub(crate) struct Planned {
    pub(crate) measurement: PartMeasurement,
    pub(crate) compactness: f64,
    pub(crate) gripper: Gripper,
    pub(crate) plan: PlanReport,
}

/// Measures the part at `pose` and plans a grasp on it: `Ok(None)` when the
/// eye camera does not see it.
///
/// With `tracker` (a tray's part), the part is the one the tracker follows
/// (see [`TrackingEstimator`]), and everything else in the frame is an
/// obstacle the fingers keep `tray.clearance_mm` away from. `part_top_mm`,
/// when given, replaces the side camera's height of the part.
pub(crate) fn observe_and_plan(
    eye: &GrayImage,
    side: &GrayImage,
    pose: &WorldPose,
    config: &CellConfig,
    planner: &vgr_grasp::PlannerConfig,
    tracker: Option<&TrackingEstimator>,
    part_top_mm: Option<f64>,
) -> Result<Option<Planned>, Error> {
    let (part_mask, neighbours) = match tracker {
        None => match find_target(eye, &config.vision.target) {
            Ok(t) => (t.mask(eye)?, None),
            Err(VisionError::NoTarget { .. }) => return Ok(None),
            Err(e) => return Err(e.into()),
        },
        Some(tracker) => {
            let parts = find_parts(eye, &parts_config(&config.vision))?;
            let Some(part) = tracker.nearest(&parts, pose)? else {
                return Ok(None);
            };
            let neighbours = foreground_except(eye, &config.vision, &part.mask);
            (part.mask.clone(), Some(neighbours))
        }
    };
    let gap = measure_side_gap(side, &config.vision.side)?;
    let part_top_mm = match part_top_mm {
        Some(h) => h,
        None => part_top_height(&config.side_camera, &config.eye_camera, pose, gap.w)?,
    };
    let px_per_mm = px_per_mm_at_plane(&config.eye_camera, pose, part_top_mm)?;
    let gripper = config.gripper.planner_gripper(px_per_mm);
    // The planner and the classifier see the outline: holes filled (§3.3).
    let mask = fill_holes(&part_mask);
    let labelling = label_blobs(&mask);
    let blob = labelling
        .blobs
        .iter()
        .max_by_key(|b| b.area)
        .ok_or(VisionError::NoTarget { blobs: 0 })?;
    let boundary = boundary_image(&mask, &config.vision.shell)?;
    let plan = match &neighbours {
        None => plan_grasp(&boundary, blob.centroid, &gripper, planner)?,
        Some(neighbours) => {
            let clearance = (config.tray.clearance_mm * px_per_mm).ceil() as u32;
            let mut obstacles = Obstacles::from_mask(neighbours, clearance);
            // The body comes down to the fingertips plus the finger length:
            // below the tallest neighbour, its footprint must be clear too.
            let g = &config.gripper;
            let body_underside = part_top_mm - config.motion.grasp_depth_mm + g.finger_length_mm;
            if body_underside < config.tray.tallest_part_mm {
                obstacles = obstacles.with_body(
                    (g.max_opening_mm / 2.0 + g.finger_depth_mm) * px_per_mm,
                    g.body_width_mm / 2.0 * px_per_mm,
                );
            }
            plan_grasp_among(&boundary, blob.centroid, &gripper, planner, &obstacles)?
        }
    };
    Ok(Some(Planned {
        measurement: PartMeasurement {
            pose: *pose,
            w_px: gap.w,
            part_top_mm,
            px_per_mm,
            centroid: blob.centroid,
            area_px: blob.area as f64,
        },
        compactness: blob.compactness(),
        gripper,
        plan,
    }))
}

#[cfg(test)]
mod tests {
    use image::Luma;

    use super::*;

    fn disc(cx: f64, cy: f64, r: f64) -> GrayImage {
        GrayImage::from_fn(640, 480, |x, y| {
            let (dx, dy) = (f64::from(x) - cx, f64::from(y) - cy);
            Luma([if dx * dx + dy * dy <= r * r { 210 } else { 60 }])
        })
    }

    #[test]
    fn look_finds_a_drawn_disc_and_reports_nothing_on_an_empty_table() {
        let config = VisionConfig::default();
        let l = look(&disc(300.0, 200.0, 100.0), &config)
            .expect("usable image")
            .expect("a disc is a target");
        assert!((l.centroid.0 - 300.0).abs() < 0.1 && (l.centroid.1 - 200.0).abs() < 0.1);
        assert!(l.compactness < 1.06, "{}", l.compactness);
        assert!(!l.touches_border);
        let empty = GrayImage::from_pixel(640, 480, Luma([60]));
        assert_eq!(look(&empty, &config).expect("usable"), None);
    }

    #[test]
    fn filled_ring_reads_as_round_a_square_does_not() {
        let ring = GrayImage::from_fn(200, 200, |x, y| {
            let d = (f64::from(x) - 100.0).hypot(f64::from(y) - 100.0);
            Luma([if (40.0..=70.0).contains(&d) { 255 } else { 0 }])
        });
        let c = compactness_of_mask(&ring).expect("one blob");
        assert!((0.95..1.06).contains(&c), "{c}");
        let square = GrayImage::from_fn(200, 200, |x, y| {
            Luma([if (50..150).contains(&x) && (50..150).contains(&y) {
                255
            } else {
                0
            }])
        });
        let c = compactness_of_mask(&square).expect("one blob");
        // A true square has 4/π ≈ 1.27; vgr-vision's chain-code perimeter is
        // scaled for the mean over edge orientations, so axis-aligned edges
        // read 5 % short and the square about 1.14 — still far from round.
        assert!((1.10..1.30).contains(&c), "{c}");
        assert_eq!(compactness_of_mask(&GrayImage::new(10, 10)), None);
    }
}
