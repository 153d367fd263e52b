//! Plots people read (plotters): an x–y map at a fixed 1:1 aspect with labelled axes (paths,
//! dot clouds coloured by time, covariance ellipses, obstacles, start and end markers with their
//! heading) and its legend beside it, outside the data; optionally an error-over-time chart
//! beside the map. Written as SVG and as PNG (text drawn with the bundled DejaVu Sans).
//!
//! ```no_run
//! use khepera::plot::{Color, Figure, Marker};
//! Figure::new("run")
//!     .axes("x (mm)", "y (mm)")
//!     .path("truth", &[(0.0, 0.0), (1.0, 1.0)], Color::BLACK)
//!     .pose("start", (0.0, 0.0, 0.78), Color::BLACK, Marker::Start)
//!     .points("landmarks", &[(0.5, 0.2)], Color::RED, 3)
//!     .save("out/run")
//!     .unwrap();
//! ```

mod draw;

use std::path::{Path, PathBuf};

use nalgebra::Matrix2;

/// An RGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Color(pub u8, pub u8, pub u8);

impl Color {
    /// Black.
    pub const BLACK: Color = Color(0, 0, 0);
    /// Red.
    pub const RED: Color = Color(220, 30, 30);
    /// Blue.
    pub const BLUE: Color = Color(30, 60, 220);
    /// Green.
    pub const GREEN: Color = Color(20, 150, 40);
    /// Orange.
    pub const ORANGE: Color = Color(240, 140, 0);
    /// Grey.
    pub const GREY: Color = Color(150, 150, 150);
    /// Dark grey (walls).
    pub const DARK_GREY: Color = Color(90, 90, 90);
    /// Magenta.
    pub const MAGENTA: Color = Color(200, 0, 200);

    /// A colour for time `t` in `0..=1`: pale yellow (early) through orange and red to dark
    /// purple (late).
    pub fn ramp(t: f64) -> Color {
        const STOPS: [(f64, f64, f64); 4] = [
            (250.0, 215.0, 110.0),
            (240.0, 130.0, 40.0),
            (200.0, 30.0, 60.0),
            (70.0, 10.0, 110.0),
        ];
        let t = if t.is_finite() {
            t.clamp(0.0, 1.0)
        } else {
            0.0
        } * (STOPS.len() - 1) as f64;
        let i = (t.floor() as usize).min(STOPS.len() - 2);
        let f = t - i as f64;
        let (a, b) = (STOPS[i], STOPS[i + 1]);
        let mix = |x: f64, y: f64| (x + (y - x) * f).round() as u8;
        Color(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
    }
}

/// Why a plot could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The output directory or the PNG file could not be written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file being written.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// plotters failed to draw or write.
    #[error("cannot draw {path}: {message}")]
    Draw {
        /// The file being written.
        path: String,
        /// plotters' message.
        message: String,
    },
}

/// The shape of a pose marker.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    /// An open circle and a heading arrow.
    Start,
    /// A filled square and a heading arrow.
    End,
}

#[derive(Debug, Clone)]
enum Item {
    Path {
        label: String,
        points: Vec<(f64, f64)>,
        color: Color,
        width: u32,
    },
    Points {
        label: String,
        points: Vec<(f64, f64)>,
        color: Color,
        size: u32,
    },
    Cloud {
        label: String,
        points: Vec<((f64, f64), Color)>,
        size: u32,
    },
    Ellipse {
        label: String,
        center: (f64, f64),
        cov: Matrix2<f64>,
        sigma: f64,
        color: Color,
    },
    Rect {
        label: String,
        min: (f64, f64),
        max: (f64, f64),
        color: Color,
    },
    Pose {
        label: String,
        pose: (f64, f64, f64),
        color: Color,
        marker: Marker,
    },
}

/// A line chart drawn beside a map: one line per series against a common x.
#[derive(Debug, Clone)]
pub struct LineChart {
    title: String,
    x_label: String,
    y_label: String,
    series: Vec<Series>,
}

/// One line of a [`LineChart`]: its label, its points and its colour.
type Series = (String, Vec<(f64, f64)>, Color);

impl LineChart {
    /// An empty chart.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
        }
    }

    /// One line.
    pub fn series(mut self, label: &str, points: &[(f64, f64)], color: Color) -> Self {
        self.series.push((label.into(), points.to_vec(), color));
        self
    }
}

/// One x–y map under construction.
#[derive(Debug, Clone)]
pub struct Figure {
    title: String,
    axes: (String, String),
    items: Vec<Item>,
    panel: Option<LineChart>,
}

/// Points on the `sigma`-ellipse of a 2×2 covariance around `center` (48 segments).
pub fn ellipse_points(center: (f64, f64), cov: &Matrix2<f64>, sigma: f64) -> Vec<(f64, f64)> {
    let sym = (cov + cov.transpose()) * 0.5;
    let eig = sym.symmetric_eigen();
    let (a, b) = (
        eig.eigenvalues[0].max(0.0).sqrt(),
        eig.eigenvalues[1].max(0.0).sqrt(),
    );
    let (u, v) = (eig.eigenvectors.column(0), eig.eigenvectors.column(1));
    (0..=48)
        .map(|i| {
            let t = i as f64 / 48.0 * std::f64::consts::TAU;
            let (s, c) = t.sin_cos();
            (
                center.0 + sigma * (a * c * u[0] + b * s * v[0]),
                center.1 + sigma * (a * c * u[1] + b * s * v[1]),
            )
        })
        .collect()
}

impl Figure {
    /// An empty figure with axes `x` and `y`.
    pub fn new(title: &str) -> Self {
        Self {
            title: title.to_string(),
            axes: ("x".into(), "y".into()),
            items: Vec::new(),
            panel: None,
        }
    }

    /// The axis labels, with their units (e.g. `"x (mm)"`).
    pub fn axes(mut self, x: &str, y: &str) -> Self {
        self.axes = (x.into(), y.into());
        self
    }

    /// A polyline (`label` empty: not in the legend).
    pub fn path(self, label: &str, points: &[(f64, f64)], color: Color) -> Self {
        self.line(label, points, color, 2)
    }

    /// A polyline `width` pixels wide.
    pub fn line(mut self, label: &str, points: &[(f64, f64)], color: Color, width: u32) -> Self {
        self.items.push(Item::Path {
            label: label.into(),
            points: points.to_vec(),
            color,
            width,
        });
        self
    }

    /// A set of dots of radius `size` pixels.
    pub fn points(mut self, label: &str, points: &[(f64, f64)], color: Color, size: u32) -> Self {
        self.items.push(Item::Points {
            label: label.into(),
            points: points.to_vec(),
            color,
            size,
        });
        self
    }

    /// Dots each in its own colour (e.g. [`Color::ramp`] of the time); the legend shows the
    /// colour ramp.
    pub fn cloud(mut self, label: &str, points: &[((f64, f64), Color)], size: u32) -> Self {
        self.items.push(Item::Cloud {
            label: label.into(),
            points: points.to_vec(),
            size,
        });
        self
    }

    /// The `sigma`-ellipse of a covariance (not in the legend).
    pub fn ellipse(self, center: (f64, f64), cov: &Matrix2<f64>, sigma: f64, color: Color) -> Self {
        self.labelled_ellipse("", center, cov, sigma, color)
    }

    /// The `sigma`-ellipse of a covariance with a legend entry.
    pub fn labelled_ellipse(
        mut self,
        label: &str,
        center: (f64, f64),
        cov: &Matrix2<f64>,
        sigma: f64,
        color: Color,
    ) -> Self {
        self.items.push(Item::Ellipse {
            label: label.into(),
            center,
            cov: *cov,
            sigma,
            color,
        });
        self
    }

    /// A filled axis-aligned rectangle (an obstacle, a wall).
    pub fn rect(mut self, label: &str, min: (f64, f64), max: (f64, f64), color: Color) -> Self {
        self.items.push(Item::Rect {
            label: label.into(),
            min,
            max,
            color,
        });
        self
    }

    /// A pose `(x, y, heading rad)`: a marker with an arrow along the heading.
    pub fn pose(
        mut self,
        label: &str,
        pose: (f64, f64, f64),
        color: Color,
        marker: Marker,
    ) -> Self {
        self.items.push(Item::Pose {
            label: label.into(),
            pose,
            color,
            marker,
        });
        self
    }

    /// A chart drawn to the right of the map, under the legend.
    pub fn panel(mut self, chart: LineChart) -> Self {
        self.panel = Some(chart);
        self
    }

    /// The square data window (equal ranges, 5 % margin) around everything drawn.
    fn bounds(&self) -> (f64, f64, f64, f64) {
        let mut b = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        let mut add = |(x, y): (f64, f64)| {
            if x.is_finite() && y.is_finite() {
                b = (b.0.min(x), b.1.max(x), b.2.min(y), b.3.max(y));
            }
        };
        for it in &self.items {
            match it {
                Item::Path { points, .. } | Item::Points { points, .. } => {
                    points.iter().for_each(|&p| add(p))
                }
                Item::Cloud { points, .. } => points.iter().for_each(|&(p, _)| add(p)),
                Item::Ellipse {
                    center, cov, sigma, ..
                } => ellipse_points(*center, cov, *sigma)
                    .into_iter()
                    .for_each(&mut add),
                Item::Rect { min, max, .. } => {
                    add(*min);
                    add(*max);
                }
                Item::Pose { pose, .. } => add((pose.0, pose.1)),
            }
        }
        if !b.0.is_finite() {
            return (-1.0, 1.0, -1.0, 1.0);
        }
        let (cx, cy) = ((b.0 + b.1) / 2.0, (b.2 + b.3) / 2.0);
        let half = ((b.1 - b.0).max(b.3 - b.2) / 2.0).max(1e-9) * 1.05;
        (cx - half, cx + half, cy - half, cy + half)
    }

    /// Draws the figure into an SVG file, creating its directory if needed.
    pub fn save_svg(&self, path: impl AsRef<Path>) -> Result<(), PlotError> {
        let path = path.as_ref();
        create_parent(path)?;
        draw::svg(self, path)
    }

    /// Draws the figure into a PNG file, creating its directory if needed.
    pub fn save_png(&self, path: impl AsRef<Path>) -> Result<(), PlotError> {
        let path = path.as_ref();
        create_parent(path)?;
        draw::png(self, path)
    }

    /// Writes `STEM.svg` and `STEM.png`; returns both paths.
    pub fn save(&self, stem: impl AsRef<Path>) -> Result<Vec<PathBuf>, PlotError> {
        let stem = stem.as_ref();
        let (svg, png) = (stem.with_extension("svg"), stem.with_extension("png"));
        self.save_svg(&svg)?;
        self.save_png(&png)?;
        Ok(vec![svg, png])
    }
}

fn create_parent(path: &Path) -> Result<(), PlotError> {
    match path.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(dir) => std::fs::create_dir_all(dir).map_err(|source| PlotError::Io {
            path: path.display().to_string(),
            source,
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ellipse_of_identity_is_unit_circle() {
        for (x, y) in ellipse_points((1.0, 2.0), &Matrix2::identity(), 2.0) {
            assert!((((x - 1.0).powi(2) + (y - 2.0).powi(2)).sqrt() - 2.0).abs() < 1e-9);
        }
    }

    #[test]
    fn the_ramp_runs_from_pale_to_dark() {
        let (first, last) = (Color::ramp(0.0), Color::ramp(1.0));
        let lum = |c: Color| u32::from(c.0) + u32::from(c.1) + u32::from(c.2);
        assert!(lum(first) > 2 * lum(last), "{first:?} {last:?}");
        assert_eq!(Color::ramp(-1.0), first);
        assert_eq!(Color::ramp(f64::NAN), first);
        assert_eq!(Color::ramp(7.0), last);
    }

    #[test]
    fn writes_an_svg_and_a_png() {
        let dir = tempfile::tempdir().unwrap();
        let files = Figure::new("t")
            .axes("x (m)", "y (m)")
            .path("p", &[(0.0, 0.0), (1.0, 2.0)], Color::BLACK)
            .points("q", &[(0.5, 0.5)], Color::RED, 3)
            .ellipse((0.0, 0.0), &Matrix2::identity(), 1.0, Color::BLUE)
            .rect("r", (0.2, 0.2), (0.4, 0.3), Color::GREY)
            .pose("start", (0.0, 0.0, 1.0), Color::BLACK, Marker::Start)
            .panel(LineChart::new("e", "step", "error (m)").series(
                "a",
                &[(0.0, 1.0), (1.0, 2.0)],
                Color::RED,
            ))
            .save(dir.path().join("t"))
            .unwrap();
        let text = std::fs::read_to_string(&files[0]).unwrap();
        assert!(text.starts_with("<svg") && text.contains("polyline") && text.contains("x (m)"));
        let png = image::open(&files[1]).unwrap().to_rgb8();
        assert_eq!(png.dimensions(), draw::SIZE);
    }
}
