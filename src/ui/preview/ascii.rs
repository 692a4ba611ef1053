//! The ASCII preview: brightness as characters, the overlay as its own characters, for
//! terminals (and operators) with no colour or graphics.

use super::raster::{self, Mark};
use crate::drone::Image;
use ratatui::text::Line;

/// Dark to bright.
const RAMP: &[u8] = b" .:-=+*#%@";

fn mark_char(m: Mark) -> char {
    match m {
        Mark::Grid => '+',
        Mark::Body => '#',
        Mark::Face => 'O',
        Mark::Line => '~',
        Mark::Anchor => 'x',
        Mark::Target => 'X',
    }
}

/// The frame as at most `cols x rows` characters (cells are about twice as tall as wide).
pub fn lines(img: &Image, over: raster::Overlay, cols: u16, rows: u16) -> Vec<Line<'static>> {
    let (w, h) = raster::fit(img.width, img.height, cols as u32, rows as u32, 2.0);
    let rgb = raster::downscale(img, w, h);
    let marks = raster::marks(over, img.width, img.height, w, h);
    (0..h as usize)
        .map(|y| {
            let row: String = (0..w as usize)
                .map(|x| {
                    let i = y * w as usize + x;
                    if let Some(m) = marks.marks[i] {
                        return mark_char(m);
                    }
                    let p = &rgb.data[i * 3..i * 3 + 3];
                    let lum =
                        (2126 * p[0] as u32 + 7152 * p[1] as u32 + 722 * p[2] as u32) / 10_000;
                    RAMP[(lum as usize * (RAMP.len() - 1) + 127) / 255] as char
                })
                .collect();
            Line::raw(row)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bright_frame_is_dense_and_the_grid_shows() {
        let mut img = Image::new(160, 90);
        img.bgr.iter_mut().for_each(|b| *b = 255);
        let l = lines(&img, raster::Overlay::default(), 40, 12);
        assert_eq!(l.len(), 11);
        let text: String = l.iter().map(|l| l.to_string()).collect();
        assert!(text.contains('@'));
        assert!(text.contains('+'));
        assert!(!text.contains(' '));
    }
}
