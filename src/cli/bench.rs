//! `khepera bench`: the engine's speed on the peers' own workloads (issue 12's table), the
//! filter's own wall time, best of several runs, so a user can compare on their machine.

use clap::Args as ClapArgs;

use super::dataset::default_data;
use khepera::experiments::{bailey, python_robotics, victoria_park, FilterOptions};
use khepera::fastslam::{Algorithm, Association, ResampleMode};

/// Arguments of `khepera bench`.
#[derive(Debug, ClapArgs)]
pub struct Args {
    /// Runs per workload; the best (shortest) filter time is printed.
    #[arg(long, default_value_t = 3)]
    pub runs: usize,
    /// Skip workloads with more particles than this (Bailey at 6,400 takes the longest).
    #[arg(long, default_value_t = 6400)]
    pub max_particles: usize,
    /// Also run Victoria Park (FastSLAM 2.0, 100 particles; the longest workload).
    #[arg(long)]
    pub victoria_park: bool,
    /// Seed of every run.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The directory holding the data sets (`bailey-webmap/`, `victoria-park/`) [default: data
    /// in the working directory or the repository of the executable].
    #[arg(long, value_name = "DIR")]
    pub data: Option<std::path::PathBuf>,
}

/// One workload: name, particles, the work it does (particle-steps), the peer's figure.
struct Row {
    name: String,
    particles: usize,
    steps: usize,
    best_s: f64,
    peer: &'static str,
}

fn best(
    runs: usize,
    mut one: impl FnMut() -> anyhow::Result<(f64, usize)>,
) -> anyhow::Result<(f64, usize)> {
    let mut best = (f64::INFINITY, 0);
    for _ in 0..runs.max(1) {
        let (t, steps) = one()?;
        if t < best.0 {
            best = (t, steps);
        }
    }
    Ok(best)
}

/// Runs `khepera bench`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if !(1..=100).contains(&args.runs) {
        anyhow::bail!("--runs {} is not in 1..=100", args.runs);
    }
    let opts = |particles, algorithm, resample| FilterOptions {
        particles,
        algorithm,
        association: Association::Known,
        resample,
        seed: args.seed,
    };
    let data_set = |name: &str| {
        let dir = match &args.data {
            Some(dir) => dir.join(name),
            None => default_data(name),
        };
        if !dir.is_dir() {
            anyhow::bail!(
                "no data set {name}/ at {}: run from the repository or pass --data DIR, the \
                 directory holding bailey-webmap/ and victoria-park/ (the repository's data/)",
                dir.display()
            );
        }
        Ok(dir)
    };
    let mut rows = Vec::new();
    let sc = bailey::Scenario::load(&data_set("bailey-webmap")?)?;
    let bailey_peer = [
        (
            100,
            "FasterSLAM AVX2 C 0.030-0.046 s; its scalar C 0.16-0.23 s",
        ),
        (1000, "FasterSLAM AVX2 C 0.38 s"),
        (6400, "FasterSLAM AVX2 C 4.8 s"),
    ];
    for (m, peer) in bailey_peer {
        if m > args.max_particles {
            continue;
        }
        let frac = (sc.params.n_effective / sc.params.particles as f64).clamp(0.0, 1.0);
        let o = opts(m, Algorithm::FastSlam1, ResampleMode::EffectiveBelow(frac));
        let (best_s, steps) = best(args.runs, || {
            let r = bailey::run(&sc, &o, false)?.report;
            Ok((r.wall_time_s, r.steps))
        })?;
        rows.push(Row {
            name: format!("Bailey webmap, FastSLAM 1.0, M={m}, known, heading estimated"),
            particles: m,
            steps,
            best_s,
            peer,
        });
    }
    let pr_peer = [
        (
            Algorithm::FastSlam2,
            "fastslam2",
            "rust_robotics fastslam2 (Rust) 0.020-0.030 s",
        ),
        (
            Algorithm::FastSlam1,
            "fastslam1",
            "PythonRobotics numpy 27.6-31 s",
        ),
    ];
    for (alg, name, peer) in pr_peer {
        let o = opts(100, alg, ResampleMode::EffectiveBelow(1.0 / 1.5));
        let (best_s, steps) = best(args.runs, || {
            let r = python_robotics::run(&o)?.report;
            Ok((r.wall_time_s, r.steps))
        })?;
        rows.push(Row {
            name: format!("PythonRobotics scenario, {name}, M=100, known"),
            particles: 100,
            steps,
            best_s,
            peer,
        });
    }
    if args.victoria_park {
        let data = victoria_park::Data::load(&data_set("victoria-park")?)?;
        let mut o = opts(
            100,
            Algorithm::FastSlam2,
            ResampleMode::EffectiveBelow(0.75),
        );
        o.association = Association::MaximumLikelihood;
        let params = victoria_park::VpParams::default();
        let (best_s, steps) = best(args.runs, || {
            let r = victoria_park::run(&data, &o, &params)?.report;
            Ok((r.wall_time_s, r.scans))
        })?;
        rows.push(Row {
            name: "Victoria Park, FastSLAM 2.0, M=100, ML".into(),
            particles: 100,
            steps,
            best_s,
            peer: "2003 paper: FastSLAM 2.0 with 1 particle 54 s on 1 GHz",
        });
    }
    println!(
        "khepera bench: filter time, best of {} runs, seed {} (release builds only are meaningful)",
        args.runs, args.seed
    );
    println!("| workload | steps | ours (s) | ns per particle-step | peer (issue 12) |");
    println!("|---|---|---|---|---|");
    for r in rows {
        let ns = r.best_s * 1e9 / (r.particles * r.steps.max(1)) as f64;
        println!(
            "| {} | {} | {:.4} | {:.0} | {} |",
            r.name, r.steps, r.best_s, ns, r.peer
        );
    }
    Ok(())
}
