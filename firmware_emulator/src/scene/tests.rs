//! The scene's physics and sensing, in process.

use super::*;
use crate::time::MS;
use crate::world::test_world as arena;

fn scene(world: World, robots: usize) -> Scene {
    Scene::new(world, FirmwareConfig::default(), robots, 11).unwrap()
}

fn proximity(s: &mut Scene, k: usize) -> Vec<u16> {
    let reply = String::from_utf8(s.handle_line(k, "N")).unwrap();
    reply
        .trim_end()
        .trim_start_matches("n,")
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect()
}

#[test]
fn two_robots_head_on_stop_at_contact_and_see_each_other() {
    // 600 × 300 mm; robot 1 at column 150 facing +x (0°... −360), robot 2 at column 450 facing −x.
    let mut s = scene(arena(300, 600, &[(150, 150, -360), (150, 450, -180)]), 2);
    let before = [proximity(&mut s, 0), proximity(&mut s, 1)];
    assert!(before.iter().flatten().all(|&v| v < 100), "{before:?}");
    for k in 0..2 {
        assert_eq!(s.handle_line(k, "D,5,5"), b"d\r\n");
    }
    s.advance_to(6000 * MS); // 40 mm/s each: they meet after about 2.9 s
    let (a, b) = (s.firmware(0).pose(), s.firmware(1).pose());
    let gap = (b.x - a.x).hypot(b.y - a.y);
    assert!((70.0..70.5).contains(&gap), "gap {gap}");
    assert!(
        (a.x + b.x - 601.0).abs() < 0.5,
        "met in the middle: {a:?} {b:?}"
    );
    assert!(s.firmware(0).robot().collided && s.firmware(1).robot().collided);
    for k in 0..2 {
        let n = proximity(&mut s, k);
        // A robot's body is grey 120 (KiKS): at contact it reads about 330, not 1023.
        assert!(n[2] > 250 && n[3] > 250, "robot {} front: {n:?}", k + 1);
        assert!(n[6] < 100 && n[7] < 100, "robot {} back: {n:?}", k + 1);
        // The wheels slip against the other robot: the counters run ahead of the travel.
        let counted = f64::from(s.firmware(k).counters()[0]) * 0.08;
        assert!(counted > 125.0, "robot {} counted {counted} mm", k + 1);
    }
}

#[test]
fn a_robot_pushes_a_ball_along_a_wall_and_the_ball_stops_at_the_end_wall() {
    // 700 × 200 mm. Ball (3) with its centre 33 mm above the bottom wall, the robot behind it
    // driving along +x, 36 mm above the wall: the ball runs along the wall to the right wall.
    let mut s = scene(
        arena(200, 700, &[(200 - 33, 150, 3), (200 - 36, 70, -360)]),
        1,
    );
    let ball0 = s.objects()[0];
    assert_eq!(ball0.kind, ObjectKind::Ball);
    s.handle_line(0, "D,10,10");
    let mut ys = Vec::new();
    for step in 1..=100 {
        s.advance_to(step * 100 * MS);
        let (o, p) = (s.objects()[0], s.firmware(0).pose());
        assert!(
            (o.x - p.x).hypot(o.y - p.y) >= 67.0 - 1e-6,
            "overlap at {step}"
        );
        // Wall cells' centres are at y ≤ −0.5 and x ≥ 700.5 (32 mm from the centre at most).
        assert!(o.y > 31.49 && o.x < 668.6, "ball in a wall: {o:?}");
        ys.push(o.y);
    }
    let ball = s.objects()[0];
    assert!(ball.x > 700.0 - 34.0, "pushed to the end wall: {ball:?}");
    assert!(
        ys.iter().all(|y| (y - ball0.y).abs() < 3.0),
        "along the wall: {ys:?}"
    );
    assert!(ball.at_rest(), "{ball:?}");
    let robot = s.firmware(0).pose();
    // Pressing on a ball held by the end wall, the robot slides off it, never through it.
    assert!(robot.x < ball.x, "the robot stays behind it: {robot:?}");
    // The robot's front sensors see the ball where it is now (dark, grey 25: a weak echo,
    // KiKS's colour falloff), well above the free-space residual of about 30.
    let n = proximity(&mut s, 0);
    assert!(n[2] > 60 && n[3] > 60, "{n:?}");
}

#[test]
fn a_lone_robot_in_a_scene_draws_exactly_what_a_lone_firmware_does() {
    let config = FirmwareConfig {
        robot: crate::robot::RobotParams {
            travel_noise: 0.02,
            ..Default::default()
        },
        ..Default::default()
    };
    let mut fw = Firmware::new(World::load("fig15").unwrap(), config.clone(), 5);
    let mut s = Scene::new(World::load("fig15").unwrap(), config, 1, 5).unwrap();
    let script = ["D,20,-3", "N", "C,400,900", "N", "H", "D,-10,12", "O", "E"];
    for (i, line) in script.iter().cycle().take(64).enumerate() {
        let t = (i as u64 + 1) * 137 * MS;
        fw.advance_to(t);
        s.advance_to(t);
        assert_eq!(fw.handle_line(line), s.handle_line(0, line), "{i}: {line}");
        assert_eq!(fw.pose(), s.firmware(0).pose(), "{i}");
    }
}

#[test]
fn robots_have_their_own_noise_and_the_same_seed_replays() {
    let run = || {
        let mut s = scene(World::load("fig15").unwrap(), 3);
        let mut out = Vec::new();
        for k in 0..3 {
            s.handle_line(k, "D,6,-6");
        }
        s.advance_to(500 * MS);
        for k in 0..3 {
            out.push(proximity(&mut s, k));
        }
        out
    };
    let (a, b) = (run(), run());
    assert_eq!(a, b);
    assert_ne!(a[1], a[2], "robots 2 and 3 draw their own noise");
    assert_eq!(robot_seed(11, 0), 11);
    assert_ne!(robot_seed(11, 1), robot_seed(11, 2));
}
