//! The bit-packed square opening and closing against imageproc's (an
//! independent implementation through the L∞ distance transform) on random
//! masks, sizes that straddle the 64-pixel word and radii past the image.

use image::{GrayImage, Luma};
use imageproc::distance_transform::Norm;
use proptest::prelude::*;
use vgr_vision::{close, open};

fn arb_mask() -> impl Strategy<Value = GrayImage> {
    (1u32..140, 1u32..40, 0.0f64..1.0, any::<u64>()).prop_map(|(w, h, density, seed)| {
        let mut state = seed | 1;
        GrayImage::from_fn(w, h, |_, _| {
            // xorshift: blobs of varied density.
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            Luma([if (state % 1000) as f64 / 1000.0 < density {
                255
            } else {
                0
            }])
        })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]
    #[test]
    fn open_and_close_equal_imageproc(mask in arb_mask(), radius in 0u8..70) {
        use imageproc::morphology as ip;
        let r = radius;
        // imageproc's distance transform of an image without a single
        // foreground pixel reads "distance 0" everywhere, so its dilation of
        // an empty mask is full, and its erosion of a full one can be empty;
        // compare only where no step is empty or full.
        let any = |m: &GrayImage| m.pixels().any(|p| p[0] != 0);
        let gap = |m: &GrayImage| m.pixels().any(|p| p[0] == 0);
        if any(&mask) && any(&ip::erode(&mask, Norm::LInf, r)) {
            prop_assert_eq!(open(&mask, u32::from(r)), ip::open(&mask, Norm::LInf, r));
        }
        if any(&mask) && gap(&ip::dilate(&mask, Norm::LInf, r)) {
            prop_assert_eq!(close(&mask, u32::from(r)), ip::close(&mask, Norm::LInf, r));
        }
    }
}

#[test]
fn huge_radii_and_empty_images_are_fine() {
    let mut mask = GrayImage::new(100, 50);
    mask.put_pixel(40, 20, Luma([255]));
    assert!(open(&mask, 4096).pixels().all(|p| p[0] == 0));
    // Closing a single pixel by a huge square: the dilation covers the image,
    // the erosion (off the image counts as part) keeps it all.
    assert!(close(&mask, 4096).pixels().all(|p| p[0] == 255));
    assert_eq!(open(&GrayImage::new(0, 0), 3).dimensions(), (0, 0));
    // Empty stays empty, full stays full (where imageproc is degenerate: see
    // above).
    let empty = GrayImage::new(70, 3);
    assert_eq!(close(&empty, 2), empty);
    assert_eq!(open(&empty, 2), empty);
    let full = GrayImage::from_pixel(70, 3, Luma([255]));
    assert_eq!(open(&full, 5), full);
    assert_eq!(close(&full, 5), full);
}
