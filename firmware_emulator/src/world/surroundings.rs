//! [`Surroundings`]: what the body and the sensors ask of the space around a robot, so that the
//! same motion and sensor models serve a lone robot in a [`World`] and a robot among other
//! moving bodies in a [`Scene`](crate::scene::Scene).

use super::{Grid, World};

/// The space around a robot: colours to see and room to move.
pub trait Surroundings {
    /// The grey level at world point (x, y): 0 = free.
    fn colour_at(&self, x: f64, y: f64) -> u8;
    /// True when a disc of `radius` mm centred at (x, y) touches nothing.
    fn disc_is_free(&self, x: f64, y: f64, radius: f64) -> bool;
    /// True when every point within `radius` of (x, y) is known to be free (a shortcut for the
    /// sensors: `false` is always a correct answer).
    fn clear_within(&self, _x: f64, _y: f64, _radius: f64) -> bool {
        false
    }
}

/// Extra distance between a cell's centre and any point a sample in it can be: a point within
/// `r` of (x, y) lies in a cell whose centre is within `r + CELL_SLACK` of the centre of the
/// cell holding (x, y).
const CELL_SLACK: f64 = std::f64::consts::SQRT_2;

impl Surroundings for World {
    fn colour_at(&self, x: f64, y: f64) -> u8 {
        World::colour_at(self, x, y)
    }

    fn disc_is_free(&self, x: f64, y: f64, radius: f64) -> bool {
        World::disc_is_free(self, x, y, radius)
    }

    fn clear_within(&self, x: f64, y: f64, radius: f64) -> bool {
        self.walls().clear_within(x, y, radius)
            && self.objects().iter().all(|o| {
                let reach = o.radius + radius;
                (o.x - x).powi(2) + (o.y - y).powi(2) > reach * reach
            })
    }
}

/// A world's walls alone ([`World::walls`]): no objects.
#[derive(Debug, Clone, Copy)]
pub struct Walls<'a>(pub(super) &'a Grid);

impl Walls<'_> {
    /// Distance from the cell holding (x, y) to the nearest wall cell, mm (0 outside the grid).
    pub fn clearance(&self, x: f64, y: f64) -> f64 {
        self.0.wall_distance(x, y).unwrap_or(0.0)
    }

    /// The direction away from the nearest walls at (x, y) (a unit vector from the clearance's
    /// gradient over ±`h` mm), `None` where the clearance is flat.
    pub fn away(&self, x: f64, y: f64, h: f64) -> Option<(f64, f64)> {
        let gx = self.clearance(x + h, y) - self.clearance(x - h, y);
        let gy = self.clearance(x, y + h) - self.clearance(x, y - h);
        let norm = gx.hypot(gy);
        (norm > 0.0).then(|| (gx / norm, gy / norm))
    }
}

impl Surroundings for Walls<'_> {
    fn colour_at(&self, x: f64, y: f64) -> u8 {
        self.0.colour_at(x, y)
    }

    fn disc_is_free(&self, x: f64, y: f64, radius: f64) -> bool {
        self.0.disc_is_free(x, y, radius)
    }

    fn clear_within(&self, x: f64, y: f64, radius: f64) -> bool {
        self.clearance(x, y) > radius + CELL_SLACK
    }
}
