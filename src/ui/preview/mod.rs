//! The frame preview: sixel, kitty or iTerm2 through ratatui-image when the terminal
//! answers the query for them, halfblocks otherwise, plain ASCII for terminals with
//! neither, or off. The frame is scaled and the overlay drawn on its own thread, so a
//! slow encoder never holds up the keys.

mod ascii;
pub mod raster;

use crate::compose::Layout;
pub use crate::config::settings::PreviewMode;
use crate::config::themes::OverlayColors;
use crate::drone::Pixels;
use image::{DynamicImage, RgbImage};
use raster::Mark;
use ratatui::layout::Size;
use ratatui::style::Color;
use ratatui::text::Line;
use ratatui_image::picker::{Picker, ProtocolType};
use ratatui_image::protocol::halfblocks::Halfblocks;
use ratatui_image::protocol::Protocol;
use ratatui_image::Resize;
use std::sync::mpsc;
use std::sync::{Arc, Condvar, Mutex};

/// The ratatui-image protocol of a graphics mode.
fn protocol_of(mode: PreviewMode) -> Option<ProtocolType> {
    match mode {
        PreviewMode::Sixel => Some(ProtocolType::Sixel),
        PreviewMode::Kitty => Some(ProtocolType::Kitty),
        PreviewMode::Iterm2 => Some(ProtocolType::Iterm2),
        _ => None,
    }
}

/// The graphics mode of a protocol ratatui-image picked.
pub fn mode_of(p: ProtocolType) -> PreviewMode {
    match p {
        ProtocolType::Sixel => PreviewMode::Sixel,
        ProtocolType::Kitty => PreviewMode::Kitty,
        ProtocolType::Iterm2 => PreviewMode::Iterm2,
        ProtocolType::Halfblocks => PreviewMode::Halfblocks,
    }
}

/// What the preview needs to draw one frame.
#[derive(Clone)]
pub struct Request {
    /// Frame number and pixels.
    pub frame: (u64, Pixels),
    /// The overlay's geometry, in frame pixels.
    pub layout: Option<Layout>,
    /// The style centres its subject.
    pub centred: bool,
    /// Coaching: where the subjects would sit after the advised move.
    pub advised: Option<Layout>,
    /// The mode.
    pub mode: PreviewMode,
    /// The area, in cells.
    pub cols: u16,
    /// The area, in cells.
    pub rows: u16,
}

/// A drawn preview.
pub enum Content {
    /// Lines of text (ASCII).
    Text(Vec<Line<'static>>),
    /// An image protocol (halfblocks or graphics).
    Image(Protocol),
}

/// A finished preview and what it was made from.
pub struct Rendered {
    /// The frame number.
    pub frame: u64,
    /// The mode.
    pub mode: PreviewMode,
    /// The area it was made for, in cells.
    pub cols: u16,
    /// The area it was made for, in cells.
    pub rows: u16,
    /// The drawing.
    pub content: Content,
    /// The pixel size it was kept within, when that was less than the panel's (the
    /// terminal's largest sixel).
    pub kept_within: Option<(u32, u32)>,
}

/// How the preview draws: the terminal's graphics picker and the overlay colours.
#[derive(Clone)]
pub struct Painter {
    /// ratatui-image's picker (font size and protocol from the terminal's answer).
    pub picker: Picker,
    /// The largest sixel image the terminal shows (width, height px), when it said:
    /// a sixel preview is kept within it, since xterm drops a larger one unseen.
    pub sixel_max: Option<(u32, u32)>,
    /// Overlay colours.
    pub colors: OverlayColors,
}

fn rgb_of(c: Color) -> [u8; 3] {
    match c {
        Color::Rgb(r, g, b) => [r, g, b],
        Color::Black => [0, 0, 0],
        Color::Red | Color::LightRed => [255, 64, 64],
        Color::Green | Color::LightGreen => [64, 220, 64],
        Color::Yellow | Color::LightYellow => [255, 220, 0],
        Color::Blue | Color::LightBlue => [80, 140, 255],
        Color::Magenta | Color::LightMagenta => [255, 64, 255],
        Color::Cyan | Color::LightCyan => [0, 230, 230],
        Color::Gray | Color::DarkGray => [160, 160, 160],
        _ => [255, 255, 255],
    }
}

impl Painter {
    /// The pixels a graphics preview may take: the panel's, within the terminal's
    /// largest sixel for sixel.
    pub fn room(&self, mode: PreviewMode, panel_w: u32, panel_h: u32) -> (u32, u32) {
        match (mode, self.sixel_max) {
            (PreviewMode::Sixel, Some((w, h))) => (panel_w.min(w), panel_h.min(h)),
            _ => (panel_w, panel_h),
        }
    }

    fn color(&self, m: Mark) -> [u8; 3] {
        let o = &self.colors;
        rgb_of(match m {
            Mark::Grid => o.grid,
            Mark::Body => o.body,
            Mark::Face => o.face,
            Mark::Line => o.line,
            Mark::Anchor => o.anchor,
            Mark::Target => o.target,
        })
    }

    /// Draws one preview (the encoder thread calls this; tests and benches too).
    pub fn render(&self, req: &Request) -> Option<Rendered> {
        let (index, img) = (&req.frame.0, req.frame.1.get());
        if req.cols == 0 || req.rows == 0 || req.mode == PreviewMode::Off {
            return None;
        }
        let over = raster::Overlay {
            layout: req.layout.as_ref(),
            advised: req.advised.as_ref(),
            centred: req.centred,
        };
        let mut kept_within = None;
        let content = match req.mode {
            PreviewMode::Off => return None,
            PreviewMode::Ascii => Content::Text(ascii::lines(img, over, req.cols, req.rows)),
            PreviewMode::Halfblocks => {
                let (w, h) = raster::fit(
                    img.width,
                    img.height,
                    req.cols as u32,
                    req.rows as u32 * 2,
                    1.0,
                );
                let rows = h.div_ceil(2);
                let mut rgb = raster::downscale(img, w, h);
                raster::marks(over, img.width, img.height, w, h).paint(&mut rgb, |m| self.color(m));
                rgb.data.resize((w * rows * 2 * 3) as usize, 0);
                let image = RgbImage::from_raw(w, rows * 2, rgb.data)?;
                let size = Size::new(w as u16, rows as u16);
                Content::Image(Protocol::Halfblocks(
                    Halfblocks::new(DynamicImage::ImageRgb8(image), size).ok()?,
                ))
            }
            graphics => {
                let mut picker = self.picker.clone();
                picker.set_protocol_type(protocol_of(graphics)?);
                let font = picker.font_size();
                let (fw, fh) = (font.width.max(1) as u32, font.height.max(1) as u32);
                let panel = (req.cols as u32 * fw, req.rows as u32 * fh);
                let room = self.room(graphics, panel.0, panel.1);
                if room != panel {
                    kept_within = self.sixel_max;
                }
                let (w, h) = raster::fit(img.width, img.height, room.0, room.1, 1.0);
                let mut rgb = raster::downscale(img, w, h);
                // Lines two pixels thick: the grid on a 1280-px frame shrunk to 600 px
                // would otherwise flicker in and out.
                let thin = raster::marks(over, img.width, img.height, w, h);
                let mut thick = thin.clone();
                for (i, m) in thin.marks.iter().enumerate() {
                    if let Some(m) = m {
                        if !(i as u32 + 1).is_multiple_of(w) {
                            thick.marks[i + 1] = Some(*m);
                        }
                        if let Some(below) = thick.marks.get_mut(i + w as usize) {
                            *below = Some(*m);
                        }
                    }
                }
                thick.paint(&mut rgb, |m| self.color(m));
                let image = RgbImage::from_raw(w, h, rgb.data)?;
                let size = Size::new(req.cols, req.rows);
                Content::Image(
                    picker
                        .new_protocol(DynamicImage::ImageRgb8(image), size, Resize::Fit(None))
                        .ok()?,
                )
            }
        };
        Some(Rendered {
            frame: *index,
            mode: req.mode,
            cols: req.cols,
            rows: req.rows,
            content,
            kept_within,
        })
    }
}

type Slot = Arc<(Mutex<Option<Option<Request>>>, Condvar)>;

/// The preview's own thread: takes the newest request, drops older ones.
pub struct Encoder {
    slot: Slot,
    results: mpsc::Receiver<Rendered>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Encoder {
    /// Starts the thread.
    pub fn spawn(painter: Painter) -> Encoder {
        let slot: Slot = Arc::new((Mutex::new(None), Condvar::new()));
        let (tx, results) = mpsc::channel();
        let worker = slot.clone();
        let thread = std::thread::Builder::new()
            .name("preview".into())
            .spawn(move || loop {
                let req = {
                    let (lock, cv) = &*worker;
                    let Ok(mut guard) = lock.lock() else { return };
                    loop {
                        match guard.take() {
                            // Some(None): the UI is going away.
                            Some(None) => return,
                            Some(Some(r)) => break r,
                            None => match cv.wait(guard) {
                                Ok(g) => guard = g,
                                Err(_) => return,
                            },
                        }
                    }
                };
                if let Some(done) = painter.render(&req) {
                    if tx.send(done).is_err() {
                        return;
                    }
                }
            })
            .ok();
        Encoder {
            slot,
            results,
            thread,
        }
    }

    /// Asks for a preview; replaces a request not yet started.
    pub fn request(&self, req: Request) {
        let (lock, cv) = &*self.slot;
        if let Ok(mut g) = lock.lock() {
            *g = Some(Some(req));
            cv.notify_one();
        }
    }

    /// The newest finished preview, if one came since the last call.
    pub fn take(&self) -> Option<Rendered> {
        self.results.try_iter().last()
    }
}

impl Drop for Encoder {
    fn drop(&mut self) {
        let (lock, cv) = &*self.slot;
        if let Ok(mut g) = lock.lock() {
            *g = Some(None);
            cv.notify_one();
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drone::Image;

    fn request(mode: PreviewMode) -> Request {
        let mut img = Image::new(320, 180);
        img.bgr
            .iter_mut()
            .enumerate()
            .for_each(|(i, b)| *b = (i % 251) as u8);
        Request {
            frame: (7, img.into()),
            layout: None,
            centred: false,
            advised: None,
            mode,
            cols: 40,
            rows: 12,
        }
    }

    #[test]
    fn a_sixel_preview_is_kept_within_the_terminals_largest_sixel() {
        #[allow(deprecated)]
        let picker = Picker::from_fontsize(ratatui_image::FontSize::new(8, 16));
        let painter = Painter {
            picker,
            sixel_max: Some((1000, 1000)),
            colors: crate::config::themes::load("dark", false).unwrap().overlay,
        };
        let wide = |mode| Request {
            cols: 130,
            rows: 40,
            ..request(mode)
        };
        // 130 x 40 cells of 8 x 16 px: a 1040 x 640 px panel, wider than xterm's 1000.
        let sixel = painter.render(&wide(PreviewMode::Sixel)).unwrap();
        assert_eq!(sixel.kept_within, Some((1000, 1000)));
        let Content::Image(p) = &sixel.content else {
            panic!("sixel is an image");
        };
        assert!(p.size().width * 8 <= 1000, "{} cells", p.size().width);
        assert!(p.size().width * 8 >= 990, "and no smaller than it must be");
        let kitty = painter.render(&wide(PreviewMode::Kitty)).unwrap();
        assert_eq!(kitty.kept_within, None, "kitty has no such limit");
        let small = painter.render(&request(PreviewMode::Sixel)).unwrap();
        assert_eq!(
            small.kept_within, None,
            "a panel within the limit is drawn whole"
        );
    }

    #[test]
    fn every_mode_renders_or_is_off() {
        let painter = Painter {
            picker: Picker::halfblocks(),
            sixel_max: None,
            colors: crate::config::themes::load("dark", false).unwrap().overlay,
        };
        for mode in [
            PreviewMode::Sixel,
            PreviewMode::Kitty,
            PreviewMode::Iterm2,
            PreviewMode::Halfblocks,
            PreviewMode::Ascii,
        ] {
            let r = painter
                .render(&request(mode))
                .unwrap_or_else(|| panic!("{mode:?}"));
            assert_eq!((r.frame, r.mode, r.cols, r.rows), (7, mode, 40, 12));
            match (mode, &r.content) {
                (PreviewMode::Ascii, Content::Text(lines)) => assert!(lines.len() <= 12),
                (PreviewMode::Ascii, _) => panic!("ascii is text"),
                (_, Content::Image(_)) => {}
                (m, _) => panic!("{m:?} is an image"),
            }
        }
        assert!(painter.render(&request(PreviewMode::Off)).is_none());
        let mut empty = request(PreviewMode::Halfblocks);
        empty.cols = 0;
        assert!(painter.render(&empty).is_none());
    }

    #[test]
    fn the_encoder_thread_returns_the_newest_request() {
        let enc = Encoder::spawn(Painter {
            picker: Picker::halfblocks(),
            sixel_max: None,
            colors: crate::config::themes::load("dark", false).unwrap().overlay,
        });
        for i in 0..5 {
            let mut r = request(PreviewMode::Ascii);
            r.frame.0 = i;
            enc.request(r);
        }
        let until = std::time::Instant::now() + std::time::Duration::from_secs(5);
        let mut last = None;
        while std::time::Instant::now() < until {
            if let Some(r) = enc.take() {
                last = Some(r.frame);
                if r.frame == 4 {
                    break;
                }
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        assert_eq!(last, Some(4));
    }
}
