//! What else is on the table: the pixels around the part being planned for
//! that no finger may touch (the neighbours in a tray), for
//! [`plan_grasp_among`](crate::plan_grasp_among).

use image::GrayImage;

/// Most clearance around the obstacles, px.
pub const MAX_CLEARANCE_PX: u32 = 64;

/// An obstacle mask in the plan's image coordinates: a pixel is occupied
/// where the mask is non-zero, grown by a clearance.
///
/// The fingers come down from above and then close, so a neighbour under
/// either finger's path (from the open jaw in to the contact) is hit. The
/// mask is the top view of the neighbours, which are no taller than the
/// finger's reach below the part's top; the clearance covers what the
/// image does not show (the fingers' own width uncertainty, a neighbour's
/// sides seen in perspective, the arm's placement error).
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacles {
    occupied: Vec<bool>,
    width: u32,
    height: u32,
    clearance_px: u32,
    body: Option<[f64; 2]>,
}

impl Obstacles {
    /// The obstacles of `mask` (non-zero = occupied), grown by
    /// `clearance_px` (a square of that half-width around every occupied
    /// pixel; at most [`MAX_CLEARANCE_PX`], larger values are clamped).
    ///
    /// ```
    /// use image::{GrayImage, Luma};
    /// use vgr_grasp::Obstacles;
    /// let mut mask = GrayImage::new(20, 10);
    /// mask.put_pixel(10, 5, Luma([255]));
    /// let obstacles = Obstacles::from_mask(&mask, 2);
    /// assert!(obstacles.is_occupied(12, 3));
    /// assert!(!obstacles.is_occupied(13, 5));
    /// assert_eq!(obstacles.count(), 25);
    /// ```
    pub fn from_mask(mask: &GrayImage, clearance_px: u32) -> Self {
        let (width, height) = mask.dimensions();
        let r = clearance_px.min(MAX_CLEARANCE_PX) as usize;
        let (w, h) = (width as usize, height as usize);
        let raw = mask.as_raw();
        // Separable square dilation: rows, then columns, each a running
        // count of occupied pixels in the window.
        let mut rows = vec![false; w * h];
        for y in 0..h {
            let row = &raw[y * w..(y + 1) * w];
            let mut count = 0usize;
            for x in 0..w + r {
                if x < w && row[x] != 0 {
                    count += 1;
                }
                if x > 2 * r && row[x - 2 * r - 1] != 0 {
                    count -= 1;
                }
                if x >= r && x - r < w {
                    rows[y * w + x - r] = count > 0;
                }
            }
        }
        let mut occupied = vec![false; w * h];
        for x in 0..w {
            let mut count = 0usize;
            for y in 0..h + r {
                if y < h && rows[y * w + x] {
                    count += 1;
                }
                if y > 2 * r && rows[(y - 2 * r - 1) * w + x] {
                    count -= 1;
                }
                if y >= r && y - r < h {
                    occupied[(y - r) * w + x] = count > 0;
                }
            }
        }
        Self {
            occupied,
            width,
            height,
            clearance_px: r as u32,
            body: None,
        }
    }

    /// Also keeps the gripper's body clear of the obstacles: a rectangle
    /// centred on the grasp, `half_length` px along the grasp axis and
    /// `half_width` px across it, in which no obstacle pixel may lie. Use
    /// it when a neighbour may be taller than the body's underside above
    /// the fingertips. Non-finite or negative extents leave the body out.
    #[must_use]
    pub fn with_body(mut self, half_length: f64, half_width: f64) -> Self {
        self.body = (half_length.is_finite()
            && half_width.is_finite()
            && half_length >= 0.0
            && half_width >= 0.0)
            .then_some([half_length, half_width]);
        self
    }

    /// The body's half extents, px, when it is checked.
    pub fn body(&self) -> Option<[f64; 2]> {
        self.body
    }

    /// The mask's size, px.
    pub fn dimensions(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// The clearance the mask was grown by, px.
    pub fn clearance_px(&self) -> u32 {
        self.clearance_px
    }

    /// True when `(x, y)` is occupied; off the mask nothing is.
    #[inline]
    pub fn is_occupied(&self, x: i32, y: i32) -> bool {
        if x < 0 || y < 0 || x as u32 >= self.width || y as u32 >= self.height {
            return false;
        }
        self.occupied[y as usize * self.width as usize + x as usize]
    }

    /// Occupied pixels.
    pub fn count(&self) -> usize {
        self.occupied.iter().filter(|&&o| o).count()
    }
}
