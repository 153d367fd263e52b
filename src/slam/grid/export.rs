//! The grid map's files: `map.pgm` + `map.yaml` in the ROS `map_server` format, a `map.png`
//! preview, and the `grid` entry of `map.json` ([`GridFile`]).
//!
//! The image is cropped to the cells observed (plus a margin of [`MARGIN_CELLS`]), row 0 at the
//! top (largest y), one pixel a cell, in map_server's trinary convention: occupied 0 (black),
//! free 254, unknown 205, with `negate: 0`, `occupied_thresh: 0.65`, `free_thresh: 0.196`
//! (map_saver's values), so `p = (255 − pixel) / 255` reads back as the thresholds say. The
//! YAML gives `resolution` in metres per pixel and `origin` (the lower-left pixel's corner, m)
//! in the start frame: x forward at the start, y to its left.

use std::path::Path;

use image::codecs::pnm::{PnmEncoder, PnmSubtype, SampleEncoding};
use image::{ExtendedColorType, GrayImage, ImageEncoder, Luma};

use crate::fastslam::grid::{GridGeometry, OccupancyGrid};
use crate::slam::output::GridFile;

/// Cells of unknown space kept around the observed ones.
pub const MARGIN_CELLS: usize = 3;
/// Pixel of an occupied cell.
pub const OCCUPIED: u8 = 0;
/// Pixel of a free cell.
pub const FREE: u8 = 254;
/// Pixel of an unknown cell.
pub const UNKNOWN: u8 = 205;
/// map_server's occupied threshold.
pub const OCCUPIED_THRESH: f64 = 0.65;
/// map_server's free threshold.
pub const FREE_THRESH: f64 = 0.196;

/// A grid cut down to what was observed, as cell states.
#[derive(Debug, Clone, PartialEq)]
pub struct Cropped {
    /// The cropped grid's geometry (same resolution, moved origin).
    pub geometry: GridGeometry,
    /// Pixels row by row from the top ([`OCCUPIED`], [`FREE`] or [`UNKNOWN`]).
    pub pixels: Vec<u8>,
}

/// The pixel for an occupancy probability.
pub fn pixel(p: f64) -> u8 {
    if p > OCCUPIED_THRESH {
        OCCUPIED
    } else if p < FREE_THRESH {
        FREE
    } else {
        UNKNOWN
    }
}

/// Crops `grid` to its observed cells (or one cell when none is).
pub fn crop(grid: &OccupancyGrid) -> Cropped {
    let g = grid.geometry();
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for iy in 0..g.height {
        for ix in 0..g.width {
            if grid.log_odds(ix, iy) != 0.0 {
                (x0, y0, x1, y1) = (x0.min(ix), y0.min(iy), x1.max(ix), y1.max(iy));
            }
        }
    }
    if x0 == usize::MAX {
        (x0, y0, x1, y1) = (g.width / 2, g.height / 2, g.width / 2, g.height / 2);
    }
    let (x0, y0) = (
        x0.saturating_sub(MARGIN_CELLS),
        y0.saturating_sub(MARGIN_CELLS),
    );
    let x1 = (x1 + MARGIN_CELLS).min(g.width - 1);
    let y1 = (y1 + MARGIN_CELLS).min(g.height - 1);
    let geometry = GridGeometry {
        resolution: g.resolution,
        origin_x: g.origin_x + x0 as f64 * g.resolution,
        origin_y: g.origin_y + y0 as f64 * g.resolution,
        width: x1 - x0 + 1,
        height: y1 - y0 + 1,
    };
    let mut pixels = Vec::with_capacity(geometry.width * geometry.height);
    for iy in (y0..=y1).rev() {
        for ix in x0..=x1 {
            pixels.push(pixel(grid.probability(ix, iy)));
        }
    }
    Cropped { geometry, pixels }
}

impl Cropped {
    fn image(&self) -> GrayImage {
        let (w, h) = (self.geometry.width as u32, self.geometry.height as u32);
        GrayImage::from_fn(w, h, |x, y| Luma([self.pixels[(y * w + x) as usize]]))
    }

    /// The map_server YAML for an image file named `image`.
    pub fn yaml(&self, image: &str) -> String {
        let g = &self.geometry;
        format!(
            "image: {image}\nmode: trinary\nresolution: {}\norigin: [{}, {}, 0.0]\nnegate: 0\noccupied_thresh: {OCCUPIED_THRESH}\nfree_thresh: {FREE_THRESH}\n",
            g.resolution / 1000.0,
            g.origin_x / 1000.0,
            g.origin_y / 1000.0
        )
    }

    /// The state of the cell holding start-frame point `(x, y)` mm: [`OCCUPIED`], [`FREE`] or
    /// [`UNKNOWN`] (also outside the image).
    pub fn at(&self, x: f64, y: f64) -> u8 {
        self.geometry.cell(x, y).map_or(UNKNOWN, |(ix, iy)| {
            self.pixels[(self.geometry.height - 1 - iy) * self.geometry.width + ix]
        })
    }

    /// Writes `map.pgm`, `map.yaml` and `map.png` into `dir`; returns the `map.json` entry.
    pub fn save(&self, dir: &Path, map_bytes_peak: usize) -> Result<GridFile, String> {
        let image = self.image();
        let io = |p: &Path, e: &dyn std::fmt::Display| format!("cannot write {}: {e}", p.display());
        // map_server reads binary PGM (P5), not the PAM (P7) the .pgm extension gets by default.
        let pgm = dir.join("map.pgm");
        let file = std::fs::File::create(&pgm).map_err(|e| io(&pgm, &e))?;
        PnmEncoder::new(std::io::BufWriter::new(file))
            .with_subtype(PnmSubtype::Graymap(SampleEncoding::Binary))
            .write_image(
                image.as_raw(),
                image.width(),
                image.height(),
                ExtendedColorType::L8,
            )
            .map_err(|e| io(&pgm, &e))?;
        let png = dir.join("map.png");
        image.save(&png).map_err(|e| io(&png, &e))?;
        let yaml = dir.join("map.yaml");
        std::fs::write(&yaml, self.yaml("map.pgm")).map_err(|e| io(&yaml, &e))?;
        let count = |v: u8| self.pixels.iter().filter(|&&p| p == v).count();
        Ok(GridFile {
            resolution_mm: self.geometry.resolution,
            origin_mm: [self.geometry.origin_x, self.geometry.origin_y],
            width: self.geometry.width,
            height: self.geometry.height,
            image: "map.pgm".into(),
            yaml: "map.yaml".into(),
            png: "map.png".into(),
            occupied_cells: count(OCCUPIED),
            free_cells: count(FREE),
            map_bytes_peak,
        })
    }

    /// Reads the image `entry` names from `dir` back (for scoring).
    pub fn load(dir: &Path, entry: &GridFile) -> Result<Cropped, String> {
        let path = dir.join(&entry.image);
        let meta = std::fs::metadata(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        if meta.len() > 64 << 20 {
            return Err(format!("{}: larger than 64 MiB", path.display()));
        }
        let img = image::open(&path)
            .map_err(|e| format!("{}: not a map image: {e}", path.display()))?
            .to_luma8();
        if (img.width() as usize, img.height() as usize) != (entry.width, entry.height) {
            return Err(format!(
                "{}: {} × {} pixels, map.json says {} × {}",
                path.display(),
                img.width(),
                img.height(),
                entry.width,
                entry.height
            ));
        }
        let geometry = GridGeometry {
            resolution: entry.resolution_mm,
            origin_x: entry.origin_mm[0],
            origin_y: entry.origin_mm[1],
            width: entry.width,
            height: entry.height,
        };
        geometry.validate()?;
        let pixels = img
            .pixels()
            .map(|p| pixel((255.0 - f64::from(p.0[0])) / 255.0))
            .collect();
        Ok(Cropped { geometry, pixels })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crops_writes_and_reads_back() {
        let mut grid = OccupancyGrid::new(GridGeometry::centred(0.0, 0.0, 500.0, 10.0));
        grid.add_at(105.0, 55.0, 2.0, 3.5);
        grid.add_at(-45.0, -25.0, -2.0, 3.5);
        let c = crop(&grid);
        // Observed cells span x ∈ [-50, 110), y ∈ [-30, 60): 16 × 9 cells, plus the margin.
        assert_eq!((c.geometry.width, c.geometry.height), (16 + 6, 9 + 6));
        assert!(
            (c.geometry.origin_x + 80.0).abs() < 1e-9 && (c.geometry.origin_y + 60.0).abs() < 1e-9
        );
        assert_eq!(
            (c.at(105.0, 55.0), c.at(-45.0, -25.0), c.at(0.0, 0.0)),
            (OCCUPIED, FREE, UNKNOWN)
        );
        assert!(c
            .yaml("map.pgm")
            .contains("resolution: 0.01\norigin: [-0.08, -0.06, 0.0]"));
        let dir = tempfile::tempdir().unwrap();
        let entry = c.save(dir.path(), 7).unwrap();
        assert_eq!((entry.occupied_cells, entry.free_cells), (1, 1));
        let pgm = std::fs::read(dir.path().join("map.pgm")).unwrap();
        assert!(pgm.starts_with(b"P5\n22 15 255\n"), "{:?}", &pgm[..12]);
        let back = Cropped::load(dir.path(), &entry).unwrap();
        assert_eq!(back, c);
        assert!(dir.path().join("map.png").exists() && dir.path().join("map.yaml").exists());
    }
}
