//! Runs FastSLAM on a landmark data set in CSV files: `controls.csv` (`t,v,omega`),
//! `observations.csv` (`t,range,bearing,id`) and, for scoring, `truth.csv` (`t,x,y,theta`).
//!
//! ```sh
//! cargo run -p khepera-fastslam --example csv_slam [DIR] [SEED]
//! ```
//!
//! DIR defaults to this example's `data/` (a simulated square path). The controls are held until
//! the next row and the two streams are stepped in time order ([`merge_by_time`],
//! [`ZeroOrderHold`]); association is known (the id column).

use std::error::Error;
use std::path::{Path, PathBuf};

use khepera_fastslam::rand::{rngs::StdRng, SeedableRng};
use khepera_fastslam::{
    merge_by_time, Association, Config, Event, FastSlam, Observation, Pose, RangeBearing, Unicycle,
    VelocityControl, ZeroOrderHold,
};

/// The numeric rows of a CSV file with the given header.
fn read(path: &Path, header: &str) -> Result<Vec<Vec<f64>>, Box<dyn Error>> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines();
    if lines.next().map(str::trim) != Some(header) {
        return Err(format!("{}: want the header {header}", path.display()).into());
    }
    lines
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            l.split(',')
                .map(|v| v.trim().parse::<f64>())
                .collect::<Result<Vec<f64>, _>>()
                .map_err(|e| format!("{}:{}: {e}", path.display(), i + 2).into())
        })
        .collect()
}

fn main() -> Result<(), Box<dyn Error>> {
    let mut args = std::env::args().skip(1);
    let dir = args.next().map_or_else(
        || PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/data")),
        PathBuf::from,
    );
    let seed: u64 = args.next().map_or(Ok(1), |s| s.parse())?;
    let controls = read(&dir.join("controls.csv"), "t,v,omega")?;
    let observations = read(&dir.join("observations.csv"), "t,range,bearing,id")?;
    let truth = read(&dir.join("truth.csv"), "t,x,y,theta").unwrap_or_default();
    let (Some(first), true) = (controls.first(), observations.iter().all(|r| r.len() == 4)) else {
        return Err("need at least one control, and four columns per observation".into());
    };

    let motion = Unicycle::new(0.3, 0.1); // m/s·√s, rad/s·√s
    let sensor = RangeBearing::from_std(0.3, 0.05); // m, rad
    let config = Config {
        particles: 50,
        association: Association::Known,
        ..Config::default()
    };
    let mut slam = FastSlam::new(motion, sensor, config, Pose::ORIGIN)?;
    let mut rng = StdRng::seed_from_u64(seed);
    println!("seed {seed}");

    let u = |r: &[f64]| VelocityControl {
        v: r[1],
        omega: r[2],
        dt: 0.0,
    };
    let scans: Vec<(f64, Vec<Observation>)> = observations
        .chunk_by(|a, b| a[0] == b[0])
        .map(|scan| {
            let obs = scan
                .iter()
                .map(|r| Observation::with_id(r[1], r[2], r[3] as usize))
                .collect();
            (scan[0][0], obs)
        })
        .collect();
    let mut hold = ZeroOrderHold::new(first[0], u(first), 0.0, f64::INFINITY);
    let (mut sq_err, mut scored, mut next_truth) = (0.0, 0usize, 0usize);
    let stream = merge_by_time(controls.iter().map(|r| (r[0], u(r))), scans);
    for (t, event) in stream {
        hold.advance_to(t, |u| slam.predict(u, &mut rng));
        match event {
            Event::Control(c) => hold.set(c),
            Event::Measurement(obs) => {
                slam.update(&obs, &mut rng);
                while truth.get(next_truth).is_some_and(|r| r[0] <= t) {
                    if truth[next_truth][0] == t {
                        let r = &truth[next_truth];
                        sq_err += (slam.mean_pose().xy() - Pose::new(r[1], r[2], r[3]).xy())
                            .norm_squared();
                        scored += 1;
                    }
                    next_truth += 1;
                }
            }
        }
    }
    let pose = slam.mean_pose();
    println!(
        "final pose ({:.2}, {:.2}, {:.3} rad), {} landmarks",
        pose.x,
        pose.y,
        pose.theta,
        slam.best_map().len()
    );
    if scored > 0 {
        println!(
            "position RMSE at the {scored} scans with truth: {:.3} m",
            (sq_err / scored as f64).sqrt()
        );
    }
    Ok(())
}
