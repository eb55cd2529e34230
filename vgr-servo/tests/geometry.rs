//! The servo with vgr-kinematics' derived Jacobian on the ideal point-target
//! projection of a camera pair that differs from the nominal model.

use nalgebra::Point3;
use vgr_kinematics::{
    CameraMount, PinholeCamera, ServoGeometry, SideCamera, WorldPose, point_image_state,
};
use vgr_servo::{
    GainSchedule, HybridPositioner, Measurement, NextStep, PdServo, ServoConfig, Strategy,
};

#[test]
fn visual_servo_converges_with_a_miscalibrated_camera() {
    let camera = PinholeCamera {
        focal_px: 770.0, // nominal 800
        mount: CameraMount {
            offset: [43.0, -3.0, 116.0],
            yaw: 0.04,
            ..CameraMount::default()
        },
        ..PinholeCamera::default()
    };
    let side = SideCamera::default();
    let target = Point3::new(5.0, -8.0, 30.0);
    let nominal = ServoGeometry::default();
    let desired = vgr_kinematics::ImageState::new(nominal.cx, nominal.cy, 155.0, 0.0);
    let starts = [
        WorldPose::new(-80.0, 30.0, 190.0, 0.0),
        WorldPose::new(20.0, -50.0, 260.0, 0.3),
        WorldPose::new(-10.0, 10.0, 140.0, -0.2),
    ];
    for (gains, name) in [
        (GainSchedule::thesis(), "thesis"),
        (GainSchedule::for_strategy(Strategy::VisualServo), "tuned"),
    ] {
        let mut iterations = Vec::new();
        for start in starts {
            let servo = PdServo::new(nominal, gains, ServoConfig::default()).expect("valid");
            let mut p = HybridPositioner::visual_servo(servo, desired);
            let mut pose = start;
            let outcome = loop {
                let s = point_image_state(&camera, &side, &target, 0.0, &pose).expect("visible");
                let observation = Measurement {
                    pose,
                    state: Some(s),
                    time_s: 0.0,
                };
                match p.step(observation).expect("valid") {
                    NextStep::Move { target, .. } => pose = target,
                    NextStep::Finished(outcome) => break outcome,
                }
            };
            assert!(outcome.is_converged(), "{name} from {start:?}: {outcome}");
            // Centred: the camera's optical centre is over the target.
            let centre = camera.position_in_world(&pose);
            let radius = ((centre.x - target.x).powi(2) + (centre.y - target.y).powi(2)).sqrt();
            assert!(radius < 3.0, "{name}: {radius} mm off");
            iterations.push(outcome.iterations());
        }
        if name == "tuned" {
            assert!(iterations.iter().all(|&n| n <= 6), "{iterations:?}");
        }
    }
}
