//! Sensors for grid SLAM: the [`GridSensor`] trait the filter is generic over, a ray update
//! helper for inverse sensor models, and [`Rangefinder`], a beam model for range sensors.

use super::super::Pose;
use super::occupancy::{LogOdds, OccupancyGrid};

/// A sensor the grid filter can weigh particles with and map with.
///
/// The filter asks for `log p(z | map, pose)` before it adds `z` to the particle's map
/// ([`integrate`](Self::integrate), an inverse sensor model in log-odds).
pub trait GridSensor {
    /// One reading (e.g. a scan).
    type Reading: ?Sized;

    /// `log p(reading | map, pose)`, up to a constant shared by all particles. Must be finite.
    fn log_likelihood(&self, map: &OccupancyGrid, pose: &Pose, reading: &Self::Reading) -> f64;

    /// Adds the reading to `map` as seen from `pose`.
    fn integrate(&self, map: &mut OccupancyGrid, pose: &Pose, reading: &Self::Reading);
}

/// A point in the robot frame (x forward, y left) moved to the world frame of `pose`.
pub fn to_world(pose: &Pose, x: f64, y: f64) -> (f64, f64) {
    let (s, c) = pose.theta.sin_cos();
    (pose.x + c * x - s * y, pose.y + s * x + c * y)
}

/// The inverse model of one ray: the cells from `from` along `angle` before `distance` are
/// observed free (`weight · miss` each), and when `hit` the cell at `distance` is observed
/// occupied (`weight · hit`).
pub fn update_ray(
    map: &mut OccupancyGrid,
    from: (f64, f64),
    angle: f64,
    distance: f64,
    hit: bool,
    weight: f32,
    odds: &LogOdds,
) {
    let (s, c) = angle.sin_cos();
    let end = (from.0 + distance * c, from.1 + distance * s);
    let end_cell = map.geometry().cell(end.0, end.1).filter(|_| hit);
    let mut free = Vec::new();
    map.trace(from, end, |ix, iy, _| {
        if Some((ix, iy)) != end_cell {
            free.push((ix, iy));
        }
        true
    });
    for (ix, iy) in free {
        map.add(ix, iy, weight * odds.miss, odds.clamp);
    }
    if let Some((ix, iy)) = end_cell {
        map.add(ix, iy, weight * odds.hit, odds.clamp);
    }
}

/// One beam of a range sensor, in the robot frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Beam {
    /// The beam's origin, forward of the robot's centre.
    pub x: f64,
    /// The beam's origin, left of the robot's centre.
    pub y: f64,
    /// Direction, rad, counter-clockwise from the robot's heading.
    pub angle: f64,
    /// The range measured, or `None` when nothing was within the sensor's range.
    pub range: Option<f64>,
}

/// A range sensor (laser, sonar, IR rangefinder) with the beam model of *Probabilistic
/// Robotics* (ch. 6.3): the measured range against the range cast in the particle's map, a
/// Gaussian around it mixed with a uniform share for unexplained readings; a beam with no return
/// is a reading at `max_range`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rangefinder {
    /// The sensor's range.
    pub max_range: f64,
    /// Standard deviation of a measured range.
    pub sigma: f64,
    /// Share of readings the map cannot explain (uniform over the range), 0..1.
    pub random: f64,
    /// The inverse model's log-odds steps.
    pub log_odds: LogOdds,
}

impl Rangefinder {
    fn endpoint(&self, pose: &Pose, beam: &Beam) -> ((f64, f64), f64) {
        (to_world(pose, beam.x, beam.y), pose.theta + beam.angle)
    }
}

impl GridSensor for Rangefinder {
    type Reading = [Beam];

    fn log_likelihood(&self, map: &OccupancyGrid, pose: &Pose, reading: &[Beam]) -> f64 {
        let norm = 1.0 / (self.sigma * std::f64::consts::TAU.sqrt());
        reading
            .iter()
            .map(|beam| {
                let (from, angle) = self.endpoint(pose, beam);
                let expected = map
                    .cast(from, angle, self.max_range, 0.0)
                    .unwrap_or(self.max_range);
                let z = beam.range.unwrap_or(self.max_range).min(self.max_range);
                let e = (z - expected) / self.sigma;
                let p = (1.0 - self.random) * norm * (-0.5 * e * e).exp()
                    + self.random / self.max_range;
                p.max(1e-300).ln()
            })
            .sum()
    }

    fn integrate(&self, map: &mut OccupancyGrid, pose: &Pose, reading: &[Beam]) {
        for beam in reading {
            let (from, angle) = self.endpoint(pose, beam);
            match beam.range {
                Some(r) if r < self.max_range => {
                    update_ray(map, from, angle, r, true, 1.0, &self.log_odds)
                }
                _ => update_ray(map, from, angle, self.max_range, false, 1.0, &self.log_odds),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::occupancy::GridGeometry;
    use super::*;

    #[test]
    fn a_ray_frees_its_path_and_marks_its_end() {
        let geometry = GridGeometry::centred(0.0, 0.0, 100.0, 10.0);
        let mut map = OccupancyGrid::new(geometry);
        let odds = LogOdds::default();
        update_ray(&mut map, (5.0, 5.0), 0.0, 40.0, true, 1.0, &odds);
        // (world x of a cell on the ray, expected sign: -1 free, 1 occupied, 0 unknown)
        let cases = [(5.0, -1), (25.0, -1), (35.0, -1), (45.0, 1), (55.0, 0)];
        for (x, sign) in cases {
            let l = map.log_odds_at(x, 5.0);
            assert_eq!(
                (l > 0.0) as i32 - (l < 0.0) as i32,
                sign,
                "x {x}: log-odds {l}"
            );
        }
        update_ray(&mut map, (5.0, 15.0), 0.0, 40.0, false, 0.5, &odds);
        assert!((map.log_odds_at(45.0, 15.0) - 0.5 * odds.miss).abs() < 1e-6);
    }

    #[test]
    fn the_beam_model_prefers_the_pose_that_explains_the_ranges() {
        let geometry = GridGeometry::centred(0.0, 0.0, 200.0, 5.0);
        let mut map = OccupancyGrid::new(geometry);
        let sensor = Rangefinder {
            max_range: 150.0,
            sigma: 5.0,
            random: 0.05,
            log_odds: LogOdds::default(),
        };
        // A wall at x = 100 seen from the origin, three beams.
        let scan: Vec<Beam> = [-0.3f64, 0.0, 0.3]
            .iter()
            .map(|&a| Beam {
                x: 0.0,
                y: 0.0,
                angle: a,
                range: Some(100.0 / a.cos()),
            })
            .collect();
        for _ in 0..3 {
            sensor.integrate(&mut map, &Pose::new(0.0, 0.0, 0.0), &scan);
        }
        let at = |x: f64| sensor.log_likelihood(&map, &Pose::new(x, 0.0, 0.0), &scan);
        assert!(
            at(0.0) > at(10.0) && at(0.0) > at(-10.0),
            "{} {} {}",
            at(-10.0),
            at(0.0),
            at(10.0)
        );
    }
}
