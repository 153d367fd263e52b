//! The built-in worlds are defined twice, by necessity: in the emulator (what the robot moves in)
//! and in the client (what `khepera score` and the plots score against, without the emulator
//! crate). This checks the two agree, world by world, through the emulator's own obstacles
//! export (what `khepera-emu --truth` writes).

use khepera::slam::world::{builtin_names, Obstacle, World};
use khepera_emulator::world::{World as EmulatedWorld, BUILTIN_NAMES};

#[test]
fn the_client_and_the_emulator_know_the_same_builtin_worlds() {
    let client: Vec<&str> = builtin_names().collect();
    assert_eq!(client, BUILTIN_NAMES.to_vec());
}

#[test]
fn every_builtin_world_has_the_same_size_obstacles_and_start_on_both_sides() {
    for name in BUILTIN_NAMES {
        let emulated = EmulatedWorld::load(name).expect("the emulator's built-in world");
        let export = serde_json::to_string(&emulated.export()).expect("export as JSON");
        let seen_by_emulator = World::from_export_json(&export).expect("the client reads it");
        let client = World::builtin(name).expect("the client's built-in world");
        assert_eq!(
            (client.width_mm, client.height_mm),
            (seen_by_emulator.width_mm, seen_by_emulator.height_mm),
            "{name}"
        );
        assert_eq!(
            in_reading_order(client.obstacles),
            in_reading_order(seen_by_emulator.obstacles),
            "{name}"
        );
        let (cx, cy, ch) = client.start.expect("a start");
        let (ex, ey, eh) = seen_by_emulator.start.expect("a start");
        assert!((cx - ex).abs() < 1e-9 && (cy - ey).abs() < 1e-9, "{name}");
        let turn = (ch - eh).rem_euclid(std::f64::consts::TAU);
        assert!(
            turn.min(std::f64::consts::TAU - turn) < 1e-9,
            "{name}: {ch} against {eh}"
        );
    }
}

/// The obstacles ordered by their first rectangle's corner (the two sides list them in their
/// own orders).
fn in_reading_order(mut obstacles: Vec<Obstacle>) -> Vec<Obstacle> {
    let corner = |o: &Obstacle| o.rects.first().map(|r| (r.x_min, r.y_min));
    obstacles.sort_by(|a, b| corner(a).partial_cmp(&corner(b)).expect("finite corners"));
    obstacles
}
