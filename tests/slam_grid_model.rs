//! The grid mapper's IR beam model against the emulator's own sensor model: fig15 rasterised
//! into an occupancy grid, the same poses, the distances the readings stand for compared.

use khepera::fastslam::grid::{GridGeometry, OccupancyGrid};
use khepera::fastslam::Pose;
use khepera::slam::grid::ir::{distance_for, IrBeams};
use khepera_emulator::sensors::Sensors;
use khepera_emulator::World;

#[test]
fn the_beam_model_predicts_the_emulators_readings() {
    let world = World::load("fig15").unwrap();
    let geometry = GridGeometry {
        resolution: 2.0,
        origin_x: -150.0,
        origin_y: -150.0,
        width: 550,
        height: 550,
    };
    let mut grid = OccupancyGrid::new(geometry);
    for iy in 0..geometry.height {
        for ix in 0..geometry.width {
            let (x, y) = geometry.centre(ix, iy);
            let v = if world.colour_at(x, y) != 0 {
                3.0
            } else {
                -3.0
            };
            grid.add(ix, iy, v, 3.5);
        }
    }
    let ir = IrBeams::default();
    let sensors = Sensors::default();
    let signal = |v: f64| (v - ir.residual) / (1023.0 - ir.residual);
    // Poses near fig15's walls and obstacles (800 × 800 mm), facing them at various angles.
    let poses = [
        (60.0, 400.0, 3.0),
        (60.0, 400.0, 2.5),
        (400.0, 290.0, -1.5),
        (740.0, 60.0, 0.3),
        (300.0, 280.0, -0.7),
        (160.0, 380.0, 0.0),
    ];
    let mut compared = 0;
    for (x, y, th) in poses {
        let emu = sensors.proximity_expected(&world, khepera_emulator::Pose::new(x, y, th));
        for (i, &e) in emu.iter().enumerate() {
            let (ours, high) = ir.expected(&grid, &Pose::new(x, y, th), i);
            assert!(
                (high - ours).abs() < 1e-9,
                "a fully known map has no interval"
            );
            if e < ir.residual + 5.0 {
                assert!(
                    ours < ir.residual + 10.0,
                    "({x}, {y}, {th}) sensor {i}: emulator {e}, model {ours}"
                );
                continue;
            }
            // The emulator samples its rays every 5 mm: within 3 mm (and 5 % where the response
            // flattens out) of the distance the reading means.
            let (de, dm) = (distance_for(signal(e)), distance_for(signal(ours)));
            assert!(
                (de - dm).abs() < 3.0 + 0.05 * de,
                "({x}, {y}, {th}) sensor {i}: emulator {e} ({de:.1} mm), model {ours} ({dm:.1} mm)"
            );
            compared += 1;
        }
    }
    assert!(compared >= 20, "{compared}");
}
