//! Test helpers: 8-connected bright-blob statistics computed independently
//! of the simulator's renderer.

#![allow(dead_code)]

use image::GrayImage;

/// One 8-connected component of pixels above a threshold.
#[derive(Debug, Clone)]
pub struct BlobStats {
    pub area: usize,
    pub cx: f64,
    pub cy: f64,
    pub top: u32,
    pub bottom: u32,
    pub left: u32,
    pub right: u32,
}

impl BlobStats {
    pub fn touches_top(&self) -> bool {
        self.top == 0
    }
}

/// All blobs of pixels `> threshold`, largest first.
pub fn blobs(img: &GrayImage, threshold: u8) -> Vec<BlobStats> {
    let (w, h) = img.dimensions();
    let mut seen = vec![false; (w * h) as usize];
    let mut out = Vec::new();
    let mut stack = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            if seen[i] || img.get_pixel(x, y)[0] <= threshold {
                continue;
            }
            seen[i] = true;
            stack.push((x, y));
            let mut b = BlobStats {
                area: 0,
                cx: 0.0,
                cy: 0.0,
                top: y,
                bottom: y,
                left: x,
                right: x,
            };
            while let Some((px, py)) = stack.pop() {
                b.area += 1;
                b.cx += f64::from(px);
                b.cy += f64::from(py);
                b.top = b.top.min(py);
                b.bottom = b.bottom.max(py);
                b.left = b.left.min(px);
                b.right = b.right.max(px);
                for dy in -1i64..=1 {
                    for dx in -1i64..=1 {
                        let (nx, ny) = (i64::from(px) + dx, i64::from(py) + dy);
                        if nx < 0 || ny < 0 || nx >= i64::from(w) || ny >= i64::from(h) {
                            continue;
                        }
                        let j = (ny as u32 * w + nx as u32) as usize;
                        if !seen[j] && img.get_pixel(nx as u32, ny as u32)[0] > threshold {
                            seen[j] = true;
                            stack.push((nx as u32, ny as u32));
                        }
                    }
                }
            }
            b.cx /= b.area as f64;
            b.cy /= b.area as f64;
            out.push(b);
        }
    }
    out.sort_by_key(|b| std::cmp::Reverse(b.area));
    out
}

/// The side-camera gap w = part.top − gripper.bottom in pixel rows, the way
/// the vision engineer measures it: the gripper is the blob touching the
/// top border, the part the largest other blob below it.
pub fn side_gap(img: &GrayImage, threshold: u8) -> Option<f64> {
    let all = blobs(img, threshold);
    let gripper = all.iter().find(|b| b.touches_top())?;
    let part = all
        .iter()
        .filter(|b| !b.touches_top() && b.top > gripper.bottom)
        .max_by_key(|b| b.area)?;
    Some(f64::from(part.top) - f64::from(gripper.bottom))
}
