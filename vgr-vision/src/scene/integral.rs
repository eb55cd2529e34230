//! Summed-area tables: box sums in O(1) per pixel, for the adaptive
//! threshold's window mean and variance.

/// A `(w + 1) × (h + 1)` summed-area table; entry `(x, y)` holds the sum over
/// the pixels left of `x` and above `y`.
pub(crate) struct Integral<T> {
    stride: usize,
    table: Vec<T>,
    width: u32,
    height: u32,
}

impl<T: Copy + Default + std::ops::Add<Output = T> + std::ops::Sub<Output = T>> Integral<T> {
    /// The table of `value(i)` for the pixels `i` of a `width × height` image.
    pub(crate) fn new(width: u32, height: u32, value: impl Fn(usize) -> T) -> Self {
        let (w, h) = (width as usize, height as usize);
        let stride = w + 1;
        let mut table = vec![T::default(); stride * (h + 1)];
        for y in 0..h {
            let mut row = T::default();
            for x in 0..w {
                row = row + value(y * w + x);
                table[(y + 1) * stride + x + 1] = table[y * stride + x + 1] + row;
            }
        }
        Self {
            stride,
            table,
            width,
            height,
        }
    }

    /// The sum over the box of half-side `radius` around `(x, y)`, clipped to
    /// the image, and the number of pixels in the clipped box.
    pub(crate) fn box_around(&self, x: u32, y: u32, radius: u32) -> (T, u32) {
        let x0 = x.saturating_sub(radius) as usize;
        let y0 = y.saturating_sub(radius) as usize;
        let x1 = (x.saturating_add(radius).min(self.width - 1) + 1) as usize;
        let y1 = (y.saturating_add(radius).min(self.height - 1) + 1) as usize;
        let s = self.stride;
        let sum = self.table[y1 * s + x1] + self.table[y0 * s + x0]
            - self.table[y0 * s + x1]
            - self.table[y1 * s + x0];
        (sum, ((x1 - x0) * (y1 - y0)) as u32)
    }
}
