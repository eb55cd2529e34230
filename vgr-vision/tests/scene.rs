//! The real-scene part finder on synthetic scenes whose part mask is known:
//! each background model must recover the drawn part (mask Jaccard ≥ 0.95
//! after hole filling), and bad input must be a typed error.

mod common;

use common::scenes::{
    Ellipse, Layout, colour_scene, depth_scene, gradient_gray, mask_jaccard, printed_pale,
};
use image::{GrayImage, Luma, Rgb, RgbImage};
use proptest::prelude::*;
use vgr_vision::{
    AdaptiveMethod, Background, ColourModel, DepthImage, DepthModel, DepthSurface, LumaWeights,
    ModelUsed, Photo, Scene, SceneConfig, SkipReason, ThresholdLevel, VisionError, fill_holes,
    find_part, to_gray,
};

fn jaccard_of(part: &vgr_vision::ScenePart, truth: &Ellipse, w: u32, h: u32) -> f64 {
    mask_jaccard(&fill_holes(&part.mask), &truth.mask(w, h))
}

fn with(background: Background) -> SceneConfig {
    SceneConfig {
        background,
        ..SceneConfig::default()
    }
}

/// Finds the part in a depth scene (a flat gray photo beside it), checks the
/// surface the depth model chose, and returns the mask Jaccard index.
fn depth_part_jaccard(layout: &Layout, depth: &DepthImage, surface: DepthSurface) -> f64 {
    let photo = GrayImage::from_pixel(layout.w, layout.h, Luma([128]));
    let part = find_part(
        &Scene::gray(&photo).with_depth(depth),
        &SceneConfig::default(),
    )
    .expect("part");
    assert_eq!(part.model, ModelUsed::Depth { surface });
    jaccard_of(&part, &layout.part, layout.w, layout.h)
}

#[test]
fn colour_finds_a_pale_printed_part_on_a_white_board_with_carpet_and_shadow() {
    let layout = Layout::standard(640, 480);
    let photo = colour_scene(&layout, printed_pale, true);
    let part = find_part(&Scene::rgb(&photo), &SceneConfig::default()).expect("part");
    assert!(
        matches!(part.model, ModelUsed::Colour { .. }),
        "{:?}",
        part.model
    );
    let j = jaccard_of(&part, &layout.part, 640, 480);
    assert!(j >= 0.95, "Jaccard {j}");
    // The carpet is foreground (not table colour), skipped as too large or
    // for touching the border.
    assert!(part.candidates.iter().any(|c| {
        matches!(
            c.skipped,
            Some(SkipReason::TouchesBorder | SkipReason::TooLarge)
        ) && c.blob.area > 10_000
    }));
}

#[test]
fn the_table_colour_is_the_board_not_the_carpet_at_the_border() {
    let layout = Layout {
        carpet: 120,
        ..Layout::standard(640, 480)
    };
    let photo = colour_scene(&layout, |_, _| [30.0, 140.0, 60.0], false);
    let part = find_part(&Scene::rgb(&photo), &SceneConfig::default()).expect("part");
    let ModelUsed::Colour { table } = part.model else {
        panic!("{:?}", part.model)
    };
    assert!(table.iter().all(|&c| c > 190.0), "table colour {table:?}");
    assert!(jaccard_of(&part, &layout.part, 640, 480) >= 0.95);
}

#[test]
fn adaptive_level_follows_a_lighting_gradient_that_defeats_one_level() {
    let layout = Layout::standard(640, 480);
    let photo = gradient_gray(&layout);
    let adaptive = with(Background::Adaptive {
        method: AdaptiveMethod::Mean,
        radius: 80,
        offset: 20.0,
        polarity: None,
    });
    let part = find_part(&Scene::gray(&photo), &adaptive).expect("part");
    assert_eq!(
        part.model,
        ModelUsed::Adaptive {
            polarity: vgr_vision::Polarity::DarkOnBright
        }
    );
    let j = jaccard_of(&part, &layout.part, 640, 480);
    assert!(j >= 0.95, "adaptive mean: Jaccard {j}");

    let sauvola = with(Background::Adaptive {
        method: AdaptiveMethod::Sauvola { k: 0.2 },
        radius: 80,
        offset: 0.0,
        polarity: None,
    });
    let part = find_part(&Scene::gray(&photo), &sauvola).expect("part");
    let j = jaccard_of(&part, &layout.part, 640, 480);
    assert!(j >= 0.95, "Sauvola: Jaccard {j}");

    // One Otsu level for the whole frame takes the dim right side with the part.
    let global = with(Background::Global {
        level: ThresholdLevel::Otsu,
        polarity: None,
    });
    let j = find_part(&Scene::gray(&photo), &global)
        .map_or(0.0, |p| jaccard_of(&p, &layout.part, 640, 480));
    assert!(
        j < 0.95,
        "a global level should not manage this gradient (Jaccard {j})"
    );
}

#[test]
fn reference_difference_finds_the_part_whatever_the_light() {
    let layout = Layout::standard(640, 480);
    let photo = gradient_gray(&layout);
    let empty = gradient_gray(&Layout {
        part: Ellipse {
            a: 0.0,
            b: 0.0,
            ..layout.part
        },
        ..layout
    });
    let scene = Scene::gray(&photo).with_reference(Photo::Gray(&empty));
    let part = find_part(&scene, &SceneConfig::default()).expect("part");
    assert_eq!(part.model, ModelUsed::Reference);
    assert!(jaccard_of(&part, &layout.part, 640, 480) >= 0.95);
}

#[test]
fn depth_plane_on_a_tilted_noisy_table() {
    let layout = Layout::standard(640, 480);
    // 1 m away, tilted 0.4 mm/px across and 0.3 mm/px down, 2 mm noise; a 30 mm part.
    let depth = depth_scene(
        &layout,
        |x, y| 1.0 + 4e-4 * x + 3e-4 * y,
        0.03,
        0.002,
        |_, _| false,
    );
    let j = depth_part_jaccard(&layout, &depth, DepthSurface::Plane);
    assert!(j >= 0.95, "Jaccard {j}");
}

/// A board seen at an angle: depth falls toward the bottom and dips toward
/// the image centre along each row, and a wall stands behind it at the top.
fn curved_board(x: f64, y: f64) -> f64 {
    if y < 60.0 {
        1.6
    } else {
        1.45 - 1.2e-3 * y + 6e-7 * (x - 320.0).powi(2)
    }
}

#[test]
fn depth_local_surface_on_a_curved_board_with_a_wall_and_holes() {
    let layout = Layout::standard(640, 480);
    // Missing depth: a dark patch on the table and a stripe across the part.
    let missing = |x: u32, y: u32| {
        ((500..560).contains(&x) && (300..360).contains(&y)) || (y == 264 || y == 265)
    };
    let depth = depth_scene(&layout, curved_board, 0.04, 0.002, missing);
    let j = depth_part_jaccard(&layout, &depth, DepthSurface::Local);
    assert!(j >= 0.95, "Jaccard {j}");
}

#[test]
fn colour_and_depth_together_find_a_part_of_the_table_colour() {
    let layout = Layout::standard(640, 480);
    // The part is as white as the board: colour alone cannot see it.
    let photo = colour_scene(
        &layout,
        |x, _| {
            let light = 0.85 + 0.15 * f64::from(x) / 640.0;
            [236.0 * light, 234.0 * light, 228.0 * light]
        },
        false,
    );
    assert!(find_part(&Scene::rgb(&photo), &SceneConfig::default()).is_err());
    let depth = depth_scene(&layout, curved_board, 0.05, 0.002, |_, _| false);
    let part = find_part(
        &Scene::rgb(&photo).with_depth(&depth),
        &SceneConfig::default(),
    )
    .expect("part");
    assert!(matches!(part.model, ModelUsed::ColourDepth { .. }));
    let j = jaccard_of(&part, &layout.part, 640, 480);
    assert!(j >= 0.95, "Jaccard {j}");
}

#[test]
fn colour_fills_what_depth_misses_on_a_thin_part() {
    let layout = Layout::standard(640, 480);
    let photo = colour_scene(&layout, |_, _| [40.0, 40.0, 45.0], false);
    // 3 mm thick: below the height threshold; and half its pixels have no depth.
    let missing = |x: u32, _| x.is_multiple_of(2);
    let depth = depth_scene(&layout, curved_board, 0.003, 0.001, missing);
    let part = find_part(
        &Scene::rgb(&photo).with_depth(&depth),
        &SceneConfig::default(),
    )
    .expect("part");
    let j = jaccard_of(&part, &layout.part, 640, 480);
    assert!(j >= 0.95, "Jaccard {j}");
}

#[test]
fn a_border_blob_is_skipped_with_its_reason_and_the_inner_one_chosen() {
    // A bright blob clipped by the left edge, larger than the inner one.
    let photo = GrayImage::from_fn(200, 100, |x, y| {
        let edge = x < 40 && (20..80).contains(&y);
        let inner = (120..150).contains(&x) && (40..60).contains(&y);
        Luma([if edge || inner { 220 } else { 30 }])
    });
    let part = find_part(&Scene::gray(&photo), &SceneConfig::default()).expect("part");
    assert_eq!(part.blob.area, 30 * 20);
    assert_eq!(part.candidates.len(), 2);
    assert_eq!(part.candidates[1].skipped, Some(SkipReason::TouchesBorder));
    assert_eq!(part.candidates[1].blob.area, 40 * 60);
}

#[test]
fn nothing_that_qualifies_is_a_typed_error_that_counts_the_reasons() {
    let photo = GrayImage::from_fn(200, 100, |x, y| {
        let edge = x < 40 && (20..80).contains(&y);
        let speck = (120..122).contains(&x) && (40..42).contains(&y);
        Luma([if edge || speck { 220 } else { 30 }])
    });
    let config = SceneConfig {
        clean_up: vgr_vision::CleanUp {
            open_radius: 0,
            close_radius: 0,
        },
        ..SceneConfig::default()
    };
    match find_part(&Scene::gray(&photo), &config) {
        Err(VisionError::NoScenePart {
            blobs: 2,
            too_small: 1,
            on_border: 1,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
}

#[test]
fn bad_inputs_are_typed_errors() {
    let photo = RgbImage::new(64, 48);
    let small = DepthImage::new(32, 48);
    assert!(matches!(
        find_part(
            &Scene::rgb(&photo).with_depth(&small),
            &SceneConfig::default()
        ),
        Err(VisionError::SizeMismatch {
            what: "depth image",
            ..
        })
    ));
    let nan = DepthImage::from_pixel(64, 48, Luma([f32::NAN]));
    assert_eq!(
        find_part(
            &Scene::rgb(&photo).with_depth(&nan),
            &SceneConfig::default()
        ),
        Err(VisionError::NoDepth)
    );
    let empty = RgbImage::new(0, 0);
    assert!(matches!(
        find_part(&Scene::rgb(&empty), &SceneConfig::default()),
        Err(VisionError::EmptyImage { .. })
    ));
    let gray = GrayImage::new(64, 48);
    let needs_colour = with(Background::Colour(ColourModel::default()));
    assert!(matches!(
        find_part(&Scene::gray(&gray), &needs_colour),
        Err(VisionError::InvalidParameter {
            name: "background",
            ..
        })
    ));
    let needs_depth = with(Background::Depth(DepthModel::default()));
    assert!(matches!(
        find_part(&Scene::rgb(&photo), &needs_depth),
        Err(VisionError::InvalidParameter {
            name: "background",
            ..
        })
    ));
    let nan_threshold = with(Background::Colour(ColourModel {
        max_chroma_distance: f64::NAN,
        ..ColourModel::default()
    }));
    assert!(matches!(
        find_part(&Scene::rgb(&photo), &nan_threshold),
        Err(VisionError::InvalidParameter { .. })
    ));
    let nan_height = with(Background::Depth(DepthModel {
        min_height: f64::NAN,
        ..DepthModel::default()
    }));
    let depth = DepthImage::from_pixel(64, 48, Luma([1.0]));
    assert!(matches!(
        find_part(&Scene::rgb(&photo).with_depth(&depth), &nan_height),
        Err(VisionError::InvalidParameter { .. })
    ));
    let wrong_kind = Scene::rgb(&photo).with_reference(Photo::Gray(&gray));
    assert!(matches!(
        find_part(&wrong_kind, &SceneConfig::default()),
        Err(VisionError::InvalidParameter {
            name: "reference",
            ..
        })
    ));
}

#[test]
fn bt709_is_what_image_computes_and_bt601_what_opencv_computes() {
    // Every level of each channel, and mixtures.
    let photo = RgbImage::from_fn(256, 4, |x, y| {
        let v = x as u8;
        Rgb(match y {
            0 => [v, 0, 0],
            1 => [0, v, 0],
            2 => [0, 0, v],
            _ => [v, 255 - v, v / 2],
        })
    });
    let ours = to_gray(&photo, LumaWeights::Bt709);
    let theirs = image::DynamicImage::ImageRgb8(photo.clone()).into_luma8();
    for (a, b) in ours.pixels().zip(theirs.pixels()) {
        assert!(a[0].abs_diff(b[0]) <= 1, "{} vs image's {}", a[0], b[0]);
    }
    // OpenCV: Y = 0.299 R + 0.587 G + 0.114 B, rounded.
    let bt601 = to_gray(&photo, LumaWeights::Bt601);
    for (p, g) in photo.pixels().zip(bt601.pixels()) {
        let y = 0.299 * f64::from(p[0]) + 0.587 * f64::from(p[1]) + 0.114 * f64::from(p[2]);
        assert!(
            (y - f64::from(g[0])).abs() <= 0.5 + 1e-3,
            "{p:?} → {} vs {y}",
            g[0]
        );
    }
}

fn arb_background() -> impl Strategy<Value = Background> {
    let f = prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(-1.0),
        0.0..300.0f64
    ];
    prop_oneof![
        Just(Background::Auto),
        (0u32..5000, f.clone()).prop_map(|(radius, offset)| Background::Adaptive {
            method: AdaptiveMethod::Sauvola { k: 0.3 },
            radius,
            offset,
            polarity: None,
        }),
        any::<u8>().prop_map(|min_difference| Background::Reference { min_difference }),
        (f.clone(), f.clone()).prop_map(|(d, r)| Background::Colour(ColourModel {
            max_chroma_distance: d,
            min_brightness_ratio: r,
            ..ColourModel::default()
        })),
        (f.clone(), 0u32..5000).prop_map(|(h, radius)| Background::Depth(DepthModel {
            min_height: h,
            local_radius: radius,
            surface: DepthSurface::Local,
            ..DepthModel::default()
        })),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn any_scene_and_config_gives_a_part_or_a_typed_error(
        w in 0u32..40, h in 0u32..30, dw in 0u32..40,
        seed in any::<u32>(), depth_value in prop_oneof![Just(f32::NAN), Just(0.0f32), Just(f32::INFINITY), -1.0f32..3.0],
        background in arb_background(),
        open_radius in 0u32..5000, close_radius in 0u32..8,
        min_frac in -0.1f64..1.1, max_frac in -0.1f64..1.1,
    ) {
        let photo = RgbImage::from_fn(w, h, |x, y| {
            let v = common::scenes::noise(x, y, seed);
            Rgb([(128.0 + 127.0 * v) as u8, (x * 7) as u8, (y * 11) as u8])
        });
        let depth = DepthImage::from_fn(dw, h, |x, y| {
            Luma([if (x + y) % 3 == 0 { depth_value } else { 1.0 + 0.01 * common::scenes::noise(x, y, seed) as f32 }])
        });
        let reference = RgbImage::new(w, h);
        let config = SceneConfig {
            background,
            clean_up: vgr_vision::CleanUp { open_radius, close_radius },
            choice: vgr_vision::PartChoice {
                min_area_fraction: min_frac,
                max_area_fraction: max_frac,
                ..vgr_vision::PartChoice::default()
            },
            ..SceneConfig::default()
        };
        let scenes = [
            Scene::rgb(&photo),
            Scene::rgb(&photo).with_depth(&depth),
            Scene::rgb(&photo).with_reference(Photo::Rgb(&reference)),
        ];
        for scene in scenes {
            if let Ok(part) = find_part(&scene, &config) {
                prop_assert_eq!(part.mask.dimensions(), (w, h));
                prop_assert!(part.blob.area > 0);
            }
        }
    }
}
