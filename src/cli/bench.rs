//! `khepera bench`: the engine's speed on the peers' own workloads (issue 12's table), the
//! filter's own wall time, best and median of several runs, so a user can compare on their
//! machine and see how noisy it is.

use clap::Args as ClapArgs;

use super::dataset::default_data;
use khepera::experiments::{bailey, python_robotics, victoria_park, FilterOptions};
use khepera::fastslam::{Algorithm, Association, ResampleMode};

/// Arguments of `khepera bench`.
#[derive(Debug, ClapArgs)]
pub struct Args {
    /// Runs per workload; the best (shortest) and the median filter time are printed.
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

/// One workload: name, particles, its runs' times, the peer's figure.
struct Row {
    name: String,
    particles: usize,
    timed: Timed,
    peer: &'static str,
}

/// The filter times of a workload's runs and the steps of one run.
struct Timed {
    /// The runs' filter times, shortest first.
    times_s: Vec<f64>,
    steps: usize,
}

impl Timed {
    /// `runs` runs of `one`, which returns a run's filter time and steps.
    fn of(
        runs: usize,
        mut one: impl FnMut() -> anyhow::Result<(f64, usize)>,
    ) -> anyhow::Result<Self> {
        let mut times_s = Vec::with_capacity(runs);
        let mut steps = 0;
        for _ in 0..runs.max(1) {
            let (t, n) = one()?;
            times_s.push(t);
            steps = n;
        }
        times_s.sort_by(f64::total_cmp);
        Ok(Self { times_s, steps })
    }

    fn best(&self) -> f64 {
        self.times_s[0]
    }

    fn median(&self) -> f64 {
        let n = self.times_s.len();
        (self.times_s[(n - 1) / 2] + self.times_s[n / 2]) / 2.0
    }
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
        let timed = Timed::of(args.runs, || {
            let r = bailey::run(&sc, &o, false)?.report;
            Ok((r.wall_time_s, r.steps))
        })?;
        rows.push(Row {
            name: format!("Bailey webmap, FastSLAM 1.0, M={m}, known, heading estimated"),
            particles: m,
            timed,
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
        let timed = Timed::of(args.runs, || {
            let r = python_robotics::run(&o)?.report;
            Ok((r.wall_time_s, r.steps))
        })?;
        rows.push(Row {
            name: format!("PythonRobotics scenario, {name}, M=100, known"),
            particles: 100,
            timed,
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
        let timed = Timed::of(args.runs, || {
            let r = victoria_park::run(&data, &o, &params)?.report;
            Ok((r.wall_time_s, r.scans))
        })?;
        rows.push(Row {
            name: "Victoria Park, FastSLAM 2.0, M=100, ML".into(),
            particles: 100,
            timed,
            peer: "2003 paper: FastSLAM 2.0 with 1 particle 54 s on 1 GHz",
        });
    }
    println!(
        "khepera bench: filter time of {} runs, seed {} (release builds only are meaningful; a \
         median well above the best means a busy machine)",
        args.runs, args.seed
    );
    println!(
        "| workload | steps | ours, best (s) | median (s) | ns per particle-step (best) | peer (issue 12) |"
    );
    println!("|---|---|---|---|---|---|");
    for r in rows {
        let t = &r.timed;
        let ns = t.best() * 1e9 / (r.particles * t.steps.max(1)) as f64;
        println!(
            "| {} | {} | {:.4} | {:.4} | {:.0} | {} |",
            r.name,
            t.steps,
            t.best(),
            t.median(),
            ns,
            r.peer
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::Timed;

    #[test]
    fn best_and_median_of_the_runs_whatever_their_order() {
        for (times, best, median) in [
            (vec![3.0], 3.0, 3.0),
            (vec![5.0, 1.0, 4.0], 1.0, 4.0),
            (vec![2.0, 8.0, 4.0, 6.0], 2.0, 5.0),
        ] {
            let mut left = times.clone().into_iter();
            let t = Timed::of(times.len(), || Ok((left.next().unwrap(), 7))).unwrap();
            assert_eq!(
                (t.best(), t.median(), t.steps),
                (best, median, 7),
                "{times:?}"
            );
        }
    }
}
