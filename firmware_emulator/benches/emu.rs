//! Criterion benches (short): IR sensor evaluations (1 ray vs 7 rays), the firmware handler
//! (a trivial command vs N), and round trips over a real pty with pacing off (B vs N).
//! `khepera-emu bench` prints p50/p99 and commands/s for the pty round trip.

use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use khepera_emulator::bench::{self, PtyClient};
use khepera_emulator::firmware::{Firmware, FirmwareConfig};
use khepera_emulator::sensors::Sensors;
use khepera_emulator::shell;
use khepera_emulator::World;
use rand::SeedableRng;

fn ir(c: &mut Criterion) {
    let world = World::load("fig15").unwrap();
    let pose = world.start();
    let mut g = c.benchmark_group("ir_reading_8_sensors");
    for rays in [1usize, 7] {
        let mut sensors = Sensors::default();
        sensors.proximity.rays = rays;
        let mut rng = rand::rngs::StdRng::seed_from_u64(1);
        g.bench_function(format!("{rays}_rays"), |b| {
            b.iter(|| sensors.proximity(&world, pose, &mut rng))
        });
    }
    g.finish();
}

fn firmware(c: &mut Criterion) {
    let mut fw = Firmware::new(World::load("fig15").unwrap(), FirmwareConfig::default(), 1);
    let mut g = c.benchmark_group("firmware_handle_line");
    for command in ["B", "N", "H"] {
        g.bench_function(command, |b| b.iter(|| fw.handle_line(command)));
    }
    g.finish();
}

fn pty(c: &mut Criterion) {
    let (path, server) = bench::serve_in_background(World::load("fig15").unwrap()).unwrap();
    let mut client = PtyClient::open(&path).unwrap();
    client.sync().unwrap();
    let mut g = c.benchmark_group("pty_round_trip");
    for command in ["B", "N"] {
        g.bench_function(command, |b| b.iter(|| client.ask(command).unwrap()));
    }
    g.finish();
    shell::request_stop();
    let _ = server.join();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(30)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1));
    targets = ir, firmware, pty
}
criterion_main!(benches);
