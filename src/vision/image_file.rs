//! Reading an image file to score, refusing what cannot be a photo before decoding it.

use super::VisionError;
use opencv::core::{Mat, Vector};
use opencv::imgcodecs;
use opencv::prelude::*;
use std::path::Path;

/// The largest side skyframe accepts, in pixels.
pub(crate) const MAX_SIDE: u32 = 16_384;
/// The most pixels skyframe accepts in one image.
pub(crate) const MAX_PIXELS: u64 = 64_000_000;

/// Width and height from a PNG or JPEG header, without decoding the image.
pub(crate) fn sniff_size(bytes: &[u8]) -> Option<(u32, u32)> {
    if bytes.starts_with(b"\x89PNG\r\n\x1a\n") && bytes.len() >= 24 && &bytes[12..16] == b"IHDR" {
        let w = u32::from_be_bytes(bytes[16..20].try_into().ok()?);
        let h = u32::from_be_bytes(bytes[20..24].try_into().ok()?);
        return Some((w, h));
    }
    if bytes.starts_with(&[0xFF, 0xD8]) {
        let mut i = 2;
        while i + 9 < bytes.len() {
            if bytes[i] != 0xFF {
                i += 1;
                continue;
            }
            let marker = bytes[i + 1];
            let len = u16::from_be_bytes([bytes[i + 2], bytes[i + 3]]) as usize;
            let is_sof = matches!(marker, 0xC0..=0xCF) && !matches!(marker, 0xC4 | 0xC8 | 0xCC);
            if is_sof {
                let h = u16::from_be_bytes([bytes[i + 5], bytes[i + 6]]) as u32;
                let w = u16::from_be_bytes([bytes[i + 7], bytes[i + 8]]) as u32;
                return Some((w, h));
            }
            if marker == 0xD8 || marker == 0x01 || (0xD0..=0xD7).contains(&marker) {
                i += 2;
            } else {
                i += 2 + len;
            }
        }
    }
    None
}

fn bad(path: &Path, why: impl Into<String>) -> VisionError {
    VisionError::Image {
        path: path.to_path_buf(),
        why: why.into(),
    }
}

fn check_size(path: &Path, w: u32, h: u32) -> Result<(), VisionError> {
    if w == 0 || h == 0 {
        return Err(bad(
            path,
            format!("the image is {w} x {h} pixels: it has no pixels to score"),
        ));
    }
    if w > MAX_SIDE || h > MAX_SIDE || w as u64 * h as u64 > MAX_PIXELS {
        return Err(bad(
            path,
            format!(
                "the image is {w} x {h} pixels, larger than skyframe scores \
                 ({MAX_SIDE} px a side, {} megapixels); scale it down first",
                MAX_PIXELS / 1_000_000
            ),
        ));
    }
    Ok(())
}

/// Decodes an image held in memory (PNG, JPEG or anything OpenCV reads) as BGR.
pub fn decode(path: &Path, bytes: &[u8]) -> Result<Mat, VisionError> {
    if bytes.is_empty() {
        return Err(bad(path, "the file is empty; give a PNG or JPEG photo"));
    }
    if let Some((w, h)) = sniff_size(bytes) {
        check_size(path, w, h)?;
    }
    let buf = Vector::<u8>::from_slice(bytes);
    let img = imgcodecs::imdecode(&buf, imgcodecs::IMREAD_COLOR)
        .map_err(|e| bad(path, format!("OpenCV cannot decode it ({})", e.message)))?;
    if img.empty() {
        return Err(bad(
            path,
            "not an image OpenCV can read; give a PNG or JPEG photo",
        ));
    }
    check_size(path, img.cols() as u32, img.rows() as u32)?;
    Ok(img)
}

/// Reads and decodes an image file as BGR, with errors that say what to do.
pub fn load(path: &Path) -> Result<Mat, VisionError> {
    let bytes = std::fs::read(path).map_err(|e| bad(path, format!("cannot read it: {e}")))?;
    decode(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sniffs_png_and_jpeg_sizes() {
        let png = include_bytes!("../assets/faces/astronaut.png");
        assert_eq!(sniff_size(png), Some((512, 512)));
        let jpg = include_bytes!("../assets/faces/grace_hopper.jpg");
        assert_eq!(sniff_size(jpg), Some((512, 600)));
        assert_eq!(sniff_size(b"hello"), None);
    }
}
