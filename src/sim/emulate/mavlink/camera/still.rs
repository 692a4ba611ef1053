//! Developing a still: the simulator's view at the camera's own resolution drawn and
//! encoded as JPEG, off the serve loop (a 4000x2250 still takes far longer than a
//! frame's 33 ms).

use crate::sim::link::Still;
use opencv::core::Vector;
use opencv::imgcodecs;

/// The still's JPEG quality (0-100).
pub const JPEG_QUALITY: i32 = 90;

/// Draws `still` and encodes it; the error says what failed.
pub fn develop(still: &Still) -> Result<Vec<u8>, String> {
    let image = still.draw();
    let mat = crate::vision::mat::to_mat(&image).map_err(|e| format!("the still's pixels: {e}"))?;
    let mut buf = Vector::<u8>::new();
    let params = Vector::from_slice(&[imgcodecs::IMWRITE_JPEG_QUALITY, JPEG_QUALITY]);
    match imgcodecs::imencode(".jpg", &mat, &mut buf, &params) {
        Ok(true) => Ok(buf.as_slice().to_vec()),
        Ok(false) => Err("OpenCV refused to encode the still as JPEG".into()),
        Err(e) => Err(format!("encoding the still as JPEG: {e}")),
    }
}
