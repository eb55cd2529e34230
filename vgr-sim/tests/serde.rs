//! The configuration survives a JSON round trip and loads partially.
#![cfg(feature = "serde")]
// Test helpers outside #[test] functions unwrap too: a failure is a test failure.
#![allow(clippy::unwrap_used)]

use vgr_sim::{SimCell, SimConfig};

#[test]
fn the_default_config_round_trips_through_json() {
    let mut cfg = SimConfig::default();
    cfg.faults.arm_fault_at_move = Some(3);
    cfg.faults.eye.dropped = vec![2, 5];
    let json = serde_json::to_string(&cfg).unwrap();
    let back: SimConfig = serde_json::from_str(&json).unwrap();
    assert_eq!(back, cfg);
}

#[test]
fn a_partial_config_fills_in_the_defaults() {
    let cfg: SimConfig =
        serde_json::from_str(r#"{"gripper": {"friction": 0.8}, "eye": {"noise_sigma": 0.0}}"#)
            .unwrap();
    assert_eq!(cfg.gripper.friction, 0.8);
    assert_eq!(
        cfg.gripper.max_opening,
        SimConfig::default().gripper.max_opening
    );
    assert_eq!(cfg.eye.noise_sigma, 0.0);
    assert_eq!(cfg.eye.camera, SimConfig::default().eye.camera);
    assert!(SimCell::new(cfg, 1).is_ok());
}
