//! Reading a video file frame by frame with OpenCV's videoio (MP4, MOV, AVI, MKV: what a
//! drone's SD card holds), with errors that name the file.

use super::VisionError;
use opencv::core::Mat;
use opencv::prelude::*;
use opencv::videoio::{self, VideoCapture};
use std::path::{Path, PathBuf};

/// File endings taken for videos (any case); everything else is read as a photo.
pub(crate) const VIDEO_ENDINGS: [&str; 9] = [
    "mp4", "mov", "avi", "mkv", "m4v", "webm", "mpg", "mpeg", "ts",
];

/// Whether `path` names a video, by its ending.
pub fn is_video(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| VIDEO_ENDINGS.iter().any(|v| v.eq_ignore_ascii_case(e)))
}

/// An open video.
pub struct VideoFile {
    path: PathBuf,
    capture: VideoCapture,
    /// Frames a second, as the container says (30 when it says nothing usable).
    pub fps: f64,
    /// The frame count the container claims (0 when unknown); the frames read are what
    /// counts.
    pub claimed_frames: u64,
    /// Frames read so far.
    pub read: u64,
}

fn bad(path: &Path, why: impl Into<String>) -> VisionError {
    VisionError::Image {
        path: path.to_path_buf(),
        why: why.into(),
    }
}

impl VideoFile {
    /// Opens `path`, refusing a missing file or one OpenCV cannot decode.
    pub fn open(path: &Path) -> Result<VideoFile, VisionError> {
        if !path.is_file() {
            return Err(bad(
                path,
                "no such video file; give the path of an MP4, MOV, AVI or MKV file",
            ));
        }
        let text = path
            .to_str()
            .ok_or_else(|| bad(path, "the path is not valid UTF-8; rename the file"))?;
        let capture = VideoCapture::from_file(text, videoio::CAP_ANY)?;
        if !capture.is_opened()? {
            return Err(bad(
                path,
                "OpenCV cannot open this as a video (its videoio has no decoder for it, or the \
                 file is damaged); convert it to MP4 (H.264) or MJPEG AVI",
            ));
        }
        let fps = capture.get(videoio::CAP_PROP_FPS)?;
        let fps = if fps.is_finite() && (1.0..=1000.0).contains(&fps) {
            fps
        } else {
            30.0
        };
        let claimed = capture.get(videoio::CAP_PROP_FRAME_COUNT)?;
        Ok(VideoFile {
            path: path.to_path_buf(),
            capture,
            fps,
            claimed_frames: if claimed.is_finite() && claimed > 0.0 {
                claimed as u64
            } else {
                0
            },
            read: 0,
        })
    }

    /// The next frame (BGR), or `None` at the end.
    pub fn next_frame(&mut self) -> Result<Option<Mat>, VisionError> {
        let mut frame = Mat::default();
        if !self.capture.read(&mut frame)? || frame.empty() {
            return Ok(None);
        }
        if frame.channels() != 3 {
            return Err(bad(
                &self.path,
                format!(
                    "frame {} has {} channels; skyframe reads colour video",
                    self.read,
                    frame.channels()
                ),
            ));
        }
        self.read += 1;
        Ok(Some(frame))
    }

    /// Skips the next frame without decoding it into an image; false at the end.
    pub fn skip(&mut self) -> Result<bool, VisionError> {
        let more = self.capture.grab()?;
        if more {
            self.read += 1;
        }
        Ok(more)
    }
}
