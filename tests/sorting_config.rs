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
