//! Developing a still: the simulator's view at the camera's own resolution drawn and
//! encoded as JPEG, off the serve loop (a 4000x2250 still takes far longer than a
//! frame's 33 ms).

use crate::sim::link::Still;
use crate::vision::VisionError;
use opencv::core::Vector;
use opencv::imgcodecs;

/// The still's JPEG quality (0-100).
pub const JPEG_QUALITY: i32 = 90;

/// Why a capture has no still.
#[derive(Debug, thiserror::Error)]
pub enum StillError {
    /// No frame was drawn yet to take the still's view from.
    #[error("no frame drawn yet to take a still of")]
    NoFrame,
    /// The drawn pixels would not become an OpenCV image.
    #[error("the still's pixels: {0}")]
    Pixels(#[from] VisionError),
    /// OpenCV failed to encode.
    #[error("encoding the still as JPEG: {0}")]
    Encode(#[from] opencv::Error),
    /// OpenCV declined to encode.
    #[error("OpenCV refused to encode the still as JPEG")]
    Refused,
}

/// Draws `still` and encodes it as JPEG.
pub fn develop(still: &Still) -> Result<Vec<u8>, StillError> {
    let image = still.draw();
    let mat = crate::vision::mat::to_mat(&image)?;
    let mut buf = Vector::<u8>::new();
    let params = Vector::from_slice(&[imgcodecs::IMWRITE_JPEG_QUALITY, JPEG_QUALITY]);
    if !imgcodecs::imencode(".jpg", &mat, &mut buf, &params)? {
        return Err(StillError::Refused);
    }
    Ok(buf.as_slice().to_vec())
}
