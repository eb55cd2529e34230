//! Rendering both cameras' frames from the world.
//!
//! A part is a vertical prism. Its silhouette in any pinhole view is the
//! union of its front-facing faces (every ray into a closed solid enters
//! through one): the top if the camera is above it, the bottom if below,
//! and the walls whose outward normal faces the camera's (x, y). The
//! eye-in-hand frame paints, per part, the silhouette in the wall shade,
//! the table seen down through any hole (the hole's top and bottom openings
//! intersected), then the top face in the part's gray; edges are
//! anti-aliased by area coverage ([`crate::raster`]). Lighting multiplies
//! the albedo; sensor noise is added last. The side frame draws each part
//! as the convex hull of its projected top and bottom outlines.

use image::GrayImage;
use nalgebra::{Matrix3, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use vgr_kinematics::{PinholeCamera, SideCamera, WorldPose};

use crate::config::{Occlusion, SimConfig};
use crate::geometry::{P2, Rigid2, oriented_rect};
use crate::raster::{Coverage, Rasterizer};
use crate::state::{PartLocation, PartState};

/// Reusable buffers, so a frame allocates only its output image. One per
/// camera.
#[derive(Debug, Default)]
pub(crate) struct RenderScratch {
    canvas: Canvas,
    raster: Rasterizer,
    cov_a: Coverage,
    cov_b: Coverage,
    world: Vec<P2>,
    poly: Vec<[f32; 2]>,
    points: Vec<[f32; 2]>,
}

/// The albedo buffer a frame is painted into. It keeps its background value
/// between frames and only the rectangle the last frame painted is reset.
#[derive(Debug, Default)]
struct Canvas {
    width: usize,
    height: usize,
    /// Background value the albedo holds outside `dirty`.
    base: f32,
    /// Pixel rectangle `[x0, y0, x1, y1)` painted since the last reset.
    dirty: Option<[usize; 4]>,
    albedo: Vec<f32>,
}

impl Canvas {
    /// Makes the albedo a `width` × `height` buffer of `base`, touching only
    /// what the last frame painted when the size and base are unchanged.
    fn reset(&mut self, width: usize, height: usize, base: f32) {
        if (self.width, self.height) != (width, height)
            || self.albedo.len() != width * height
            || self.base != base
        {
            self.albedo.clear();
            self.albedo.resize(width * height, base);
            (self.width, self.height, self.base) = (width, height, base);
        } else if let Some([x0, y0, x1, y1]) = self.dirty {
            for row in y0..y1 {
                self.albedo[row * width + x0..row * width + x1].fill(base);
            }
        }
        self.dirty = None;
    }

    /// Grows the dirty rectangle to cover `cov`.
    fn mark(&mut self, cov: &Coverage) {
        if cov.w == 0 || cov.h == 0 {
            return;
        }
        let r = [cov.x0, cov.y0, cov.x0 + cov.w, cov.y0 + cov.h];
        self.dirty = Some(match self.dirty {
            None => r,
            Some(d) => [
                d[0].min(r[0]),
                d[1].min(r[1]),
                d[2].max(r[2]),
                d[3].max(r[3]),
            ],
        });
    }

    /// `albedo = albedo · (1 − a) + value · a` over the coverage.
    fn composite(&mut self, cov: &Coverage, value: f32) {
        self.mark(cov);
        for row in 0..cov.h {
            let src = &cov.data[row * cov.w..(row + 1) * cov.w];
            let start = (cov.y0 + row) * self.width + cov.x0;
            for (d, &a) in self.albedo[start..start + cov.w].iter_mut().zip(src) {
                if a > 0.0 {
                    *d += (value - *d) * a;
                }
            }
        }
    }

    /// Fills the rasteriser's polygons into `cov` and composites them in `value`.
    fn paint(&mut self, raster: &mut Rasterizer, cov: &mut Coverage, value: f32) {
        raster.fill(self.width, self.height, cov);
        self.composite(cov, value);
    }
}

/// Nearest depth rendered, mm: a part closer to the camera than this is skipped.
const NEAR_MM: f64 = 1.0;

/// A view: projects world points and knows where its centre is.
trait View {
    fn project(&self, p: [f64; 3]) -> Option<[f32; 2]>;
    fn centre(&self) -> [f64; 3];
}

struct EyeView {
    r_cw: Matrix3<f64>,
    c: Vector3<f64>,
    f: f64,
    cx: f64,
    cy: f64,
}

impl EyeView {
    fn new(cam: &PinholeCamera, tool: &WorldPose) -> EyeView {
        let r = cam.rotation_to_world(tool);
        let c = cam.position_in_world(tool);
        EyeView {
            r_cw: *r.inverse().matrix(),
            c: c.coords,
            f: cam.focal_px,
            cx: cam.cx,
            cy: cam.cy,
        }
    }
}

impl View for EyeView {
    fn project(&self, p: [f64; 3]) -> Option<[f32; 2]> {
        let q = self.r_cw * (Vector3::from(p) - self.c);
        if q.z < NEAR_MM {
            return None;
        }
        Some([
            (self.cx + self.f * q.x / q.z) as f32,
            (self.cy + self.f * q.y / q.z) as f32,
        ])
    }
    fn centre(&self) -> [f64; 3] {
        [self.c.x, self.c.y, self.c.z]
    }
}

struct SideView<'a>(&'a SideCamera);

impl View for SideView<'_> {
    fn project(&self, p: [f64; 3]) -> Option<[f32; 2]> {
        let s = self.0;
        let depth = p[0] - s.position[0];
        if depth < NEAR_MM {
            return None;
        }
        Some([
            (s.cx - s.focal_px * (p[1] - s.position[1]) / depth) as f32,
            (s.cy - s.focal_px * (p[2] - s.position[2]) / depth) as f32,
        ])
    }
    fn centre(&self) -> [f64; 3] {
        self.0.position
    }
}

/// Projects a horizontal ring at height `z` into `poly`; false when a vertex
/// is behind the camera.
fn project_ring(view: &dyn View, ring: &[P2], z: f64, poly: &mut Vec<[f32; 2]>) -> bool {
    poly.clear();
    for p in ring {
        match view.project([p[0], p[1], z]) {
            Some(q) => poly.push(q),
            None => return false,
        }
    }
    true
}

/// Adds the silhouette of the prism over `ring` (world xy, material on the
/// left) between `z0` and `z1` to the rasteriser. False when it cannot be
/// projected (behind the camera).
fn add_prism(
    raster: &mut Rasterizer,
    view: &dyn View,
    ring: &[P2],
    z0: f64,
    z1: f64,
    poly: &mut Vec<[f32; 2]>,
) -> bool {
    let c = view.centre();
    if c[2] > z1 {
        if !project_ring(view, ring, z1, poly) {
            return false;
        }
        raster.add(poly, true);
    }
    if c[2] < z0 {
        if !project_ring(view, ring, z0, poly) {
            return false;
        }
        raster.add(poly, true);
    }
    let n = ring.len();
    for i in 0..n {
        let (a, b) = (ring[i], ring[(i + 1) % n]);
        // Outward normal of a → b with the material on the left: (b − a) turned clockwise.
        let normal = [b[1] - a[1], a[0] - b[0]];
        if (c[0] - a[0]) * normal[0] + (c[1] - a[1]) * normal[1] <= 0.0 {
            continue;
        }
        let quad = [
            view.project([a[0], a[1], z1]),
            view.project([b[0], b[1], z1]),
            view.project([b[0], b[1], z0]),
            view.project([a[0], a[1], z0]),
        ];
        let [Some(p0), Some(p1), Some(p2), Some(p3)] = quad else {
            return false;
        };
        raster.add(&[p0, p1, p2, p3], true);
    }
    true
}

fn transform_ring(r: &Rigid2, ring: &[P2], out: &mut Vec<P2>) {
    out.clear();
    out.extend(ring.iter().map(|p| r.apply(*p)));
}

/// Inverse of the standard normal CDF (Acklam's rational approximation,
/// relative error below 1.2e-9), for `p` in (0, 1).
fn inverse_normal_cdf(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// 256 equiprobable Gaussian noise values with standard deviation exactly
/// `sigma`: the quantiles at (i + ½)/256, rescaled (the discrete set's own
/// spread is a little under 1). One random byte picks one.
fn noise_table(sigma: f64) -> [f32; 256] {
    let mut q = [0.0f64; 256];
    for (i, v) in q.iter_mut().enumerate() {
        *v = inverse_normal_cdf((i as f64 + 0.5) / 256.0);
    }
    let sd = (q.iter().map(|v| v * v).sum::<f64>() / 256.0).sqrt();
    q.map(|v| (v * sigma / sd) as f32)
}

/// SplitMix64: a fast generator for a frame's 300 k noise bytes, seeded per
/// frame from the camera's ChaCha stream (ChaCha itself would cost more than
/// the whole render).
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
}

/// Pixels between exact evaluations of the lighting factor; it is a smooth
/// linear-fractional function, so linear interpolation in between is exact
/// to far below a gray level.
const LIGHT_STEP: usize = 32;

/// Writes `albedo · light + noise` as 8-bit pixels in one pass per row.
/// `light(v)` gives the brightness factor along row `v` as
/// `(n0 + n1·u) / (d0 + d1·u)`.
fn finish(
    albedo: &[f32],
    width: usize,
    height: usize,
    sigma: f64,
    rng: &mut ChaCha8Rng,
    light: impl Fn(usize) -> Option<([f32; 2], [f32; 2])>,
) -> GrayImage {
    let mut out = vec![0u8; width * height];
    let table = if sigma > 0.0 {
        noise_table(sigma)
    } else {
        [0.0; 256]
    };
    let mut fast = SplitMix64(rng.next_u64());
    for v in 0..height {
        let row = &albedo[v * width..(v + 1) * width];
        let dst = &mut out[v * width..(v + 1) * width];
        let lit = light(v);
        let at = |u: usize| match lit {
            Some(([n0, n1], [d0, d1])) => {
                let uf = u as f32;
                ((n0 + n1 * uf) / (d0 + d1 * uf)).clamp(0.2, 2.0)
            }
            None => 1.0,
        };
        for (k, (src, dst)) in row
            .chunks(LIGHT_STEP)
            .zip(dst.chunks_mut(LIGHT_STEP))
            .enumerate()
        {
            let u0 = k * LIGHT_STEP;
            let l0 = at(u0);
            let step = (at(u0 + LIGHT_STEP) - l0) / LIGHT_STEP as f32;
            for (j, (s8, d8)) in src.chunks(8).zip(dst.chunks_mut(8)).enumerate() {
                let bytes = if sigma > 0.0 {
                    fast.next().to_le_bytes()
                } else {
                    [0; 8]
                };
                let base = l0 + step * (8 * j) as f32;
                for (i, ((&a, d), b)) in s8.iter().zip(d8.iter_mut()).zip(bytes).enumerate() {
                    let value = a * (base + step * i as f32) + table[usize::from(b)];
                    // `as` saturates (and maps NaN to 0): no clamp needed.
                    *d = (value + 0.5) as u8;
                }
            }
        }
    }
    GrayImage::from_raw(width as u32, height as u32, out).expect("buffer has width × height bytes")
}

/// Parts in painter's order: lowest top first, so a raised (held) part is
/// painted over table parts.
fn visible_parts(parts: &[PartState]) -> Vec<&PartState> {
    let mut v: Vec<&PartState> = parts
        .iter()
        .filter(|s| matches!(s.location, PartLocation::Table | PartLocation::Held))
        .collect();
    v.sort_by(|a, b| (a.elevation + a.part.height()).total_cmp(&(b.elevation + b.part.height())));
    v
}

/// Renders the eye-in-hand frame for a tool at `tool` (its TRUE pose).
pub(crate) fn render_eye(
    scratch: &mut RenderScratch,
    cfg: &SimConfig,
    parts: &[PartState],
    tool: &WorldPose,
    sigma: f64,
    occlusion: Option<&Occlusion>,
    rng: &mut ChaCha8Rng,
) -> GrayImage {
    let cam = &cfg.eye.camera;
    let (width, height) = (cam.width as usize, cam.height as usize);
    let view = EyeView::new(cam, tool);
    let table = f32::from(cfg.table.gray);
    scratch.canvas.reset(width, height, table);
    let RenderScratch {
        canvas,
        raster,
        cov_a,
        cov_b,
        world,
        poly,
        ..
    } = scratch;
    for s in visible_parts(parts) {
        let r = s.pose.rigid();
        let z0 = s.elevation;
        let z1 = s.elevation + s.part.height();
        let gray = f32::from(s.part.gray());
        let outline = s.part.outline();
        // Silhouette of the outer solid, in the wall shade.
        raster.clear();
        transform_ring(&r, outline.outer(), world);
        if !add_prism(raster, &view, world, z0, z1, poly) {
            raster.clear();
            continue;
        }
        canvas.paint(raster, cov_a, gray * cfg.eye.wall_shade as f32);
        // The table seen through each hole.
        for hole in outline.holes() {
            transform_ring(&r, hole, world);
            raster.clear();
            if project_ring(&view, world, z1, poly) {
                raster.add(poly, true);
            }
            raster.fill(width, height, cov_a);
            raster.clear();
            if project_ring(&view, world, z0, poly) {
                raster.add(poly, true);
            }
            raster.fill(width, height, cov_b);
            canvas.mark(cov_a);
            for row in 0..cov_a.h {
                for col in 0..cov_a.w {
                    let (x, y) = (cov_a.x0 + col, cov_a.y0 + row);
                    let a = cov_a.data[row * cov_a.w + col].min(cov_b.at(x, y));
                    if a > 0.0 {
                        let d = &mut canvas.albedo[y * width + x];
                        *d += (table - *d) * a;
                    }
                }
            }
        }
        // The top face, holes cut out.
        if view.centre()[2] > z1 {
            raster.clear();
            for (k, ring) in outline.contours().enumerate() {
                transform_ring(&r, ring, world);
                if project_ring(&view, world, z1, poly) {
                    raster.add(poly, k == 0);
                }
            }
            canvas.paint(raster, cov_a, gray);
        }
    }
    if let Some(o) = occlusion {
        raster.clear();
        let [u0, v0, u1, v1] = o.rect.map(|v| v as f32);
        raster.add(&[[u0, v0], [u1, v0], [u1, v1], [u0, v1]], true);
        canvas.paint(raster, cov_a, f32::from(o.gray));
    }
    // Lighting 1 + gx·X + gy·Y at the table point under each pixel: with the
    // ray r(u, v) = r0 + u·ru + v·rv and the camera centre c, the table point
    // is c − (c_z / r_z)·r, so the factor is
    // (r_z·(1 + gx·c_x + gy·c_y) − c_z·(gx·r_x + gy·r_y)) / r_z, linear over linear.
    let [gx, gy] = cfg.table.gradient;
    let lit = gx != 0.0 || gy != 0.0;
    let r_wc = view.r_cw.transpose();
    let f = cam.focal_px;
    let ru = r_wc * Vector3::new(1.0 / f, 0.0, 0.0);
    let rv = r_wc * Vector3::new(0.0, 1.0 / f, 0.0);
    let r0 = r_wc * Vector3::new(-cam.cx / f, -cam.cy / f, 1.0);
    let c = view.c;
    let k = 1.0 + gx * c.x + gy * c.y;
    let light = |v: usize| {
        if !lit {
            return None;
        }
        let vf = v as f64;
        let row0 = r0 + rv * vf;
        let num0 = row0.z * k - c.z * (gx * row0.x + gy * row0.y);
        let num1 = ru.z * k - c.z * (gx * ru.x + gy * ru.y);
        Some(([num0 as f32, num1 as f32], [row0.z as f32, ru.z as f32]))
    };
    finish(&canvas.albedo, width, height, sigma, rng, light)
}

/// Convex hull (monotone chain) of a few points, counter-clockwise.
fn convex_hull(points: &mut [[f32; 2]], out: &mut Vec<[f32; 2]>) {
    out.clear();
    points.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let cross = |o: [f32; 2], a: [f32; 2], b: [f32; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    for pass in 0..2 {
        let start = out.len();
        let iter: Box<dyn Iterator<Item = &[f32; 2]>> = if pass == 0 {
            Box::new(points.iter())
        } else {
            Box::new(points.iter().rev())
        };
        for &p in iter {
            while out.len() >= start + 2 && cross(out[out.len() - 2], out[out.len() - 1], p) <= 0.0
            {
                out.pop();
            }
            out.push(p);
        }
        out.pop();
    }
}

/// An upright box in the world: centre (x, y), axes along `d` and its
/// perpendicular, half sizes, z range.
struct BoxShape {
    centre: P2,
    d: P2,
    half: [f64; 2],
    z: [f64; 2],
}

fn add_box(raster: &mut Rasterizer, view: &dyn View, b: &BoxShape, hull: &mut Vec<[f32; 2]>) {
    let mut pts = [[0.0f32; 2]; 8];
    let corners = oriented_rect(b.centre, b.d, b.half);
    for (k, (c, z)) in corners.iter().flat_map(|c| b.z.map(|z| (c, z))).enumerate() {
        match view.project([c[0], c[1], z]) {
            Some(p) => pts[k] = p,
            None => return,
        }
    }
    convex_hull(&mut pts, hull);
    raster.add(hull, true);
}

/// Renders the side camera frame: bright gripper and parts on a dark
/// background, the table top as dark as the background.
pub(crate) fn render_side(
    scratch: &mut RenderScratch,
    cfg: &SimConfig,
    parts: &[PartState],
    tool: &WorldPose,
    opening: f64,
    sigma: f64,
    rng: &mut ChaCha8Rng,
) -> GrayImage {
    let sc = &cfg.side;
    let cam = &sc.camera;
    let (width, height) = (cam.width as usize, cam.height as usize);
    let view = SideView(cam);
    scratch
        .canvas
        .reset(width, height, f32::from(sc.background));
    let RenderScratch {
        canvas,
        raster,
        cov_a,
        world,
        poly,
        points,
        ..
    } = scratch;
    // The table top.
    let (hx, hy) = (cfg.table.half_x, cfg.table.half_y);
    raster.clear();
    let corners = [[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]];
    if project_ring(&view, &corners, 0.0, poly) {
        raster.add(poly, true);
    }
    canvas.paint(raster, cov_a, f32::from(sc.table_gray));
    // A part's side silhouette: the convex hull of its projected top and
    // bottom outlines. Exact for convex parts; for concave ones it also fills
    // gaps one could see through sideways (the top row, which `w` uses, is
    // exact either way), and it costs one polygon instead of hundreds of
    // full-height wall quads.
    for s in visible_parts(parts) {
        transform_ring(&s.pose.rigid(), s.part.outline().outer(), world);
        let (z0, z1) = (s.elevation, s.elevation + s.part.height());
        points.clear();
        let mut ok = true;
        for z in [z0, z1] {
            ok &= project_ring(&view, world, z, poly);
            points.extend_from_slice(poly);
        }
        if !ok {
            continue;
        }
        convex_hull(points, poly);
        raster.clear();
        raster.add(poly, true);
        canvas.paint(
            raster,
            cov_a,
            f32::from(s.part.gray().max(sc.min_part_gray)),
        );
    }
    // The gripper: two fingers and a tall body above them.
    let g = &cfg.gripper;
    let d = [tool.theta.cos(), tool.theta.sin()];
    raster.clear();
    for sign in [1.0, -1.0] {
        let c = opening / 2.0 + g.finger_depth / 2.0;
        add_box(
            raster,
            &view,
            &BoxShape {
                centre: [tool.x + sign * c * d[0], tool.y + sign * c * d[1]],
                d,
                half: [g.finger_depth / 2.0, g.finger_width / 2.0],
                z: [tool.z, tool.z + g.finger_length],
            },
            poly,
        );
    }
    add_box(
        raster,
        &view,
        &BoxShape {
            centre: [tool.x, tool.y],
            d,
            half: [g.max_opening / 2.0 + g.finger_depth, g.body_width / 2.0],
            z: [
                tool.z + g.finger_length,
                tool.z + g.finger_length + g.body_height,
            ],
        },
        poly,
    );
    canvas.paint(raster, cov_a, f32::from(sc.gripper_gray));
    finish(&canvas.albedo, width, height, sigma, rng, |_| None)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_of_a_box_projection_is_its_outline() {
        let mut pts = [
            [0.0, 0.0],
            [1.0, 0.0],
            [0.5, 0.5],
            [1.0, 1.0],
            [0.0, 1.0],
            [0.2, 0.8],
            [0.0, 0.0],
            [1.0, 1.0],
        ];
        let mut hull = Vec::new();
        convex_hull(&mut pts, &mut hull);
        assert_eq!(hull.len(), 4);
    }

    #[test]
    fn the_noise_table_is_zero_mean_with_the_requested_sigma() {
        let t = noise_table(2.5);
        let mean = t.iter().map(|&v| f64::from(v)).sum::<f64>() / 256.0;
        let sd = (t.iter().map(|&v| f64::from(v).powi(2)).sum::<f64>() / 256.0).sqrt();
        assert!(mean.abs() < 1e-6, "{mean}");
        assert!((sd - 2.5).abs() < 1e-5, "{sd}");
        // Known quantiles of the standard normal.
        assert!((inverse_normal_cdf(0.975) - 1.959_963_985).abs() < 1e-8);
        assert!((inverse_normal_cdf(0.001) + 3.090_232_306).abs() < 1e-8);
        assert!(inverse_normal_cdf(0.5).abs() < 1e-12);
    }
}
