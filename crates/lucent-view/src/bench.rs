//! Frame timing: the frame rate the status bar shows, and `--bench-frames`, which times a
//! run of frames that each re-render the viewport and prints a summary line.

use std::time::{Duration, Instant};

use crate::settings::{RenderMode, RenderSettings};

/// Frames presented per second, over windows of at least half a second.
pub(crate) struct FrameClock {
    since: Instant,
    frames: u32,
}

impl FrameClock {
    pub fn new() -> FrameClock {
        FrameClock {
            since: Instant::now(),
            frames: 0,
        }
    }

    /// Counts a presented frame; returns the rate when a window closed.
    pub fn tick(&mut self) -> Option<f32> {
        self.frames += 1;
        let dt = self.since.elapsed().as_secs_f32();
        if dt < 0.5 {
            return None;
        }
        let fps = self.frames as f32 / dt;
        *self = FrameClock::new();
        Some(fps)
    }
}

/// A `--bench-frames` run: the wall time of each frame (UI, sync, render, present).
pub(crate) struct Bench {
    /// Frames still to time.
    left: u32,
    /// The first frames (window mapping, pipeline and environment set-up) are not timed.
    warmup: u32,
    times: Vec<Duration>,
    started: Option<Instant>,
}

impl Bench {
    pub fn new(frames: u32) -> Bench {
        Bench {
            left: frames.max(1),
            warmup: 3,
            times: Vec::new(),
            started: None,
        }
    }

    pub fn done(&self) -> bool {
        self.left == 0
    }

    pub fn record(&mut self, frame: Duration) {
        if self.warmup > 0 {
            self.warmup -= 1;
            return;
        }
        self.started.get_or_insert_with(Instant::now);
        self.times.push(frame);
        self.left = self.left.saturating_sub(1);
    }

    /// One line: frames, median and worst frame time, and the frame rate over the whole run.
    pub fn report(&self, viewport: (u32, u32), settings: &RenderSettings) -> String {
        let mut ms: Vec<f64> = self.times.iter().map(|t| t.as_secs_f64() * 1e3).collect();
        ms.sort_by(f64::total_cmp);
        let median = ms.get(ms.len() / 2).copied().unwrap_or(0.0);
        let worst = ms.last().copied().unwrap_or(0.0);
        let total: f64 = ms.iter().sum::<f64>() / 1e3;
        let fps = if total > 0.0 {
            ms.len() as f64 / total
        } else {
            0.0
        };
        let mode = match settings.mode {
            RenderMode::Raster => format!("raster msaa {}", settings.msaa),
            RenderMode::PathTrace => format!("path tracing {} spp/frame", settings.samples_per_frame),
        };
        format!(
            "bench: {} frames, viewport {}x{}, {mode}: median {median:.1} ms, worst {worst:.1} ms, {fps:.2} fps",
            ms.len(),
            viewport.0,
            viewport.1
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bench_skips_warmup_frames_and_reports_the_rate_of_the_timed_ones() {
        let mut b = Bench::new(2);
        for ms in [900, 900, 900, 100, 300] {
            assert!(!b.done());
            b.record(Duration::from_millis(ms));
        }
        assert!(b.done());
        let line = b.report((64, 32), &RenderSettings::default());
        assert!(line.contains("2 frames"), "{line}");
        assert!(line.contains("viewport 64x32"), "{line}");
        assert!(line.contains("median 300.0 ms"), "{line}");
        assert!(line.contains("5.00 fps"), "{line}");
    }
}
