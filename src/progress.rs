//! The progress bar of `macsph run` on standard error: an observer of the run's steps.

use macsph_solver::observe::Observer;

/// Shows simulated time against the run's end, the step and an estimate of the time left.
pub struct ProgressBar {
    bar: Option<indicatif::ProgressBar>,
}

impl ProgressBar {
    pub fn new() -> ProgressBar {
        ProgressBar { bar: None }
    }
}

impl Default for ProgressBar {
    fn default() -> ProgressBar {
        ProgressBar::new()
    }
}

impl Observer for ProgressBar {
    fn stepped(&mut self, step: u64, time: f64, until: f64) {
        // Milliseconds of simulated time as the bar's unit: its length is known from the start.
        let bar = self.bar.get_or_insert_with(|| {
            let b = indicatif::ProgressBar::new((until.max(0.0) * 1000.0).ceil() as u64);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{spinner} [{elapsed_precise}] {bar:40} sim {msg} (eta {eta})",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b
        });
        bar.set_position((time * 1000.0) as u64);
        bar.set_message(format!("{time:.3}/{until:.3} s, step {step}"));
    }

    fn finish(&mut self) -> anyhow::Result<()> {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
        Ok(())
    }
}
