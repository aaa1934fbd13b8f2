//! The sweep's progress bar: done / running / pending / failed counts from the run directories.

use super::sweep::{PointState, Sweep};

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    pub done: usize,
    pub running: usize,
    pub pending: usize,
    pub failed: usize,
    pub invalid: usize,
}

impl Counts {
    pub fn of(sweep: &Sweep) -> Counts {
        let mut c = Counts::default();
        for i in 0..sweep.len() {
            match sweep.state(i) {
                PointState::Done(_) => c.done += 1,
                PointState::Running(_) => c.running += 1,
                PointState::Pending => c.pending += 1,
                PointState::Failed(_) => c.failed += 1,
                PointState::Invalid(_) => c.invalid += 1,
            }
        }
        c
    }

    pub fn line(&self) -> String {
        let mut s = format!(
            "done {} · running {} · pending {} · failed {}",
            self.done, self.running, self.pending, self.failed
        );
        if self.invalid > 0 {
            s.push_str(&format!(" · invalid {}", self.invalid));
        }
        s
    }
}

/// A bar over the sweep's points (hidden with `quiet`), its message the counts.
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
}

impl Progress {
    pub fn new(total: usize, quiet: bool) -> Self {
        let bar = (!quiet).then(|| {
            let b = indicatif::ProgressBar::new(total as u64);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "[{elapsed_precise}] {bar:30} {pos}/{len} {msg}",
            ) {
                b.set_style(style);
            }
            b
        });
        Progress { bar }
    }

    pub fn update(&self, sweep: &Sweep, note: &str) -> Counts {
        let c = Counts::of(sweep);
        if let Some(b) = &self.bar {
            b.set_position((c.done + c.failed + c.invalid) as u64);
            b.set_message(format!("{}{note}", c.line()));
        }
        c
    }

    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish();
        }
    }
}
