//! Line charts for the examples: plotters on a bitmap buffer, text in the
//! committed DejaVu Sans (no system font libraries), saved as PNG with `image`.

use std::path::Path;

use plotters::prelude::*;
use plotters::style::FontStyle;

/// The font vgr-cell draws its captions with.
static FONT: &[u8] = vgr::cell::draw::FONT_TTF;

/// One line of a chart.
pub struct Series {
    /// Legend text.
    pub name: String,
    /// `(x, y)` points in order.
    pub points: Vec<(f64, f64)>,
}

/// Registers the committed font under "sans-serif" (idempotent).
fn register_font() -> Result<(), Box<dyn std::error::Error>> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .map_err(|_| "the committed DejaVu Sans font did not load")?;
    Ok(())
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// Draws `series` as lines with markers and writes a PNG to `path`.
/// `log_y` uses a logarithmic y axis (values ≤ 0 are clamped to `1e-6`).
pub fn line_chart(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    log_y: bool,
) -> Result<(), Box<dyn std::error::Error>> {
    register_font()?;
    let (width, height) = (900u32, 540u32);
    let mut buffer = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (width, height)).into_drawing_area();
        root.fill(&WHITE)?;
        let all = series.iter().flat_map(|s| s.points.iter());
        let (mut x_max, mut y_min, mut y_max) = (1.0f64, f64::INFINITY, 0.0f64);
        for &(x, y) in all {
            x_max = x_max.max(x);
            y_max = y_max.max(y);
            y_min = y_min.min(y);
        }
        if !y_min.is_finite() {
            y_min = 0.0;
        }
        let mut builder = ChartBuilder::on(&root);
        let chart = builder
            .caption(title, ("sans-serif", 22))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(64);
        let style = |c: RGBColor| ShapeStyle::from(c).stroke_width(2);
        if log_y {
            let lo = y_min.max(1e-6) * 0.8;
            let hi = (y_max * 1.25).max(lo * 10.0);
            let mut chart = chart.build_cartesian_2d(0.0..x_max, (lo..hi).log_scale())?;
            chart
                .configure_mesh()
                .x_desc(x_label)
                .y_desc(y_label)
                .label_style(("sans-serif", 14))
                .draw()?;
            for (i, s) in series.iter().enumerate() {
                let c = PALETTE[i % PALETTE.len()];
                let pts: Vec<(f64, f64)> = s.points.iter().map(|&(x, y)| (x, y.max(lo))).collect();
                chart
                    .draw_series(LineSeries::new(pts, style(c)))?
                    .label(s.name.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style(c)));
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .draw()?;
        } else {
            let hi = (y_max * 1.1).max(1.0);
            let mut chart = chart.build_cartesian_2d(0.0..x_max, 0.0..hi)?;
            chart
                .configure_mesh()
                .x_desc(x_label)
                .y_desc(y_label)
                .label_style(("sans-serif", 14))
                .draw()?;
            for (i, s) in series.iter().enumerate() {
                let c = PALETTE[i % PALETTE.len()];
                chart
                    .draw_series(LineSeries::new(s.points.clone(), style(c)))?
                    .label(s.name.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style(c)));
                chart.draw_series(
                    s.points
                        .iter()
                        .map(|&(x, y)| Circle::new((x, y), 3, ShapeStyle::from(c).filled())),
                )?;
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .draw()?;
        }
        root.present()?;
    }
    let image = image::RgbImage::from_raw(width, height, buffer).ok_or("plot buffer size")?;
    image.save(path)?;
    Ok(())
}
