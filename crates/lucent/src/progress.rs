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
            if let Some(line) = lines.set_at(done, Instant::now()) {
                eprintln!("lucent: {line}");
            }
        }
    }

    pub fn finish(self) {
        if let Some(bar) = self.bar {
            bar.finish_and_clear();
        }
    }
}

impl Lines {
    /// The line to write when `done` units are finished at `now`, if one is due.
    fn set_at(&mut self, done: u64, now: Instant) -> Option<String> {
        let due = match self.every {
            Some(every) => now.duration_since(self.last_line) >= every && done < self.total,
            None => {
                let tenth = done.min(self.total) * 10 / self.total;
                let due = tenth > self.last_tenth;
                self.last_tenth = self.last_tenth.max(tenth);
                due
            }
        };
        if !due {
            return None;
        }
        self.last_line = now;
        Some(self.line(done, now))
    }

    fn line(&self, done: u64, now: Instant) -> String {
        let elapsed = now.duration_since(self.started).as_secs_f64();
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

#[cfg(test)]
mod tests {
    use super::*;

    fn lines(every: Option<Duration>, total: u64) -> Lines {
        let t0 = Instant::now();
        Lines {
            what: "path tracing",
            unit: "spp",
            total,
            started: t0,
            every,
            last_line: t0,
            last_tenth: 0,
        }
    }

    /// Time-paced lines (a log): one once 10 s have passed since the last, none at the end
    /// (the render's summary line follows). The clock is passed in, so nothing here waits.
    #[test]
    fn auto_lines_come_every_ten_seconds() {
        let mut l = lines(Some(LINE_INTERVAL), 64);
        let t0 = l.started;
        let at = |s: u64| t0 + Duration::from_secs(s);
        assert_eq!(l.set_at(4, at(5)), None);
        let line = l.set_at(10, at(11)).expect("a line after 11 s");
        assert_eq!(
            line,
            "path tracing 10/64 spp (15%), 11 s elapsed, about 59 s left"
        );
        assert_eq!(l.set_at(14, at(15)), None, "only 4 s since the last line");
        assert!(l.set_at(30, at(22)).is_some());
        assert_eq!(
            l.set_at(64, at(40)),
            None,
            "done: the summary says the rest"
        );
    }

    /// `--progress lines`: one line at each tenth reached, whatever the time.
    #[test]
    fn lines_mode_writes_each_tenth_once() {
        let mut l = lines(None, 20);
        let now = l.started;
        let written: Vec<u64> = (1..=20).filter(|&d| l.set_at(d, now).is_some()).collect();
        assert_eq!(written, [2, 4, 6, 8, 10, 12, 14, 16, 18, 20]);
        let mut l = lines(None, 3);
        let written: Vec<u64> = [1, 3]
            .into_iter()
            .filter(|&d| l.set_at(d, now).is_some())
            .collect();
        assert_eq!(written, [1, 3]);
    }
}
