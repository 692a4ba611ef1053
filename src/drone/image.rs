//! A camera frame, whoever made it: the pixels and when they were taken.

use std::sync::Arc;

/// A BGR image, 8 bits a channel, rows top to bottom.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// `width * height * 3` bytes.
    pub bgr: Vec<u8>,
}

impl Image {
    /// A black image.
    pub fn new(width: u32, height: u32) -> Image {
        Image {
            width,
            height,
            bgr: vec![0; width as usize * height as usize * 3],
        }
    }
}

/// One camera frame.
#[derive(Debug, Clone)]
pub struct Frame {
    /// Running number, from 1.
    pub index: u64,
    /// Link clock when it was taken, s.
    pub t: f64,
    /// The pixels (shared: the preview and the photo store read the same buffer).
    pub image: Arc<Image>,
}
