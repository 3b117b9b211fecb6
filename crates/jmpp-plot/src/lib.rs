//! # jmpp-plot
//!
//! The SVG figures of jmpp, drawn with [plotters]: one function, [`line_chart`], for every
//! figure (trajectories in a plane, error curves), so figures share one look.
#![warn(missing_docs)]

use plotters::prelude::*;
use std::path::Path;

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    /// A solid line.
    Line,
    /// A dashed line.
    Dashed,
    /// Markers only.
    Points,
    /// A line with markers.
    LinePoints,
}

/// One named series of (x, y) points.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend label.
    pub name: String,
    /// Points.
    pub points: Vec<(f64, f64)>,
    /// How to draw it.
    pub style: Style,
    /// Index into the palette, so related series share a colour.
    pub colour: usize,
}

/// A chart's labels and axes.
#[derive(Clone, Debug)]
pub struct Chart<'a> {
    /// Title.
    pub title: &'a str,
    /// x-axis label.
    pub x_label: &'a str,
    /// y-axis label.
    pub y_label: &'a str,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// Equal scales on both axes (maps, trajectories).
    pub equal_aspect: bool,
    /// Draw the legend in a panel right of the plot instead of over the data (the axes then
    /// span the data alone).
    pub legend_outside: bool,
}

/// Errors while drawing.
#[derive(Debug, thiserror::Error)]
#[error("cannot draw {path}: {message}")]
pub struct PlotError {
    path: String,
    message: String,
}

/// Ten distinguishable colours (the "tab10" order, blue, red and green first).
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
];

fn range(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if log {
        return (lo / 1.5, hi * 1.5);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9);
    (lo - pad, hi + pad)
}

/// Draw `series` as an 800×600 SVG at `path`.
pub fn line_chart(path: &Path, chart: &Chart, series: &[Series]) -> Result<(), PlotError> {
    draw(path, chart, series).map_err(|e| PlotError {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

fn draw(
    path: &Path,
    chart: &Chart,
    series: &[Series],
) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let (w, h) = (800u32, 600u32);
    let root = SVGBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE)?;
    let all = || series.iter().flat_map(|s| s.points.iter());
    let (mut x0, mut x1) = range(all().map(|p| p.0), false);
    let (mut y0, mut y1) = range(all().map(|p| p.1), chart.log_y);
    let (root, legend) = if chart.legend_outside {
        let (plot, legend) = root.split_horizontally(w - LEGEND_WIDTH);
        (plot, Some(legend))
    } else {
        (root, None)
    };
    let plot_width = root.dim_in_pixel().0;
    if chart.equal_aspect {
        // Plot area is roughly (width - 90) × (h - 100); widen the narrower range to match.
        let (pw, ph) = ((plot_width - 90) as f64, (h - 100) as f64);
        let scale = ((x1 - x0) / pw).max((y1 - y0) / ph);
        let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
        (x0, x1) = (cx - scale * pw / 2.0, cx + scale * pw / 2.0);
        (y0, y1) = (cy - scale * ph / 2.0, cy + scale * ph / 2.0);
    }
    let mut builder = ChartBuilder::on(&root);
    builder
        .caption(chart.title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70);
    macro_rules! body {
        ($ctx:expr) => {{
            let mut ctx = $ctx;
            ctx.configure_mesh()
                .x_desc(chart.x_label)
                .y_desc(chart.y_label)
                .draw()?;
            for s in series {
                let c = PALETTE[s.colour % PALETTE.len()];
                let pts = s.points.iter().copied();
                let anno = match s.style {
                    Style::Line => ctx.draw_series(LineSeries::new(pts, c.stroke_width(2)))?,
                    Style::Dashed => {
                        ctx.draw_series(DashedLineSeries::new(pts, 6, 4, c.stroke_width(2)))?
                    }
                    Style::Points => ctx.draw_series(pts.map(|p| Circle::new(p, 3, c.filled())))?,
                    Style::LinePoints => {
                        ctx.draw_series(pts.clone().map(|p| Circle::new(p, 3, c.filled())))?;
                        ctx.draw_series(LineSeries::new(pts, c.stroke_width(2)))?
                    }
                };
                let style = s.style;
                if s.name.is_empty() {
                    continue;
                }
                anno.label(s.name.clone()).legend(move |(x, y)| {
                    let line = |a: i32, b: i32| {
                        PathElement::new(vec![(x + a, y), (x + b, y)], c.stroke_width(2))
                    };
                    let dot = Circle::new((x + 10, y), 3, c.filled());
                    match style {
                        Style::Line => {
                            EmptyElement::at((0, 0))
                                + line(0, 20)
                                + line(0, 0)
                                + Circle::new((x, y), 0, c)
                        }
                        Style::Dashed => {
                            EmptyElement::at((0, 0))
                                + line(0, 7)
                                + line(13, 20)
                                + Circle::new((x, y), 0, c)
                        }
                        Style::Points => {
                            EmptyElement::at((0, 0)) + line(10, 10) + line(10, 10) + dot
                        }
                        Style::LinePoints => {
                            EmptyElement::at((0, 0)) + line(0, 20) + line(0, 0) + dot
                        }
                    }
                });
            }
            if legend.is_none() {
                ctx.configure_series_labels()
                    .position(SeriesLabelPosition::UpperRight)
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .draw()?;
            }
        }};
    }
    if chart.log_y {
        body!(builder.build_cartesian_2d(x0..x1, (y0..y1).log_scale())?);
    } else {
        body!(builder.build_cartesian_2d(x0..x1, y0..y1)?);
    }
    if let Some(area) = legend {
        draw_legend(&area, series)?;
    }
    root.present()?;
    Ok(())
}

/// Width of the legend panel of [`Chart::legend_outside`] (px).
const LEGEND_WIDTH: u32 = 250;

/// The legend as a column of samples and names, in its own panel.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    series: &[Series],
) -> Result<(), Box<dyn std::error::Error + Send + Sync>>
where
    DB::ErrorType: 'static,
{
    let font = ("sans-serif", 12).into_font().color(&BLACK);
    let named = series.iter().filter(|s| !s.name.is_empty());
    for (i, s) in named.enumerate() {
        let y = 50 + 17 * i as i32;
        let c = PALETTE[s.colour % PALETTE.len()];
        let line = |a: i32, b: i32| PathElement::new(vec![(a, y), (b, y)], c.stroke_width(2));
        match s.style {
            Style::Line => area.draw(&line(5, 25))?,
            Style::Dashed => {
                area.draw(&line(5, 12))?;
                area.draw(&line(18, 25))?;
            }
            Style::Points => area.draw(&Circle::new((15, y), 3, c.filled()))?,
            Style::LinePoints => {
                area.draw(&line(5, 25))?;
                area.draw(&Circle::new((15, y), 3, c.filled()))?;
            }
        }
        area.draw(&Text::new(s.name.clone(), (32, y - 6), font.clone()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_an_svg_with_legend_text() {
        let dir = std::env::temp_dir().join(format!("jmpp-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.svg");
        let s = Series {
            name: "truth".into(),
            points: vec![(0.0, 1.0), (1.0, 10.0), (2.0, 100.0)],
            style: Style::LinePoints,
            colour: 0,
        };
        let chart = Chart {
            title: "test",
            x_label: "x",
            y_label: "y",
            log_y: true,
            equal_aspect: false,
            legend_outside: true,
        };
        line_chart(&path, &chart, &[s]).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("truth") && svg.contains("</svg>"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
