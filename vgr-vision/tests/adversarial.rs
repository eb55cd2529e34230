//! Hand-built values of the public types (every field is public, so a caller
//! or a deserialiser can make any of them): never a panic.

use image::{GrayImage, ImageBuffer, Luma};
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
