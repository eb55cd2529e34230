//! Hand-built values of the public types (every field is public, so a caller
//! or a deserialiser can make any of them): never a panic.

use image::{GrayImage, Luma};
use vgr_vision::{BoundingBox, Labelling, label_blobs, polygon_angle};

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
