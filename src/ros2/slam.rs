//! `khepera slam --ros2`: the run live, as RViz or Foxglove show it (what `particles.svg` shows).
//!
//! Frames: `map` is the SLAM frame (the robot's start pose at the origin, x forward at the
//! start), `odom` the encoders' dead reckoning, `base_link` the robot. Each step publishes
//! `map` → `odom` (the filter's correction) and `odom` → `base_link` on `tf`, `slam/pose`
//! (`PoseWithCovarianceStamped`, the particles' weighted mean and spread), `slam/particles`
//! (`PoseArray`) and `slam/landmarks` (`MarkerArray`: the best particle's landmarks, each a
//! flat ellipse at 2σ of its covariance). `slam/obstacles` (latched) holds the `--world`'s
//! obstacles moved into `map` through the world's start pose, for comparison. With the grid
//! mapper, `map` (`nav_msgs/OccupancyGrid`, latched) is the best particle's grid after each step.

use khepera_protocol::RobotUnits;
use nalgebra::{Matrix2, SymmetricEigen};

use crate::fastslam::grid::OccupancyGrid;
use crate::slam::controller::StepView;
use crate::slam::mapper::Mapper;
use crate::slam::world::World;

use super::error::Result;
use super::msg::{
    self, viz, ColorRGBA, Covariance, Header, MapMetaData, Marker, MarkerArray, Point, Pose,
    PoseArray, PoseWithCovariance, PoseWithCovarianceStamped, TFMessage, Time, Vector3,
};
use super::node::{Ros2Node, TopicPublisher};
use super::odometry::{Odometry, UNMEASURED};
use super::qos;
use super::readings::{transform, Frames};

/// The SLAM frame.
pub const MAP_FRAME: &str = "map";

/// Height of the obstacle boxes, m (for a 3-D view).
const OBSTACLE_HEIGHT_M: f64 = 0.05;

/// Publishes a SLAM run.
pub struct SlamPublisher {
    tf: TopicPublisher<TFMessage>,
    pose: TopicPublisher<PoseWithCovarianceStamped>,
    particles: TopicPublisher<PoseArray>,
    landmarks: TopicPublisher<MarkerArray>,
    obstacles: TopicPublisher<MarkerArray>,
    map: Option<TopicPublisher<msg::OccupancyGrid>>,
    odometry: Odometry,
    frames: Frames,
    start: std::time::Instant,
}

fn colour(r: f32, g: f32, b: f32, a: f32) -> ColorRGBA {
    ColorRGBA { r, g, b, a }
}

fn marker(
    stamp: Time,
    ns: &str,
    id: i32,
    kind: i32,
    pose: Pose,
    scale: Vector3,
    color: ColorRGBA,
) -> Marker {
    Marker {
        header: Header::new(stamp, MAP_FRAME),
        ns: ns.into(),
        id,
        r#type: kind,
        action: viz::ADD,
        pose,
        scale,
        color,
        ..Marker::default()
    }
}

fn delete_all(stamp: Time, ns: &str) -> Marker {
    Marker {
        header: Header::new(stamp, MAP_FRAME),
        ns: ns.into(),
        action: viz::DELETEALL,
        pose: Pose::planar(0.0, 0.0, 0.0),
        ..Marker::default()
    }
}

/// A covariance ellipse (mm²) as sphere scale and yaw: diameters at `k` σ, m.
pub fn ellipse(cov: &Matrix2<f64>, k: f64) -> (f64, f64, f64) {
    let sym = (cov + cov.transpose()) * 0.5;
    let eig = SymmetricEigen::new(sym);
    let (i, j) = if eig.eigenvalues[0] >= eig.eigenvalues[1] {
        (0, 1)
    } else {
        (1, 0)
    };
    let major = eig.eigenvectors.column(i);
    let d = |l: f64| 2.0 * k * l.max(0.0).sqrt() / 1000.0;
    (
        d(eig.eigenvalues[i]),
        d(eig.eigenvalues[j]),
        major[1].atan2(major[0]),
    )
}

impl SlamPublisher {
    /// Creates the topics on `node` (`map` too when `grid`: the run maps an occupancy grid).
    pub fn create(node: &mut Ros2Node, grid: bool) -> Result<SlamPublisher> {
        let map = if grid {
            Some(node.publisher("map", &qos::latched())?)
        } else {
            None
        };
        Ok(SlamPublisher {
            tf: node.publisher("tf", &qos::tf())?,
            pose: node.publisher("slam/pose", &qos::reliable())?,
            particles: node.publisher("slam/particles", &qos::reliable())?,
            landmarks: node.publisher("slam/landmarks", &qos::reliable())?,
            obstacles: node.publisher("slam/obstacles", &qos::latched())?,
            map,
            odometry: Odometry::new(RobotUnits::KHEPERA_II),
            frames: Frames::default(),
            start: std::time::Instant::now(),
        })
    }

    /// The world's obstacles (boxes and cylinders) and its border, in `map`.
    pub fn publish_world(&self, world: &World) -> Result<()> {
        let stamp = Time::now();
        let (sx, sy, sh) = world.start.unwrap_or((0.0, 0.0, 0.0));
        let (s, c) = (-sh).sin_cos();
        // World mm → map m: relative to the start pose, rotated by −heading.
        let to_map = |x: f64, y: f64| {
            let (dx, dy) = (x - sx, y - sy);
            ((c * dx - s * dy) / 1000.0, (s * dx + c * dy) / 1000.0)
        };
        let grey = colour(0.5, 0.5, 0.5, 0.8);
        let mut markers = vec![delete_all(stamp, "obstacles")];
        let mut id = 0;
        for o in &world.obstacles {
            for r in &o.rects {
                let (x, y) = to_map((r.x_min + r.x_max) / 2.0, (r.y_min + r.y_max) / 2.0);
                let scale = Vector3 {
                    x: (r.x_max - r.x_min) / 1000.0,
                    y: (r.y_max - r.y_min) / 1000.0,
                    z: OBSTACLE_HEIGHT_M,
                };
                let mut pose = Pose::planar(x, y, -sh);
                pose.position.z = OBSTACLE_HEIGHT_M / 2.0;
                markers.push(marker(
                    stamp,
                    "obstacles",
                    id,
                    viz::CUBE,
                    pose,
                    scale,
                    grey.clone(),
                ));
                id += 1;
            }
            for (cx, cy, radius) in &o.discs {
                let (x, y) = to_map(*cx, *cy);
                let d = 2.0 * radius / 1000.0;
                let mut pose = Pose::planar(x, y, 0.0);
                pose.position.z = OBSTACLE_HEIGHT_M / 2.0;
                let scale = Vector3 {
                    x: d,
                    y: d,
                    z: OBSTACLE_HEIGHT_M,
                };
                markers.push(marker(
                    stamp,
                    "obstacles",
                    id,
                    viz::CYLINDER,
                    pose,
                    scale,
                    grey.clone(),
                ));
                id += 1;
            }
        }
        let corners = [
            (0.0, 0.0),
            (world.width_mm, 0.0),
            (world.width_mm, world.height_mm),
            (0.0, world.height_mm),
            (0.0, 0.0),
        ];
        let mut border = marker(
            stamp,
            "obstacles",
            id,
            viz::LINE_STRIP,
            Pose::planar(0.0, 0.0, 0.0),
            Vector3 {
                x: 0.003,
                y: 0.0,
                z: 0.0,
            },
            grey,
        );
        border.points = corners
            .iter()
            .map(|(x, y)| {
                let (x, y) = to_map(*x, *y);
                Point { x, y, z: 0.0 }
            })
            .collect();
        markers.push(border);
        self.obstacles.publish(MarkerArray { markers })
    }

    /// One step of the run: tf, pose, particles, and landmarks or the grid.
    pub fn publish_step(&mut self, view: &StepView<'_>) -> Result<()> {
        let stamp = Time::now();
        let row = view.row;
        let counters = (row.enc_left as i32, row.enc_right as i32);
        self.odometry
            .update(counters.0, counters.1, self.start.elapsed().as_secs_f64());
        let o = self.odometry.pose();
        let (mx, my, myaw) = (row.x / 1000.0, row.y / 1000.0, row.heading);
        // map → odom = (map → base) · (odom → base)⁻¹.
        let yaw = myaw - o.yaw;
        let (s, c) = yaw.sin_cos();
        let (tx, ty) = (mx - (c * o.x - s * o.y), my - (s * o.x + c * o.y));
        self.tf.publish(TFMessage {
            transforms: vec![
                transform(stamp, MAP_FRAME, &self.frames.odom, tx, ty, yaw),
                transform(stamp, &self.frames.odom, &self.frames.base, o.x, o.y, o.yaw),
            ],
        })?;
        let p = view.mapper.pose_covariance();
        // mm², mm·rad, rad² → m², m·rad, rad².
        let scale = [1e-3, 1e-3, 1.0];
        let mut cov = Covariance::diagonal([0.0, 0.0, UNMEASURED, UNMEASURED, UNMEASURED, 0.0]);
        let idx = [0, 1, 5];
        for (i, a) in idx.iter().enumerate() {
            for (j, b) in idx.iter().enumerate() {
                cov.0[a * 6 + b] = p[(i, j)] * scale[i] * scale[j];
            }
        }
        self.pose.publish(PoseWithCovarianceStamped {
            header: Header::new(stamp, MAP_FRAME),
            pose: PoseWithCovariance {
                pose: Pose::planar(mx, my, myaw),
                covariance: cov,
            },
        })?;
        self.particles.publish(PoseArray {
            header: Header::new(stamp, MAP_FRAME),
            poses: view
                .mapper
                .poses()
                .iter()
                .map(|(q, _)| Pose::planar(q.x / 1000.0, q.y / 1000.0, q.theta))
                .collect(),
        })?;
        let mut markers = vec![delete_all(stamp, "landmarks")];
        let landmarks = match view.mapper {
            Mapper::Landmarks(slam) => slam.best_map(),
            Mapper::Grid(slam) => {
                if let Some(map) = &self.map {
                    map.publish(occupancy_grid(&slam.best_particle().map, stamp))?;
                }
                Vec::new()
            }
        };
        for (id, l) in landmarks {
            let (a, b, angle) = ellipse(&l.cov, 2.0);
            let mut pose = Pose::planar(l.mean.x / 1000.0, l.mean.y / 1000.0, angle);
            pose.position.z = 0.001;
            let scale = Vector3 {
                x: a.max(0.002),
                y: b.max(0.002),
                z: 0.002,
            };
            let id = i32::try_from(id).unwrap_or(i32::MAX);
            markers.push(marker(
                stamp,
                "landmarks",
                id,
                viz::SPHERE,
                pose,
                scale,
                colour(0.9, 0.2, 0.1, 0.6),
            ));
        }
        self.landmarks.publish(MarkerArray { markers })
    }
}

/// The grid as `nav_msgs/OccupancyGrid` in `map`: cropped to the observed cells, row-major from
/// the lower-left cell, each observed cell its occupancy probability in percent, unknown −1.
pub fn occupancy_grid(grid: &OccupancyGrid, stamp: Time) -> msg::OccupancyGrid {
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
        (x0, y0, x1, y1) = (0, 0, 0, 0);
    }
    let mut data = Vec::with_capacity((x1 - x0 + 1) * (y1 - y0 + 1));
    for iy in y0..=y1 {
        for ix in x0..=x1 {
            data.push(if grid.log_odds(ix, iy) == 0.0 {
                -1
            } else {
                (grid.probability(ix, iy) * 100.0).round() as i8
            });
        }
    }
    let metres = |mm: f64| mm / 1000.0;
    msg::OccupancyGrid {
        header: Header::new(stamp, MAP_FRAME),
        info: MapMetaData {
            map_load_time: stamp,
            resolution: metres(g.resolution) as f32,
            width: (x1 - x0 + 1) as u32,
            height: (y1 - y0 + 1) as u32,
            origin: Pose::planar(
                metres(g.origin_x + x0 as f64 * g.resolution),
                metres(g.origin_y + y0 as f64 * g.resolution),
                0.0,
            ),
        },
        data,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ellipses_follow_the_covariance() {
        // σ = 10 mm along x, 5 mm along y: 2σ diameters 40 mm and 20 mm, major axis along x.
        let (a, b, yaw) = ellipse(&Matrix2::new(100.0, 0.0, 0.0, 25.0), 2.0);
        assert!((a - 0.04).abs() < 1e-9 && (b - 0.02).abs() < 1e-9);
        assert!(yaw.sin().abs() < 1e-9);
        // Rotated 90°.
        let (a, _, yaw) = ellipse(&Matrix2::new(25.0, 0.0, 0.0, 100.0), 2.0);
        assert!((a - 0.04).abs() < 1e-9 && yaw.cos().abs() < 1e-9);
    }
}
