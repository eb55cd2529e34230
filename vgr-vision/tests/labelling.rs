//! Brushfire labelling against imageproc, plus its features' bookkeeping.

mod common;

use image::{GrayImage, Luma};
use imageproc::region_labelling::{Connectivity, connected_components};
use proptest::prelude::*;
use std::collections::BTreeMap;
use vgr_vision::{Labelling, label_blobs};

/// Same partition: background agrees and the label maps are a bijection.
fn assert_same_partition(ours: &Labelling, theirs: &image::ImageBuffer<Luma<u32>, Vec<u32>>) {
    let mut forward = BTreeMap::new();
    let mut backward = BTreeMap::new();
    for (a, b) in ours.labels.pixels().zip(theirs.pixels()) {
        let (a, b) = (a[0], b[0]);
        assert_eq!(a == 0, b == 0, "background differs");
        if a == 0 {
            continue;
        }
        assert_eq!(
            *forward.entry(a).or_insert(b),
            b,
            "our blob {a} spans two of theirs"
        );
        assert_eq!(
            *backward.entry(b).or_insert(a),
            a,
            "their blob {b} spans two of ours"
        );
    }
    assert_eq!(forward.len(), ours.blobs.len());
}

/// Every blob's bookkeeping against a direct recount from the label image.
fn assert_features_match_labels(img: &GrayImage, l: &Labelling) {
    let (w, h) = img.dimensions();
    for (k, b) in l.blobs.iter().enumerate() {
        assert_eq!(b.label, k as u32 + 1);
        let (mut n, mut sx, mut sy, mut perim) = (0u64, 0f64, 0f64, 0u64);
        let (mut l0, mut r0, mut t0, mut b0) = (u32::MAX, 0, u32::MAX, 0);
        for (x, y, p) in l.labels.enumerate_pixels() {
            if p[0] != b.label {
                continue;
            }
            n += 1;
            sx += f64::from(x);
            sy += f64::from(y);
            (l0, r0, t0, b0) = (l0.min(x), r0.max(x), t0.min(y), b0.max(y));
            let bg = |dx: i64, dy: i64| {
                let (nx, ny) = (i64::from(x) + dx, i64::from(y) + dy);
                nx < 0
                    || ny < 0
                    || nx >= i64::from(w)
                    || ny >= i64::from(h)
                    || img.get_pixel(nx as u32, ny as u32)[0] == 0
            };
            perim += u64::from(bg(-1, 0) || bg(1, 0) || bg(0, -1) || bg(0, 1));
        }
        assert_eq!(b.area, n);
        assert_eq!(b.perimeter, perim);
        assert_eq!(
            (b.bbox.left, b.bbox.right, b.bbox.top, b.bbox.bottom),
            (l0, r0, t0, b0)
        );
        assert!(
            (b.centroid.0 - sx / n as f64).abs() < 1e-9
                && (b.centroid.1 - sy / n as f64).abs() < 1e-9
        );
        assert_eq!(l.labels.get_pixel(b.seed.0, b.seed.1)[0], b.label);
        assert!(b.perimeter_length.is_finite() && b.perimeter_length > 0.0);
        assert!(b.compactness() >= 1.0);
        let border = l0 == 0 || t0 == 0 || r0 + 1 == w || b0 + 1 == h;
        assert_eq!(b.touches_border, border);
        assert_eq!(common::count(&l.mask(b.label)), n);
    }
}

fn arb_binary() -> impl Strategy<Value = GrayImage> {
    (1u32..40, 1u32..40, 0.05f64..0.95, any::<u64>()).prop_map(|(w, h, density, seed)| {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        GrayImage::from_fn(w, h, |_, _| {
            Luma([if rng.random_bool(density) { 255 } else { 0 }])
        })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn partition_equals_imageproc(img in arb_binary()) {
        // imageproc 0.27 panics when every pixel gets its own provisional
        // label: a 1×1 foreground image.
        prop_assume!(!(img.width() * img.height() == 1 && img.get_pixel(0, 0)[0] != 0));
        let ours = label_blobs(&img);
        let theirs = connected_components(&img, Connectivity::Eight, Luma([0u8]));
        assert_same_partition(&ours, &theirs);
        assert_features_match_labels(&img, &ours);
    }
}

#[test]
fn large_uniform_and_structured_images() {
    let white = GrayImage::from_pixel(640, 480, Luma([255]));
    let l = label_blobs(&white);
    assert_eq!(l.blobs.len(), 1);
    let b = &l.blobs[0];
    assert_eq!(b.area, 640 * 480);
    assert_eq!(b.perimeter, 2 * (640 + 480) - 4);
    // The outer contour of a 640×480 rectangle of pixel centres is 2·(639 + 479)
    // axis steps with 4 corners, plus the half-pixel offset.
    let expected = 0.980 * 2.0 * (639.0 + 479.0) - 0.091 * 4.0 + std::f64::consts::PI;
    assert!(
        (b.perimeter_length - expected).abs() < 1e-9,
        "{}",
        b.perimeter_length
    );
    assert!(label_blobs(&GrayImage::new(640, 480)).blobs.is_empty());
    // Vertical stripes two pixels apart: one blob per stripe.
    let stripes = GrayImage::from_fn(64, 32, |x, _| Luma([if x % 2 == 0 { 255 } else { 0 }]));
    assert_eq!(label_blobs(&stripes).blobs.len(), 32);
    // A checkerboard is one 8-connected blob.
    let checker = GrayImage::from_fn(33, 17, |x, y| {
        Luma([if (x + y) % 2 == 0 { 255 } else { 0 }])
    });
    let l = label_blobs(&checker);
    assert_eq!(l.blobs.len(), 1);
    assert_eq!(l.blobs[0].area, 281, "ceil(33·17 / 2) even squares");
    assert!(label_blobs(&GrayImage::new(0, 0)).blobs.is_empty());
    let one = label_blobs(&GrayImage::from_pixel(1, 1, Luma([9])));
    assert_eq!(one.blobs[0].area, 1);
    assert_eq!(one.blobs[0].perimeter_length, std::f64::consts::PI);
}

#[test]
fn an_all_white_4096_square_is_one_blob() {
    let white = GrayImage::from_pixel(4096, 4096, Luma([255]));
    let l = label_blobs(&white);
    assert_eq!(l.blobs.len(), 1);
    assert_eq!(l.blobs[0].area, 4096 * 4096);
    assert_eq!(l.blobs[0].centroid, (2047.5, 2047.5));
}
