//! Finding and loading the Haar frontal-face cascade.

use super::VisionError;
use opencv::objdetect::CascadeClassifier;
use opencv::prelude::*;
use std::path::{Path, PathBuf};

/// The file name of the paper's cascade, as Debian's `opencv-data` ships it.
pub(crate) const FRONTAL_FACE: &str = "haarcascade_frontalface_default.xml";

/// Folders where OpenCV distributions put their cascades, most likely first.
const FOLDERS: [&str; 4] = [
    "/usr/share/opencv4/haarcascades",
    "/usr/share/opencv/haarcascades",
    "/usr/local/share/opencv4/haarcascades",
    "/opt/homebrew/share/opencv4/haarcascades",
];

/// The default cascade path: the first of the usual folders that holds it, else the
/// Debian path (so that the error names where it should be).
pub(crate) fn default_path() -> PathBuf {
    FOLDERS
        .iter()
        .map(|d| Path::new(d).join(FRONTAL_FACE))
        .find(|p| p.is_file())
        .unwrap_or_else(|| Path::new(FOLDERS[0]).join(FRONTAL_FACE))
}

/// Where the companion cascades (profile, eyes) of the frontal cascade at `frontal`
/// are looked for: its own folder when it holds them, else the usual folders.
pub(crate) fn companion_folder(frontal: &Path) -> PathBuf {
    let own = frontal.parent().map(Path::to_path_buf).unwrap_or_default();
    if own.join(super::faces::PROFILE_FACE).is_file() {
        return own;
    }
    FOLDERS
        .iter()
        .map(PathBuf::from)
        .find(|d| d.join(super::faces::PROFILE_FACE).is_file())
        .unwrap_or(own)
}

/// Loads a cascade, with an error that names the file and the package that provides it.
pub fn load(path: &Path) -> Result<CascadeClassifier, VisionError> {
    if !path.is_file() {
        return Err(VisionError::CascadeMissing {
            path: path.to_path_buf(),
        });
    }
    let text = path.to_str().ok_or_else(|| VisionError::CascadeInvalid {
        path: path.to_path_buf(),
    })?;
    let classifier = CascadeClassifier::new(text).map_err(|_| VisionError::CascadeInvalid {
        path: path.to_path_buf(),
    })?;
    if classifier.empty()? {
        return Err(VisionError::CascadeInvalid {
            path: path.to_path_buf(),
        });
    }
    Ok(classifier)
}
