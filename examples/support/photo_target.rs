//! Choosing the part in a photo or silhouette for the examples: Otsu level,
//! the polarity from the image border, and the largest blob away from the
//! border (in a photo the table or the lit background is one huge blob that
//! touches the edges).

use image::GrayImage;
use vgr_vision::{
    Blob, BlobFilter, Polarity, Target, TargetConfig, ThresholdLevel, find_target, label_blobs,
};

/// Without a polarity flag: the polarity that makes most of the image border
/// background; if no part shows that way away from the border (dark parts on
/// a light box that sits on a dark table), the other one; if neither shows
/// one, the border polarity's largest blob, which may be clipped.
pub fn auto_target(gray: &GrayImage, allow_border: bool) -> Result<Target, String> {
    let first = background_polarity(gray);
    let other = match first {
        Polarity::BrightOnDark => Polarity::DarkOnBright,
        Polarity::DarkOnBright => Polarity::BrightOnDark,
    };
    if allow_border {
        return pick_target(gray, first, true);
    }
    for p in [first, other] {
        if let Some(t) = inner_target(gray, p)? {
            eprintln!("note: {}", polarity_name(p));
            return Ok(t);
        }
    }
    eprintln!("note: {}", polarity_name(first));
    pick_target(gray, first, true)
}

fn polarity_name(p: Polarity) -> &'static str {
    match p {
        Polarity::BrightOnDark => "bright parts on a dark table (--bright-on-dark)",
        Polarity::DarkOnBright => "dark parts on a bright table (--dark-on-light)",
    }
}

/// The polarity under which most of the image border is background (Otsu
/// level): a photo's frame edge is mostly table.
fn background_polarity(gray: &GrayImage) -> Polarity {
    let level = ThresholdLevel::Otsu.level_for(gray);
    let (w, h) = gray.dimensions();
    let border = (0..w)
        .flat_map(|x| [(x, 0), (x, h.saturating_sub(1))])
        .chain((0..h).flat_map(|y| [(0, y), (w.saturating_sub(1), y)]));
    let (mut bright, mut total) = (0usize, 0usize);
    for (x, y) in border {
        total += 1;
        bright += usize::from(gray.get_pixel(x, y)[0] > level);
    }
    if 2 * bright > total {
        Polarity::DarkOnBright
    } else {
        Polarity::BrightOnDark
    }
}

/// The largest blob passing the default shape filter (any size: the thesis'
/// 20 000 px cap is for its camera) that does not touch the image border;
/// with `allow_border`, or when every blob touches it, the largest of all.
/// (`find_target` with `reject_border` would instead fail whenever the
/// largest blob is the table.)
pub fn pick_target(
    gray: &GrayImage,
    polarity: Polarity,
    allow_border: bool,
) -> Result<Target, String> {
    if !allow_border && let Some(t) = inner_target(gray, polarity)? {
        return Ok(t);
    }
    find_target(gray, &any_size(polarity)).map_err(|e| format!("no target: {e}"))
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

/// The largest blob passing the filter that does not touch the border.
fn inner_target(gray: &GrayImage, polarity: Polarity) -> Result<Option<Target>, String> {
    let config = any_size(polarity);
    config.validate().map_err(|e| e.to_string())?;
    let level = config.level.level_for(gray);
    let labelling = label_blobs(&polarity.binarize(gray, level));
    let inner: Vec<&Blob> = config
        .filter
        .apply(&labelling.blobs)
        .into_iter()
        .filter(|b| !b.touches_border)
        .collect();
    let largest = inner
        .iter()
        .copied()
        .reduce(|best, b| if b.area > best.area { b } else { best });
    Ok(largest.map(|blob| Target {
        blob: blob.clone(),
        level,
        polarity,
        candidates: inner.len(),
        blobs: labelling.blobs.len(),
    }))
}
