//! Thresholds, filters, find_target and the side-camera gap.

mod common;

use common::*;
use image::{GrayImage, Luma};
use proptest::prelude::*;
use vgr_vision::*;

/// Gray frame: `parts` (discs: cx, cy, r) at `fg` on `bg`.
fn frame(w: u32, h: u32, parts: &[(f64, f64, f64)], fg: u8, bg: u8) -> GrayImage {
    GrayImage::from_fn(w, h, |x, y| {
        let on = parts
            .iter()
            .any(|&(cx, cy, r)| (f64::from(x) - cx).hypot(f64::from(y) - cy) <= r);
        Luma([if on { fg } else { bg }])
    })
}

#[test]
fn thresholds_follow_eqs_6_and_7() {
    let ramp = GrayImage::from_fn(256, 1, |x, _| Luma([x as u8]));
    let t = threshold(&ramp, 100);
    for x in 0..256u32 {
        assert_eq!(t.get_pixel(x, 0)[0] == 255, x > 100);
    }
    let mut allowed = [false; 256];
    for g in [3usize, 50, 51, 200] {
        allowed[g] = true;
    }
    let s = threshold_set(&ramp, &allowed);
    assert_eq!(count(&s), 4);
    assert_eq!(s.get_pixel(51, 0)[0], 255);
    let dark = Polarity::DarkOnBright.binarize(&ramp, 100);
    assert_eq!(count(&dark), 101);
    assert_eq!(Polarity::BrightOnDark.binarize(&ramp, 100), t);
}

#[test]
fn otsu_splits_two_modes() {
    let img = frame(200, 150, &[(100.0, 75.0, 40.0)], 180, 60);
    let t = otsu_level(&img);
    assert!((60..180).contains(&t), "{t}");
    assert_eq!(otsu_level(&GrayImage::new(0, 0)), 0);
    assert_eq!(otsu_level(&GrayImage::from_pixel(5, 5, Luma([77]))), 77);
}

#[test]
fn find_target_picks_and_filters() {
    let parts = [
        (100.0, 100.0, 30.0),
        (400.0, 300.0, 45.0),
        (500.0, 80.0, 5.0),
    ];
    let img = frame(640, 480, &parts, 200, 40);
    let largest = find_target(&img, &TargetConfig::default()).unwrap();
    assert!(
        (largest.blob.centroid.0 - 400.0).abs() < 0.1
            && (largest.blob.centroid.1 - 300.0).abs() < 0.1
    );
    assert_eq!(
        largest.candidates, 2,
        "the r = 5 disc (81 px) fails the size filter"
    );
    assert_eq!(largest.blobs, 3);
    assert_eq!(largest.polarity, Polarity::BrightOnDark);

    let near = TargetConfig {
        pick: Pick::NearestTo(90.0, 120.0),
        ..TargetConfig::default()
    };
    let t = find_target(&img, &near).unwrap();
    assert!((t.blob.centroid.0 - 100.0).abs() < 0.1);

    let single = TargetConfig {
        require_single: true,
        ..TargetConfig::default()
    };
    assert_eq!(
        find_target(&img, &single),
        Err(VisionError::TooManyTargets { count: 2 })
    );

    let window = TargetConfig {
        filter: BlobFilter {
            window: Some(Region {
                left: 0.0,
                top: 0.0,
                right: 200.0,
                bottom: 200.0,
            }),
            ..BlobFilter::default()
        },
        require_single: true,
        ..TargetConfig::default()
    };
    assert!((find_target(&img, &window).unwrap().blob.centroid.1 - 100.0).abs() < 0.1);

    let tiny = TargetConfig {
        filter: BlobFilter {
            min_area: 10_000,
            ..BlobFilter::default()
        },
        ..TargetConfig::default()
    };
    assert_eq!(
        find_target(&img, &tiny),
        Err(VisionError::NoTarget { blobs: 3 })
    );

    // Dark-on-bright: the same scene inverted.
    let dark = TargetConfig {
        polarity: Polarity::DarkOnBright,
        ..TargetConfig::default()
    };
    let t = find_target(&invert(&img), &dark).unwrap();
    assert_eq!(t.blob, largest.blob);

    // The target's own mask, and its boundary image.
    let mask = largest.mask(&img).unwrap();
    assert_eq!(count(&mask), largest.blob.area);
    assert_eq!(
        mask.get_pixel(100, 100)[0],
        0,
        "other blobs are not in the mask"
    );
    let shell = boundary_image(&mask, &ShellParams::default()).unwrap();
    assert!(shell.is_interior(400, 300));
    assert!(largest.mask(&GrayImage::new(640, 480)).is_err());
}

#[test]
fn shape_filter_rejects_ragged_artefacts() {
    // A solid disc and a sparse checkerboard patch of about the same area.
    let mut img = frame(300, 200, &[(70.0, 100.0, 25.0)], 255, 0);
    for y in 40..160u32 {
        for x in 160..280u32 {
            if (x + y) % 2 == 0 && (x / 3 + y / 5) % 2 == 0 {
                img.put_pixel(x, y, Luma([255]));
            }
        }
    }
    let all = label_blobs(&img);
    let ragged = all.blobs.iter().max_by_key(|b| b.area).unwrap();
    assert!(
        ragged.perimeter_ratio() > 0.9,
        "{}",
        ragged.perimeter_ratio()
    );
    let t = find_target(
        &img,
        &TargetConfig {
            level: ThresholdLevel::Fixed(128),
            ..TargetConfig::default()
        },
    )
    .unwrap();
    assert!(
        (t.blob.centroid.0 - 70.0).abs() < 0.1,
        "the disc wins, not the larger ragged patch"
    );
    assert!(BlobFilter::default().apply(&all.blobs).len() == 1);
}

#[test]
fn border_and_bad_configs() {
    let img = frame(200, 150, &[(10.0, 75.0, 30.0)], 230, 20);
    let t = find_target(&img, &TargetConfig::default()).unwrap();
    assert!(t.blob.touches_border);
    let strict = TargetConfig {
        reject_border: true,
        ..TargetConfig::default()
    };
    assert!(matches!(
        find_target(&img, &strict),
        Err(VisionError::TouchesBorder { .. })
    ));
    assert!(matches!(
        find_target(&GrayImage::new(0, 3), &TargetConfig::default()),
        Err(VisionError::EmptyImage { .. })
    ));
    let bad = [
        TargetConfig {
            filter: BlobFilter {
                min_area: 10,
                max_area: 5,
                ..BlobFilter::default()
            },
            ..TargetConfig::default()
        },
        TargetConfig {
            filter: BlobFilter {
                max_perimeter_ratio: f64::NAN,
                ..BlobFilter::default()
            },
            ..TargetConfig::default()
        },
        TargetConfig {
            filter: BlobFilter {
                window: Some(Region {
                    left: 5.0,
                    top: 0.0,
                    right: 1.0,
                    bottom: 9.0,
                }),
                ..BlobFilter::default()
            },
            ..TargetConfig::default()
        },
        TargetConfig {
            pick: Pick::NearestTo(f64::INFINITY, 0.0),
            ..TargetConfig::default()
        },
    ];
    for config in bad {
        assert!(
            matches!(
                find_target(&img, &config),
                Err(VisionError::InvalidParameter { .. })
            ),
            "{config:?}"
        );
    }
}

/// A side view: a gripper (two fingers and a palm) from the top border down to
/// `gripper_bottom`, a part from `part_top` to `part_bottom`.
fn side_view(gripper_bottom: u32, part_top: u32, part_bottom: u32, bright: bool) -> GrayImage {
    let (fg, bg) = if bright { (210, 25) } else { (25, 210) };
    GrayImage::from_fn(160, 120, |x, y| {
        let palm = (60..100).contains(&x) && y < 15;
        let finger = ((60..66).contains(&x) || (94..100).contains(&x)) && y <= gripper_bottom;
        let part = (55..105).contains(&x) && (part_top..=part_bottom).contains(&y);
        Luma([if palm || finger || part { fg } else { bg }])
    })
}

#[test]
fn side_gap_measures_rows_between_gripper_and_part() {
    // Rows gb + 1 .. pt − 1 are empty; at pt = gb + 1 the blobs would touch.
    for (gb, pt) in [(30u32, 70u32), (50, 52), (15, 100)] {
        let gap =
            measure_side_gap(&side_view(gb, pt, 110, true), &SideGapConfig::default()).unwrap();
        assert_eq!(gap.w, f64::from(pt - gb));
        assert_eq!(gap.gripper.bbox.top, 0);
        assert_eq!(gap.gripper.bbox.bottom, gb);
        assert_eq!(gap.part.bbox.top, pt);
        let dark = SideGapConfig {
            polarity: Polarity::DarkOnBright,
            ..SideGapConfig::default()
        };
        assert_eq!(
            measure_side_gap(&side_view(gb, pt, 110, false), &dark)
                .unwrap()
                .w,
            f64::from(pt - gb)
        );
    }
    // Gripper not touching the top: the topmost blob is the gripper.
    let img = GrayImage::from_fn(100, 100, |x, y| {
        let g = (40..60).contains(&x) && (5..20).contains(&y);
        let p = (30..70).contains(&x) && (50..80).contains(&y);
        Luma([if g || p { 255 } else { 0 }])
    });
    assert_eq!(
        measure_side_gap(&img, &SideGapConfig::default()).unwrap().w,
        31.0
    );
}

#[test]
fn side_gap_errors() {
    let config = SideGapConfig {
        table_row: Some(110),
        ..SideGapConfig::default()
    };
    // Merged: the fingers reach the part, one blob down to the table.
    let merged = side_view(80, 75, 110, true);
    assert_eq!(
        measure_side_gap(&merged, &config),
        Err(VisionError::Merged {
            bottom: 110,
            table_row: 110
        })
    );
    assert_eq!(
        measure_side_gap(&merged, &SideGapConfig::default()),
        Err(VisionError::NoPart {
            gripper_bottom: 110
        })
    );
    // No part at all.
    let gripper_only = GrayImage::from_fn(100, 100, |x, y| {
        Luma([if (40..60).contains(&x) && y < 30 {
            255
        } else {
            0
        }])
    });
    assert_eq!(
        measure_side_gap(&gripper_only, &config),
        Err(VisionError::NoPart { gripper_bottom: 29 })
    );
    assert_eq!(
        measure_side_gap(&GrayImage::new(50, 50), &config),
        Err(VisionError::NoGripper)
    );
    assert!(matches!(
        measure_side_gap(&GrayImage::new(0, 0), &config),
        Err(VisionError::EmptyImage { .. })
    ));
}

#[test]
fn bad_inputs_never_panic() {
    let mut images = vec![
        GrayImage::new(0, 0),
        GrayImage::new(0, 7),
        GrayImage::new(1, 1),
        GrayImage::from_pixel(1, 1, Luma([255])),
        GrayImage::new(64, 48),
        GrayImage::from_pixel(64, 48, Luma([255])),
        GrayImage::from_fn(64, 48, |x, _| Luma([if x % 2 == 0 { 255 } else { 0 }])),
        GrayImage::from_fn(64, 48, |_, y| Luma([if y % 3 == 0 { 255 } else { 0 }])),
        GrayImage::from_fn(64, 48, |x, y| {
            Luma([((x * 7919 + y * 104_729) % 251) as u8])
        }),
    ];
    let mut single = GrayImage::new(30, 30);
    single.put_pixel(12, 17, Luma([255]));
    images.push(single);
    for img in &images {
        exercise(img);
    }
    // 4096×4096: all white (one blob filling the frame, the brushfire's
    // deepest stack) and noise (hundreds of thousands of blobs).
    let white = GrayImage::from_pixel(4096, 4096, Luma([255]));
    let any = TargetConfig {
        level: ThresholdLevel::Fixed(128),
        filter: BlobFilter {
            max_area: u64::MAX,
            ..BlobFilter::default()
        },
        ..TargetConfig::default()
    };
    assert_eq!(find_target(&white, &any).unwrap().blob.area, 4096 * 4096);
    assert!(
        boundary_image(&white, &ShellParams::default())
            .unwrap()
            .is_interior(2000, 2000)
    );
    let noise = GrayImage::from_fn(4096, 4096, |x, y| {
        Luma([((x ^ y).wrapping_mul(2_654_435_761) >> 13) as u8])
    });
    let _ = find_target(&noise, &TargetConfig::default());
}

/// Runs every public entry point on `img` with several configurations; they
/// may return errors but must not panic.
fn exercise(img: &GrayImage) {
    let t = otsu_level(img);
    let bin = threshold(img, t);
    let _ = threshold_set(img, &[true; 256]);
    let _ = Polarity::DarkOnBright.binarize(img, t);
    let labelling = label_blobs(&bin);
    for b in labelling.blobs.iter().take(3) {
        for n in [0, 3, 4, 6] {
            let _ = polygon_angle(b, n);
            let _ = polygon_angle_from_moments(&labelling, b.label, n);
        }
        let _ = (b.compactness(), b.circularity(), b.squareness(), b.axes());
    }
    for polarity in [Polarity::BrightOnDark, Polarity::DarkOnBright] {
        for reject_border in [false, true] {
            let config = TargetConfig {
                polarity,
                reject_border,
                require_single: true,
                ..TargetConfig::default()
            };
            if let Ok(target) = find_target(img, &config) {
                let _ = target.mask(img);
            }
        }
        let _ = measure_side_gap(
            img,
            &SideGapConfig {
                polarity,
                table_row: Some(3),
                ..SideGapConfig::default()
            },
        );
    }
    let _ = fill_holes(&bin);
    let _ = boundary_image(&bin, &ShellParams::default());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn threshold_and_polarity_are_complements(w in 0u32..20, h in 0u32..20, seed in any::<u32>(), t in any::<u8>()) {
        let img = GrayImage::from_fn(w, h, |x, y| Luma([(seed.wrapping_mul(x * 31 + y * 17 + 1) >> 7) as u8]));
        let bright = threshold(&img, t);
        let dark = Polarity::DarkOnBright.binarize(&img, t);
        for ((p, b), d) in img.pixels().zip(bright.pixels()).zip(dark.pixels()) {
            prop_assert_eq!(b[0] == 255, p[0] > t);
            prop_assert_eq!(d[0] == 255, p[0] <= t);
        }
        let mut allowed = [false; 256];
        for (g, a) in allowed.iter_mut().enumerate() { *a = g > usize::from(t); }
        prop_assert_eq!(threshold_set(&img, &allowed), bright);
    }

    #[test]
    fn otsu_maximises_between_class_variance(w in 1u32..24, h in 1u32..24, seed in any::<u32>()) {
        let img = GrayImage::from_fn(w, h, |x, y| Luma([(seed.wrapping_mul(x * 131 + y * 7 + 3) >> 9) as u8 / 3]));
        let t = otsu_level(&img);
        let between = |t: u8| {
            let (lo, hi): (Vec<f64>, Vec<f64>) = img.pixels().map(|p| f64::from(p[0])).partition(|&g| g <= f64::from(t));
            if lo.is_empty() || hi.is_empty() { return 0.0; }
            let m = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
            lo.len() as f64 * hi.len() as f64 * (m(&lo) - m(&hi)).powi(2)
        };
        let best = (0..=255u8).map(between).fold(0.0, f64::max);
        prop_assert!(between(t) >= best * (1.0 - 1e-9));
    }

    #[test]
    fn find_target_results_satisfy_the_config(seed in any::<u64>(), n in 0usize..4, min_area in 1u64..400, single in any::<bool>(), border in any::<bool>()) {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let parts: Vec<(f64, f64, f64)> = (0..n).map(|_| (rng.random_range(0.0..120.0), rng.random_range(0.0..90.0), rng.random_range(2.0..20.0))).collect();
        let img = frame(120, 90, &parts, 200, 30);
        let config = TargetConfig {
            level: ThresholdLevel::Fixed(100),
            filter: BlobFilter { min_area, ..BlobFilter::default() },
            require_single: single,
            reject_border: border,
            ..TargetConfig::default()
        };
        let labelling = label_blobs(&threshold(&img, 100));
        let passing: Vec<_> = labelling.blobs.iter().filter(|b| config.filter.accepts(b)).collect();
        match find_target(&img, &config) {
            Ok(t) => {
                prop_assert!(config.filter.accepts(&t.blob));
                prop_assert_eq!(t.candidates, passing.len());
                prop_assert_eq!(t.blob.area, passing.iter().map(|b| b.area).max().unwrap());
                prop_assert!(!(border && t.blob.touches_border));
                prop_assert!(!(single && t.candidates > 1));
                prop_assert_eq!(count(&t.mask(&img).unwrap()), t.blob.area);
            }
            Err(VisionError::NoTarget { blobs }) => { prop_assert!(passing.is_empty()); prop_assert_eq!(blobs, labelling.blobs.len()); }
            Err(VisionError::TooManyTargets { count }) => { prop_assert!(single); prop_assert_eq!(count, passing.len()); }
            Err(VisionError::TouchesBorder { .. }) => prop_assert!(border),
            Err(e) => prop_assert!(false, "unexpected {e}"),
        }
    }

    #[test]
    fn side_gap_is_exact_on_synthetic_views(gb in 15u32..60, gap in 2u32..40, bright in any::<bool>()) {
        let pt = gb + gap;
        let img = side_view(gb, pt, 115, bright);
        let polarity = if bright { Polarity::BrightOnDark } else { Polarity::DarkOnBright };
        let measured = measure_side_gap(&img, &SideGapConfig { polarity, ..SideGapConfig::default() }).unwrap();
        prop_assert_eq!(measured.w, f64::from(gap));
    }

    #[test]
    fn polygon_angles_stay_in_range(r in 8.0f64..40.0, psi in 0.0f64..6.3, n in 3u32..9) {
        let img = polygon(100, 100, &regular_polygon(n as usize, 50.0, 50.0, r, psi));
        let labelling = label_blobs(&img);
        let blob = &labelling.blobs[0];
        let a = polygon_angle(blob, n).unwrap();
        prop_assert!(a >= 0.0 && a <= std::f64::consts::PI / f64::from(n) + 1e-12);
        match polygon_angle_from_moments(&labelling, 1, n) {
            Ok(m) => prop_assert!(m >= 0.0 && m < 2.0 * std::f64::consts::PI / f64::from(n)),
            Err(e) => prop_assert_eq!(e, VisionError::NoOrientation { sides: n }),
        }
    }

    #[test]
    fn orientation_codes_round_trip(angle in -20.0f32..20.0) {
        let g = encode_orientation(angle);
        prop_assert!((1..=254).contains(&g));
        let back = decode_orientation(g).unwrap();
        let d = (back - angle).rem_euclid(std::f32::consts::PI);
        prop_assert!(d.min(std::f32::consts::PI - d) <= std::f32::consts::PI / 254.0 / 2.0 + 1e-4);
    }
}
