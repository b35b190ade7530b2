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

/// What each benchmark frame changes, so that it re-renders.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BenchKind {
    /// The camera orbits a little.
    Orbit,
    /// A gizmo-style drag of one leaf node with a mesh: every frame one live `SetTrs` edit
    /// (replacing the last, as a drag does), the transform fast path and the surgical sync.
    Drag,
}

/// A `--bench-frames` run: the wall time of each frame (UI, sync, render, present) and, for
/// a drag, of the edit (apply + world update) and the sync.
pub(crate) struct Bench {
    pub kind: BenchKind,
    /// Frames still to time.
    left: u32,
    /// The first frames (window mapping, pipeline and environment set-up) are not timed.
    warmup: u32,
    times: Vec<Duration>,
    edits: Vec<Duration>,
    syncs: Vec<Duration>,
    sync_cpu: Vec<Duration>,
    started: Option<Instant>,
    /// Drag: the node and its translation at the start.
    pub drag: Option<(usize, [f32; 3])>,
    /// Drag: frames dragged so far.
    pub step: u32,
}

impl Bench {
    pub fn new(frames: u32, kind: BenchKind) -> Bench {
        Bench {
            kind,
            left: frames.max(1),
            warmup: 3,
            times: Vec::new(),
            edits: Vec::new(),
            syncs: Vec::new(),
            sync_cpu: Vec::new(),
            started: None,
            drag: None,
            step: 0,
        }
    }

    /// The edit and sync times of the last frame, and the window thread's CPU time in that
    /// sync (recorded with the next `record`).
    pub fn record_edit(&mut self, edit: Duration, sync: Duration, sync_cpu: Duration) {
        if self.warmup == 0 {
            self.edits.push(edit);
            self.syncs.push(sync);
            self.sync_cpu.push(sync_cpu);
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
            RenderMode::PathTrace => {
                format!("path tracing {} spp/frame", settings.samples_per_frame)
            }
        };
        let mut line = format!(
            "bench: {} frames, viewport {}x{}, {mode}: median {median:.1} ms, worst {worst:.1} ms, {fps:.2} fps",
            ms.len(),
            viewport.0,
            viewport.1
        );
        if self.kind == BenchKind::Drag {
            let med = |v: &[Duration]| {
                let mut us: Vec<f64> = v.iter().map(|t| t.as_secs_f64() * 1e6).collect();
                us.sort_by(f64::total_cmp);
                us.get(us.len() / 2).copied().unwrap_or(0.0)
            };
            line += &format!(
                "; drag: edit + world update median {:.1} us, sync median {:.1} us (window thread's CPU {:.1} us)",
                med(&self.edits),
                med(&self.syncs),
                med(&self.sync_cpu)
            );
        }
        line
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bench_skips_warmup_frames_and_reports_the_rate_of_the_timed_ones() {
        let mut b = Bench::new(2, BenchKind::Orbit);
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
