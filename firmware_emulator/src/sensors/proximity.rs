//! The KiKS proximity model (spec 6.5), with a documented response curve in place of KiKS's
//! neural network.
//!
//! 1. Each sensor casts `rays` rays spread evenly over ±`spread` around its direction, sampled
//!    every `step_mm` out to `range_mm`; the first non-free sample is refined back towards the
//!    surface in 1 mm steps.
//! 2. A ray's inverted distance `x = range − hit` gets KiKS's colour falloff
//!    `x −= 0.5·x·(255 − grey)/255` (a black surface looks up to twice as far).
//! 3. Each ray's signal is [`proximity_curve`] at the effective distance `range − x` (scaled by
//!    100 mm / range, so that a 50 mm Khepera I range compresses the curve), times the
//!    angular sensitivity `cos²(ray angle)`; the sensor's signal is the strongest ray's. The
//!    expected reading is `residual + signal · (1023 − residual)`: 1023 within 8 mm of a white
//!    wall, `residual` with nothing in range.
//! 4. Noise: relative error `q = 0.25 − (v/1000)·0.15`, the value multiplied by `1 + q·u³` or
//!    `1 − 0.9·q·u³` (50/50), clamped to 1023, then mixed with 1 % uniform background noise
//!    `v·0.99 + U(0,1023)·0.01`.

use rand::rngs::StdRng;
use rand::RngExt;

use super::response::proximity_curve;
use super::Mount;
use crate::pose::Pose;
use crate::world::Surroundings;

/// Proximity model parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProximityParams {
    /// Range, mm (Khepera II: 100).
    pub range_mm: f64,
    /// Sample step along a ray, mm (`KIKS_SIM_PROX_STEP`).
    pub step_mm: f64,
    /// Rays per sensor (KiKS: 7).
    pub rays: usize,
    /// Half the fan of rays, degrees (KiKS: 60).
    pub spread_deg: f64,
    /// Reading with nothing in range, before noise (the real robot: "below 100").
    pub residual: f64,
    /// Relative noise near 0 and near 1000 (KiKS: 0.25 and 0.10).
    pub rel_noise: (f64, f64),
    /// Exponent of the uniform draw in the relative noise (KiKS code: 3).
    pub noise_exponent: i32,
    /// Scale of the negative side of the relative noise (`KIKS_PROX_MINRAND`).
    pub negative_scale: f64,
    /// Share of uniform background noise (KiKS: 0.01).
    pub background: f64,
}

impl Default for ProximityParams {
    fn default() -> Self {
        ProximityParams {
            range_mm: 100.0,
            step_mm: 5.0,
            rays: 7,
            spread_deg: 60.0,
            residual: 30.0,
            rel_noise: (0.25, 0.10),
            noise_exponent: 3,
            negative_scale: 0.9,
            background: 0.01,
        }
    }
}

impl ProximityParams {
    /// Distance from (x, y) along angle `a` to the first non-free cell within range, with its
    /// grey; `None` when nothing is within range.
    pub fn cast(&self, world: &impl Surroundings, x: f64, y: f64, a: f64) -> Option<(f64, u8)> {
        let (s, c) = a.sin_cos();
        let step = self.step_mm.max(1.0);
        let samples = (self.range_mm / step).floor() as usize;
        for k in 0..=samples {
            let d = k as f64 * step;
            let grey = world.colour_at(x + d * c, y + d * s);
            if grey == 0 {
                continue;
            }
            // Refine back towards the surface, 1 mm at a time.
            let (mut hit, mut hit_grey) = (d, grey);
            let mut back = d - 1.0;
            while back > d - step && back >= 0.0 {
                let g = world.colour_at(x + back * c, y + back * s);
                if g == 0 {
                    break;
                }
                hit = back;
                hit_grey = g;
                back -= 1.0;
            }
            return Some((hit, hit_grey));
        }
        None
    }

    /// The noise-free reading of the sensor at `mount` on a robot at `pose`.
    pub fn expected(&self, world: &impl Surroundings, pose: Pose, mount: &Mount) -> f64 {
        let (sx, sy) = pose.to_world(mount.x, mount.y);
        if world.clear_within(sx, sy, self.range_mm) {
            return self.residual; // no ray can hit anything
        }
        let base = pose.theta + mount.direction;
        let spread = self.spread_deg.to_radians();
        let n = self.rays.max(1);
        let mut signal = 0.0f64;
        for j in 0..n {
            let offset = if n == 1 {
                0.0
            } else {
                -spread + 2.0 * spread * j as f64 / (n - 1) as f64
            };
            let Some((hit, grey)) = self.cast(world, sx, sy, base + offset) else {
                continue;
            };
            let mut x = (self.range_mm - hit).max(0.0);
            x -= 0.5 * x * f64::from(255 - grey) / 255.0;
            let gain = offset.cos().powi(2);
            // The curve is the Khepera II's (100 mm); a shorter range compresses it.
            let scaled = (self.range_mm - x) * 100.0 / self.range_mm.max(1.0);
            signal = signal.max(gain * proximity_curve(scaled));
        }
        self.residual + signal * (1023.0 - self.residual)
    }

    /// A noisy integer reading from an expected value.
    pub fn noisy(&self, expected: f64, rng: &mut StdRng) -> u16 {
        let (near0, near1000) = self.rel_noise;
        let q = near0 - (expected / 1000.0) * (near0 - near1000);
        let u: f64 = rng.random::<f64>().powi(self.noise_exponent);
        let mut v = if rng.random_bool(0.5) {
            expected * (1.0 + q * u)
        } else {
            expected * (1.0 - self.negative_scale * q * u)
        };
        v = v.min(1023.0);
        v = v * (1.0 - self.background) + rng.random_range(0.0..=1023.0) * self.background;
        v.round().clamp(0.0, 1023.0) as u16
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use crate::pose::Pose;
    use crate::sensors::Sensors;
    use crate::world::World;

    #[test]
    fn saturates_at_a_wall_and_reads_low_in_free_space() {
        let w = World::load("empty").unwrap(); // 650 × 500, walls at x = 0 and x = 650
        let s = Sensors::default();
        // Facing the right wall; sensors 2/3 are about 35 mm ahead of the centre.
        let cases: &[(f64, usize, f64, f64)] = &[
            (650.0 - 36.0 - 5.0, 2, 1000.0, 1023.0),
            (650.0 - 36.0 - 20.0, 2, 380.0, 520.0),
            (325.0, 2, 30.0, 30.0),
            (325.0, 0, 30.0, 30.0),
        ];
        for &(x, sensor, lo, hi) in cases {
            let v = s.proximity_expected(&w, Pose::new(x, 250.0, 0.0))[sensor];
            assert!(
                v >= lo - 1e-9 && v <= hi + 1e-9,
                "x {x} sensor {sensor}: {v}"
            );
        }
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        for _ in 0..50 {
            let free = s.proximity(&w, Pose::new(325.0, 250.0, 0.0), &mut rng);
            assert!(free.iter().all(|&v| v < 100), "{free:?}");
            let near = s.proximity(&w, Pose::new(650.0 - 38.0, 250.0, 0.0), &mut rng);
            assert!(near[2] > 900 && near[3] > 900, "{near:?}");
        }
    }

    /// The world without the free-space shortcut.
    struct NoShortcut(World);

    impl crate::world::Surroundings for NoShortcut {
        fn colour_at(&self, x: f64, y: f64) -> u8 {
            self.0.colour_at(x, y)
        }
        fn disc_is_free(&self, x: f64, y: f64, radius: f64) -> bool {
            self.0.disc_is_free(x, y, radius)
        }
    }

    #[test]
    fn the_free_space_shortcut_changes_no_reading() {
        let world = World::load("fig15").unwrap();
        let full = NoShortcut(world.clone());
        let s = Sensors::default();
        let mut shortcuts = 0;
        for i in 0..400 {
            let pose = Pose::new(
                40.0 + (i % 20) as f64 * 37.0,
                40.0 + (i / 20) as f64 * 37.0,
                i as f64 * 0.7,
            );
            let (a, b) = (
                s.proximity_expected(&world, pose),
                s.proximity_expected(&full, pose),
            );
            assert_eq!(a, b, "{pose:?}");
            shortcuts += a.iter().filter(|&&v| v == 30.0).count();
        }
        assert!(shortcuts > 1000, "{shortcuts}");
    }

    #[test]
    fn a_dark_surface_reads_lower_than_a_white_one() {
        let mut cells = vec![0u8; 300 * 300];
        for row in 0..300 {
            cells[row * 300 + 200] = 255;
            cells[row * 300 + 201] = 255;
        }
        let white =
            World::from_cells("w", 300, 300, &cells, vec![], vec![], Pose::default()).unwrap();
        for c in cells.iter_mut().filter(|c| **c != 0) {
            *c = 1;
        }
        let black =
            World::from_cells("b", 300, 300, &cells, vec![], vec![], Pose::default()).unwrap();
        let s = Sensors::default();
        let pose = Pose::new(200.0 - 36.0 - 20.0, 150.0, 0.0);
        let (vw, vb) = (
            s.proximity_expected(&white, pose)[2],
            s.proximity_expected(&black, pose)[2],
        );
        assert!(vb < vw * 0.8, "white {vw}, black {vb}");
    }
}
