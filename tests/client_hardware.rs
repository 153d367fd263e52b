//! Hardware test: the safe conformance suite against a real robot, run only when
//! `KHEPERA_HARDWARE_PORT` names its port (and `KHEPERA_HARDWARE_BAUD` its rate, default 9600),
//! e.g. `KHEPERA_HARDWARE_PORT=/dev/ttyUSB0 cargo test --test client_hardware -- --ignored --nocapture`.
//! It is ignored by default, so a run without a robot lists it as ignored, never as passed; run
//! with `--ignored` and no port set, it fails and says what to set. It never moves the robot.

use khepera::client::{conformance, open_serial, ClientConfig};

#[test]
#[ignore = "needs a real robot: set KHEPERA_HARDWARE_PORT and run with --ignored"]
fn safe_conformance_on_a_real_robot() {
    let port = std::env::var_os("KHEPERA_HARDWARE_PORT")
        .expect("set KHEPERA_HARDWARE_PORT to the robot's serial port (e.g. /dev/ttyUSB0)");
    let baud = std::env::var("KHEPERA_HARDWARE_BAUD")
        .ok()
        .and_then(|b| b.parse().ok())
        .unwrap_or(9600);
    let mut robot = open_serial(&port, baud, ClientConfig::default())
        .unwrap_or_else(|e| panic!("{}: {e}", port.to_string_lossy()));
    let options = conformance::Options {
        safe: true,
        ..conformance::Options::default()
    };
    let results = conformance::run(&mut robot, &options, |r| eprintln!("{}", r.line()));
    let failed: Vec<String> = results
        .iter()
        .filter(|r| !r.passed)
        .map(|r| r.line())
        .collect();
    assert!(failed.is_empty(), "{failed:#?}");
}
