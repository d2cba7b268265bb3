//! The options of a training run and the label definition.

use anyhow::Result;
use feasibility_svm::Encoding;
use std::path::PathBuf;

/// The options of a training (or test-only) run, as `cargo xtask train-svm` takes them;
/// [`Default`] gives the command line's defaults.
#[derive(clap::Args, Debug, Clone)]
pub struct TrainOptions {
    /// Which robot(s): indy7, panda or all.
    #[arg(long, default_value = "all")]
    pub robot: String,
    /// Training poses per robot (with --test-only: fresh poses to test on).
    #[arg(long, default_value_t = 20_000)]
    pub samples: usize,
    /// Held-out test poses per robot.
    #[arg(long, default_value_t = 5_000)]
    pub test: usize,
    /// More training poses, drawn after the test poses of the stream: the training
    /// set grows and the test set (the `--test` poses after the first `--samples`)
    /// stays the same.
    #[arg(long, default_value_t = 0)]
    pub extra_samples: usize,
    /// Seed of the pose sampler, the labeller and the folds.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Where the models and table1.json go (default `assets/models`); with
    /// `--test-only`, where table1-test-only.json goes (default
    /// `target/train-svm/test-only`): a test never writes into `--models`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// With `--test-only`: the folder of the models to test (default `assets/models`).
    #[arg(long)]
    pub models: Option<PathBuf>,
    /// Also write Table 1 as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Where the labelled poses (resumable) and the CSV datasets go.
    #[arg(long)]
    pub data_dir: Option<PathBuf>,
    /// Label fresh poses and report the models' accuracy (`--models`); no training,
    /// nothing written but the table.
    #[arg(long)]
    pub test_only: bool,
    /// Samples used for the encoding comparison and the coarse grid (the fine grid
    /// runs on the whole training set).
    #[arg(long, default_value_t = 5_000)]
    pub cv_subsample: usize,
    /// Cross-validation folds.
    #[arg(long, default_value_t = 3)]
    pub folds: usize,
    /// Encodings compared by cross-validation on the subsample (all by default).
    #[arg(long, value_delimiter = ',', value_parser = parse_encoding,
          default_value = "raw,sin_cos,relative_sin_cos,axis_vector,cartesian")]
    pub encodings: Vec<Encoding>,
    /// Weights of the azimuth columns tried (on the CV subsample) for the encoding
    /// that scored best unweighted; the best weight is folded into the scaler.
    #[arg(long, value_delimiter = ',', default_value = "1,0.5,0.25")]
    pub azimuth_weights: Vec<f64>,
    /// Largest log2 C of the coarse grid (refinement may go one step beyond). Very
    /// large C with a wide kernel gives huge, cancelling coefficients: thousands of
    /// bounded support vectors, and sums the f32 fast path cannot follow exactly.
    #[arg(long, default_value_t = 10.0)]
    pub max_log2_c: f64,
    /// Samples (a prefix of the training set) for the fine grid; the final model is
    /// trained on the whole set.
    #[arg(long, default_value_t = usize::MAX)]
    pub fine_subsample: usize,
    /// RRT-Connect timeout per pose (ms).
    #[arg(long, default_value_t = 200)]
    pub plan_timeout_ms: u64,
    /// Collision-free IK solutions tried per pose and pass (default: 8 with
    /// `--spin free`, whose tries also search the last joint's angle: with 4, 0.35 %
    /// of 2000 Panda poses changed label when spun, with 8 0.10 %, as many as a plain
    /// relabelling changes; 4 with `--spin fixed`, the old labels).
    #[arg(long)]
    pub ik_tries: Option<u32>,
    /// Independent labelling attempts per pose (IK tries + RRT-Connect each); a pose
    /// is feasible when any attempt reaches it. A found plan proves feasibility, so
    /// the labeller's only error is a missed plan, and each pass removes some of
    /// those. Labels of different pass counts go to different files.
    #[arg(long, default_value_t = 3)]
    pub label_passes: u32,
    /// What a label means. `free`: the pose is reachable at SOME angle of the last
    /// joint (the first IK try takes the pose as given, every further try and pass
    /// turns it about the last joint's axis by a fresh random angle), which is what
    /// the 5-D features describe: they leave that angle out. `fixed`: reachable as
    /// given (the labels before this option; their files keep their names).
    #[arg(long, value_enum, default_value_t = Spin::Free)]
    pub spin: Spin,
    /// Diagnostic: label the first N test poses again with other random choices and
    /// report how often the labels differ (the label noise that bounds accuracy).
    #[arg(long, default_value_t = 0)]
    pub relabel_check: usize,
    /// Label and write the CSV datasets (`<data-dir>/<robot>-{train,test}.csv`), no
    /// training.
    #[arg(long)]
    pub label_only: bool,
    /// Edit the training set: drop the samples the first model misclassifies and
    /// train the final model on the rest (same C, gamma times
    /// --edit-gamma-factor). Far fewer support vectors, smaller coefficients.
    #[arg(long, default_value_t = true, action = clap::ArgAction::Set)]
    pub edit: bool,
    /// Candidates (encoding and azimuth weight) of the coarse stage that get a fine
    /// grid on --fine-subsample samples; the best fine cross-validated accuracy wins.
    #[arg(long, default_value_t = 2)]
    pub fine_candidates: usize,
    /// Factor on gamma for the edited model's training. 2 was chosen on a held-out
    /// slice of the training data (the last 10k of 150k Panda poses): the edited
    /// model at gamma x 2 had half the support vectors of gamma x 1 (1669 vs 3194)
    /// and the same accuracy (98.51 vs 98.46 %; unedited 98.47 %, 7003 SVs).
    #[arg(long, default_value_t = 2.0)]
    pub edit_gamma_factor: f64,
    /// Held-out selection: the last N training poses are held out, each candidate
    /// around the fine grid's pick is trained (and edited, with --edit) on the rest
    /// and scored on them, the best within --max-sv is trained on the whole set.
    /// 0: the fine grid's pick is trained directly. Cross-validation on a subsample
    /// favours wide kernels that underfit the whole set.
    #[arg(long, default_value_t = 0)]
    pub holdout: usize,
    /// Rows (a prefix) the held-out candidates are trained on; 0: all but the
    /// held-out slice.
    #[arg(long, default_value_t = 0)]
    pub holdout_fit: usize,
    /// Offsets (log2) added to the fine grid's log2 gamma for the held-out selection
    /// (with --holdout-gamma-absolute: the log2 gammas themselves).
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        default_value = "0,1,2"
    )]
    pub holdout_log2_gamma: Vec<f64>,
    /// --holdout-log2-gamma lists log2 gammas, not offsets (the inputs are
    /// standardised, so a gamma means about the same width in every encoding).
    #[arg(long)]
    pub holdout_gamma_absolute: bool,
    /// Offsets (log2) added to the fine grid's log2 C for the held-out selection.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        default_value = "0"
    )]
    pub holdout_log2_c: Vec<f64>,
    /// Support-vector budget of the held-out selection (prediction time grows with
    /// the support vectors: about 2,200 keep the median under 2 us on this machine).
    #[arg(long, default_value_t = 2200)]
    pub max_sv: usize,
}

/// The label definition (`--spin`).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Spin {
    /// Reachable at some angle of the last joint.
    Free,
    /// Reachable as given.
    Fixed,
}

impl Spin {
    /// IK tries per pose and pass unless `--ik-tries` says otherwise.
    pub fn default_ik_tries(self) -> u32 {
        match self {
            Spin::Free => 8,
            Spin::Fixed => 4,
        }
    }
}

impl TrainOptions {
    /// IK tries per pose and pass (`--ik-tries`, else the spin's default).
    pub fn ik_tries(&self) -> u32 {
        self.ik_tries.unwrap_or(self.spin.default_ik_tries())
    }
}

pub fn parse_encoding(s: &str) -> Result<Encoding, String> {
    Encoding::from_name(s).ok_or_else(|| {
        let names: Vec<&str> = Encoding::ALL.iter().map(|e| e.name()).collect();
        format!("unknown encoding `{s}` (one of {})", names.join(", "))
    })
}

impl Default for TrainOptions {
    /// The command line's defaults.
    fn default() -> Self {
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            options: TrainOptions,
        }
        <Cli as clap::Parser>::parse_from(["train-svm"]).options
    }
}
