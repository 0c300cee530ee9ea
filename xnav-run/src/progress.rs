//! A progress bar on stderr: redrawn in place on a terminal, one line per 5% otherwise (logs).

use std::io::{IsTerminal, Write};
use std::time::Instant;

pub struct Progress {
    label: String,
    total: usize,
    started: Instant,
    terminal: bool,
    last_logged: usize,
}

impl Progress {
    pub fn new(label: impl Into<String>, total: usize) -> Self {
        Self { label: label.into(), total: total.max(1), started: Instant::now(), terminal: std::io::stderr().is_terminal(), last_logged: 0 }
    }

    /// `done` of `total` are finished; `detail` follows the bar.
    pub fn update(&mut self, done: usize, detail: &str) {
        let fraction = (done as f64 / self.total as f64).min(1.0);
        let elapsed = self.started.elapsed().as_secs_f64();
        let eta = if fraction > 0.0 { elapsed * (1.0 - fraction) / fraction } else { f64::NAN };
        let width = 24;
        let filled = (fraction * width as f64).round() as usize;
        let line = format!("{} [{}{}] {done}/{} {} eta {} {detail}", self.label, "#".repeat(filled), " ".repeat(width - filled), self.total, clock(elapsed), clock(eta));
        let mut err = std::io::stderr().lock();
        if self.terminal {
            let _ = write!(err, "\r\x1b[2K{line}");
            if done >= self.total {
                let _ = writeln!(err);
            }
        } else if done > self.last_logged && (done >= self.total || done * 20 / self.total > self.last_logged * 20 / self.total || done == 1) {
            let _ = writeln!(err, "{line}");
            self.last_logged = done;
        }
        let _ = err.flush();
    }
}

fn clock(seconds: f64) -> String {
    if !seconds.is_finite() {
        return "--:--".into();
    }
    let s = seconds.round() as u64;
    if s >= 3600 { format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60) } else { format!("{:02}:{:02}", s / 60, s % 60) }
}
