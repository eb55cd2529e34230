//! Issue 15: positioning onto one part of several in view. The tracker keeps
//! its part when a neighbour is closer to the image centre, judged against
//! the simulator's ground truth.

use vgr::cell::Devices;
use vgr::cell::positioning::{Positioner, TrackingEstimator};
use vgr::hal::{Arm, Camera, WorldPose};
use vgr::kinematics::{PinholeCamera, ServoGeometry};
use vgr::servo::Strategy;
use vgr::sim::{LibraryPart, PartPose, SimCell, SimConfig};
use vgr::vision::{PartsConfig, find_parts};

const CUP_HEIGHT: f64 = 58.0;

#[test]
fn the_tracker_keeps_its_part_when_a_neighbour_is_nearer_the_centre() {
    let sim = SimCell::new(SimConfig::default(), 5).expect("default sim");
    let chosen = (95.0, 40.0);
    let neighbour = (35.0, -5.0);
    for at in [chosen, neighbour] {
        sim.place_part(LibraryPart::GoodCup.part(), PartPose::new(at.0, at.1, 0.0))
            .expect("on the table");
    }
    let mut rig = Devices::new(sim.eye_camera(), sim.side_camera(), sim.arm(), ());
    // The camera (40 mm ahead of the tool) above (30, 0), 170 mm over the cups.
    let start = WorldPose::new(-10.0, 0.0, CUP_HEIGHT + 170.0, 0.0);
    rig.arm.move_to(start).expect("reachable");

    // Both cups are in the first frame, the neighbour nearer its centre.
    let frame = rig.eye.capture().expect("a frame");
    let mut config = PartsConfig::default();
    config.filter.max_area = 150_000;
    let parts = find_parts(&frame.image, &config).expect("valid");
    assert_eq!(parts.len(), 2, "both cups in view");
    let camera = PinholeCamera::default();
    let (cx, cy) = (camera.cx, camera.cy);
    let tracker = TrackingEstimator::new([chosen.0, chosen.1], camera);
    let by_distance: Vec<([f64; 2], f64)> = parts
        .iter()
        .map(|p| {
            let (u, v) = p.blob.centroid;
            (
                tracker.locate(&start, (u, v)).expect("in front"),
                (u - cx).hypot(v - cy),
            )
        })
        .collect();
    let nearest_centre = by_distance
        .iter()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .expect("two parts");
    let located = nearest_centre.0;
    assert!(
        (located[0] - neighbour.0).hypot(located[1] - neighbour.1) < 15.0,
        "the neighbour is the part nearest the centre: {located:?}"
    );

    let positioner = Positioner::new(Strategy::VisualServo, ServoGeometry::default(), tracker);
    let desired = positioner.default_desired(155.0);
    let run = positioner
        .run(&mut rig, &desired)
        .expect("no hardware error");
    assert!(run.is_converged(), "{}", run.outcome);
    // Ground truth: the true optical centre is over the chosen cup.
    let (centre, _) = sim.true_eye_camera_pose();
    let off = (centre.x - chosen.0).hypot(centre.y - chosen.1);
    assert!(
        off < 5.0,
        "optical centre {off:.1} mm off the chosen cup ({:.1}, {:.1})",
        centre.x,
        centre.y
    );
}

#[test]
fn without_the_pose_a_tracking_estimate_is_an_error() {
    use vgr::cell::positioning::StateEstimator;
    let tracker = TrackingEstimator::new([0.0, 0.0], PinholeCamera::default());
    let frame = image::GrayImage::new(64, 48);
    assert!(tracker.estimate(&frame, &frame).is_err());
}
