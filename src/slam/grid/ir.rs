//! The Khepera's eight IR proximity sensors as a grid-SLAM sensor ([`GridSensor`]).
//!
//! **Geometry** (spec 4.2): the sensors sit on the body circle, 1 mm outside a 70 mm body, at
//! KiKS's placement angles, pointing in KiKS's directions. Each sensor sees a wide cone (about
//! 120°, spec 4.3): it is modelled by [`IrBeams::rays`] rays spread over ±[`IrBeams::spread_deg`],
//! each with the angular sensitivity `g = cos²(offset)`.
//!
//! **Forward model** (the likelihood): along each ray the particle's map is cast to its first
//! occupied cell at distance `d`; the sensor's signal is the strongest ray's `g · f(d)`, `f` the
//! white-paper response (spec 4.3: 1023 at 8 mm, 450 at 20 mm, … the residual at 100 mm), and
//! the expected reading `residual + signal · (1023 − residual)`. The reading is scored against it
//! with a Gaussian whose deviation grows with the value (`sigma_counts + sigma_relative · v`),
//! mixed with a small uniform share (spikes, other robots, the model's own errors). A ray that
//! meets a cell not yet known free before any occupied one could have seen anything up to it:
//! the expected reading is then an interval (the known hits' signal up to what an obstacle at
//! that cell would give), a reading inside it scores as one deviation off, outside it by its
//! distance to the interval plus that deviation. So a particle is judged only on what its map
//! knows, and moving into unmapped space is neither rewarded nor punished.
//!
//! **Inverse model** (the map update): a signal `s` says that no ray can have an obstacle closer
//! than `f⁻¹(s / g)`, so every ray is free up to there; the obstacle that gave `s` lies at that
//! distance on one of the rays (an arc), so the arc's cells get occupied evidence, the central
//! rays most. A reading at the residual (nothing seen, "0" on a robot whose ambient light is
//! subtracted exactly) is free space along every ray out to where an obstacle would have been
//! detected. Unknown cells count as free in the forward model, so a new wall costs every particle
//! alike.

use crate::fastslam::grid::{to_world, update_ray, GridSensor, LogOdds, OccupancyGrid};
use crate::fastslam::Pose;
use khepera_protocol::units::ir_mounts;

use crate::slam::sensor::{AveragedReading, SENSORS};

/// The white-paper response and its inverse (spec 4.3), shared with the emulator and the ROS 2
/// node: the signal at a distance as a share of the curve's span, and the distance of a signal.
pub use khepera_protocol::units::{
    proximity_distance_for as distance_for, proximity_signal_at as signal_at,
};

/// One sensor's mounting in the robot frame (the protocol crate's, shared with every side).
pub use khepera_protocol::units::IrMount as Mount;

/// The eight IR sensors as a grid-SLAM sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct IrBeams {
    /// The sensors' mountings, in N-reply order.
    pub mounts: [Mount; SENSORS],
    /// Rays per sensor.
    pub rays: usize,
    /// Half the cone, degrees.
    pub spread_deg: f64,
    /// Farthest distance cast, mm (the response reaches the residual there).
    pub range_mm: f64,
    /// The reading with nothing in range (the emulator's default: 30; a real robot: "below 100").
    pub residual: f64,
    /// Counts above the residual from which a reading is taken as an obstacle.
    pub detect_counts: f64,
    /// The likelihood's deviation: constant part, counts.
    pub sigma_counts: f64,
    /// The likelihood's deviation: part proportional to the expected reading.
    pub sigma_relative: f64,
    /// Share of readings the map cannot explain (uniform over 0..1023).
    pub outliers: f64,
    /// Rays whose sensitivity `g` is below this get no occupied evidence (only free space).
    pub hit_min_gain: f64,
    /// Cells with log-odds above this are obstacles for the forward model (1.0: more than one
    /// hit's worth of evidence). A sensor's strongest ray need not be its axis (a diagonal
    /// sensor along a wall sees it best 40° off axis), so a single hit on the axis may lie in
    /// front of the surface; only cells that several readings agree on shadow what lies behind.
    pub occupied: f32,
    /// Cells with log-odds below this are known free (the forward model casts through them).
    pub known_free: f32,
    /// Free space stops this far short of the distance a signal gives, mm (the reading's noise).
    pub free_margin_mm: f64,
    /// The inverse model's log-odds steps.
    pub log_odds: LogOdds,
}

impl Default for IrBeams {
    fn default() -> Self {
        IrBeams::for_body(70.0)
    }
}

impl IrBeams {
    /// The sensors on the circle of a body of `diameter` mm (1 mm outside it, as KiKS), with the
    /// emulator's cone (7 rays over ±60°) and residual (30).
    pub fn for_body(diameter: f64) -> IrBeams {
        let mounts = ir_mounts(diameter);
        IrBeams {
            mounts,
            rays: 7,
            spread_deg: 60.0,
            range_mm: 100.0,
            residual: 30.0,
            detect_counts: 20.0,
            sigma_counts: 6.0,
            sigma_relative: 0.12,
            outliers: 0.02,
            hit_min_gain: 0.95,
            free_margin_mm: 0.0,
            known_free: -0.2,
            occupied: 1.0,
            log_odds: LogOdds::default(),
        }
    }

    /// The rays of one sensor: `(offset from its direction, rad; sensitivity g)`.
    fn ray_offsets(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        let n = self.rays.max(1);
        let spread = self.spread_deg.to_radians();
        (0..n).map(move |j| {
            let offset = if n == 1 {
                0.0
            } else {
                -spread + 2.0 * spread * j as f64 / (n - 1) as f64
            };
            (offset, offset.cos().powi(2))
        })
    }

    /// The noise-free reading of sensor `i` at `pose` in `map`, as the interval `(low, high)`:
    /// `low` from the occupied cells alone, `high` with an obstacle in every cell not known free.
    pub fn expected(&self, map: &OccupancyGrid, pose: &Pose, i: usize) -> (f64, f64) {
        let m = &self.mounts[i];
        let from = to_world(pose, m.x, m.y);
        let base = pose.theta + m.direction;
        let (mut low, mut high) = (0.0f64, 0.0f64);
        for (offset, g) in self.ray_offsets() {
            let cast = map.cast_known(
                from,
                base + offset,
                self.range_mm,
                self.occupied,
                self.known_free,
            );
            let hit = cast.hit.map_or(0.0, |d| g * signal_at(d));
            let unknown = cast.unknown.map_or(0.0, |d| g * signal_at(d));
            low = low.max(hit);
            high = high.max(hit.max(unknown));
        }
        let reading = |s: f64| self.residual + s * (1023.0 - self.residual);
        (reading(low), reading(high))
    }

    fn signal_of(&self, reading: f64) -> f64 {
        ((reading - self.residual) / (1023.0 - self.residual)).clamp(0.0, 1.0)
    }
}

impl GridSensor for IrBeams {
    type Reading = AveragedReading;

    fn log_likelihood(&self, map: &OccupancyGrid, pose: &Pose, reading: &AveragedReading) -> f64 {
        let norm = 1.0 / std::f64::consts::TAU.sqrt();
        (0..SENSORS)
            .map(|i| {
                let (low, high) = self.expected(map, pose, i);
                let v = reading.values[i];
                let nearest = v.clamp(low, high);
                let sigma = self.sigma_counts + self.sigma_relative * nearest;
                let z = (v - nearest) / sigma;
                let uncertain = if high > low + 1e-9 { 1.0 } else { 0.0 };
                let p = (1.0 - self.outliers) * norm / sigma * (-0.5 * (z * z + uncertain)).exp()
                    + self.outliers / 1023.0;
                p.ln()
            })
            .sum()
    }

    fn integrate(&self, map: &mut OccupancyGrid, pose: &Pose, reading: &AveragedReading) {
        let detect = self.signal_of(self.residual + self.detect_counts);
        for (i, m) in self.mounts.iter().enumerate() {
            let from = to_world(pose, m.x, m.y);
            let base = pose.theta + m.direction;
            let s = self.signal_of(reading.values[i]);
            let seen = s >= detect;
            for (offset, g) in self.ray_offsets() {
                let angle = base + offset;
                if seen {
                    // No obstacle on this ray closer than the distance that would give s.
                    let d = distance_for(s / g).min(self.range_mm);
                    let hit = g >= self.hit_min_gain;
                    let free = (d - self.free_margin_mm - 0.5 * map.geometry().resolution).max(0.0);
                    update_ray(map, from, angle, free, false, 1.0, &self.log_odds);
                    if hit {
                        // The forward model casts to where a ray enters an occupied cell: the
                        // cell is the one just past `d`.
                        let d = d + 0.5 * map.geometry().resolution;
                        let (sn, cs) = angle.sin_cos();
                        map.add_at(
                            from.0 + d * cs,
                            from.1 + d * sn,
                            (g as f32) * self.log_odds.hit,
                            self.log_odds.clamp,
                        );
                    }
                } else {
                    // Nothing seen: free out to where an obstacle would have been detected.
                    let d = distance_for(detect / g).min(self.range_mm);
                    update_ray(map, from, angle, d, false, 1.0, &self.log_odds);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fastslam::grid::GridGeometry;

    #[test]
    fn a_wall_ahead_is_mapped_and_explains_the_reading() {
        let ir = IrBeams::default();
        let geometry = GridGeometry::centred(0.0, 0.0, 300.0, 5.0);
        let mut map = OccupancyGrid::new(geometry);
        // A wall across x = 55..60, free space before it: sensors 2 and 3 (x ≈ 35 mm) are
        // ≈ 20 mm from it.
        for k in -40..40 {
            let y = f64::from(k) * 5.0;
            map.add_at(58.0, y, 3.0, 3.5);
            for x in (-59..12).map(|i| f64::from(i) * 5.0 - 2.5) {
                map.add_at(x, y, -1.0, 3.5);
            }
        }
        let pose = Pose::new(0.0, 0.0, 0.0);
        let (front, high) = ir.expected(&map, &pose, 2);
        assert!(
            front > 350.0 && front < 500.0 && (high - front).abs() < 1e-9,
            "{front}"
        );
        assert_eq!(ir.expected(&map, &pose, 6), (ir.residual, ir.residual));
        // Unknown space ahead: anything up to saturation could be there.
        let unknown = OccupancyGrid::new(geometry);
        assert_eq!(ir.expected(&unknown, &pose, 2), (ir.residual, 1023.0));
        let mut values = [ir.residual; SENSORS];
        values[2] = front;
        values[3] = ir.expected(&map, &pose, 3).0;
        let reading = AveragedReading::from_values(values, 1);
        // The reading is likelier where it was taken than 10 mm closer to or farther from the wall.
        let ll = |x: f64| ir.log_likelihood(&map, &Pose::new(x, 0.0, 0.0), &reading);
        assert!(ll(0.0) > ll(10.0) && ll(0.0) > ll(-10.0));
        // Mapped on an empty grid: the wall's cells occupied, the gap free, behind unknown.
        let mut fresh = OccupancyGrid::new(geometry);
        for _ in 0..3 {
            ir.integrate(&mut fresh, &pose, &reading);
        }
        // Sensor 2's axis meets the wall at y ≈ 11.6 mm.
        let wall = fresh.log_odds_at(57.0, 11.6);
        assert!(wall > 0.0, "wall {wall}");
        assert!(fresh.log_odds_at(45.0, 11.6) < 0.0 && fresh.log_odds_at(80.0, 11.6) == 0.0);
        assert!(
            fresh.log_odds_at(-80.0, 0.0) < 0.0,
            "free space behind the robot"
        );
    }
}
