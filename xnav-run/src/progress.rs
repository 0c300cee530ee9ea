//! Progress on stderr. On a terminal: indicatif bars, one per piece of work in flight, so that
//! the workers of `run --jobs N` each show their own, stacked; a finished bar becomes one line,
//! and lines printed meanwhile through [`say`] appear above the bars. Elsewhere (a log file, CI,
//! a Slurm job): one line per 5% of the work and at its end, with no control codes.

use std::io::{IsTerminal, Write};
use std::sync::OnceLock;
use std::time::Instant;

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

/// The bars of this process, drawn together.
fn bars() -> &'static MultiProgress {
    static BARS: OnceLock<MultiProgress> = OnceLock::new();
    BARS.get_or_init(|| MultiProgress::with_draw_target(ProgressDrawTarget::stderr()))
}

fn on_terminal() -> bool {
    std::io::stderr().is_terminal()
}

/// Prints `line` on stderr, above any bars being drawn.
pub fn say(line: &str) {
    if on_terminal() {
        let _ = bars().println(line);
    } else {
        eprintln!("{line}");
    }
}

/// One piece of work's progress: `done` of `total` steps, and a detail after the bar.
pub struct Progress {
    label: String,
    total: usize,
    started: Instant,
    /// The bar, on a terminal.
    bar: Option<ProgressBar>,
    last_logged: usize,
}

impl Progress {
    /// A bar for `total` steps of the work called `label`.
    pub fn new(label: impl Into<String>, total: usize) -> Self {
        let label = label.into();
        let total = total.max(1);
        let bar = on_terminal().then(|| {
            let bar = bars().add(ProgressBar::new(total as u64));
            bar.set_style(
                ProgressStyle::with_template("{prefix} [{bar:24}] {pos}/{len} {elapsed_precise} eta {eta} {wide_msg}")
                    .expect("a valid template")
                    .progress_chars("#>-"),
            );
            bar.set_prefix(label.clone());
            bar
        });
        Self { label, total, started: Instant::now(), bar, last_logged: 0 }
    }

    /// `done` of `total` are finished; `detail` follows the bar.
    pub fn update(&mut self, done: usize, detail: &str) {
        let line = || {
            let fraction = (done as f64 / self.total as f64).min(1.0);
            let elapsed = self.started.elapsed().as_secs_f64();
            let eta = if fraction > 0.0 { elapsed * (1.0 - fraction) / fraction } else { f64::NAN };
            let width = 24;
            let filled = (fraction * width as f64).round() as usize;
            format!(
                "{} [{}{}] {done}/{} {} eta {} {detail}",
                self.label,
                "#".repeat(filled),
                " ".repeat(width - filled),
                self.total,
                clock(elapsed),
                clock(eta)
            )
        };
        if let Some(bar) = &self.bar {
            bar.set_position(done as u64);
            bar.set_message(detail.to_string());
            if done >= self.total && !bar.is_finished() {
                let last = line();
                bar.finish_and_clear();
                let _ = bars().println(last);
            }
        } else if done > self.last_logged
            && (done >= self.total || done * 20 / self.total > self.last_logged * 20 / self.total || done == 1)
        {
            let mut err = std::io::stderr().lock();
            let _ = writeln!(err, "{}", line());
            let _ = err.flush();
            self.last_logged = done;
        }
    }
}

impl Drop for Progress {
    /// Work that stopped early (an error, a pause) leaves its bar where it stood.
    fn drop(&mut self) {
        if let Some(bar) = &self.bar
            && !bar.is_finished()
        {
            bar.abandon();
        }
    }
}

fn clock(seconds: f64) -> String {
    if !seconds.is_finite() {
        return "--:--".into();
    }
    let s = seconds.round() as u64;
    if s >= 3600 {
        format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
    } else {
        format!("{:02}:{:02}", s / 60, s % 60)
    }
}
