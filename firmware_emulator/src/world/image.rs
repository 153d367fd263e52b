//! Image worlds (KiKS's TIF arenas, spec 6.3): 8-bit grey, black = floor, any other grey = a wall
//! of that grey. PNG, TIFF and PGM are read; colour images are converted to grey (luma).

use std::path::Path;

use super::{check_size, World, MAX_SIDE_MM};
use crate::error::{EmuError, Result};
use crate::pose::Pose;

/// Largest image file read, bytes.
pub const MAX_IMAGE_BYTES: u64 = 64 * 1024 * 1024;

/// True when the file name says PNG, TIFF or PGM/PNM.
pub fn is_image(path: &Path) -> bool {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    matches!(ext.as_str(), "png" | "tif" | "tiff" | "pgm" | "pnm" | "ppm")
}

/// Reads an image world; the robot starts at the arena centre facing +y unless that is a wall,
/// in which case at the free cell nearest to the centre.
pub fn load(path: &Path) -> Result<World> {
    let fail = |problem: String| EmuError::WorldFile {
        path: path.to_path_buf(),
        problem,
    };
    let bytes = super::read_world_file(path, MAX_IMAGE_BYTES, "image worlds", fail)?;
    let reader = || {
        let mut r = ::image::ImageReader::new(std::io::Cursor::new(&bytes));
        if let Ok(format) = ::image::ImageFormat::from_path(path) {
            r.set_format(format);
        }
        r.with_guessed_format()
            .map_err(|e| fail(format!("cannot read: {e}")))
    };
    let (w, h) = reader()?
        .into_dimensions()
        .map_err(|e| fail(format!("not a readable PNG, TIFF or PGM image: {e}")))?;
    if w as usize > MAX_SIDE_MM || h as usize > MAX_SIDE_MM {
        return Err(fail(format!(
            "image is {w} × {h} pixels; the maximum arena is {MAX_SIDE_MM} × {MAX_SIDE_MM} mm (1 pixel = 1 mm)"
        )));
    }
    let img = reader()?
        .decode()
        .map_err(|e| fail(format!("not a readable PNG, TIFF or PGM image: {e}")))?
        .into_luma8();
    let (width, height) = (img.width() as usize, img.height() as usize);
    check_size(width, height).map_err(|e| fail(e.to_string().replace("world: ", "")))?;
    let cells = img.into_raw();
    let start = free_start(width, height, &cells);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "image".into());
    let world = World::from_cells(name, width, height, &cells, vec![], vec![], start)?;
    super::check_start_free(&world).map_err(|e| fail(e.to_string().replace("world: ", "")))?;
    Ok(world)
}

/// The free cell nearest to the centre whose 35 mm disc is free (the centre if none is).
fn free_start(width: usize, height: usize, cells: &[u8]) -> Pose {
    let centre = Pose::new(
        width as f64 / 2.0,
        height as f64 / 2.0,
        std::f64::consts::FRAC_PI_2,
    );
    let probe = match World::from_cells("probe", width, height, cells, vec![], vec![], centre) {
        Ok(w) => w,
        Err(_) => return centre,
    };
    let radius = 36.0;
    let step = 5usize;
    let max_ring = width.max(height) / step;
    for ring in 0..=max_ring {
        let d = (ring * step) as f64;
        let mut candidates = vec![];
        let n = (ring * 8).max(1);
        for k in 0..n {
            let a = k as f64 / n as f64 * std::f64::consts::TAU;
            candidates.push((centre.x + d * a.cos(), centre.y + d * a.sin()));
        }
        for (x, y) in candidates {
            if probe.disc_is_free(x, y, radius) {
                return Pose::new(x, y, centre.theta);
            }
        }
    }
    centre
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str) -> std::path::PathBuf {
        std::env::temp_dir().join(format!("khepera-emu-image-{}-{name}", std::process::id()))
    }

    #[test]
    fn black_is_floor_and_other_greys_are_walls_in_every_format() {
        let (w, h) = (200u32, 150u32);
        let mut img = ::image::GrayImage::new(w, h);
        for x in 10..20 {
            for y in 0..5 {
                img.put_pixel(x, y, ::image::Luma([100]));
            }
        }
        img.put_pixel(199, 149, ::image::Luma([1]));
        for ext in ["png", "tif", "pgm"] {
            let path = temp(&format!("world.{ext}"));
            img.save(&path).unwrap();
            let world = World::load(path.to_str().unwrap()).unwrap();
            let _ = std::fs::remove_file(&path);
            assert_eq!((world.width_mm(), world.height_mm()), (200, 150), "{ext}");
            // Pixel (x, y) from the top-left is row y + 1, column x + 1.
            let cases = [
                (10.5, 149.5, 100),
                (19.5, 145.5, 100),
                (20.5, 149.5, 0),
                (199.5, 0.5, 1),
            ];
            for (x, y, want) in cases {
                assert_eq!(world.colour_at(x, y), want, "{ext} ({x}, {y})");
            }
            let s = world.start();
            assert!(world.disc_is_free(s.x, s.y, 35.0), "{ext}");
        }
    }
}
