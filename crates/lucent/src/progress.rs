//! Progress of a long render: a bar on a terminal, plain lines otherwise (a log or a CI job
//! would see nothing of a bar for all of a long render).

use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// `--progress`: how a render reports how far it is.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ProgressMode {
    /// A bar on a terminal; otherwise a line every 10 seconds.
    #[default]
    Auto,
    /// A line at every tenth of the work, terminal or not.
    Lines,
    /// Nothing.
    None,
}

/// How often `auto` writes a line when standard error is not a terminal.
const LINE_INTERVAL: Duration = Duration::from_secs(10);

pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
    lines: Option<Lines>,
}

struct Lines {
    what: &'static str,
    unit: &'static str,
    total: u64,
    started: Instant,
    /// `Some`: time-paced lines; `None`: a line at every tenth.
    every: Option<Duration>,
    last_line: Instant,
    last_tenth: u64,
}

impl Progress {
    /// Progress over `total` units of `unit` (`spp`, `frames`) of `what` (`path tracing`).
    pub fn new(mode: ProgressMode, what: &'static str, unit: &'static str, total: u64) -> Self {
        let lines = |every| Lines {
            what,
            unit,
            total: total.max(1),
            started: Instant::now(),
            every,
            last_line: Instant::now(),
            last_tenth: 0,
        };
        match mode {
            ProgressMode::None => Progress {
                bar: None,
                lines: None,
            },
            ProgressMode::Lines => Progress {
                bar: None,
                lines: Some(lines(None)),
            },
            ProgressMode::Auto if std::io::stderr().is_terminal() => Progress {
                bar: Some(bar(what, unit, total)),
                lines: None,
            },
            ProgressMode::Auto => Progress {
                bar: None,
                lines: Some(lines(Some(LINE_INTERVAL))),
            },
        }
    }

    /// `done` units are finished.
    pub fn set(&mut self, done: u64) {
        if let Some(bar) = &self.bar {
            bar.set_position(done);
        }
        if let Some(lines) = &mut self.lines {
            lines.set(done);
        }
    }

    pub fn finish(self) {
        if let Some(bar) = self.bar {
            bar.finish_and_clear();
        }
    }
}

impl Lines {
    fn set(&mut self, done: u64) {
        let due = match self.every {
            Some(every) => self.last_line.elapsed() >= every && done < self.total,
            None => {
                let tenth = done.min(self.total) * 10 / self.total;
                let due = tenth > self.last_tenth;
                self.last_tenth = self.last_tenth.max(tenth);
                due
            }
        };
        if due {
            self.last_line = Instant::now();
            eprintln!("lucent: {}", self.line(done));
        }
    }

    fn line(&self, done: u64) -> String {
        let elapsed = self.started.elapsed().as_secs_f64();
        let left = if done > 0 && done < self.total {
            let rest = elapsed / done as f64 * (self.total - done) as f64;
            format!(", about {rest:.0} s left")
        } else {
            String::new()
        };
        format!(
            "{} {done}/{} {} ({}%), {elapsed:.0} s elapsed{left}",
            self.what,
            self.total,
            self.unit,
            done * 100 / self.total
        )
    }
}

fn bar(what: &str, unit: &str, total: u64) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(total);
    let template = format!("{{spinner}} {what} [{{bar:32}}] {{pos}}/{{len}} {unit}, {{eta}} left");
    bar.set_style(
        indicatif::ProgressStyle::with_template(&template)
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}
