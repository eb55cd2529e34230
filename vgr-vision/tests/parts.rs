//! Several parts in view: touching parts separated, single parts kept
//! whole, unseparable blobs marked, against shapes drawn with known areas.

use image::{GrayImage, Luma};
use proptest::prelude::*;
use vgr_vision::{FoundPart, PartsConfig, find_parts};

/// A frame with the shapes `inside` accepts bright on a dark table.
fn frame(w: u32, h: u32, inside: impl Fn(f64, f64) -> bool) -> GrayImage {
    GrayImage::from_fn(w, h, |x, y| {
        Luma([if inside(f64::from(x), f64::from(y)) {
            220
        } else {
            30
        }])
    })
}

/// A drawn shape: true on its pixels.
type Shape = dyn Fn(f64, f64) -> bool;

fn disc(cx: f64, cy: f64, r: f64) -> impl Fn(f64, f64) -> bool {
    move |x, y| (x - cx).hypot(y - cy) <= r
}

/// Pixels of a drawn disc.
fn disc_area(cx: f64, cy: f64, r: f64, w: u32, h: u32) -> u64 {
    let d = disc(cx, cy, r);
    (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| d(f64::from(x), f64::from(y)))
        .count() as u64
}

fn nearest(parts: &[FoundPart], (x, y): (f64, f64)) -> &FoundPart {
    parts
        .iter()
        .min_by(|a, b| {
            let d = |p: &FoundPart| (p.blob.centroid.0 - x).hypot(p.blob.centroid.1 - y);
            d(a).total_cmp(&d(b))
        })
        .expect("parts")
}

#[test]
fn two_touching_discs_are_separated_into_their_own_areas() {
    let centres = [(100.0, 100.0), (160.5, 104.0)];
    let r = 30.0;
    let (d0, d1) = (
        disc(centres[0].0, centres[0].1, r),
        disc(centres[1].0, centres[1].1, r),
    );
    let image = frame(300, 200, |x, y| d0(x, y) || d1(x, y));
    let parts = find_parts(&image, &PartsConfig::default()).expect("valid");
    assert_eq!(parts.len(), 2, "{parts:?}");
    for &(cx, cy) in &centres {
        let part = nearest(&parts, (cx, cy));
        let truth = disc_area(cx, cy, r, 300, 200);
        let error = (part.blob.area as f64 - truth as f64).abs() / truth as f64;
        assert!(error < 0.02, "area {} vs {truth}", part.blob.area);
        let (ux, uy) = part.blob.centroid;
        assert!(
            (ux - cx).hypot(uy - cy) < 1.0,
            "centroid ({ux}, {uy}) vs ({cx}, {cy})"
        );
        assert_eq!(part.split_from, Some(2));
        assert!(!part.merged);
        // Its mask is its blob.
        let pixels = part.mask.pixels().filter(|p| p[0] != 0).count() as u64;
        assert_eq!(pixels, part.blob.area);
    }
    // The masks are disjoint and cover the drawn discs.
    let union = parts[0]
        .mask
        .pixels()
        .zip(parts[1].mask.pixels())
        .filter(|(a, b)| a[0] != 0 || b[0] != 0)
        .count() as u64;
    assert_eq!(union, parts[0].blob.area + parts[1].blob.area);
    assert_eq!(
        union,
        disc_area(centres[0].0, centres[0].1, r, 300, 200)
            + disc_area(centres[1].0, centres[1].1, r, 300, 200)
    );
}

#[test]
fn three_discs_in_a_row_are_three_parts() {
    let r = 25.0;
    let xs = [60.0, 110.5, 161.0];
    let ds: Vec<_> = xs.iter().map(|&x| disc(x, 80.0, r)).collect();
    let image = frame(240, 160, |x, y| ds.iter().any(|d| d(x, y)));
    let parts = find_parts(&image, &PartsConfig::default()).expect("valid");
    assert_eq!(
        parts.len(),
        3,
        "{:?}",
        parts.iter().map(|p| p.blob.area).collect::<Vec<_>>()
    );
    for &x in &xs {
        let (ux, _) = nearest(&parts, (x, 80.0)).blob.centroid;
        assert!((ux - x).abs() < 1.5, "{ux} vs {x}");
    }
}

#[test]
fn single_parts_stay_whole_and_unmarked() {
    let shapes: Vec<(&str, Box<Shape>)> = vec![
        ("disc", Box::new(disc(100.0, 100.0, 40.0))),
        (
            "ellipse 60 × 24",
            Box::new(|x: f64, y: f64| {
                ((x - 100.0) / 60.0).powi(2) + ((y - 100.0) / 24.0).powi(2) <= 1.0
            }),
        ),
        (
            "notched square",
            Box::new(|x: f64, y: f64| {
                (60.0..140.0).contains(&x)
                    && (60.0..140.0).contains(&y)
                    && !((95.0..105.0).contains(&x) && y < 80.0)
            }),
        ),
    ];
    for (name, shape) in shapes {
        let image = frame(200, 200, shape);
        let parts = find_parts(&image, &PartsConfig::default()).expect("valid");
        assert_eq!(parts.len(), 1, "{name}");
        assert_eq!(parts[0].split_from, None, "{name}");
        assert!(!parts[0].merged, "{name}");
    }
}

#[test]
fn crossed_bars_that_cannot_be_separated_are_marked_merged() {
    // Two 12-px bars crossing: one blob, one core at the crossing.
    let image = frame(200, 200, |x, y| {
        let (u, v) = (x - 100.0, y - 100.0);
        let a = (u + v).abs() <= 8.5 && (u - v).abs() <= 110.0;
        let b = (u - v).abs() <= 8.5 && (u + v).abs() <= 110.0;
        a || b
    });
    let parts = find_parts(&image, &PartsConfig::default()).expect("valid");
    assert_eq!(parts.len(), 1, "{parts:?}");
    assert!(parts[0].merged);
    // Without separation it is still marked.
    let config = PartsConfig {
        separate: false,
        ..PartsConfig::default()
    };
    assert!(find_parts(&image, &config).expect("valid")[0].merged);
}

#[test]
fn a_small_part_touching_a_large_one_is_split_off() {
    // A 16 px bar (a plug) standing against a disc of radius 70 (a cup),
    // touching its rim: the bar's largest distance to the background, 8 px,
    // is far below half the disc's, so it has no core; the narrow neck
    // where it touches is what splits it.
    let (cx, cy, r) = (120.0, 120.0, 70.0);
    let big = disc(cx, cy, r);
    let bar = |x: f64, y: f64| (190.5..206.5).contains(&x) && (80.0..160.0).contains(&y);
    let image = frame(300, 240, |x, y| big(x, y) || bar(x, y));
    let parts = find_parts(&image, &PartsConfig::default()).expect("valid");
    assert_eq!(parts.len(), 2, "{parts:?}");
    let disc_part = nearest(&parts, (cx, cy));
    let truth = disc_area(cx, cy, r, 300, 240);
    let error = (disc_part.blob.area as f64 - truth as f64).abs() / truth as f64;
    assert!(error < 0.01, "disc area {} vs {truth}", disc_part.blob.area);
    let bar_part = nearest(&parts, (198.0, 120.0));
    // The bar's drawn pixels: x 191..=206, y 80..=159.
    let bar_truth = 16 * 80;
    let error = (bar_part.blob.area as f64 - f64::from(bar_truth)).abs() / f64::from(bar_truth);
    assert!(
        error < 0.03,
        "bar area {} vs {bar_truth}",
        bar_part.blob.area
    );
    assert!(parts.iter().all(|p| p.split_from == Some(2) && !p.merged));
    // Joined along a collar as wide as the bar itself, it is one part with
    // a handle: no neck.
    let collar = |x: f64, y: f64| (180.0..195.0).contains(&x) && (105.0..135.0).contains(&y);
    let image = frame(300, 240, |x, y| big(x, y) || bar(x, y) || collar(x, y));
    let parts = find_parts(&image, &PartsConfig::default()).expect("valid");
    assert_eq!(parts.len(), 1, "{parts:?}");
}

#[test]
fn bad_parameters_and_empty_frames_are_typed_errors() {
    let image = frame(20, 20, |_, _| false);
    assert!(
        find_parts(&image, &PartsConfig::default())
            .expect("valid")
            .is_empty()
    );
    assert!(find_parts(&GrayImage::new(0, 5), &PartsConfig::default()).is_err());
    for config in [
        PartsConfig {
            neck_fraction: 0.0,
            ..PartsConfig::default()
        },
        PartsConfig {
            neck_fraction: f64::NAN,
            ..PartsConfig::default()
        },
        PartsConfig {
            min_solidity: 1.5,
            ..PartsConfig::default()
        },
    ] {
        assert!(find_parts(&image, &config).is_err(), "{config:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Random discs, touching or not: the parts' masks are disjoint, lie on
    /// the drawn foreground, and each mask is its blob; never a panic.
    #[test]
    fn parts_are_disjoint_pieces_of_the_foreground(
        discs in prop::collection::vec((20.0f64..180.0, 20.0f64..140.0, 8.0f64..30.0), 1..6),
    ) {
        let image = frame(200, 160, |x, y| discs.iter().any(|&(cx, cy, r)| (x - cx).hypot(y - cy) <= r));
        let parts = find_parts(&image, &PartsConfig::default()).expect("valid");
        let mut owner = vec![0u8; 200 * 160];
        for part in &parts {
            let mut pixels = 0;
            for (k, p) in part.mask.pixels().enumerate() {
                if p[0] != 0 {
                    prop_assert_eq!(image.as_raw()[k], 220);
                    prop_assert_eq!(owner[k], 0);
                    owner[k] = 1;
                    pixels += 1;
                }
            }
            prop_assert_eq!(pixels, part.blob.area);
        }
    }
}

/// With several parts in the side view (a tray), the gap is measured to the
/// part under the gripper, not to the largest blob below it.
#[test]
fn the_side_gap_is_measured_to_the_part_under_the_gripper() {
    use vgr_vision::{SideGapConfig, measure_side_gap};
    let image = frame(200, 120, |x, y| {
        let gripper = (90.0..110.0).contains(&x) && y <= 30.0;
        let under = (85.0..115.0).contains(&x) && (60.0..100.0).contains(&y);
        let larger_aside = (130.0..190.0).contains(&x) && (45.0..100.0).contains(&y);
        gripper || under || larger_aside
    });
    let gap = measure_side_gap(&image, &SideGapConfig::default()).expect("a gap");
    assert_eq!(gap.w, 60.0 - 30.0);
    // With nothing under the gripper, the largest blob below it, as before.
    let image = frame(200, 120, |x, y| {
        let gripper = (90.0..110.0).contains(&x) && y <= 30.0;
        let small = (10.0..30.0).contains(&x) && (80.0..100.0).contains(&y);
        let large = (130.0..190.0).contains(&x) && (45.0..100.0).contains(&y);
        gripper || small || large
    });
    let gap = measure_side_gap(&image, &SideGapConfig::default()).expect("a gap");
    assert_eq!(gap.w, 45.0 - 30.0);
}
