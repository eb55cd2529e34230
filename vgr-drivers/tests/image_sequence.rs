//! The image-sequence camera over real PNG files in a temporary folder.

#![allow(clippy::unwrap_used)]

use std::time::Duration;

use image::{GrayImage, Luma};
use vgr_drivers::image_sequence::{AtEnd, ImageSequence, SequenceError};
use vgr_hal::{Camera, Error as _, ErrorKind};

/// Writes frames whose every pixel is the frame's number × 10, named so that
/// name order is not creation order.
fn folder_of_frames(n: u8) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for i in (0..n).rev() {
        let image = GrayImage::from_pixel(8, 6, Luma([i * 10]));
        image
            .save(dir.path().join(format!("frame_{i:03}.png")))
            .unwrap();
    }
    // Not served: another format and a sub-folder.
    std::fs::write(dir.path().join("notes.txt"), "not a frame").unwrap();
    std::fs::create_dir(dir.path().join("sub.png")).unwrap();
    dir
}

#[test]
fn a_folder_is_served_in_name_order_with_growing_sequence_and_clock() {
    let dir = folder_of_frames(3);
    let mut camera = ImageSequence::from_folder(dir.path())
        .unwrap()
        .with_interval(Duration::from_millis(100));
    assert_eq!(camera.len(), 3);
    for k in 1..=3u64 {
        let frame = camera.capture().unwrap();
        assert_eq!(frame.sequence, k);
        assert_eq!(frame.timestamp, Some(Duration::from_millis(100 * k)));
        assert_eq!(frame.image.dimensions(), (8, 6));
        assert_eq!(frame.image.get_pixel(3, 3)[0], (k as u8 - 1) * 10);
    }
    let end = camera.capture().unwrap_err();
    assert!(matches!(end, SequenceError::Ended { served: 3 }), "{end}");
    assert_eq!(end.kind(), ErrorKind::Disconnected);
}

#[test]
fn a_looping_sequence_starts_again_and_keeps_counting() {
    let dir = folder_of_frames(2);
    let mut camera = ImageSequence::from_folder(dir.path())
        .unwrap()
        .at_end(AtEnd::Loop);
    let values: Vec<(u64, u8)> = (0..5)
        .map(|_| {
            let f = camera.capture().unwrap();
            (f.sequence, f.image.get_pixel(0, 0)[0])
        })
        .collect();
    assert_eq!(values, vec![(1, 0), (2, 10), (3, 0), (4, 10), (5, 0)]);
}

#[test]
fn empty_folders_missing_folders_and_broken_files_are_typed_errors() {
    let empty = tempfile::tempdir().unwrap();
    assert!(matches!(
        ImageSequence::from_folder(empty.path()),
        Err(SequenceError::Empty(_))
    ));
    assert!(matches!(
        ImageSequence::from_folder(empty.path().join("missing")),
        Err(SequenceError::Folder { .. })
    ));
    assert!(matches!(
        ImageSequence::from_files(Vec::new()),
        Err(SequenceError::Empty(_))
    ));
    let broken = empty.path().join("broken.png");
    std::fs::write(&broken, b"\x89PNG but not really").unwrap();
    let mut camera = ImageSequence::from_files(vec![broken]).unwrap();
    let err = camera.capture().unwrap_err();
    assert!(matches!(err, SequenceError::Image { .. }), "{err}");
    assert_eq!(err.kind(), ErrorKind::Other);
    // An empty in-memory sequence ends at once, looping or not.
    let mut none = ImageSequence::from_images(Vec::new()).at_end(AtEnd::Loop);
    assert!(matches!(
        none.capture(),
        Err(SequenceError::Ended { served: 0 })
    ));
}
