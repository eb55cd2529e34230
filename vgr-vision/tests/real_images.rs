//! The real images vendored in the workspace's `tests/data` (see `SOURCES.md` there).

mod common;

use common::invert;
use image::GrayImage;
use imageproc::region_labelling::{Connectivity, connected_components};
use vgr_vision::{
    BlobFilter, Polarity, TargetConfig, VisionError, fill_holes, find_target, label_blobs,
    otsu_level,
};

fn load(path: &str) -> GrayImage {
    let full = format!("{}/../tests/data/{path}", env!("CARGO_MANIFEST_DIR"));
    image::open(&full)
        .unwrap_or_else(|e| panic!("{full}: {e}"))
        .to_luma8()
}

/// Area of the largest 8-connected component of `mask`, by imageproc.
fn largest_component_area(mask: &GrayImage) -> u64 {
    let labels = connected_components(mask, Connectivity::Eight, image::Luma([0u8]));
    let mut counts = std::collections::BTreeMap::new();
    for p in labels.pixels().filter(|p| p[0] != 0) {
        *counts.entry(p[0]).or_insert(0u64) += 1;
    }
    counts.values().copied().max().unwrap_or(0)
}

fn any_size(polarity: Polarity) -> TargetConfig {
    TargetConfig {
        polarity,
        filter: BlobFilter {
            max_area: u64::MAX,
            ..BlobFilter::default()
        },
        ..TargetConfig::default()
    }
}

#[test]
fn silhouettes_give_one_target_in_either_polarity() {
    for i in 1..=20 {
        let name = format!("silhouettes/opencv-shape-{i}.png");
        let img = load(&name);
        let target = find_target(&img, &any_size(Polarity::BrightOnDark))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let mask = Polarity::BrightOnDark.binarize(&img, target.level);
        assert_eq!(target.blob.area, largest_component_area(&mask), "{name}");
        assert!(
            target.blob.compactness() > 1.2,
            "{name}: silhouettes are not discs"
        );

        // Dark-on-bright handling of the negative finds the same blob.
        let negative = invert(&img);
        let dark = find_target(&negative, &any_size(Polarity::DarkOnBright)).unwrap();
        assert_eq!(dark.blob, target.blob, "{name}");

        // The wrong polarity picks the background, which always touches the border.
        let wrong = TargetConfig {
            reject_border: true,
            ..any_size(Polarity::BrightOnDark)
        };
        assert!(
            matches!(
                find_target(&negative, &wrong),
                Err(VisionError::TouchesBorder { .. })
            ),
            "{name}"
        );
        let strict = TargetConfig {
            reject_border: true,
            ..any_size(Polarity::BrightOnDark)
        };
        match find_target(&img, &strict) {
            Ok(t) => assert!(!t.blob.touches_border),
            Err(VisionError::TouchesBorder { bbox }) => {
                assert!(
                    bbox.left == 0
                        || bbox.top == 0
                        || bbox.right + 1 == img.width()
                        || bbox.bottom + 1 == img.height()
                )
            }
            Err(e) => panic!("{name}: {e}"),
        }
    }
}

#[test]
fn the_clipped_silhouette_is_reported() {
    let img = load("silhouettes/opencv-shape-19.png");
    let strict = TargetConfig {
        reject_border: true,
        ..any_size(Polarity::BrightOnDark)
    };
    assert!(matches!(
        find_target(&img, &strict),
        Err(VisionError::TouchesBorder { .. })
    ));
    assert!(
        find_target(&img, &any_size(Polarity::BrightOnDark))
            .unwrap()
            .blob
            .touches_border
    );
}

#[test]
fn horse_is_dark_on_bright() {
    let img = load("silhouettes/horse.png");
    let target = find_target(&img, &any_size(Polarity::DarkOnBright)).unwrap();
    let mask = Polarity::DarkOnBright.binarize(&img, otsu_level(&img));
    assert_eq!(target.blob.area, largest_component_area(&mask));
    assert!(!target.blob.touches_border);
    // The horse is wider than tall.
    assert!(target.blob.bbox.width() > target.blob.bbox.height());
}

/// Blobs of at least `min_area` pixels that do not touch the border.
fn count_parts(mask: &GrayImage, min_area: u64) -> usize {
    label_blobs(mask)
        .blobs
        .iter()
        .filter(|b| b.area >= min_area && !b.touches_border)
        .count()
}

#[test]
fn multi_object_images_have_the_parts_counted_by_eye() {
    // Nine hand tools (brush, hammer, pliers, hex nut, screw, bolt, pincers,
    // spatula, wrench), counted by eye.
    let tools = load("silhouettes/tools-small.png");
    let mask = Polarity::DarkOnBright.binarize(&tools, otsu_level(&tools));
    assert_eq!(count_parts(&mask, 100), 9);

    // Six propellers on a light box, counted by eye; the dark surround of the
    // box touches the border and is not counted.
    let pca = load("photos/pca_test1.png");
    let mask = Polarity::DarkOnBright.binarize(&pca, otsu_level(&pca));
    assert_eq!(count_parts(&mask, 1000), 6);

    // 24 coins in four rows of six, counted by eye. The photo has a lighting
    // gradient: Otsu's global level (107) lets the bright top-left background
    // swallow a coin, so this uses a fixed level; holes from the coins' relief
    // are filled first.
    let coins = load("photos/coins.png");
    let mask = fill_holes(&Polarity::BrightOnDark.binarize(&coins, 125));
    assert_eq!(count_parts(&mask, 500), 24);
}

/// The real-scene finder on the vendored photos with its defaults: each time
/// one of the parts counted above (its centroid on a part of the reference
/// mask), off the border, where `find_target`'s defaults find nothing or
/// the lit background.
#[test]
fn find_part_defaults_find_one_of_the_counted_parts_in_each_photo() {
    use vgr_vision::{Scene, SceneConfig, find_part, label_blobs};
    let rgb = |path: &str| {
        let full = format!("{}/../tests/data/{path}", env!("CARGO_MANIFEST_DIR"));
        image::open(&full)
            .unwrap_or_else(|e| panic!("{full}: {e}"))
            .to_rgb8()
    };
    let on_a_counted_part = |reference: &GrayImage, min_area: u64, (x, y): (f64, f64)| {
        let labelling = label_blobs(reference);
        let label = labelling
            .labels
            .get_pixel(x.round() as u32, y.round() as u32)[0];
        labelling
            .blob(label)
            .is_some_and(|b| b.area >= min_area && !b.touches_border)
    };

    let pca = rgb("photos/pca_test1.png");
    let part = find_part(&Scene::rgb(&pca), &SceneConfig::default()).expect("pca_test1");
    let gray = load("photos/pca_test1.png");
    let reference = Polarity::DarkOnBright.binarize(&gray, otsu_level(&gray));
    assert!(!part.blob.touches_border);
    assert!(
        on_a_counted_part(&reference, 1000, part.blob.centroid),
        "{:?}",
        part.blob.centroid
    );

    let coins = load("photos/coins.png");
    let part = find_part(&Scene::gray(&coins), &SceneConfig::default()).expect("coins");
    let reference = fill_holes(&Polarity::BrightOnDark.binarize(&coins, 125));
    assert!(!part.blob.touches_border);
    assert!(
        on_a_counted_part(&reference, 500, part.blob.centroid),
        "{:?}",
        part.blob.centroid
    );

    // stuff.png: five parts on a wooden table, none counted above; the part
    // is one of them (1 000–20 000 px), not the table.
    let stuff = rgb("photos/stuff.png");
    let part = find_part(&Scene::rgb(&stuff), &SceneConfig::default()).expect("stuff");
    assert!(!part.blob.touches_border);
    assert!(
        (1_000..20_000).contains(&part.blob.area),
        "{}",
        part.blob.area
    );
}
