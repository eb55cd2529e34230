//! What a scene is made of: the photo, and optionally a registered depth
//! image and a reference photo of the empty table.

use image::{GrayImage, ImageBuffer, Luma, RgbImage};

use crate::error::VisionError;

/// A single-channel depth image in metres, registered to the photo pixel for
/// pixel. `0`, negative and non-finite values mean "no depth here".
pub type DepthImage = ImageBuffer<Luma<f32>, Vec<f32>>;

/// A gray or a colour photo.
#[derive(Debug, Clone, Copy)]
pub enum Photo<'a> {
    /// 8-bit gray.
    Gray(&'a GrayImage),
    /// 8-bit RGB.
    Rgb(&'a RgbImage),
}

impl Photo<'_> {
    /// Width and height, px.
    pub fn dimensions(&self) -> (u32, u32) {
        match self {
            Photo::Gray(g) => g.dimensions(),
            Photo::Rgb(c) => c.dimensions(),
        }
    }
}

/// The input of [`find_part`](crate::find_part): a photo, and what else the
/// cell can give — a registered depth image, a reference photo of the empty
/// table.
///
/// ```
/// use image::{GrayImage, RgbImage};
/// use vgr_vision::{DepthImage, Scene};
/// let (photo, depth) = (RgbImage::new(64, 48), DepthImage::new(64, 48));
/// let scene = Scene::rgb(&photo).with_depth(&depth);
/// assert!(scene.validate().is_ok());
/// let wrong = DepthImage::new(32, 48);
/// assert!(Scene::rgb(&photo).with_depth(&wrong).validate().is_err());
/// ```
#[derive(Debug, Clone, Copy)]
pub struct Scene<'a> {
    /// The photo.
    pub photo: Photo<'a>,
    /// Depth in metres, registered to the photo.
    pub depth: Option<&'a DepthImage>,
    /// A photo of the empty table from the same viewpoint, the same kind
    /// (gray or colour) as `photo`.
    pub reference: Option<Photo<'a>>,
}

impl<'a> Scene<'a> {
    /// A gray photo alone.
    pub fn gray(photo: &'a GrayImage) -> Self {
        Self {
            photo: Photo::Gray(photo),
            depth: None,
            reference: None,
        }
    }

    /// A colour photo alone.
    pub fn rgb(photo: &'a RgbImage) -> Self {
        Self {
            photo: Photo::Rgb(photo),
            depth: None,
            reference: None,
        }
    }

    /// Adds a registered depth image.
    pub fn with_depth(mut self, depth: &'a DepthImage) -> Self {
        self.depth = Some(depth);
        self
    }

    /// Adds a reference photo of the empty table (same kind as the photo).
    pub fn with_reference(mut self, reference: Photo<'a>) -> Self {
        self.reference = Some(reference);
        self
    }

    /// Width and height of the photo, px.
    pub fn dimensions(&self) -> (u32, u32) {
        self.photo.dimensions()
    }

    /// Checks that the photo has pixels and that depth and reference match
    /// it in size (and the reference in kind).
    ///
    /// # Errors
    /// [`VisionError::EmptyImage`], [`VisionError::SizeMismatch`],
    /// [`VisionError::InvalidParameter`] (a reference of the other kind).
    pub fn validate(&self) -> Result<(), VisionError> {
        let (width, height) = self.dimensions();
        if width == 0 || height == 0 {
            return Err(VisionError::EmptyImage { width, height });
        }
        if let Some(depth) = self.depth
            && depth.dimensions() != (width, height)
        {
            return Err(VisionError::SizeMismatch {
                what: "depth image",
                expected: (width, height),
                found: depth.dimensions(),
            });
        }
        if let Some(reference) = self.reference {
            if reference.dimensions() != (width, height) {
                return Err(VisionError::SizeMismatch {
                    what: "reference photo",
                    expected: (width, height),
                    found: reference.dimensions(),
                });
            }
            if matches!(
                (self.photo, reference),
                (Photo::Gray(_), Photo::Rgb(_)) | (Photo::Rgb(_), Photo::Gray(_))
            ) {
                return Err(VisionError::InvalidParameter {
                    name: "reference",
                    reason: "the reference photo must be gray when the photo is, colour when it is"
                        .into(),
                });
            }
        }
        Ok(())
    }
}

/// The pixels of a `w × h` image's border (corners twice), for the models
/// that read the table off the frame edge. `w` and `h` are at least 1.
pub(crate) fn border_pixels(w: u32, h: u32) -> impl Iterator<Item = (u32, u32)> {
    (0..w)
        .flat_map(move |x| [(x, 0), (x, h - 1)])
        .chain((0..h).flat_map(move |y| [(0, y), (w - 1, y)]))
}

/// True for a usable depth value.
pub(crate) fn valid_depth(d: f32) -> bool {
    d.is_finite() && d > 0.0
}
