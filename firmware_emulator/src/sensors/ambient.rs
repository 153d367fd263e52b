//! The KiKS ambient-light model (spec 6.6): about 500 in the dark, lower towards a lamp.
//!
//! With no light in sight a sensor reads `dark + U(0, dark_spread)` (KiKS: 470 + U(0,20)). For
//! each light with a clear line of sight, at distance `d` and angle `a` off the sensor's axis:
//! `R = R0(d) + F·(500 − R0(d)) + U(−15, 15)` with `F = (1 − cos a)^5` for `a < 90°`, else 1,
//! and `R0` = [`ambient_curve`]. The reading is the minimum over the dark value and all lights.

use rand::rngs::StdRng;
use rand::RngExt;

use super::response::ambient_curve;
use super::Mount;
use crate::pose::Pose;
use crate::world::{Light, Surroundings};

/// Ambient model parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AmbientParams {
    /// Dark reading's lower end (KiKS: 470).
    pub dark: f64,
    /// Spread of the dark reading (KiKS: 20).
    pub dark_spread: f64,
    /// Exponent of the off-axis factor (`KIKS_SIM_LIGHT_FEXP` = 5).
    pub off_axis_exponent: i32,
    /// Half-width of the per-light noise (KiKS: 15).
    pub light_noise: f64,
    /// Step of the line-of-sight test, mm.
    pub sight_step_mm: f64,
}

impl Default for AmbientParams {
    fn default() -> Self {
        AmbientParams {
            dark: 470.0,
            dark_spread: 20.0,
            off_axis_exponent: 5,
            light_noise: 15.0,
            sight_step_mm: 2.0,
        }
    }
}

impl AmbientParams {
    fn visible(
        &self,
        world: &impl Surroundings,
        (x0, y0): (f64, f64),
        (x1, y1): (f64, f64),
    ) -> bool {
        let d = ((x1 - x0).powi(2) + (y1 - y0).powi(2)).sqrt();
        let n = (d / self.sight_step_mm.max(0.5)).ceil() as usize;
        (1..n).all(|k| {
            let t = k as f64 / n as f64;
            world.colour_at(x0 + (x1 - x0) * t, y0 + (y1 - y0) * t) == 0
        })
    }

    /// One noisy reading of the sensor at `mount` on a robot at `pose`, among `lights` seen past
    /// what `sight` holds.
    pub fn reading(
        &self,
        lights: &[Light],
        sight: &impl Surroundings,
        pose: Pose,
        mount: &Mount,
        rng: &mut StdRng,
    ) -> u16 {
        let mut v = self.dark + rng.random_range(0.0..=self.dark_spread);
        let (sx, sy) = pose.to_world(mount.x, mount.y);
        let axis = pose.theta + mount.direction;
        for light in lights {
            let (dx, dy) = (light.x - sx, light.y - sy);
            let d = (dx * dx + dy * dy).sqrt();
            if !self.visible(sight, (sx, sy), (light.x, light.y)) {
                continue;
            }
            let a = crate::pose::wrap_angle(dy.atan2(dx) - axis).abs();
            let f = if a < std::f64::consts::FRAC_PI_2 {
                (1.0 - a.cos()).powi(self.off_axis_exponent)
            } else {
                1.0
            };
            let r0 = ambient_curve(d);
            let r = r0 + f * (500.0 - r0) + rng.random_range(-self.light_noise..=self.light_noise);
            v = v.min(r);
        }
        v.round().clamp(0.0, 1023.0) as u16
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use crate::pose::Pose;
    use crate::sensors::Sensors;
    use crate::world::{Light, World};

    #[test]
    fn dark_is_about_500_and_a_lamp_ahead_reads_low() {
        let cells = vec![0u8; 400 * 400];
        let lit = World::from_cells(
            "lit",
            400,
            400,
            &cells,
            vec![Light { x: 300.0, y: 200.0 }],
            vec![],
            Pose::default(),
        )
        .unwrap();
        let dark =
            World::from_cells("dark", 400, 400, &cells, vec![], vec![], Pose::default()).unwrap();
        let s = Sensors::default();
        let mut rng = rand::rngs::StdRng::seed_from_u64(5);
        let pose = Pose::new(150.0, 200.0, 0.0); // facing the lamp, 150 mm away
        for _ in 0..20 {
            let d = s.ambient(&dark, pose, &mut rng);
            assert!(d.iter().all(|&v| (470..=490).contains(&v)), "{d:?}");
            let l = s.ambient(&lit, pose, &mut rng);
            assert!(l[2] < 250 && l[3] < 250, "front {l:?}");
            assert!(l[6] >= 470, "back {l:?}");
        }
    }
}
