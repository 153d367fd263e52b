//! The filter flags every SLAM subcommand shares (`slam`, `demo`, `slam-compare`, `synthetic`,
//! `dataset *`): one name and one set of values for the algorithm, the particle count, the
//! resampling rule, the data association and the seed. A subcommand whose default differs from
//! the one written here changes it with `mut_arg` (so `--help` shows its own default).

use std::fmt;
use std::str::FromStr;

use clap::{Args as ClapArgs, ValueEnum};
use khepera::fastslam::{Algorithm, Association, ResampleMode};

/// Which FastSLAM.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AlgorithmArg {
    /// FastSLAM 1.0: poses sampled from the motion model (the report).
    Fastslam1,
    /// FastSLAM 2.0: the step's observations in the proposal.
    Fastslam2,
}

impl AlgorithmArg {
    /// The engine's algorithm.
    pub fn algorithm(self) -> Algorithm {
        match self {
            AlgorithmArg::Fastslam1 => Algorithm::FastSlam1,
            AlgorithmArg::Fastslam2 => Algorithm::FastSlam2,
        }
    }
}

/// Which data association.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AssociationArg {
    /// The landmark ids the simulator gives (data sets only).
    Known,
    /// Unknown: per particle the scan's joint maximum-likelihood assignment (mutual exclusion,
    /// joint compatibility, new-landmark likelihood p0), tentative landmarks.
    Ml,
    /// Unknown: per particle the correspondences sampled from their likelihoods (mutual
    /// exclusion, joint compatibility), tentative landmarks.
    Sampled,
    /// The report's filter: per observation the most likely landmark or a new one (no mutual
    /// exclusion, no tentative landmarks, FastSLAM 2.0 without pose diversity).
    MlGreedy,
}

impl AssociationArg {
    /// The engine's association.
    pub fn association(self) -> Association {
        match self {
            AssociationArg::Known => Association::Known,
            AssociationArg::Ml => Association::MaximumLikelihood,
            AssociationArg::Sampled => Association::Sampled,
            AssociationArg::MlGreedy => Association::GreedyMaximumLikelihood,
        }
    }
}

/// A resampling rule as the flags spell it: `always`, `never` or `neff:F` (resample when the
/// effective sample size falls below F times the particle count).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resample(pub ResampleMode);

impl FromStr for Resample {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "always" => Ok(Resample(ResampleMode::Always)),
            "never" => Ok(Resample(ResampleMode::Never)),
            _ => s
                .strip_prefix("neff:")
                .and_then(|f| f.parse::<f64>().ok())
                .filter(|f| (0.0..=1.0).contains(f))
                .map(|f| Resample(ResampleMode::EffectiveBelow(f)))
                .ok_or_else(|| {
                    format!("{s:?}: want always, never or neff:F with F in 0..=1 (e.g. neff:0.5)")
                }),
        }
    }
}

impl fmt::Display for Resample {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            ResampleMode::Always => f.write_str("always"),
            ResampleMode::Never => f.write_str("never"),
            ResampleMode::EffectiveBelow(x) => write!(f, "neff:{x}"),
        }
    }
}

/// The filter flags, flattened into every SLAM subcommand. A subcommand whose defaults differ
/// sets them with `mut_arg`, so that its `--help` shows its own.
#[derive(Debug, Clone, ClapArgs)]
pub struct FilterArgs {
    /// FastSLAM variant.
    #[arg(long, value_enum, default_value_t = AlgorithmArg::Fastslam1)]
    pub algorithm: AlgorithmArg,
    /// Number of particles.
    #[arg(long, default_value = "50")]
    pub particles: Option<usize>,
    /// Resampling: `always`, `never` or `neff:F` (when the effective sample size falls below F
    /// times the particle count).
    #[arg(long, value_delimiter = ',', default_value = "neff:0.5")]
    pub resample: Vec<Resample>,
    /// Data association: `known` uses the landmark ids a simulator gives; `ml` takes per
    /// particle the scan's jointly most likely assignment (each landmark at most once, a new one
    /// costs p0) with tentative landmarks; `sampled` draws it from the likelihoods; `ml-greedy` is
    /// the report's (per observation the most likely landmark or a new one).
    #[arg(long, value_enum, default_value_t = AssociationArg::Ml)]
    pub association: AssociationArg,
    /// Seed of every random draw (printed with the results).
    #[arg(long, default_value = "1")]
    pub seed: Option<u64>,
}

impl FilterArgs {
    /// The particle count (`default` where the subcommand has none, e.g. Bailey's config.ini),
    /// checked against the range every filter accepts.
    pub fn particles_or(&self, default: usize) -> anyhow::Result<usize> {
        let particles = self.particles.unwrap_or(default);
        if !(1..=100_000).contains(&particles) {
            anyhow::bail!("--particles {particles} is not in 1..=100000");
        }
        Ok(particles)
    }

    /// The one resampling mode of a single run (`default` where the subcommand has none).
    pub fn resample_or(&self, default: ResampleMode) -> anyhow::Result<ResampleMode> {
        match self.resample.as_slice() {
            [] => Ok(default),
            [one] => Ok(one.0),
            _ => anyhow::bail!("--resample takes one mode here (only slam-compare takes a list)"),
        }
    }

    /// The association, refusing `known` where the landmarks carry no ids (`what` names them).
    pub fn unknown_association(&self, what: &str) -> anyhow::Result<Association> {
        match self.association {
            AssociationArg::Known => {
                anyhow::bail!(
                    "--association known: {what} carry no landmark ids; use ml, sampled or ml-greedy"
                )
            }
            a => Ok(a.association()),
        }
    }
}
