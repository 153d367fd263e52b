//! Hardware test: the safe conformance suite against a real robot, run only when
//! `KHEPERA_HARDWARE_PORT` names its port (and `KHEPERA_HARDWARE_BAUD` its rate, default 9600),
//! e.g. `KHEPERA_HARDWARE_PORT=/dev/ttyUSB0 cargo test --test client_hardware -- --nocapture`.
//! Without the variable it reports that it was skipped. It never moves the robot.

use khepera::client::{conformance, open_serial, ClientConfig};

#[test]
fn safe_conformance_on_a_real_robot() {
    let Some(port) = std::env::var_os("KHEPERA_HARDWARE_PORT") else {
        eprintln!("skipped: set KHEPERA_HARDWARE_PORT to run against a real robot");
        return;
    };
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
