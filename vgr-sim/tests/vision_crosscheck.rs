//! The simulator's frames measured with vgr-vision's own routines, on the
//! default (noisy, perturbed) cell: the conventions agreed between the two
//! crates hold end to end.

// Test helpers outside #[test] functions unwrap too: a failure is a test failure.
#![allow(clippy::unwrap_used)]

mod common;

use nalgebra::Point3;
use vgr_hal::{Arm, Camera, WorldPose};
use vgr_sim::{LibraryPart, PartPose, SimCell, SimConfig};
use vgr_vision::{SideGapConfig, label_blobs, measure_side_gap, threshold};

#[test]
fn vision_side_gap_agrees_with_the_test_helper_for_every_part() {
    for (k, lp) in LibraryPart::ALL.iter().enumerate() {
        let cell = SimCell::new(SimConfig::default(), k as u64).unwrap();
        let part = lp.part();
        let h = part.height();
        cell.place_part(part, PartPose::new(5.0, -8.0, 0.3 * k as f64))
            .unwrap();
        let mut arm = cell.arm();
        let mut side = cell.side_camera();
        let mut ws = Vec::new();
        for gap_mm in [20.0, 60.0, 103.0] {
            arm.move_to(WorldPose::new(5.0, -8.0, h + gap_mm, 0.5))
                .unwrap();
            let img = side.capture().unwrap().image;
            let gap = measure_side_gap(&img, &SideGapConfig::default())
                .unwrap_or_else(|e| panic!("{} at {gap_mm} mm: {e}", lp.name()));
            let ours = common::side_gap(&img, 120).unwrap();
            assert!(
                (gap.w - ours).abs() <= 1.0,
                "{}: vision {} vs {ours}",
                lp.name(),
                gap.w
            );
            ws.push(gap.w);
        }
        // The gap grows with height at f / depth of the lowest fingertip
        // corner: 1.5 px/mm at 600 mm, more for a finger nearer the camera
        // (the exact geometry is checked in rendering.rs).
        let slope = (ws[2] - ws[0]) / (103.0 - 20.0);
        assert!(ws[0] < ws[1] && ws[1] < ws[2], "{}: {ws:?}", lp.name());
        assert!(
            (1.35..1.75).contains(&slope),
            "{}: dw/dz {slope} ({ws:?})",
            lp.name()
        );
    }
}

#[test]
fn vision_blob_centroid_of_the_top_face_lands_on_the_true_projection() {
    // The default cell: perturbed camera (2° yaw, small tilts), noise,
    // lighting. The top face is the blob above a level between the wall
    // shade and the top's gray; the tilt is small enough that its centroid
    // still lands on the centroid's projection.
    for (k, lp) in [
        LibraryPart::GoodCup,
        LibraryPart::Plug,
        LibraryPart::ComplexPolygon,
    ]
    .iter()
    .enumerate()
    {
        let cell = SimCell::new(SimConfig::default(), 20 + k as u64).unwrap();
        let part = lp.part();
        let (gray, h) = (f64::from(part.gray()), part.height());
        let pose = PartPose::new(-10.0, 15.0, 0.8);
        cell.place_part(part, pose).unwrap();
        cell.arm()
            .move_to(WorldPose::new(-52.0, 18.0, h + 110.0, 0.1))
            .unwrap();
        let img = cell.eye_camera().capture().unwrap().image;
        let level = (0.9 * gray * 0.97) as u8;
        let labelling = label_blobs(&threshold(&img, level));
        let blob = labelling.blobs.iter().max_by_key(|b| b.area).unwrap();
        let (u, v) = cell
            .true_eye_camera()
            .project(&cell.true_arm_pose(), &Point3::new(pose.x, pose.y, h))
            .unwrap();
        let (du, dv) = (blob.centroid.0 - u, blob.centroid.1 - v);
        assert!(
            du.abs() < 0.5 && dv.abs() < 0.5,
            "{}: ({du:.3}, {dv:.3})",
            lp.name()
        );
    }
}

#[test]
fn vision_compactness_on_rendered_cups_separates_accept_from_reject() {
    // Centred under the camera at the thesis' working height, default cell.
    let measure = |lp: LibraryPart, seed: u64| {
        let cell = SimCell::new(SimConfig::default(), seed).unwrap();
        let part = lp.part();
        let h = part.height();
        cell.place_part(part, PartPose::new(0.0, 0.0, 0.6)).unwrap();
        cell.arm()
            .move_to(WorldPose::new(-41.5, 1.2, h + 103.0, 0.0))
            .unwrap();
        let img = cell.eye_camera().capture().unwrap().image;
        let labelling = label_blobs(&threshold(&img, vgr_vision::otsu_level(&img)));
        let blob = labelling.blobs.iter().max_by_key(|b| b.area).unwrap();
        blob.compactness()
    };
    let accept: Vec<f64> = [LibraryPart::GoodCup, LibraryPart::OvalCup]
        .iter()
        .map(|&lp| measure(lp, 1))
        .collect();
    let reject: Vec<f64> = [
        LibraryPart::DentedCup,
        LibraryPart::CrushedCup,
        LibraryPart::BadlyCrushedCup,
        LibraryPart::Plug,
    ]
    .iter()
    .map(|&lp| measure(lp, 1))
    .collect();
    let worst_accept = accept.iter().cloned().fold(f64::MIN, f64::max);
    let best_reject = reject.iter().cloned().fold(f64::MAX, f64::min);
    assert!(
        worst_accept + 0.05 < best_reject,
        "accept {accept:?} vs reject {reject:?}"
    );
}
