//! The part finder for real scenes: a background model turns the photo (and
//! depth, and a reference photo, when the cell has them) into a foreground
//! mask; a clean-up opens and closes it; the part is the best-ranked blob
//! that qualifies, and every other blob is reported with why it was skipped.
//!
//! The thesis' [`find_target`](crate::find_target) assumes a dark table, a
//! bright part and a known level; this finder is for photos where that does
//! not hold — a white board over a carpet, uneven light, printed packaging,
//! pale parts that only depth shows. Its output feeds
//! [`fill_holes`](crate::fill_holes) → [`boundary_image`](crate::boundary_image)
//! → `vgr_grasp::plan_grasp` like a [`Target`](crate::Target)'s mask does.

mod choose;
mod colour;
mod depth;
mod gray;
mod input;
mod integral;
mod luma;
mod morphology;

use image::GrayImage;

pub use choose::{PartChoice, Ranking, SkipReason};
pub use colour::{ColourModel, TableColour};
pub use depth::{DepthModel, DepthSurface};
pub use gray::AdaptiveMethod;
pub use input::{DepthImage, Photo, Scene};
pub use luma::{LumaWeights, to_gray};
pub use morphology::{close, open};

use crate::blob::Blob;
use crate::error::VisionError;
use crate::label::{brushfire, burn_one};
use crate::target::ThresholdLevel;
use crate::threshold::{Polarity, histogram, otsu_from_histogram};
use morphology::{BitMask, close_bits, open_bits};

/// Largest accepted window radius and morphology radius, px: beyond it a
/// window covers any real frame and only costs time.
pub const MAX_SCENE_RADIUS: u32 = 4096;

/// How the table is told from what lies on it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Background {
    /// The best model for what the scene holds: `Reference` when it has a
    /// reference photo, else `ColourDepth` for colour with depth, `Colour`
    /// for colour, `Depth` for gray with depth, and `Global` (Otsu, polarity
    /// from the border) for a gray photo alone; each with its defaults.
    #[default]
    Auto,
    /// One gray level for the whole photo (§3.1, Eq. 6). With `polarity`
    /// `None`, the polarity under which most of the image border is
    /// background; if no blob qualifies that way, the other one (dark parts
    /// on a light box that stands on a dark table).
    Global {
        /// Fixed or Otsu.
        level: ThresholdLevel,
        /// Part brighter or darker than the table; `None`: from the border.
        polarity: Option<Polarity>,
    },
    /// A level per pixel from the window around it, for uneven light.
    Adaptive {
        /// Mean or Sauvola.
        method: AdaptiveMethod,
        /// Half-side of the window, px (OpenCV's block size is `2r + 1`).
        radius: u32,
        /// How far past the local level a part pixel must be, gray levels.
        offset: f64,
        /// As for `Global`.
        polarity: Option<Polarity>,
    },
    /// Differs from the reference photo of the empty table by more than
    /// `min_difference` gray levels (colour photos: in any channel).
    Reference {
        /// Gray levels.
        min_difference: u8,
    },
    /// Not the table's colour (colour photos only).
    Colour(ColourModel),
    /// Stands above the table's surface (needs depth).
    Depth(DepthModel),
    /// Either stands above the table or is not its colour: depth finds pale
    /// parts on a white table, colour finds parts too thin for depth and
    /// covers pixels without depth (dark or shiny surfaces).
    ColourDepth {
        /// The colour model.
        colour: ColourModel,
        /// The depth model.
        depth: DepthModel,
    },
}

/// Everything [`find_part`] needs; every field has a documented default.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct SceneConfig {
    /// The background model (default [`Background::Auto`]).
    pub background: Background,
    /// Colour-to-gray weights for gray models on colour photos (default
    /// BT.601, as OpenCV).
    pub luma: LumaWeights,
    /// Morphological clean-up of the foreground.
    pub clean_up: CleanUp,
    /// Choosing the part.
    pub choice: PartChoice,
}

/// The clean-up between the background model and the choice: an opening
/// (drops specks, thin strands and texture), then a closing (joins a part's
/// pieces, such as the print of light packaging), both with square
/// structuring elements.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct CleanUp {
    /// Opening half-side, px (default 1: a 3 × 3 square).
    pub open_radius: u32,
    /// Closing half-side, px (default 5: an 11 × 11 square, which joins the
    /// print fragments of light packaging).
    pub close_radius: u32,
}

impl Default for CleanUp {
    fn default() -> Self {
        Self {
            open_radius: 1,
            close_radius: 5,
        }
    }
}

/// A blob of the cleaned foreground and whether it was skipped.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Candidate {
    /// Its features.
    pub blob: Blob,
    /// Why it was not a qualifying part; `None` when it qualified.
    pub skipped: Option<SkipReason>,
}

/// The background model that produced a result, resolved from
/// [`Background::Auto`] and automatic polarities.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum ModelUsed {
    /// A global level.
    Global {
        /// The level.
        level: u8,
        /// The polarity.
        polarity: Polarity,
    },
    /// An adaptive level.
    Adaptive {
        /// The polarity.
        polarity: Polarity,
    },
    /// The reference photo.
    Reference,
    /// Colour, with the table colour found.
    Colour {
        /// RGB.
        table: [f64; 3],
    },
    /// Depth, with the surface used.
    Depth {
        /// Plane or local.
        surface: DepthSurface,
    },
    /// Colour and depth.
    ColourDepth {
        /// RGB.
        table: [f64; 3],
        /// Plane or local.
        surface: DepthSurface,
    },
}

/// The part found in a scene.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenePart {
    /// Its blob features.
    pub blob: Blob,
    /// Its mask (255 on its pixels, 0 elsewhere), the size of the photo.
    pub mask: GrayImage,
    /// The background model used.
    pub model: ModelUsed,
    /// Every blob of the cleaned foreground: the qualifying ones first, in
    /// rank order (the part is the first), then the skipped ones.
    pub candidates: Vec<Candidate>,
    /// The cleaned foreground (255 part-like, 0 table).
    pub foreground: GrayImage,
}

impl ScenePart {
    /// The qualifying candidates after the part, best first: where to look
    /// when the first part cannot be grasped.
    pub fn runners_up(&self) -> impl Iterator<Item = &Blob> {
        self.candidates
            .iter()
            .skip(1)
            .filter(|c| c.skipped.is_none())
            .map(|c| &c.blob)
    }
}

impl SceneConfig {
    /// One part on a plain background, wherever it lies in the view — a
    /// back-lit photo, a silhouette, a part on a dark or a light table: one
    /// Otsu level with the given polarity (`None`: the one under which most
    /// of the image border is background, else the other), no clean-up (the
    /// mask stays the thresholded blob, pixel for pixel), and the largest
    /// blob off the border of any size. This is the chooser the `grasp` and
    /// `vision` examples use.
    ///
    /// ```
    /// use image::{GrayImage, Luma};
    /// use vgr_vision::{Scene, SceneConfig, find_part};
    /// // A dark 30 × 20 part and a dark 5 × 5 speck on a light box.
    /// let photo = GrayImage::from_fn(120, 80, |x, y| {
    ///     let part = (20..50).contains(&x) && (30..50).contains(&y);
    ///     let speck = (90..95).contains(&x) && (10..15).contains(&y);
    ///     Luma([if part || speck { 40 } else { 200 }])
    /// });
    /// let part = find_part(&Scene::gray(&photo), &SceneConfig::plain_background(None))?;
    /// assert_eq!(part.blob.area, 600);
    /// # Ok::<(), vgr_vision::VisionError>(())
    /// ```
    pub fn plain_background(polarity: Option<Polarity>) -> Self {
        Self {
            background: Background::Global {
                level: ThresholdLevel::Otsu,
                polarity,
            },
            luma: LumaWeights::default(),
            clean_up: CleanUp {
                open_radius: 0,
                close_radius: 0,
            },
            choice: PartChoice {
                min_area_fraction: 0.0,
                max_area_fraction: 1.0,
                allow_border: false,
                region: None,
                rank: Ranking::Largest,
            },
        }
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), VisionError> {
        let invalid = |name: &'static str, reason: String| {
            Err(VisionError::InvalidParameter { name, reason })
        };
        let radius_ok = |r: u32| r <= MAX_SCENE_RADIUS;
        if !radius_ok(self.clean_up.open_radius) || !radius_ok(self.clean_up.close_radius) {
            return invalid(
                "clean_up",
                format!(
                    "radii must be at most {MAX_SCENE_RADIUS}: {:?}",
                    self.clean_up
                ),
            );
        }
        let c = &self.choice;
        let fraction_ok = |f: f64| (0.0..=1.0).contains(&f);
        if !fraction_ok(c.min_area_fraction)
            || !fraction_ok(c.max_area_fraction)
            || c.min_area_fraction > c.max_area_fraction
        {
            return invalid(
                "choice",
                format!(
                    "area fractions must satisfy 0 ≤ min ≤ max ≤ 1: {} and {}",
                    c.min_area_fraction, c.max_area_fraction
                ),
            );
        }
        if let Some(r) = c.region {
            r.validate("choice.region")?;
        }
        match self.background {
            Background::Auto | Background::Global { .. } | Background::Reference { .. } => Ok(()),
            Background::Adaptive {
                method,
                radius,
                offset,
                ..
            } => {
                if !radius_ok(radius) || radius == 0 {
                    return invalid(
                        "radius",
                        format!("must be in 1..={MAX_SCENE_RADIUS}, got {radius}"),
                    );
                }
                if !offset.is_finite() {
                    return invalid("offset", format!("must be finite, got {offset}"));
                }
                if let AdaptiveMethod::Sauvola { k } = method
                    && !(k.is_finite() && (0.0..=1.0).contains(&k))
                {
                    return invalid("k", format!("must be in [0, 1], got {k}"));
                }
                Ok(())
            }
            Background::Colour(colour) => validate_colour(&colour),
            Background::Depth(depth) => validate_depth(&depth),
            Background::ColourDepth { colour, depth } => {
                validate_colour(&colour)?;
                validate_depth(&depth)
            }
        }
    }
}

fn validate_colour(m: &ColourModel) -> Result<(), VisionError> {
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if !positive(m.max_chroma_distance)
        || !positive(m.min_brightness_ratio)
        || !positive(m.max_brightness_ratio)
        || m.min_brightness_ratio > m.max_brightness_ratio
    {
        return Err(VisionError::InvalidParameter {
            name: "colour",
            reason: format!(
                "distances and ratios must be finite and positive, min ratio ≤ max ratio: {m:?}"
            ),
        });
    }
    if let TableColour::Region(r) = m.table {
        r.validate("colour.table")?;
    }
    Ok(())
}

fn validate_depth(m: &DepthModel) -> Result<(), VisionError> {
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if !positive(m.min_height) || !positive(m.plane_tolerance) {
        return Err(VisionError::InvalidParameter {
            name: "depth",
            reason: format!("min_height and plane_tolerance must be finite and positive: {m:?}"),
        });
    }
    if m.local_radius == 0 || m.local_radius > MAX_SCENE_RADIUS || m.refinements > 16 {
        return Err(VisionError::InvalidParameter {
            name: "depth",
            reason: format!(
                "local_radius must be in 1..={MAX_SCENE_RADIUS} and refinements at most 16: {m:?}"
            ),
        });
    }
    Ok(())
}

/// Finds the part in a real scene: background model → open → close → label
/// → choose (see [`PartChoice`] for the rule).
///
/// # Errors
/// [`VisionError::EmptyImage`], [`VisionError::SizeMismatch`] (depth or
/// reference not the photo's size), [`VisionError::InvalidParameter`] (bad
/// config, or a model that needs an input the scene lacks),
/// [`VisionError::NoDepth`] (a depth model on a depth image without one valid
/// pixel), [`VisionError::NoScenePart`] (nothing qualified; it counts why).
///
/// ```
/// use image::{Rgb, RgbImage};
/// use vgr_vision::{Scene, SceneConfig, find_part};
/// // A white board with a red 40 × 20 block on it, and carpet down the left edge.
/// let photo = RgbImage::from_fn(320, 240, |x, y| {
///     if x < 30 {
///         Rgb([90, 70, 50])
///     } else if (140..180).contains(&x) && (110..130).contains(&y) {
///         Rgb([200, 40, 40])
///     } else {
///         Rgb([235, 235, 230])
///     }
/// });
/// let part = find_part(&Scene::rgb(&photo), &SceneConfig::default())?;
/// assert_eq!(part.blob.area, 40 * 20);
/// assert_eq!(part.blob.centroid, (159.5, 119.5));
/// # Ok::<(), vgr_vision::VisionError>(())
/// ```
pub fn find_part(scene: &Scene<'_>, config: &SceneConfig) -> Result<ScenePart, VisionError> {
    config.validate()?;
    scene.validate()?;
    let (w, h) = scene.dimensions();
    let backgrounds = models_to_try(scene, config);
    // The error reports the first model tried (an automatic polarity's
    // border polarity): the fallback's one huge table blob says nothing.
    let mut first_counts: Option<(usize, [usize; 4])> = None;
    // Lazily: a fallback model is computed only when the one before it
    // found nothing.
    for background in backgrounds {
        for (states, model) in foreground_masks(scene, config, background)? {
            let mut bits = BitMask::from_states(&states, w, h);
            open_bits(&mut bits, config.clean_up.open_radius);
            close_bits(&mut bits, config.clean_up.close_radius);
            let cleaned = bits.to_states();
            let mut fire = cleaned.clone();
            let blobs = brushfire(&mut fire, w, h, None);
            let focus = config.choice.focus(w, h);
            let mut candidates: Vec<Candidate> = blobs
                .into_iter()
                .map(|blob| Candidate {
                    skipped: config.choice.skip_reason(&blob, w, h),
                    blob,
                })
                .collect();
            let mut counts = [0usize; 4];
            for c in &candidates {
                if let Some(reason) = c.skipped {
                    counts[reason as usize] += 1;
                }
            }
            first_counts.get_or_insert((candidates.len(), counts));
            // Qualifying first, then by the ranking; the sort is stable, so
            // ties keep raster order.
            let rank = |c: &Candidate| match config.choice.rank {
                Ranking::NearestFocus => choose::distance_to_box(&c.blob, focus),
                Ranking::Largest => 0.0,
            };
            candidates.sort_by(|a, b| {
                a.skipped
                    .is_some()
                    .cmp(&b.skipped.is_some())
                    .then(rank(a).total_cmp(&rank(b)))
                    .then(b.blob.area.cmp(&a.blob.area))
            });
            if let Some(first) = candidates.first().filter(|c| c.skipped.is_none()) {
                let blob = first.blob.clone();
                let mut unburnt = cleaned.clone();
                let mask = burn_one(&mut unburnt, w, h, blob.seed);
                let foreground = cleaned.iter().map(|&s| s * 255).collect();
                return Ok(ScenePart {
                    blob,
                    mask: gray_image(w, h, mask),
                    model,
                    candidates,
                    foreground: gray_image(w, h, foreground),
                });
            }
        }
    }
    let (blobs_seen, counts) = first_counts.unwrap_or_default();
    Err(VisionError::NoScenePart {
        blobs: blobs_seen,
        too_small: counts[SkipReason::TooSmall as usize],
        too_large: counts[SkipReason::TooLarge as usize],
        on_border: counts[SkipReason::TouchesBorder as usize],
        outside_region: counts[SkipReason::OutsideRegion as usize],
    })
}

/// The raw foreground (255 part-like, 0 table) the configured background
/// model gives, before clean-up; for inspecting a model.
///
/// # Errors
/// As [`find_part`], less `NoPart`.
pub fn scene_foreground(scene: &Scene<'_>, config: &SceneConfig) -> Result<GrayImage, VisionError> {
    config.validate()?;
    scene.validate()?;
    let (w, h) = scene.dimensions();
    // models_to_try always names at least one model.
    let first = models_to_try(scene, config)
        .into_iter()
        .next()
        .unwrap_or(Background::Auto);
    let mut masks = foreground_masks(scene, config, first)?;
    let states = masks.swap_remove(0).0;
    Ok(gray_image(
        w,
        h,
        states.into_iter().map(|s| s * 255).collect(),
    ))
}

/// A `w × h` gray image of `raw` (which has `w·h` bytes by construction).
fn gray_image(w: u32, h: u32, raw: Vec<u8>) -> GrayImage {
    GrayImage::from_raw(w, h, raw).unwrap_or_else(|| GrayImage::new(w, h))
}

/// The background models to try, in order: the configured one, or what
/// [`Background::Auto`] stands for with this scene. A colour photo alone
/// falls back to a global gray level (a back-lit photo, where the view is
/// mostly dark surround and the "table" is the light box, is better seen
/// in gray).
fn models_to_try(scene: &Scene<'_>, config: &SceneConfig) -> Vec<Background> {
    let global = Background::Global {
        level: ThresholdLevel::Otsu,
        polarity: None,
    };
    match config.background {
        Background::Auto => match (scene.photo, scene.depth, scene.reference) {
            (_, _, Some(_)) => vec![Background::Reference { min_difference: 25 }],
            (Photo::Rgb(_), Some(_), None) => vec![Background::ColourDepth {
                colour: ColourModel::default(),
                depth: DepthModel::default(),
            }],
            (Photo::Rgb(_), None, None) => vec![Background::Colour(ColourModel::default()), global],
            (Photo::Gray(_), Some(_), None) => vec![Background::Depth(DepthModel::default())],
            (Photo::Gray(_), None, None) => vec![global],
        },
        other => vec![other],
    }
}

/// The foreground states (1 part-like, 0 table) one background model gives,
/// each with the resolved model (two for an automatic polarity: the
/// border's, then the other).
fn foreground_masks(
    scene: &Scene<'_>,
    config: &SceneConfig,
    background: Background,
) -> Result<Vec<(Vec<u8>, ModelUsed)>, VisionError> {
    let gray = || match scene.photo {
        Photo::Gray(g) => g.clone(),
        Photo::Rgb(c) => to_gray(c, config.luma),
    };
    let missing = |model: &'static str, input: &'static str| VisionError::InvalidParameter {
        name: "background",
        reason: format!("the {model} model needs {input}, which the scene does not have"),
    };
    let polarities = |gray: &GrayImage, level: u8, given: Option<Polarity>| match given {
        Some(p) => vec![p],
        None => {
            let first = gray::border_polarity(gray, level);
            vec![first, first.opposite()]
        }
    };
    match background {
        Background::Auto => unreachable_auto(),
        Background::Global { level, polarity } => {
            let gray = gray();
            let level = match level {
                ThresholdLevel::Fixed(t) => t,
                ThresholdLevel::Otsu => otsu_from_histogram(&histogram(&gray)),
            };
            polarities(&gray, level, polarity)
                .into_iter()
                .map(|p| {
                    Ok((
                        crate::target::part_states(&gray, p, level),
                        ModelUsed::Global { level, polarity: p },
                    ))
                })
                .collect()
        }
        Background::Adaptive {
            method,
            radius,
            offset,
            polarity,
        } => {
            let gray = gray();
            let otsu = otsu_from_histogram(&histogram(&gray));
            polarities(&gray, otsu, polarity)
                .into_iter()
                .map(|p| {
                    let states = gray::adaptive(&gray, p, method, radius, offset);
                    Ok((states, ModelUsed::Adaptive { polarity: p }))
                })
                .collect()
        }
        Background::Reference { min_difference } => {
            let states = match (scene.photo, scene.reference) {
                (Photo::Gray(p), Some(Photo::Gray(r))) => {
                    gray::difference(p.as_raw(), r.as_raw(), min_difference)
                }
                (Photo::Rgb(p), Some(Photo::Rgb(r))) => {
                    gray::difference(p.as_raw(), r.as_raw(), min_difference)
                        .chunks_exact(3)
                        .map(|c| c[0] | c[1] | c[2])
                        .collect()
                }
                _ => return Err(missing("reference", "a reference photo")),
            };
            Ok(vec![(states, ModelUsed::Reference)])
        }
        Background::Colour(model) => {
            let Photo::Rgb(photo) = scene.photo else {
                return Err(missing("colour", "a colour photo"));
            };
            let table = colour::table_colour(photo, model.table);
            let states = colour::foreground(photo, table, &model);
            Ok(vec![(states, ModelUsed::Colour { table })])
        }
        Background::Depth(model) => {
            let depth = scene
                .depth
                .ok_or_else(|| missing("depth", "a depth image"))?;
            let (states, surface) = depth_states(depth, &model)?;
            let states = states.into_iter().map(|s| u8::from(s == 1)).collect();
            Ok(vec![(states, ModelUsed::Depth { surface })])
        }
        Background::ColourDepth { colour, depth } => {
            let Photo::Rgb(photo) = scene.photo else {
                return Err(missing("colour-and-depth", "a colour photo"));
            };
            let depth_image = scene
                .depth
                .ok_or_else(|| missing("colour-and-depth", "a depth image"))?;
            let table = colour::table_colour(photo, colour.table);
            let by_colour = colour::foreground(photo, table, &colour);
            let (by_depth, surface) = depth_states(depth_image, &depth)?;
            let states = by_colour
                .iter()
                .zip(&by_depth)
                .map(|(&c, &d)| u8::from(c == 1 || d == 1))
                .collect();
            Ok(vec![(states, ModelUsed::ColourDepth { table, surface })])
        }
    }
}

/// `Background::Auto` is resolved by `models_to_try` before it reaches
/// `foreground_masks`; the arm exists for the type's sake.
fn unreachable_auto() -> Result<Vec<(Vec<u8>, ModelUsed)>, VisionError> {
    Err(VisionError::InvalidParameter {
        name: "background",
        reason: "Auto was not resolved".into(),
    })
}

fn depth_states(
    depth: &DepthImage,
    model: &DepthModel,
) -> Result<(Vec<u8>, DepthSurface), VisionError> {
    if !depth.as_raw().iter().any(|&d| input::valid_depth(d)) {
        return Err(VisionError::NoDepth);
    }
    Ok(depth::foreground(depth, model))
}
