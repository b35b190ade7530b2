//! Animation options of `lucent render`: which animations play, the time of one pose, or a
//! frame range rendered to numbered images or an animated GIF.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _, Result};
use lucent_scene::anim::AnimationSelection;
use lucent_scene::Scene;

#[derive(clap::Args, Debug, Clone, Default)]
pub struct AnimationArgs {
    /// Play animation N, NAME, or `all` (every animation at once). --time and --frames
    /// without it play all.
    #[arg(long)]
    pub animation: Option<String>,
    /// Render the pose at this time, in seconds (default 0).
    #[arg(long, conflicts_with = "frames", allow_hyphen_values = true)]
    pub time: Option<f32>,
    /// Render a sequence START:END:FPS (seconds, seconds, frames per second) to
    /// `-o name_####.png` (the run of # becomes the frame number) or to `-o name.gif`.
    #[arg(long, value_parser = parse_frames)]
    pub frames: Option<FrameRange>,
}

/// Times `start, start + 1/fps, …` up to and including `end`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameRange {
    pub start: f32,
    pub end: f32,
    pub fps: f32,
}

impl FrameRange {
    pub fn times(&self) -> Vec<f32> {
        let count = ((self.end - self.start) * self.fps + 1e-3).floor() as usize + 1;
        (0..count)
            .map(|k| self.start + k as f32 / self.fps)
            .collect()
    }
}

fn parse_frames(s: &str) -> Result<FrameRange, String> {
    let parts: Vec<&str> = s.split(':').collect();
    let [start, end, fps] = parts[..] else {
        return Err("expected START:END:FPS, e.g. 0:2:24".into());
    };
    let number = |p: &str| {
        p.trim()
            .parse::<f32>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or(format!("bad number {p:?}"))
    };
    let range = FrameRange {
        start: number(start)?,
        end: number(end)?,
        fps: number(fps)?,
    };
    if range.end < range.start {
        return Err("END must not be before START".into());
    }
    if !(range.fps > 0.0 && range.fps <= 1000.0) {
        return Err("FPS must be above 0 and at most 1000".into());
    }
    if range.times().len() > 100_000 {
        return Err("more than 100,000 frames".into());
    }
    Ok(range)
}

impl AnimationArgs {
    /// The animations to play, if any option asks for a pose.
    pub fn selection(&self, scene: &Scene) -> Result<Option<AnimationSelection>> {
        if self.animation.is_none() && self.time.is_none() && self.frames.is_none() {
            return Ok(None);
        }
        let spec = self.animation.as_deref().unwrap_or("all");
        AnimationSelection::parse(scene.model(), spec)
            .map(Some)
            .with_context(|| format!("--animation {spec}"))
    }
}

/// How a sequence is written.
pub enum SequenceOutput {
    /// One image per frame: the path with its run of `#` replaced by the frame number.
    Numbered(PathBuf),
    Gif(PathBuf),
}

impl SequenceOutput {
    pub fn for_path(path: &Path) -> Result<SequenceOutput> {
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
        let name = name.unwrap_or_default();
        if name.to_ascii_lowercase().ends_with(".gif") {
            return Ok(SequenceOutput::Gif(path.to_owned()));
        }
        if !name.contains('#') {
            bail!(
                "{}: a sequence needs a frame-number run in the name (out_####.png) or a .gif",
                path.display()
            );
        }
        Ok(SequenceOutput::Numbered(path.to_owned()))
    }

    /// The file of frame `index` (numbered output).
    pub fn frame_path(pattern: &Path, index: usize) -> PathBuf {
        let name = pattern
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        // The last run of '#' is the frame number, zero-padded to the run's length.
        let end = name.rfind('#').map_or(0, |i| i + 1);
        let start = name[..end].trim_end_matches('#').len();
        let width = end - start;
        let file = format!("{}{index:0width$}{}", &name[..start], &name[end..]);
        pattern.with_file_name(file)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_ranges_include_both_ends() {
        let r = parse_frames("0:1:4").unwrap();
        assert_eq!(r.times(), vec![0.0, 0.25, 0.5, 0.75, 1.0]);
        assert_eq!(parse_frames("2:2:30").unwrap().times(), vec![2.0]);
        assert!(parse_frames("1:0:30").is_err());
        assert!(parse_frames("0:1:0").is_err());
        assert!(parse_frames("0:1").is_err());
        assert!(parse_frames("0:nan:1").is_err());
    }

    #[test]
    fn the_last_run_of_hashes_is_the_frame_number() {
        let p = Path::new("dir/out_####.png");
        assert_eq!(
            SequenceOutput::frame_path(p, 7),
            PathBuf::from("dir/out_0007.png")
        );
        assert_eq!(
            SequenceOutput::frame_path(Path::new("a#b##.png"), 123),
            PathBuf::from("a#b123.png")
        );
        assert!(SequenceOutput::for_path(Path::new("out.png")).is_err());
        assert!(matches!(
            SequenceOutput::for_path(Path::new("out.GIF")).unwrap(),
            SequenceOutput::Gif(_)
        ));
    }
}
