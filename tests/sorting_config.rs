#![cfg(feature = "serde")]
//! `examples/cell.toml` is the complete default configuration.

use vgr::cell::CellConfig;
use vgr::servo::{GainSchedule, Gains, Strategy};

const CELL_TOML: &str = include_str!("../examples/cell.toml");

#[test]
fn the_example_config_is_exactly_the_defaults() {
    let parsed = CellConfig::from_toml_str(CELL_TOML).expect("examples/cell.toml parses");
    assert_eq!(parsed, CellConfig::default());
}

#[test]
fn the_example_config_names_every_section() {
    // Complete means every top-level section of the serialized defaults is in
    // the file, so a new parameter cannot go undocumented there.
    let defaults: toml::Table =
        toml::from_str(&CellConfig::default().to_toml_string().expect("serializes"))
            .expect("valid TOML");
    let file: toml::Table = toml::from_str(CELL_TOML).expect("valid TOML");
    fn keys(prefix: &str, t: &toml::Table, out: &mut Vec<String>) {
        for (k, v) in t {
            let path = format!("{prefix}{k}");
            if let toml::Value::Table(inner) = v {
                keys(&format!("{path}."), inner, out);
            } else {
                out.push(path);
            }
        }
    }
    let (mut want, mut have) = (Vec::new(), Vec::new());
    keys("", &defaults, &mut want);
    keys("", &file, &mut have);
    let missing: Vec<_> = want.iter().filter(|k| !have.contains(k)).collect();
    assert!(missing.is_empty(), "examples/cell.toml lacks {missing:?}");
}

#[test]
fn the_commented_gain_example_is_valid() {
    // The commented-out [positioning.gains] block of examples/cell.toml,
    // uncommented, parses to exactly what it says.
    let block: String = CELL_TOML
        .lines()
        .skip_while(|l| !l.starts_with("# [positioning.gains]"))
        .take_while(|l| l.starts_with('#'))
        .map(|l| format!("{}\n", l.trim_start_matches('#').trim_start()))
        .collect();
    assert!(block.contains("switch_px"), "gain example not found");
    let text = format!("[positioning]\nstrategy = \"LookAndMoveHybrid\"\n{block}");
    let c = CellConfig::from_toml_str(&text).expect("gain example parses");
    assert_eq!(c.positioning.strategy, Strategy::LookAndMoveHybrid);
    assert_eq!(
        c.positioning.gains,
        Some(GainSchedule {
            high: Gains::uniform(0.8, 0.0),
            low: Gains::uniform(0.9, 0.0),
            switch_px: 15.0,
        })
    );
}

#[test]
fn bad_files_are_typed_errors() {
    assert!(CellConfig::from_toml_file("/nonexistent/cell.toml").is_err());
    assert!(CellConfig::from_toml_str("[motion]\ncarry_z_mm = \"high\"\n").is_err());
    assert!(
        CellConfig::from_toml_str("[bins.accept]\nx_mm = 1e9\ny_mm = 0.0\nrelease_z_mm = 100.0\n")
            .is_err()
    );
}

/// Issue 14, D7: NaN and infinity in the side camera loaded, and then every
/// cycle failed with "depth is not finite". They are refused at load,
/// naming the field.
#[test]
fn non_finite_side_camera_values_are_refused_at_load_naming_the_field() {
    for (line, field) in [
        ("cx = nan", "cx"),
        ("cy = inf", "cy"),
        ("position = [nan, 0.0, 120.0]", "position.x"),
        ("position = [-600.0, -inf, 120.0]", "position.y"),
        ("position = [-600.0, 0.0, nan]", "position.z"),
        ("focal_px = nan", "focal_px"),
    ] {
        // The section is complete (the camera has no defaults field by
        // field); the line under test overrides one value.
        let key = line.split(' ').next().unwrap_or_default();
        let defaults = [
            "focal_px = 900.0",
            "cx = 319.5",
            "cy = 239.5",
            "width = 640",
            "height = 480",
            "position = [-600.0, 0.0, 120.0]",
        ];
        let rest: String = defaults
            .iter()
            .filter(|d| !d.starts_with(&format!("{key} ")))
            .map(|d| format!("{d}\n"))
            .collect();
        let text = format!("[side_camera]\n{rest}{line}\n");
        let err = CellConfig::from_toml_str(&text).expect_err(&text);
        let message = err.to_string();
        assert!(
            message.contains("side_camera") && message.contains(field),
            "{line}: {message}"
        );
    }
}

/// Issue 14, D6: counts without a bound validated, so a cycle could loop for
/// as long as `u32::MAX` search rings or `usize::MAX` recaptures take. Each
/// is bounded, and the error names the field and the bound.
#[test]
fn unbounded_counts_are_refused_naming_the_field_and_the_bound() {
    use vgr::cell::{MAX_CAPTURE_RETRIES, MAX_GRASP_ATTEMPTS, MAX_LOST_RETRIES, MAX_SEARCH_RINGS};
    let cases: [(&str, &str, u64); 4] = [
        (
            "[search]\nrings = 4294967295\n",
            "search.rings",
            u64::from(MAX_SEARCH_RINGS),
        ),
        (
            "[positioning]\nlost_retries = 9223372036854775807\n",
            "positioning.lost_retries",
            MAX_LOST_RETRIES as u64,
        ),
        (
            "[retries]\ncapture_retries = 4294967295\n",
            "retries.capture_retries",
            u64::from(MAX_CAPTURE_RETRIES),
        ),
        (
            "[retries]\ngrasp_attempts = 11\n",
            "retries.grasp_attempts",
            u64::from(MAX_GRASP_ATTEMPTS),
        ),
    ];
    for (text, field, bound) in cases {
        let message = CellConfig::from_toml_str(text).expect_err(text).to_string();
        assert!(
            message.contains(field) && message.contains(&format!("at most {bound}")),
            "{text}: {message}"
        );
    }
    // At the bounds they are accepted.
    let mut config = CellConfig::default();
    config.search.rings = MAX_SEARCH_RINGS;
    config.positioning.lost_retries = MAX_LOST_RETRIES;
    config.retries.capture_retries = MAX_CAPTURE_RETRIES;
    config.retries.grasp_attempts = MAX_GRASP_ATTEMPTS;
    config.validate().expect("the bounds themselves are valid");
}

#[test]
fn a_bin_opening_must_be_positive() {
    let text = "[bins.accept]\nx_mm = 0.0\ny_mm = -170.0\nrelease_z_mm = 120.0\nhalf_size_mm = [0.0, 50.0]\n";
    let message = CellConfig::from_toml_str(text).expect_err(text).to_string();
    assert!(message.contains("bins.accept.half_size_mm"), "{message}");
}

/// The pre-shaping clearance is refused at load when it is negative or not
/// finite, naming the field; zero (the fingers' planning margin only) is
/// taken.
#[test]
fn a_bad_approach_clearance_is_refused_at_load_naming_the_field() {
    for value in ["-1.0", "nan", "inf"] {
        let text = format!("[gripper]\napproach_clearance_mm = {value}\n");
        let message = CellConfig::from_toml_str(&text)
            .expect_err(&text)
            .to_string();
        assert!(
            message.contains("gripper.approach_clearance_mm"),
            "{value}: {message}"
        );
    }
    let text = "[gripper]\napproach_clearance_mm = 0.0\npre_shape = false\n";
    let config = CellConfig::from_toml_str(text).expect("valid");
    assert_eq!(config.gripper.approach_clearance_mm, 0.0);
    assert!(!config.gripper.pre_shape);
}
