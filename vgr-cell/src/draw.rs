//! The nine-frame sequence of one part, in the spirit of thesis Figs. 41–45:
//! six frames of the positioning run (initial, middle, final), the sampled
//! grasps, the chosen grasp, and the placement. Drawn with imageproc; the
//! captions in DejaVu Sans, committed with its licence in `assets/` (no
//! system font library is needed).

use std::sync::OnceLock;

use ab_glyph::{FontRef, PxScale};
use image::{GrayImage, Rgb, RgbImage};
use imageproc::drawing::{
    draw_filled_circle_mut, draw_filled_rect_mut, draw_hollow_rect_mut, draw_line_segment_mut,
    draw_text_mut, text_size,
};
use imageproc::rect::Rect;

use crate::classify::Grade;
use crate::geometry::Pixel;

/// DejaVu Sans (its licence is `assets/DejaVuSans-LICENSE.txt`): the font
/// of the captions, for other drawings (the examples' plots use it too).
pub const FONT_TTF: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The committed font, parsed once (`None` only if the file were corrupt:
/// the captions are then left out rather than the drawing failing).
fn font() -> Option<&'static FontRef<'static>> {
    static FONT: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(FONT_TTF).ok())
        .as_ref()
}

/// Caption size in pixels for a caption scale (1 small, 2 large).
fn text_px(scale: u32) -> PxScale {
    PxScale::from(if scale >= 2 { 15.0 } else { 11.0 })
}

/// Width of `text` at caption `scale`, px.
fn text_width(text: &str, scale: u32) -> u32 {
    font().map_or(0, |f| text_size(text_px(scale), f, text).0)
}

/// Draws `text` with its top-left corner near `(x, y)`; what falls outside
/// the image is clipped.
fn draw_text(image: &mut RgbImage, x: i64, y: i64, scale: u32, color: Rgb<u8>, text: &str) {
    let clamp = |v: i64| v.clamp(i64::from(i32::MIN / 2), i64::from(i32::MAX / 2)) as i32;
    if let Some(f) = font() {
        draw_text_mut(image, color, clamp(x), clamp(y), text_px(scale), f, text);
    }
}

/// Height of the caption strip above each panel, px.
const CAPTION: u32 = 18;
/// Gap between panels, px.
const GAP: u32 = 4;
/// At most this many sampled grasps are drawn.
const MAX_DRAWN: usize = 120;

const WHITE: Rgb<u8> = Rgb([255, 255, 255]);
const YELLOW: Rgb<u8> = Rgb([250, 210, 40]);
const GREEN: Rgb<u8> = Rgb([40, 200, 80]);
const RED: Rgb<u8> = Rgb([230, 50, 40]);
const CYAN: Rgb<u8> = Rgb([60, 200, 230]);
const BACKDROP: Rgb<u8> = Rgb([24, 24, 28]);

/// What one part's sequence shows.
#[derive(Debug, Clone, Default)]
pub struct SequenceInput<'a> {
    /// Title line, e.g. the part's name and the result.
    pub title: String,
    /// Every eye-camera frame of the positioning run, in order; six are
    /// picked, evenly spaced from the first to the last.
    pub servo_frames: &'a [GrayImage],
    /// Labelled frames shown after the servo frames when there are fewer
    /// than six of those.
    pub extra_frames: &'a [(String, GrayImage)],
    /// The eye-camera frame the grasp was planned on.
    pub grasp_frame: Option<&'a GrayImage>,
    /// Every grasp the planner sampled, as contact pairs (px).
    pub samples: &'a [(Pixel, Pixel)],
    /// The grasp that was executed (the last attempt), as a contact pair.
    pub chosen: Option<(Pixel, Pixel)>,
    /// The jaw opening in pixels for the chosen grasp, to draw the fingers.
    pub jaw_opening_px: Option<f64>,
    /// The grade, for the placement panel (`None`: nothing placed).
    pub grade: Option<Grade>,
    /// One line under the placement panel (the outcome).
    pub outcome: String,
}

/// Indices of `count` frames evenly spaced over `n` (first and last
/// included); fewer when there are fewer frames.
pub fn pick_frames(n: usize, count: usize) -> Vec<usize> {
    match (n, count) {
        (0, _) | (_, 0) => Vec::new(),
        _ if n <= count => (0..n).collect(),
        (_, 1) => vec![n - 1],
        _ => (0..count)
            .map(|k| (k * (n - 1) + (count - 1) / 2) / (count - 1))
            .collect(),
    }
}

/// Composes the 3×3 sequence. Each panel is a frame reduced by `shrink`
/// (1 = full size, 2 = half) under a caption strip.
pub fn compose_sequence(input: &SequenceInput<'_>, shrink: u32) -> RgbImage {
    let shrink = shrink.max(1);
    let (fw, fh) = input
        .servo_frames
        .first()
        .or(input.grasp_frame)
        .map_or((640, 480), |f| (f.width(), f.height()));
    let (pw, ph) = ((fw / shrink).max(1), (fh / shrink).max(1));
    let title_h = CAPTION + 6;
    let width = 3 * pw + 4 * GAP;
    let height = title_h + 3 * (ph + CAPTION) + 4 * GAP;
    let mut out = RgbImage::from_pixel(width, height, BACKDROP);
    draw_text(
        &mut out,
        i64::from(GAP),
        6,
        fit_scale(&input.title, width),
        WHITE,
        &input.title,
    );

    let mut panels: Vec<(String, RgbImage)> = Vec::with_capacity(9);
    let picked = pick_frames(input.servo_frames.len(), 6);
    let last = input.servo_frames.len().saturating_sub(1);
    for (k, &i) in picked.iter().enumerate() {
        let label = if i == 0 {
            "START".to_string()
        } else if i == last {
            format!("SERVO {i} FINAL")
        } else {
            format!("SERVO {i}")
        };
        let mut rgb = to_rgb(&shrink_gray(&input.servo_frames[i], shrink));
        mark_centre(&mut rgb);
        panels.push((format!("{} {label}", k + 1), rgb));
    }
    for (label, frame) in input.extra_frames {
        if panels.len() >= 6 {
            break;
        }
        let rgb = to_rgb(&shrink_gray(frame, shrink));
        panels.push((format!("{} {label}", panels.len() + 1), rgb));
    }
    while panels.len() < 6 {
        panels.push((format!("{} -", panels.len() + 1), blank(pw, ph)));
    }

    let grasp_base = input.grasp_frame.map(|f| to_rgb(&shrink_gray(f, shrink)));
    let scale = 1.0 / f64::from(shrink);
    let mut sampled = grasp_base.clone().unwrap_or_else(|| blank(pw, ph));
    // A deep plan samples hundreds of grasps; beyond MAX_DRAWN the panel is
    // a solid smear, so an even subset is drawn and the label says so.
    let shown = pick_frames(input.samples.len(), MAX_DRAWN);
    for &i in &shown {
        let (a, b) = input.samples[i];
        draw_segment(&mut sampled, a, b, scale, YELLOW, 1);
    }
    let label = if shown.len() < input.samples.len() {
        format!("7 SAMPLED {}/{}", shown.len(), input.samples.len())
    } else {
        format!("7 SAMPLED {}", input.samples.len())
    };
    panels.push((label, sampled));

    let mut chosen = grasp_base.unwrap_or_else(|| blank(pw, ph));
    if let Some((a, b)) = input.chosen {
        draw_grasp(&mut chosen, a, b, scale, input.jaw_opening_px);
        panels.push(("8 CHOSEN GRASP".into(), chosen));
    } else {
        panels.push(("8 NO GRASP".into(), chosen));
    }

    panels.push((
        match input.grade {
            Some(Grade::Accept) => "9 PLACE: ACCEPT (RIGHT)".into(),
            Some(Grade::Reject) => "9 PLACE: REJECT (LEFT)".into(),
            None => "9 NOT PLACED".into(),
        },
        placement_panel(pw, ph, input.grade, &input.outcome),
    ));

    place_panels(&mut out, &panels, 3, title_h);
    out
}

/// Places `panels` under their captions in rows of `columns`, below a
/// title strip `title_h` px high; one caption size for all of them, the
/// larger one if every caption fits its panel.
fn place_panels(out: &mut RgbImage, panels: &[(String, RgbImage)], columns: u32, title_h: u32) {
    let columns = columns.max(1);
    let caption_scale = panels
        .iter()
        .map(|(label, panel)| fit_scale(label, panel.width()))
        .min()
        .unwrap_or(1);
    for (k, (label, panel)) in panels.iter().enumerate() {
        let (col, row) = (k as u32 % columns, k as u32 / columns);
        let (pw, ph) = panel.dimensions();
        let x = GAP + col * (pw + GAP);
        let y = title_h + GAP + row * (ph + CAPTION + GAP);
        draw_text(
            out,
            i64::from(x),
            i64::from(y) + 4,
            caption_scale,
            WHITE,
            label,
        );
        image::imageops::replace(out, panel, i64::from(x), i64::from(y + CAPTION));
    }
}

/// Draws a grasp on a panel reduced by `1/scale`: the fingers at the jaw
/// opening, the grasp line, and the two contacts.
fn draw_grasp(image: &mut RgbImage, a: Pixel, b: Pixel, scale: f64, opening: Option<f64>) {
    draw_jaws(image, a, b, scale, opening);
    draw_segment(image, a, b, scale, GREEN, 2);
    for p in [a, b] {
        draw_dot(image, (p.0 * scale, p.1 * scale), 3, RED);
    }
}

/// One panel of a tray's sequence: a frame, what it shows, and the grasp
/// executed on it.
#[derive(Debug, Clone, Default)]
pub struct TrayPanel<'a> {
    /// The caption, e.g. the cycle and its outcome.
    pub label: String,
    /// The eye-camera frame (`None`: a blank panel).
    pub frame: Option<&'a GrayImage>,
    /// The executed grasp's contacts, px.
    pub grasp: Option<(Pixel, Pixel)>,
    /// The jaw opening in pixels, to draw the fingers.
    pub jaw_opening_px: Option<f64>,
}

/// Composes a tray's sequence: `panels` left to right in rows of
/// `columns`, each frame reduced by `shrink` under its caption, the
/// executed grasps drawn as in [`compose_sequence`]'s chosen grasp.
pub fn compose_tray(title: &str, panels: &[TrayPanel<'_>], columns: u32, shrink: u32) -> RgbImage {
    let (shrink, columns) = (shrink.max(1), columns.max(1));
    let (fw, fh) = panels
        .iter()
        .find_map(|p| p.frame)
        .map_or((640, 480), |f| (f.width(), f.height()));
    let (pw, ph) = ((fw / shrink).max(1), (fh / shrink).max(1));
    let rows = (panels.len() as u32).div_ceil(columns).max(1);
    let title_h = CAPTION + 6;
    let width = columns * pw + (columns + 1) * GAP;
    let height = title_h + rows * (ph + CAPTION) + (rows + 1) * GAP;
    let mut out = RgbImage::from_pixel(width, height, BACKDROP);
    draw_text(
        &mut out,
        i64::from(GAP),
        6,
        fit_scale(title, width),
        WHITE,
        title,
    );
    let scale = 1.0 / f64::from(shrink);
    let drawn: Vec<(String, RgbImage)> = panels
        .iter()
        .map(|panel| {
            let mut rgb = panel
                .frame
                .map_or_else(|| blank(pw, ph), |f| to_rgb(&shrink_gray(f, shrink)));
            if let Some((a, b)) = panel.grasp {
                draw_grasp(&mut rgb, a, b, scale, panel.jaw_opening_px);
            }
            (panel.label.clone(), rgb)
        })
        .collect();
    place_panels(&mut out, &drawn, columns, title_h);
    out
}

/// Caption scale: 2 when the text fits `width`, else 1.
fn fit_scale(text: &str, width: u32) -> u32 {
    if text_width(text, 2) + 4 <= width {
        2
    } else {
        1
    }
}

/// A box-filtered reduction by an integer factor.
pub fn shrink_gray(image: &GrayImage, factor: u32) -> GrayImage {
    let factor = factor.max(1);
    if factor == 1 {
        return image.clone();
    }
    let (w, h) = (
        (image.width() / factor).max(1),
        (image.height() / factor).max(1),
    );
    GrayImage::from_fn(w, h, |x, y| {
        let mut sum = 0u32;
        let mut n = 0u32;
        for dy in 0..factor {
            for dx in 0..factor {
                let (sx, sy) = (x * factor + dx, y * factor + dy);
                if sx < image.width() && sy < image.height() {
                    sum += u32::from(image.get_pixel(sx, sy)[0]);
                    n += 1;
                }
            }
        }
        image::Luma([(sum / n.max(1)) as u8])
    })
}

fn to_rgb(image: &GrayImage) -> RgbImage {
    RgbImage::from_fn(image.width(), image.height(), |x, y| {
        let g = image.get_pixel(x, y)[0];
        Rgb([g, g, g])
    })
}

fn blank(w: u32, h: u32) -> RgbImage {
    RgbImage::from_pixel(w, h, Rgb([48, 48, 52]))
}

/// A small cross at the image centre: where positioning drives the part.
fn mark_centre(image: &mut RgbImage) {
    let (cx, cy) = (image.width() as f32 / 2.0, image.height() as f32 / 2.0);
    draw_line_segment_mut(image, (cx - 6.0, cy), (cx + 6.0, cy), CYAN);
    draw_line_segment_mut(image, (cx, cy - 6.0), (cx, cy + 6.0), CYAN);
}

fn draw_segment(image: &mut RgbImage, a: Pixel, b: Pixel, scale: f64, color: Rgb<u8>, width: i32) {
    let (w, h) = (f64::from(image.width()), f64::from(image.height()));
    let Some(((ax, ay), (bx, by))) = clip_segment(
        (a.0 * scale, a.1 * scale),
        (b.0 * scale, b.1 * scale),
        (-2.0, -2.0, w + 1.0, h + 1.0),
    ) else {
        return;
    };
    let (ax, ay, bx, by) = (ax as f32, ay as f32, bx as f32, by as f32);
    for d in -(width / 2)..=(width - 1) / 2 {
        let d = d as f32;
        draw_line_segment_mut(image, (ax + d, ay), (bx + d, by), color);
        draw_line_segment_mut(image, (ax, ay + d), (bx, by + d), color);
    }
}

/// Liang–Barsky: the part of segment `a`–`b` inside the box
/// `(x0, y0, x1, y1)`, or `None` (also for non-finite input). Drawing
/// routines overflow on far-away coordinates, so everything is clipped first.
fn clip_segment(
    a: Pixel,
    b: Pixel,
    (x0, y0, x1, y1): (f64, f64, f64, f64),
) -> Option<(Pixel, Pixel)> {
    if ![a.0, a.1, b.0, b.1].iter().all(|v| v.is_finite()) {
        return None;
    }
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - x0),
        (dx, x1 - a.0),
        (-dy, a.1 - y0),
        (dy, y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

/// A filled dot, only when its centre lies in (or just around) the image.
fn draw_dot(image: &mut RgbImage, p: Pixel, radius: i32, color: Rgb<u8>) {
    let (w, h) = (f64::from(image.width()), f64::from(image.height()));
    if p.0.is_finite()
        && p.1.is_finite()
        && p.0 > -10.0
        && p.1 > -10.0
        && p.0 < w + 10.0
        && p.1 < h + 10.0
    {
        draw_filled_circle_mut(image, (p.0 as i32, p.1 as i32), radius, color);
    }
}

/// The open jaws as two short bars across the grasp axis, outside the contacts.
fn draw_jaws(image: &mut RgbImage, a: Pixel, b: Pixel, scale: f64, opening: Option<f64>) {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len = (dx * dx + dy * dy).sqrt();
    if !(len.is_finite() && len > 1e-9) {
        return;
    }
    let (ux, uy) = (dx / len, dy / len);
    let extra = opening.map_or(10.0, |o| ((o - len) / 2.0).max(4.0));
    let half_bar = (len * 0.25).clamp(8.0, 40.0);
    for (p, sign) in [(a, -1.0), (b, 1.0)] {
        let c = (p.0 + sign * ux * extra, p.1 + sign * uy * extra);
        let e1 = (c.0 - uy * half_bar, c.1 + ux * half_bar);
        let e2 = (c.0 + uy * half_bar, c.1 - ux * half_bar);
        draw_segment(image, e1, e2, scale, CYAN, 3);
    }
}

/// A schematic top view of the cell as an operator facing the robot sees it:
/// the reject bin on the left, the accept bin on the right, the work area in
/// the middle, and an arrow to the bin the part went to.
fn placement_panel(w: u32, h: u32, grade: Option<Grade>, outcome: &str) -> RgbImage {
    let mut img = RgbImage::from_pixel(w, h, Rgb([70, 66, 60]));
    let bin_w = (w / 4).max(4);
    let bin_h = (h / 3).max(4);
    let top = (h / 2).saturating_sub(bin_h / 2) as i32;
    let left_x = (w / 12) as i32;
    let right_x = (w - w / 12 - bin_w) as i32;
    let bins = [
        (left_x, Grade::Reject, RED, "REJECT"),
        (right_x, Grade::Accept, GREEN, "ACCEPT"),
    ];
    for (x, which, color, name) in bins {
        let rect = Rect::at(x, top).of_size(bin_w, bin_h);
        if grade == Some(which) {
            draw_filled_rect_mut(&mut img, rect, color);
        } else {
            draw_hollow_rect_mut(&mut img, rect, color);
        }
        let tx = i64::from(x) + (i64::from(bin_w) - i64::from(text_width(name, 1))) / 2;
        draw_text(&mut img, tx, i64::from(top) - 12, 1, WHITE, name);
    }
    let (cx, cy) = (w as f32 / 2.0, h as f32 / 2.0);
    draw_filled_circle_mut(
        &mut img,
        (cx as i32, cy as i32),
        (w / 40).max(2) as i32,
        WHITE,
    );
    if let Some(d) = grade {
        let tip_x = match d {
            Grade::Accept => right_x as f32 - 4.0,
            Grade::Reject => (left_x as u32 + bin_w) as f32 + 4.0,
        };
        let dir = (tip_x - cx).signum();
        for off in -1..=1 {
            let o = off as f32;
            draw_line_segment_mut(&mut img, (cx, cy + o), (tip_x, cy + o), WHITE);
            draw_line_segment_mut(
                &mut img,
                (tip_x, cy + o),
                (tip_x - dir * 10.0, cy - 8.0 + o),
                WHITE,
            );
            draw_line_segment_mut(
                &mut img,
                (tip_x, cy + o),
                (tip_x - dir * 10.0, cy + 8.0 + o),
                WHITE,
            );
        }
    }
    let scale = if text_width(outcome, 2) + 8 <= w {
        2
    } else {
        1
    };
    let tx = (i64::from(w) - i64::from(text_width(outcome, scale))) / 2;
    draw_text(
        &mut img,
        tx.max(2),
        i64::from(h) - 10 - 7 * i64::from(scale),
        scale,
        WHITE,
        outcome,
    );
    img
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_are_picked_evenly_with_both_ends() {
        assert_eq!(pick_frames(11, 6), vec![0, 2, 4, 6, 8, 10]);
        assert_eq!(pick_frames(4, 6), vec![0, 1, 2, 3]);
        assert_eq!(pick_frames(0, 6), Vec::<usize>::new());
        assert_eq!(pick_frames(7, 1), vec![6]);
        let p = pick_frames(9, 6);
        assert_eq!((p[0], p[5], p.len()), (0, 8, 6));
        assert!(p.windows(2).all(|w| w[0] < w[1]), "{p:?}");
    }

    #[test]
    fn segments_are_clipped_to_the_box() {
        let b = (0.0, 0.0, 10.0, 10.0);
        assert_eq!(
            clip_segment((-5.0, 5.0), (15.0, 5.0), b),
            Some(((0.0, 5.0), (10.0, 5.0)))
        );
        assert_eq!(
            clip_segment((2.0, 2.0), (3.0, 4.0), b),
            Some(((2.0, 2.0), (3.0, 4.0)))
        );
        assert_eq!(clip_segment((-5.0, -5.0), (-1.0, 20.0), b), None);
        assert_eq!(clip_segment((f64::NAN, 0.0), (1.0, 1.0), b), None);
        let ((x, y), _) = clip_segment((-1e300, 5.0), (5.0, 5.0), b).expect("crosses");
        assert_eq!((x, y), (0.0, 5.0));
    }

    #[test]
    fn shrinking_averages_blocks() {
        let img = GrayImage::from_fn(4, 2, |x, _| image::Luma([if x < 2 { 0 } else { 200 }]));
        let s = shrink_gray(&img, 2);
        assert_eq!((s.width(), s.height()), (2, 1));
        assert_eq!(s.get_pixel(0, 0)[0], 0);
        assert_eq!(s.get_pixel(1, 0)[0], 200);
    }

    #[test]
    fn a_tray_composite_has_its_panels_in_rows_and_draws_the_grasps() {
        let frame = GrayImage::from_pixel(64, 48, image::Luma([100]));
        let panels: Vec<TrayPanel<'_>> = (0..5)
            .map(|k| TrayPanel {
                label: format!("{k}"),
                frame: (k != 3).then_some(&frame),
                grasp: (k == 1).then_some(((10.0, 24.0), (54.0, 24.0))),
                jaw_opening_px: Some(50.0),
            })
            .collect();
        let out = compose_tray("TRAY", &panels, 3, 1);
        assert_eq!(out.width(), 3 * 64 + 4 * GAP);
        assert_eq!(out.height(), CAPTION + 6 + 2 * (48 + CAPTION) + 3 * GAP);
        // Panel 1 (row 0, column 1): its grasp line runs through row 24.
        let (x1, y0) = (GAP + (64 + GAP), CAPTION + 6 + GAP + CAPTION);
        assert_eq!(out.get_pixel(x1 + 30, y0 + 24), &GREEN);
        // Panel 0 has no grasp: the frame's grey.
        assert_eq!(out.get_pixel(GAP + 30, y0 + 24), &Rgb([100, 100, 100]));
        // Panel 3 (row 1, column 0) has no frame: blank.
        let y1 = y0 + 48 + CAPTION + GAP;
        assert_eq!(out.get_pixel(GAP + 30, y1 + 24), &Rgb([48, 48, 52]));
        // No panels still composes.
        assert_eq!(compose_tray("", &[], 4, 4).width(), 4 * 160 + 5 * GAP);
    }

    #[test]
    fn the_composite_has_nine_panels_and_draws_the_chosen_grasp() {
        let frame = GrayImage::from_pixel(64, 48, image::Luma([100]));
        let frames = vec![frame.clone(); 8];
        let input = SequenceInput {
            title: "TEST".into(),
            servo_frames: &frames,
            extra_frames: &[],
            grasp_frame: Some(&frame),
            samples: &[((10.0, 10.0), (50.0, 40.0))],
            chosen: Some(((10.0, 24.0), (54.0, 24.0))),
            jaw_opening_px: Some(50.0),
            grade: Some(Grade::Accept),
            outcome: "SORTED".into(),
        };
        let out = compose_sequence(&input, 1);
        assert_eq!(out.width(), 3 * 64 + 4 * GAP);
        assert_eq!(out.height(), CAPTION + 6 + 3 * (48 + CAPTION) + 4 * GAP);
        // Panel 8 (row 2, column 1): its grasp line runs through row 24.
        let x0 = GAP + (64 + GAP);
        let y0 = CAPTION + 6 + GAP + 2 * (48 + CAPTION + GAP) + CAPTION;
        assert_eq!(out.get_pixel(x0 + 30, y0 + 24), &GREEN);
        // Panel 7 has the sampled grasp in yellow somewhere.
        let x7 = GAP;
        let yellow = (0..48).any(|y| (0..64).any(|x| out.get_pixel(x7 + x, y0 + y) == &YELLOW));
        assert!(yellow);
        // With no frames at all it still composes (blank panels).
        let empty = compose_sequence(&SequenceInput::default(), 4);
        assert_eq!(empty.width(), 3 * 160 + 4 * GAP);
    }
}
