//! Differential-drive kinematics of one tick, with the body colliding with walls.

use rand::rngs::StdRng;
use rand::RngExt;

use super::Robot;
use crate::world::Surroundings;

/// Bisection steps used to find how far a blocked translation can go.
const BISECTIONS: usize = 8;

/// Where one tick's wheel rotations would take the body if nothing were in the way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Intent {
    /// Translation, world frame, mm.
    pub dx: f64,
    /// Translation, world frame, mm.
    pub dy: f64,
    /// Signed length of the translation along the mid-tick heading, mm.
    pub ds: f64,
    /// Rotation, radians.
    pub dtheta: f64,
}

/// The body's free motion for the planned wheel rotations (pulses), with the odometry errors
/// (gain error, and one travel-noise draw per moving wheel when enabled).
pub(crate) fn intend(robot: &Robot, planned: [f64; 2], rng: &mut StdRng) -> Intent {
    let p = robot.params;
    let k = p.units.mm_per_pulse;
    let mut travel = [
        planned[0] * k * (1.0 + p.gain_error[0]),
        planned[1] * k * (1.0 + p.gain_error[1]),
    ];
    if p.travel_noise > 0.0 {
        for t in travel.iter_mut().filter(|t| **t != 0.0) {
            *t *= 1.0 + p.travel_noise * gaussian(rng);
        }
    }
    let dtheta = (travel[1] - travel[0]) / p.units.wheel_base_mm;
    let ds = (travel[0] + travel[1]) / 2.0;
    let heading = robot.pose.theta + dtheta / 2.0;
    Intent {
        dx: ds * heading.cos(),
        dy: ds * heading.sin(),
        ds,
        dtheta,
    }
}

/// What the encoders count when a translation was blocked and only `moved` (0..1) of it was
/// travelled: the spin fully, of the translation `moved` plus 10–20 % of wheel slip (one draw).
pub(crate) fn count_blocked(
    robot: &Robot,
    planned: [f64; 2],
    moved: f64,
    rng: &mut StdRng,
) -> [f64; 2] {
    let p = robot.params;
    let slip = rng.random_range(p.slip.0..=p.slip.1);
    let fraction = (moved + slip).min(1.0);
    let spin = (planned[1] - planned[0]) / 2.0;
    let trans = (planned[0] + planned[1]) / 2.0;
    [trans * fraction - spin, trans * fraction + spin]
}

/// Moves the robot by the planned wheel rotations (pulses); returns what the encoders count.
///
/// The wheel rotation splits into a spin part (the body turns in place, never blocked: the body
/// is a disc) and a translation part. A translation that would put the body into a wall goes as
/// far as it can, then slides along x or y; the encoders count the spin fully, and of the
/// translation the fraction actually travelled plus 10–20 % of wheel slip (KiKS, spec 6.7).
pub(super) fn drive(
    robot: &mut Robot,
    around: &impl Surroundings,
    planned: [f64; 2],
    rng: &mut StdRng,
) -> [f64; 2] {
    let Intent { dx, dy, ds, dtheta } = intend(robot, planned, rng);
    let radius = robot.params.units.body_diameter_mm / 2.0;
    let (x0, y0) = (robot.pose.x, robot.pose.y);
    robot.pose.theta += dtheta;
    robot.collided = false;
    if ds == 0.0 {
        return planned;
    }
    let key = [x0, y0, dx, dy];
    let stuck = robot.blocked == Some(key);
    if !stuck && around.disc_is_free(x0 + dx, y0 + dy, radius) {
        robot.pose.x += dx;
        robot.pose.y += dy;
        robot.blocked = None;
        return planned;
    }
    robot.collided = true;
    let (x, y) = if stuck {
        (x0, y0)
    } else {
        blocked_move(around, (x0, y0), (dx, dy), radius)
    };
    robot.blocked = (x == x0 && y == y0).then_some(key);
    robot.pose.x = x;
    robot.pose.y = y;
    let moved = ((x - x0).powi(2) + (y - y0).powi(2)).sqrt() / ds.abs();
    count_blocked(robot, planned, moved, rng)
}

/// A standard normal draw (Box–Muller).
fn gaussian(rng: &mut StdRng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>(); // (0, 1]
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Where a blocked translation from `from` by `d` ends: as far along it as a disc of `radius`
/// can go, then sliding along x or y for the rest.
pub(crate) fn blocked_move(
    world: &impl Surroundings,
    from: (f64, f64),
    d: (f64, f64),
    radius: f64,
) -> (f64, f64) {
    let ((x0, y0), (dx, dy)) = (from, d);
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..BISECTIONS {
        let mid = (lo + hi) / 2.0;
        if world.disc_is_free(x0 + dx * mid, y0 + dy * mid, radius) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let (mut x, mut y) = (x0 + dx * lo, y0 + dy * lo);
    let (rx, ry) = (dx * (1.0 - lo), dy * (1.0 - lo));
    if world.disc_is_free(x + rx, y, radius) {
        x += rx;
    } else if world.disc_is_free(x, y + ry, radius) {
        y += ry;
    }
    (x, y)
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;
    use crate::pose::Pose;
    use crate::robot::RobotParams;
    use crate::world::World;

    #[test]
    fn travel_noise_spreads_the_pose_but_not_the_counts() {
        let world = World::load("empty").unwrap();
        let mut rng = StdRng::seed_from_u64(2);
        let params = RobotParams {
            travel_noise: 0.05,
            ..RobotParams::default()
        };
        let mut xs = Vec::new();
        for _ in 0..200 {
            let mut r = Robot::new(Pose::new(325.0, 250.0, 0.0), params);
            let c = drive(&mut r, &world, [100.0, 100.0], &mut rng);
            assert_eq!(c, [100.0, 100.0]);
            xs.push(r.pose.x - 325.0);
        }
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let sd = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64).sqrt();
        // 8 mm a tick, each wheel ±5 %: the mean stays, the spread is 8 · 0.05 / √2 ≈ 0.28 mm.
        assert!((mean - 8.0).abs() < 0.1, "{mean}");
        assert!(sd > 0.2 && sd < 0.37, "{sd}");
    }

    #[test]
    fn free_motion_is_exact_and_a_wall_blocks_with_slip() {
        let world = World::load("empty").unwrap();
        let mut rng = StdRng::seed_from_u64(1);
        let start = Pose::new(325.0, 250.0, 0.0);
        let mut r = Robot::new(start, RobotParams::default());
        let c = drive(&mut r, &world, [100.0, 100.0], &mut rng);
        assert_eq!(c, [100.0, 100.0]);
        assert!((r.pose.x - 333.0).abs() < 1e-9 && !r.collided);
        // Against the right wall (x = 650): the body stops at 650 − 35.
        r.pose = Pose::new(614.0, 250.0, 0.0);
        let c = drive(&mut r, &world, [100.0, 100.0], &mut rng);
        assert!(r.collided);
        assert!(r.pose.x <= 615.5 && r.pose.x >= 614.0, "{}", r.pose.x);
        assert!(c[0] < 45.0 && c[0] >= 10.0, "{c:?}");
        // Spinning against the wall is never blocked.
        let c = drive(&mut r, &world, [-50.0, 50.0], &mut rng);
        assert_eq!(c, [-50.0, 50.0]);
    }
}
