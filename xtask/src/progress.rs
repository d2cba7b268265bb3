//! Progress bars for the library's long jobs ([`testbed::Progress`]).

use indicatif::{ProgressBar, ProgressStyle};

/// A progress bar (hidden when stderr is not a terminal).
pub struct Bar(ProgressBar);

impl Bar {
    /// A bar drawn with the indicatif `template` once a job starts.
    pub fn new(template: &str) -> Self {
        let bar = ProgressBar::hidden();
        bar.set_style(
            ProgressStyle::with_template(template).unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        Self(bar)
    }

    /// A bar for labelling: count, rate and time left.
    pub fn labelling() -> Self {
        Self::new("{prefix} [{elapsed_precise}] {wide_bar} {pos}/{len} ({per_sec}, eta {eta})")
    }
}

impl testbed::Progress for Bar {
    fn start(&self, what: &str, total: u64) {
        self.0
            .set_draw_target(indicatif::ProgressDrawTarget::stderr());
        self.0.reset();
        self.0.set_length(total);
        self.0.set_prefix(what.to_string());
    }
    fn inc(&self, n: u64) {
        self.0.inc(n);
    }
    fn finish(&self) {
        self.0.finish_and_clear();
    }
}
