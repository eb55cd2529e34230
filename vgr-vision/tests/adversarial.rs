//! Hand-built values of the public types (every field is public, so a caller
//! or a deserialiser can make any of them): never a panic.

use image::{GrayImage, ImageBuffer, Luma};
use proptest::prelude::*;
use vgr_vision::{BoundingBox, Labelling, label_blobs, polygon_angle, polygon_angle_from_moments};

fn square_labelling() -> Labelling {
    let img = GrayImage::from_fn(40, 40, |x, y| {
        Luma([if (10..30).contains(&x) && (10..30).contains(&y) {
            255
        } else {
            0
        }])
    });
    label_blobs(&img)
}

#[test]
fn an_inverted_or_huge_bounding_box_has_a_size_not_a_panic() {
    let inverted = BoundingBox {
        left: 10,
        right: 3,
        top: 8,
        bottom: 2,
    };
    assert_eq!((inverted.width(), inverted.height()), (0, 0));
    let full = BoundingBox {
        left: 0,
        right: u32::MAX,
        top: 0,
        bottom: u32::MAX,
    };
    assert_eq!((full.width(), full.height()), (u32::MAX, u32::MAX));
    let mut blob = square_labelling().blobs[0].clone();
    blob.bbox = inverted;
    assert!(polygon_angle(&blob, 4).is_ok_and(f64::is_finite));
}

#[test]
fn moments_of_a_labelling_whose_boxes_do_not_fit_its_image() {
    let mut l = square_labelling();
    let label = l.blobs[0].label;
    // A box past the image, an inverted box, and a label image of another size.
    for bbox in [
        BoundingBox {
            left: 35,
            right: 90,
            top: 0,
            bottom: 1000,
        },
        BoundingBox {
            left: 20,
            right: 5,
            top: 20,
            bottom: 5,
        },
    ] {
        let mut bad = l.clone();
        bad.blobs[0].bbox = bbox;
        let _ = polygon_angle_from_moments(&bad, label, 4);
    }
    l.labels = ImageBuffer::from_pixel(5, 5, Luma([label]));
    let _ = polygon_angle_from_moments(&l, label, 4);
    l.labels = ImageBuffer::new(0, 0);
    let _ = polygon_angle_from_moments(&l, label, 4);
}

#[test]
fn a_huge_number_of_sides_is_a_number_or_an_error() {
    let l = square_labelling();
    for sides in [1000, 1 << 20, u32::MAX] {
        if let Ok(a) = polygon_angle(&l.blobs[0], sides) {
            assert!(a.is_finite(), "{sides}: {a}");
        }
        if let Ok(a) = polygon_angle_from_moments(&l, 1, sides) {
            assert!(a.is_finite(), "{sides}: {a}");
        }
    }
}

fn extreme() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -50.0..150.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(f64::MAX),
        1 => Just(-f64::MAX),
        1 => Just(5e-324),
        1 => Just(0.0),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Every config field at its extremes: a target satisfying the config or
    /// a typed error.
    #[test]
    fn find_target_with_extreme_configs(
        seed in any::<u32>(),
        min_area in prop_oneof![Just(0u64), 1u64..300, Just(u64::MAX)],
        max_area in prop_oneof![Just(0u64), 1u64..3000, Just(u64::MAX)],
        ratio in extreme(),
        window in proptest::option::of(proptest::array::uniform4(extreme())),
        near in proptest::option::of((extreme(), extreme())),
        level in any::<u8>(),
        flags in any::<(bool, bool, bool)>(),
        table_row in proptest::option::of(prop_oneof![0u32..60, Just(u32::MAX)]),
    ) {
        use vgr_vision::{
            BlobFilter, Pick, Polarity, Region, SideGapConfig, TargetConfig, ThresholdLevel,
            find_target, measure_side_gap,
        };
        let img = GrayImage::from_fn(64, 48, |x, y| {
            let h = (x ^ seed).wrapping_mul(2_654_435_761) ^ y.wrapping_mul(40_503);
            Luma([if (x / 9 + y / 7 + (h >> 29)) % 3 == 0 { 220 } else { 30 }])
        });
        let polarity = if flags.0 { Polarity::DarkOnBright } else { Polarity::BrightOnDark };
        let config = TargetConfig {
            polarity,
            level: ThresholdLevel::Fixed(level),
            filter: BlobFilter {
                min_area,
                max_area,
                max_perimeter_ratio: ratio,
                window: window.map(|[left, top, right, bottom]| Region { left, top, right, bottom }),
            },
            pick: near.map_or(Pick::Largest, |(x, y)| Pick::NearestTo(x, y)),
            require_single: flags.1,
            reject_border: flags.2,
        };
        if let Ok(t) = find_target(&img, &config) {
            prop_assert!(config.validate().is_ok());
            prop_assert!(config.filter.accepts(&t.blob));
            prop_assert!(!(config.reject_border && t.blob.touches_border));
            let mask = t.mask(&img).expect("the frame it came from");
            prop_assert_eq!(mask.pixels().filter(|p| p[0] != 0).count() as u64, t.blob.area);
            // Another frame: the seed may not be part there.
            let _ = t.mask(&GrayImage::new(3, 3));
        }
        let _ = measure_side_gap(&img, &SideGapConfig {
            polarity,
            level: ThresholdLevel::Fixed(level),
            min_area,
            table_row,
        });
    }
}
