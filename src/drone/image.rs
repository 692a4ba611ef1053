//! A camera frame, whoever made it: the pixels and when they were taken.

use std::sync::{Arc, OnceLock};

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

/// Draws a frame's pixels when first asked.
pub type Draw = Arc<dyn Fn() -> Image + Send + Sync>;

/// A frame's pixels: there from the start (a real camera's), or drawn the first time
/// something looks (the simulator's, so that a flight whose detector reads the scene's
/// geometry pays only for the frames a photo, a recording or the preview shows). Clones
/// share one buffer, drawn at most once.
#[derive(Clone)]
pub struct Pixels {
    width: u32,
    height: u32,
    image: Arc<OnceLock<Arc<Image>>>,
    draw: Option<Draw>,
}

impl Pixels {
    /// Pixels already there.
    pub fn ready(image: Arc<Image>) -> Pixels {
        let cell = OnceLock::new();
        let (width, height) = (image.width, image.height);
        let _ = cell.set(image);
        Pixels {
            width,
            height,
            image: Arc::new(cell),
            draw: None,
        }
    }

    /// Pixels of `width` x `height` that `draw` paints when first asked for.
    pub fn on_demand(width: u32, height: u32, draw: Draw) -> Pixels {
        Pixels {
            width,
            height,
            image: Arc::new(OnceLock::new()),
            draw: Some(draw),
        }
    }

    /// Width, pixels (never draws).
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height, pixels (never draws).
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The pixels, drawn now if they were not yet.
    pub fn get(&self) -> &Arc<Image> {
        self.image.get_or_init(|| match &self.draw {
            Some(draw) => Arc::new(draw()),
            None => Arc::new(Image::new(self.width, self.height)),
        })
    }

    /// Whether the pixels exist yet.
    pub fn is_drawn(&self) -> bool {
        self.image.get().is_some()
    }
}

impl std::fmt::Debug for Pixels {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Pixels({}x{}, {})",
            self.width,
            self.height,
            if self.is_drawn() {
                "drawn"
            } else {
                "not drawn"
            }
        )
    }
}

impl From<Image> for Pixels {
    fn from(image: Image) -> Pixels {
        Pixels::ready(Arc::new(image))
    }
}

impl From<Arc<Image>> for Pixels {
    fn from(image: Arc<Image>) -> Pixels {
        Pixels::ready(image)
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
    pub image: Pixels,
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicU32, Ordering};

    #[test]
    fn pixels_on_demand_are_drawn_once_on_first_look_and_shared_by_clones() {
        let draws = Arc::new(AtomicU32::new(0));
        let counter = draws.clone();
        let p = Pixels::on_demand(
            4,
            2,
            Arc::new(move || {
                counter.fetch_add(1, Ordering::SeqCst);
                let mut img = Image::new(4, 2);
                img.bgr[0] = 7;
                img
            }),
        );
        let copy = p.clone();
        assert_eq!((p.width(), p.height()), (4, 2));
        assert!(!p.is_drawn() && draws.load(Ordering::SeqCst) == 0);
        assert_eq!(copy.get().bgr[0], 7);
        assert_eq!(p.get().bgr[0], 7);
        assert!(p.is_drawn());
        assert_eq!(draws.load(Ordering::SeqCst), 1);
    }
}
