//! The optimizer's progress as indicatif bars on the terminal, one per step.

use keel::carve::optimize::{Progress, StepProgress, StopReason};

/// Draws a bar per optimization step: `name [=====>    ] 42 it  J = …, u = … mm`.
#[derive(Debug, Default)]
pub struct Bars;

struct Bar(indicatif::ProgressBar);

impl Progress for Bars {
    fn start_step(&self, name: &str, max_iterations: usize) -> Box<dyn StepProgress> {
        let b = indicatif::ProgressBar::new(max_iterations as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{prefix:>16} [{bar:30}] {pos:>3} it  {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        b.set_prefix(name.to_string());
        Box::new(Bar(b))
    }
}

impl StepProgress for Bar {
    fn iteration(&self, iterations: usize, objective: f64, step_limit: f64) {
        self.0.set_position(iterations as u64);
        self.0.set_message(format!("J = {objective:.6e}, u = {step_limit:.3} mm"));
    }

    fn finish(self: Box<Self>, objective: f64, stop: StopReason) {
        self.0.finish_with_message(format!("J = {objective:.6e} ({stop:?})"));
    }
}
