//! Small SVG plotting helpers (plotters): paths, point sets, covariance ellipses and rectangular
//! obstacles on one equal-aspect x–y chart, written to an `.svg` file.
//!
//! ```no_run
//! use khepera::plot::{Figure, Color};
//! Figure::new("run")
//!     .path("truth", &[(0.0, 0.0), (1.0, 1.0)], Color::BLACK)
//!     .points("landmarks", &[(0.5, 0.2)], Color::RED, 3)
//!     .save_svg("out/run.svg")
//!     .unwrap();
//! ```

use std::path::Path;

use nalgebra::Matrix2;
use plotters::prelude::*;
use plotters::style::Color as _;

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
    /// Magenta.
    pub const MAGENTA: Color = Color(200, 0, 200);

    fn rgb(self) -> RGBColor {
        RGBColor(self.0, self.1, self.2)
    }
}

/// Why a plot could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The output directory could not be created.
    #[error("cannot create the directory for {path}: {source}")]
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

#[derive(Debug, Clone)]
enum Item {
    Path {
        label: String,
        points: Vec<(f64, f64)>,
        color: Color,
    },
    Points {
        label: String,
        points: Vec<(f64, f64)>,
        color: Color,
        size: u32,
    },
    Ellipse {
        center: (f64, f64),
        cov: Matrix2<f64>,
        sigma: f64,
        color: Color,
    },
    Rect {
        min: (f64, f64),
        max: (f64, f64),
        color: Color,
    },
}

/// One x–y chart under construction.
#[derive(Debug, Clone)]
pub struct Figure {
    title: String,
    items: Vec<Item>,
    size: (u32, u32),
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
    /// An empty 900×900 figure.
    pub fn new(title: &str) -> Self {
        Self {
            title: title.to_string(),
            items: Vec::new(),
            size: (900, 900),
        }
    }

    /// Changes the pixel size.
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.size = (width.clamp(100, 8000), height.clamp(100, 8000));
        self
    }

    /// A polyline.
    pub fn path(mut self, label: &str, points: &[(f64, f64)], color: Color) -> Self {
        self.items.push(Item::Path {
            label: label.into(),
            points: points.to_vec(),
            color,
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

    /// The `sigma`-ellipse of a covariance.
    pub fn ellipse(
        mut self,
        center: (f64, f64),
        cov: &Matrix2<f64>,
        sigma: f64,
        color: Color,
    ) -> Self {
        self.items.push(Item::Ellipse {
            center,
            cov: *cov,
            sigma,
            color,
        });
        self
    }

    /// A filled axis-aligned rectangle (an obstacle).
    pub fn rect(mut self, min: (f64, f64), max: (f64, f64), color: Color) -> Self {
        self.items.push(Item::Rect { min, max, color });
        self
    }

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
                Item::Ellipse {
                    center, cov, sigma, ..
                } => ellipse_points(*center, cov, *sigma)
                    .into_iter()
                    .for_each(&mut add),
                Item::Rect { min, max, .. } => {
                    add(*min);
                    add(*max);
                }
            }
        }
        if !b.0.is_finite() {
            return (-1.0, 1.0, -1.0, 1.0);
        }
        // Equal aspect: a square window around the data with a 5 % margin.
        let (cx, cy) = ((b.0 + b.1) / 2.0, (b.2 + b.3) / 2.0);
        let half = ((b.1 - b.0).max(b.3 - b.2) / 2.0).max(1e-9) * 1.05;
        (cx - half, cx + half, cy - half, cy + half)
    }

    /// Draws the figure into an SVG file, creating its directory if needed.
    pub fn save_svg(&self, path: impl AsRef<Path>) -> Result<(), PlotError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| PlotError::Io {
                path: name.clone(),
                source,
            })?;
        }
        let err = |e: &dyn std::fmt::Display| PlotError::Draw {
            path: name.clone(),
            message: e.to_string(),
        };
        let (x0, x1, y0, y1) = self.bounds();
        let root = SVGBackend::new(path, self.size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&self.title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(50)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .draw()
            .map_err(|e| err(&e))?;
        let mut labelled = false;
        for it in &self.items {
            match it {
                Item::Rect { min, max, color } => {
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            [*min, *max],
                            color.rgb().filled(),
                        )))
                        .map_err(|e| err(&e))?;
                }
                Item::Path {
                    label,
                    points,
                    color,
                } => {
                    let c = color.rgb();
                    let s = chart
                        .draw_series(LineSeries::new(points.iter().copied(), c))
                        .map_err(|e| err(&e))?;
                    if !label.is_empty() {
                        s.label(label.as_str())
                            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c));
                        labelled = true;
                    }
                }
                Item::Points {
                    label,
                    points,
                    color,
                    size,
                } => {
                    let c = color.rgb();
                    let sz = *size;
                    let s = chart
                        .draw_series(points.iter().map(|&p| Circle::new(p, sz, c.filled())))
                        .map_err(|e| err(&e))?;
                    if !label.is_empty() {
                        s.label(label.as_str())
                            .legend(move |(x, y)| Circle::new((x + 10, y), sz.max(2), c.filled()));
                        labelled = true;
                    }
                }
                Item::Ellipse {
                    center,
                    cov,
                    sigma,
                    color,
                } => {
                    chart
                        .draw_series(LineSeries::new(
                            ellipse_points(*center, cov, *sigma),
                            color.rgb(),
                        ))
                        .map_err(|e| err(&e))?;
                }
            }
        }
        if labelled {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(|e| err(&e))?;
        }
        root.present().map_err(|e| err(&e))?;
        Ok(())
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
    fn writes_an_svg() {
        let dir = std::env::temp_dir().join(format!("khepera-plot-{}", std::process::id()));
        let file = dir.join("t.svg");
        Figure::new("t")
            .path("p", &[(0.0, 0.0), (1.0, 2.0)], Color::BLACK)
            .points("q", &[(0.5, 0.5)], Color::RED, 3)
            .ellipse((0.0, 0.0), &Matrix2::identity(), 1.0, Color::BLUE)
            .rect((0.2, 0.2), (0.4, 0.3), Color::GREY)
            .save_svg(&file)
            .unwrap();
        let text = std::fs::read_to_string(&file).unwrap();
        assert!(text.starts_with("<svg") && text.contains("polyline"));
        std::fs::remove_dir_all(dir).ok();
    }
}
