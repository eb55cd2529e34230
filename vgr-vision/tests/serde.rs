//! Configs and results survive JSON (feature `serde`).
#![cfg(feature = "serde")]

mod common;

use vgr_vision::*;

#[test]
fn target_and_configs_round_trip() {
    let img = common::disc(120, 100, 60.3, 50.2, 25.0);
    let target = find_target(&img, &TargetConfig::default()).unwrap();
    let json = serde_json::to_string(&target).unwrap();
    let back: Target = serde_json::from_str(&json).unwrap();
    // serde_json's default float parsing may differ in the last bit.
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(1.0);
    let (a, b) = (&back.blob, &target.blob);
    assert_eq!(
        (
            a.label,
            a.seed,
            a.area,
            a.perimeter,
            a.bbox,
            a.touches_border
        ),
        (
            b.label,
            b.seed,
            b.area,
            b.perimeter,
            b.bbox,
            b.touches_border
        )
    );
    assert!(close(a.centroid.0, b.centroid.0) && close(a.centroid.1, b.centroid.1));
    assert!(close(a.perimeter_length, b.perimeter_length) && close(a.orientation, b.orientation));
    assert!(
        close(a.moments.mu20, b.moments.mu20)
            && close(a.moments.mu02, b.moments.mu02)
            && close(a.moments.mu11, b.moments.mu11)
    );
    assert_eq!(
        (back.level, back.polarity, back.candidates, back.blobs),
        (
            target.level,
            target.polarity,
            target.candidates,
            target.blobs
        )
    );

    let config = TargetConfig {
        polarity: Polarity::DarkOnBright,
        level: ThresholdLevel::Fixed(90),
        pick: Pick::NearestTo(3.0, 4.0),
        filter: BlobFilter {
            window: Some(Region {
                left: 1.0,
                top: 2.0,
                right: 30.0,
                bottom: 40.0,
            }),
            ..BlobFilter::default()
        },
        require_single: true,
        reject_border: true,
    };
    let back: TargetConfig =
        serde_json::from_str(&serde_json::to_string(&config).unwrap()).unwrap();
    assert_eq!(back, config);

    // Missing fields take their defaults.
    let partial: TargetConfig =
        serde_json::from_str(r#"{"polarity": "DarkOnBright", "filter": {"min_area": 50}}"#)
            .unwrap();
    assert_eq!(partial.polarity, Polarity::DarkOnBright);
    assert_eq!(partial.filter.min_area, 50);
    assert_eq!(partial.filter.max_area, BlobFilter::default().max_area);
    assert_eq!(partial.level, ThresholdLevel::Otsu);

    let shell: ShellParams = serde_json::from_str(r#"{"smoothing_iterations": 5}"#).unwrap();
    assert_eq!(
        shell,
        ShellParams {
            smoothing_iterations: 5,
            ..ShellParams::default()
        }
    );
    let side: SideGapConfig = serde_json::from_str(r#"{"table_row": 400}"#).unwrap();
    assert_eq!(side.table_row, Some(400));
    assert_eq!(side.min_area, SideGapConfig::default().min_area);
}
