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

/// A view in which the part merges with a touching neighbour (one blob,
/// much larger than the part) is not taken for the part. A block pressed
/// along its side has no neck at the default core level, but splits off at
/// a higher one: the state is the part's own piece. A second disc that
/// overlaps it by two thirds splits at no level: the state is the track's
/// position projected into the view, not the blob's centroid. The next
/// view of the part alone is measured again.
#[test]
fn a_view_where_the_part_merges_with_a_neighbour_keeps_to_the_track() {
    use vgr::cell::positioning::{Sighting, StateEstimator};
    let sim = SimCell::new(SimConfig::default(), 6).expect("default sim");
    // A real side-camera frame (a cup under the tool) for the gap.
    sim.place_part(LibraryPart::GoodCup.part(), PartPose::new(40.0, 0.0, 0.0))
        .expect("on the table");
    let pose = WorldPose::new(0.0, 0.0, CUP_HEIGHT + 170.0, 0.0);
    sim.arm().move_to(pose).expect("reachable");
    let side = sim.side_camera().capture().expect("a frame").image;
    // Drawn eye frames: the part, a disc at (300, 240), alone or with a
    // neighbour.
    let draw = |neighbour: &dyn Fn(f64, f64) -> bool| {
        image::GrayImage::from_fn(640, 480, |x, y| {
            let (x, y) = (f64::from(x), f64::from(y));
            let disc = (x - 300.0).hypot(y - 240.0) <= 60.0;
            image::Luma([if disc || neighbour(x, y) { 210 } else { 60 }])
        })
    };
    let alone = draw(&|_, _| false);
    let block = draw(&|x, y| (330.0..460.0).contains(&x) && (170.0..310.0).contains(&y));
    let overlapping = draw(&|x, y| (x - 340.0).hypot(y - 240.0) <= 60.0);
    let camera = PinholeCamera::default();
    let probe = TrackingEstimator::new([0.0, 0.0], camera);
    let at = probe.locate(&pose, (300.0, 240.0)).expect("in front");
    let tracker = TrackingEstimator::new(at, camera);
    let first = tracker.estimate_at(&alone, &side, &pose).expect("the part");
    assert!(
        (first.u - 300.0).abs() < 0.5 && (first.v - 240.0).abs() < 0.5,
        "{first:?}"
    );
    for merged in [&block, &overlapping] {
        let parts = find_parts(merged, &tracker.parts).expect("valid");
        assert_eq!(parts.len(), 1, "one blob");
        let blob = parts[0].blob.centroid;
        assert!(
            blob.0 > 315.0,
            "the merged blob's centroid is off the part: {blob:?}"
        );
        let ratio = tracker
            .area_ratio_of(&parts[0], &pose)
            .expect("seen alone before");
        assert!(!tracker.is_alone(ratio), "ratio {ratio}");
    }
    // The block splits off at a higher core level: the part's own piece,
    // within a few pixels of the disc (the cut runs along the contact).
    let parts = find_parts(&block, &tracker.parts).expect("valid");
    let Sighting::SplitOff { part, ratio } = tracker.sight(&parts, &pose).expect("valid") else {
        panic!("the block does not split off");
    };
    assert!(ratio > 2.0, "{ratio}");
    // Every pixel of the piece is the disc's, and most of the disc is in
    // it: the block, the taller peak, floods over the contact into the disc
    // by up to a fifth of it.
    let inside = part
        .mask
        .enumerate_pixels()
        .filter(|(_, _, p)| p[0] != 0)
        .all(|(x, y, _)| (f64::from(x) - 300.0).hypot(f64::from(y) - 240.0) <= 61.0);
    assert!(inside, "the piece reaches out of the disc");
    let area = part.blob.area as f64 / (std::f64::consts::PI * 60.0 * 60.0);
    assert!(area > 0.75, "{area}");
    // The overlapping disc splits at no level.
    let parts = find_parts(&overlapping, &tracker.parts).expect("valid");
    assert!(matches!(
        tracker.sight(&parts, &pose).expect("valid"),
        Sighting::NotAlone(_)
    ));
    // Neither frame moves the track: the state is the track's position,
    // where the part was last seen alone.
    for merged in [&block, &overlapping] {
        let held = tracker.estimate_at(merged, &side, &pose).expect("a state");
        assert!(
            (held.u - 300.0).abs() < 0.5 && (held.v - 240.0).abs() < 0.5,
            "{held:?}"
        );
        assert_eq!(held.theta, 0.0);
        assert!((tracker.position()[0] - at[0]).abs() < 1e-9);
    }
    let again = tracker.estimate_at(&alone, &side, &pose).expect("the part");
    assert!((again.u - 300.0).abs() < 0.5, "{again:?}");
}

/// A side-camera frame with the gap of a cup under the tool, made once.
fn side_frame() -> &'static image::GrayImage {
    static SIDE: std::sync::OnceLock<image::GrayImage> = std::sync::OnceLock::new();
    SIDE.get_or_init(|| {
        let sim = SimCell::new(SimConfig::default(), 6).expect("default sim");
        sim.place_part(LibraryPart::GoodCup.part(), PartPose::new(40.0, 0.0, 0.0))
            .expect("on the table");
        sim.arm()
            .move_to(WorldPose::new(0.0, 0.0, CUP_HEIGHT + 170.0, 0.0))
            .expect("reachable");
        sim.side_camera().capture().expect("a frame").image
    })
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]

    /// Whatever lies around the part, `sight` gives a typed answer; a piece
    /// it takes for the part (alone or split off) lies within the gate of
    /// the track and agrees with the part's area, and one it refuses
    /// disagrees with it or is marked merged.
    #[test]
    fn sight_takes_any_neighbourhood(
        shapes in proptest::collection::vec(
            (0.0f64..640.0, 0.0f64..480.0, 5.0f64..120.0, 5.0f64..120.0, proptest::bool::ANY),
            0..5,
        ),
    ) {
        use vgr::cell::positioning::{Sighting, StateEstimator};
        let pose = WorldPose::new(0.0, 0.0, CUP_HEIGHT + 170.0, 0.0);
        let draw = |others: bool| {
            image::GrayImage::from_fn(640, 480, |x, y| {
                let (x, y) = (f64::from(x), f64::from(y));
                let disc = (x - 300.0).hypot(y - 240.0) <= 60.0;
                let other = others && shapes.iter().any(|&(cx, cy, a, b, round)| {
                    if round {
                        ((x - cx) / a).powi(2) + ((y - cy) / b).powi(2) <= 1.0
                    } else {
                        (x - cx).abs() <= a / 2.0 && (y - cy).abs() <= b / 2.0
                    }
                });
                image::Luma([if disc || other { 210 } else { 60 }])
            })
        };
        let camera = PinholeCamera::default();
        let at = TrackingEstimator::new([0.0, 0.0], camera)
            .locate(&pose, (300.0, 240.0))
            .expect("in front");
        let tracker = TrackingEstimator::new(at, camera);
        tracker.estimate_at(&draw(false), side_frame(), &pose).expect("the part alone");
        let frame = draw(true);
        let parts = find_parts(&frame, &tracker.parts).expect("valid");
        let part = match tracker.sight(&parts, &pose).expect("valid") {
            Sighting::Alone(part) => Some(part.clone()),
            Sighting::SplitOff { part, .. } => Some(part),
            Sighting::NotAlone(ratio) => {
                // Of the wrong area, or marked merged (less convex than a
                // part) whatever its area.
                proptest::prop_assert!(!tracker.is_alone(ratio) || parts.iter().any(|p| p.merged));
                None
            }
            Sighting::NotSeen => None,
        };
        if let Some(part) = part {
            let ratio = tracker.area_ratio_of(&part, &pose).expect("seen alone before");
            proptest::prop_assert!(tracker.is_alone(ratio), "ratio {}", ratio);
            let found = tracker.locate(&pose, part.blob.centroid).expect("in front");
            proptest::prop_assert!((found[0] - at[0]).hypot(found[1] - at[1]) <= tracker.gate_mm);
        }
    }
}
