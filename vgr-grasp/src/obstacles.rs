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
/// mask is the top view of the neighbours that reach above the fingertips
/// (a lower one passes under them); the body, higher up, may have its own
/// mask of the neighbours that reach it ([`Obstacles::with_body_among`]).
/// The clearance covers what the image does not show (the fingers' own
/// width uncertainty, a neighbour's sides seen in perspective, the arm's
/// placement error).
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacles {
    fingers: Grid,
    clearance_px: u32,
    body: Option<Body>,
}

/// The body's extents and, when it differs from the fingers', its own grid.
#[derive(Debug, Clone, PartialEq)]
struct Body {
    extents: [f64; 2],
    grid: Option<Grid>,
}

/// An occupancy grid: a mask grown by the clearance.
#[derive(Debug, Clone, PartialEq)]
struct Grid {
    occupied: Vec<bool>,
    width: u32,
    height: u32,
}

impl Grid {
    /// `mask` (non-zero = occupied) grown by a square of half-width `r`.
    fn grown(mask: &GrayImage, r: usize) -> Self {
        let (width, height) = mask.dimensions();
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
        }
    }

    #[inline]
    fn is_occupied(&self, x: i32, y: i32) -> bool {
        if x < 0 || y < 0 || x as u32 >= self.width || y as u32 >= self.height {
            return false;
        }
        self.occupied[y as usize * self.width as usize + x as usize]
    }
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
        let r = clearance_px.min(MAX_CLEARANCE_PX);
        Self {
            fingers: Grid::grown(mask, r as usize),
            clearance_px: r,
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
        self.body = body_extents(half_length, half_width).map(|extents| Body {
            extents,
            grid: None,
        });
        self
    }

    /// [`Obstacles::with_body`], with the body checked against its own
    /// obstacles: `mask` (non-zero = occupied, grown by the same clearance).
    /// The body rides higher than the fingertips, so fewer neighbours reach
    /// it: pass the ones taller than its underside. Off `mask` nothing is
    /// occupied.
    ///
    /// ```
    /// use image::{GrayImage, Luma};
    /// use vgr_grasp::Obstacles;
    /// let mut tall = GrayImage::new(20, 10);
    /// tall.put_pixel(10, 5, Luma([255]));
    /// let obstacles = Obstacles::from_mask(&GrayImage::new(20, 10), 1).with_body_among(&tall, 4.0, 2.0);
    /// assert!(!obstacles.is_occupied(10, 5));
    /// assert!(obstacles.is_body_occupied(11, 6));
    /// ```
    #[must_use]
    pub fn with_body_among(mut self, mask: &GrayImage, half_length: f64, half_width: f64) -> Self {
        self.body = body_extents(half_length, half_width).map(|extents| Body {
            extents,
            grid: Some(Grid::grown(mask, self.clearance_px as usize)),
        });
        self
    }

    /// The body's half extents, px, when it is checked.
    pub fn body(&self) -> Option<[f64; 2]> {
        self.body.as_ref().map(|b| b.extents)
    }

    /// The mask's size, px.
    pub fn dimensions(&self) -> (u32, u32) {
        (self.fingers.width, self.fingers.height)
    }

    /// The clearance the mask was grown by, px.
    pub fn clearance_px(&self) -> u32 {
        self.clearance_px
    }

    /// True when `(x, y)` is occupied for the fingers; off the mask nothing
    /// is.
    #[inline]
    pub fn is_occupied(&self, x: i32, y: i32) -> bool {
        self.fingers.is_occupied(x, y)
    }

    /// True when `(x, y)` is occupied for the body: by its own obstacles
    /// ([`Obstacles::with_body_among`]), else by the fingers'.
    #[inline]
    pub fn is_body_occupied(&self, x: i32, y: i32) -> bool {
        match self.body.as_ref().and_then(|b| b.grid.as_ref()) {
            Some(grid) => grid.is_occupied(x, y),
            None => self.fingers.is_occupied(x, y),
        }
    }

    /// Occupied pixels (for the fingers).
    pub fn count(&self) -> usize {
        self.fingers.occupied.iter().filter(|&&o| o).count()
    }
}

/// Finite, non-negative body extents, or `None`.
fn body_extents(half_length: f64, half_width: f64) -> Option<[f64; 2]> {
    (half_length.is_finite() && half_width.is_finite() && half_length >= 0.0 && half_width >= 0.0)
        .then_some([half_length, half_width])
}
