//! Drawing a [`Figure`] on any plotters backend: the title on top, the map at a 1:1 scale on the
//! left (its plotting area is square and so is its data window), the legend and the optional
//! chart on the right, outside the data.

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{Color as _, FontStyle};

use super::{ellipse_points, Color, Figure, Item, LineChart, Marker, PlotError};

/// Pixel size of every figure.
pub(super) const SIZE: (u32, u32) = (1400, 800);
/// Height of the title strip.
const TITLE_H: u32 = 40;
/// Margin around the map's chart.
const MARGIN: u32 = 10;
/// Height of the x label area under the map.
const X_LABELS: u32 = 45;
/// Width of the y label area left of the map; the map block is as much wider than it is tall
/// as this exceeds [`X_LABELS`], which makes its plotting area square.
const Y_LABELS: u32 = 60;
/// Height of one legend line.
const LEGEND_LINE: i32 = 26;
/// The font family registered for text.
const FONT: &str = "sans-serif";

type Area<DB> = DrawingArea<DB, Shift>;

fn rgb(c: Color) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

/// Registers the bundled DejaVu Sans as the font of every plot (once).
fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        if plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_err()
        {
            log::warn!("the bundled font could not be registered: plots will lack text");
        }
    });
}

/// Writes `fig` as SVG.
pub(super) fn svg(fig: &Figure, path: &Path) -> Result<(), PlotError> {
    register_font();
    let root = SVGBackend::new(path, SIZE).into_drawing_area();
    draw(fig, &root)
        .and_then(|()| root.present().map_err(|e| e.to_string()))
        .map_err(|message| PlotError::Draw {
            path: path.display().to_string(),
            message,
        })
}

/// Writes `fig` as PNG.
pub(super) fn png(fig: &Figure, path: &Path) -> Result<(), PlotError> {
    register_font();
    let name = path.display().to_string();
    let mut buf = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, SIZE).into_drawing_area();
        draw(fig, &root)
            .and_then(|()| root.present().map_err(|e| e.to_string()))
            .map_err(|message| PlotError::Draw {
                path: name.clone(),
                message,
            })?;
    }
    let image = image::RgbImage::from_raw(SIZE.0, SIZE.1, buf).ok_or_else(|| PlotError::Draw {
        path: name.clone(),
        message: "the pixel buffer has the wrong size".into(),
    })?;
    image.save(path).map_err(|e| PlotError::Io {
        path: name,
        source: std::io::Error::other(e),
    })
}

fn draw<DB: DrawingBackend>(fig: &Figure, root: &Area<DB>) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (title, body) = root.split_vertically(TITLE_H);
    title
        .draw_text(&fig.title, &(FONT, 22).into_font().color(&BLACK), (12, 10))
        .map_err(e)?;
    let map_h = SIZE.1 - TITLE_H;
    let (map, side) = body.split_horizontally(map_h + (Y_LABELS - X_LABELS));
    draw_map(fig, &map)?;
    let entries = legend_entries(fig);
    let used = draw_legend(&side, &entries)?;
    if let Some(chart) = &fig.panel {
        let (_, below) = side.split_vertically(used as u32 + 10);
        draw_chart(chart, &below)?;
    }
    Ok(())
}

fn draw_map<DB: DrawingBackend>(fig: &Figure, area: &Area<DB>) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let (x0, x1, y0, y1) = fig.bounds();
    let mut chart = ChartBuilder::on(area)
        .margin(MARGIN)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(Y_LABELS)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(215, 215, 215))
        .x_desc(fig.axes.0.as_str())
        .y_desc(fig.axes.1.as_str())
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .draw()
        .map_err(e)?;
    let arrow = 0.05 * (x1 - x0);
    for it in &fig.items {
        match it {
            Item::Rect {
                min, max, color, ..
            } => {
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [*min, *max],
                        rgb(*color).filled(),
                    )))
                    .map_err(e)?;
            }
            Item::Path {
                points,
                color,
                width,
                ..
            } => {
                let style = rgb(*color).stroke_width(*width);
                chart
                    .draw_series(LineSeries::new(points.iter().copied(), style))
                    .map_err(e)?;
            }
            Item::Points {
                points,
                color,
                size,
                ..
            } => {
                let c = rgb(*color).filled();
                chart
                    .draw_series(points.iter().map(|&p| Circle::new(p, *size, c)))
                    .map_err(e)?;
            }
            Item::Cloud { points, size, .. } => {
                chart
                    .draw_series(
                        points
                            .iter()
                            .map(|&(p, c)| Circle::new(p, *size, rgb(c).filled())),
                    )
                    .map_err(e)?;
            }
            Item::Ellipse {
                center,
                cov,
                sigma,
                color,
                ..
            } => {
                chart
                    .draw_series(LineSeries::new(
                        ellipse_points(*center, cov, *sigma),
                        rgb(*color).stroke_width(1),
                    ))
                    .map_err(e)?;
            }
            Item::Pose {
                pose,
                color,
                marker,
                ..
            } => {
                let (x, y, h) = *pose;
                let (s, c) = h.sin_cos();
                let tip = (x + arrow * c, y + arrow * s);
                let head = |turn: f64| {
                    let (s, c) = (h + std::f64::consts::PI + turn).sin_cos();
                    (tip.0 + 0.35 * arrow * c, tip.1 + 0.35 * arrow * s)
                };
                let style = rgb(*color).stroke_width(2);
                let lines = [vec![(x, y), tip], vec![head(0.45), tip, head(-0.45)]];
                chart
                    .draw_series(lines.into_iter().map(|l| PathElement::new(l, style)))
                    .map_err(e)?;
                match marker {
                    Marker::Start => chart.draw_series(std::iter::once(Circle::new(
                        (x, y),
                        8,
                        rgb(*color).stroke_width(2),
                    ))),
                    Marker::End => chart.draw_series(std::iter::once(
                        EmptyElement::at((x, y))
                            + Rectangle::new([(-6, -6), (6, 6)], rgb(*color).filled()),
                    )),
                }
                .map_err(e)?;
            }
        }
    }
    Ok(())
}

/// What a legend line shows beside its text.
enum Sample {
    Line(Color, u32),
    Dot(Color, u32),
    Ramp,
    Box(Color),
    Ring(Color),
    Pose(Color, Marker),
    Header,
}

fn legend_entries(fig: &Figure) -> Vec<(String, Sample)> {
    let mut out: Vec<(String, Sample)> = Vec::new();
    for it in &fig.items {
        let (label, sample) = match it {
            Item::Path {
                label,
                color,
                width,
                ..
            } => (label, Sample::Line(*color, *width)),
            Item::Points {
                label, color, size, ..
            } => (label, Sample::Dot(*color, *size)),
            Item::Cloud { label, .. } => (label, Sample::Ramp),
            Item::Rect { label, color, .. } => (label, Sample::Box(*color)),
            Item::Ellipse { label, color, .. } => (label, Sample::Ring(*color)),
            Item::Pose {
                label,
                color,
                marker,
                ..
            } => (label, Sample::Pose(*color, *marker)),
        };
        if !label.is_empty() && !out.iter().any(|(l, _)| l == label) {
            out.push((label.clone(), sample));
        }
    }
    if let Some(chart) = &fig.panel {
        out.push((format!("{}:", chart.title), Sample::Header));
        for (label, _, color) in &chart.series {
            out.push((label.clone(), Sample::Line(*color, 2)));
        }
    }
    out
}

/// Draws the legend from the top of `area`; returns the height used.
fn draw_legend<DB: DrawingBackend>(
    area: &Area<DB>,
    entries: &[(String, Sample)],
) -> Result<i32, String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let text = (FONT, 16).into_font().color(&BLACK);
    let mut y = 20;
    for (label, sample) in entries {
        let (x0, x1) = (20, 56);
        let mid = (x0 + x1) / 2;
        match sample {
            Sample::Line(c, w) => area.draw(&PathElement::new(
                vec![(x0, y), (x1, y)],
                rgb(*c).stroke_width(*w + 1),
            )),
            Sample::Dot(c, s) => area.draw(&Circle::new((mid, y), (*s).max(3), rgb(*c).filled())),
            Sample::Ramp => (0..5).try_for_each(|i| {
                area.draw(&Circle::new(
                    (x0 + 2 + i * 8, y),
                    4,
                    rgb(Color::ramp(f64::from(i) / 4.0)).filled(),
                ))
            }),
            Sample::Box(c) => area.draw(&Rectangle::new(
                [(x0, y - 7), (x1, y + 7)],
                rgb(*c).filled(),
            )),
            Sample::Ring(c) => area.draw(&Circle::new((mid, y), 8, rgb(*c).stroke_width(1))),
            Sample::Pose(c, Marker::Start) => {
                area.draw(&Circle::new((mid, y), 8, rgb(*c).stroke_width(2)))
            }
            Sample::Pose(c, Marker::End) => area.draw(&Rectangle::new(
                [(mid - 6, y - 6), (mid + 6, y + 6)],
                rgb(*c).filled(),
            )),
            Sample::Header => Ok(()),
        }
        .map_err(e)?;
        let at = if matches!(sample, Sample::Header) {
            x0
        } else {
            x1 + 12
        };
        area.draw_text(label, &text, (at, y - 9)).map_err(e)?;
        y += LEGEND_LINE;
    }
    Ok(y)
}

fn draw_chart<DB: DrawingBackend>(chart: &LineChart, area: &Area<DB>) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let xs = chart.series.iter().flat_map(|s| s.1.iter().map(|p| p.0));
    let ys = chart.series.iter().flat_map(|s| s.1.iter().map(|p| p.1));
    let finite = |v: f64| v.is_finite();
    let (x0, x1) = xs
        .filter(|v| finite(*v))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    let y1 = ys.filter(|v| finite(*v)).fold(0.0_f64, f64::max);
    let (x0, x1) = if x0 < x1 { (x0, x1) } else { (0.0, 1.0) };
    let y1 = if y1 > 0.0 { y1 * 1.1 } else { 1.0 };
    let mut c = ChartBuilder::on(area)
        .caption(&chart.title, (FONT, 18))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, 0.0..y1)
        .map_err(e)?;
    c.configure_mesh()
        .light_line_style(RGBColor(235, 235, 235))
        .x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 15))
        .draw()
        .map_err(e)?;
    for (_, points, color) in &chart.series {
        c.draw_series(LineSeries::new(
            points.iter().copied().filter(|p| finite(p.1)),
            rgb(*color).stroke_width(2),
        ))
        .map_err(e)?;
    }
    Ok(())
}
