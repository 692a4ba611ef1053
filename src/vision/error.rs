//! Errors of the vision room.

use std::path::PathBuf;

/// What went wrong while setting up or running the vision pipeline.
#[derive(Debug, thiserror::Error)]
pub enum VisionError {
    /// The Haar cascade file is not where it was looked for.
    #[error(
        "the cascade {} does not exist; install Debian's `opencv-data` package \
         (apt-get install opencv-data), or give the file's path with --cascade",
        path.display()
    )]
    CascadeMissing {
        /// The path looked at.
        path: PathBuf,
    },
    /// The file exists but OpenCV could not load it as a cascade.
    #[error("{}: not a Haar cascade OpenCV can load; give haarcascade_frontalface_default.xml from `opencv-data`", path.display())]
    CascadeInvalid {
        /// The file.
        path: PathBuf,
    },
    /// The learned face detector's model is not where it was looked for.
    #[error(
        "the face model {} does not exist; run scripts/setup, which installs \
         face_detection_yunet_2023mar.onnx there, or give a copy with --model FILE, \
         or use --detector haar",
        path.display()
    )]
    ModelMissing {
        /// The path looked at.
        path: PathBuf,
    },
    /// The file exists but is not the YuNet model.
    #[error(
        "{}: not a YuNet face model: {why}; run scripts/setup to install \
         face_detection_yunet_2023mar.onnx, or give that file with --model FILE",
        path.display()
    )]
    ModelInvalid {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        why: String,
    },
    /// An image file that cannot be scored.
    #[error("{}: {why}", path.display())]
    Image {
        /// The file.
        path: PathBuf,
        /// What is wrong with it, and what to do.
        why: String,
    },
    /// OpenCV itself failed.
    #[error("OpenCV: {0}")]
    OpenCv(#[from] opencv::Error),
    /// The vision worker stopped or failed, as said.
    #[error("vision worker: {0}")]
    Worker(String),
    /// One of vision's threads could not be started.
    #[error(
        "cannot start vision's {thread} thread; the system is out of threads or memory: \
         close other programs and start again"
    )]
    Spawn {
        /// Which thread.
        thread: &'static str,
        /// Why the system refused it.
        #[source]
        source: std::io::Error,
    },
    /// A face pass on one of vision's own threads failed.
    #[error("the face pass on vision's {thread} thread failed")]
    Thread {
        /// Which thread.
        thread: &'static str,
        /// What failed on it.
        #[source]
        source: Box<VisionError>,
    },
}
