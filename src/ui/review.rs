//! The photo review: the photo folder's photos, this flight's and earlier ones, newest
//! first, each with its scores and what took it, and the selected one in the preview.
//! Opened and closed with `v`; `j` and `k` move down and up the list. Every other key
//! keeps its meaning, so the drone can be flown (and aborted) with the review open.

use crate::drone::Pixels;
use crate::record::catalogue::{self, PhotoEntry};
use std::path::{Path, PathBuf};

/// The review's state.
#[derive(Debug, Clone)]
pub struct Review {
    /// The folder listed.
    pub dir: PathBuf,
    /// Its photos, newest first.
    pub photos: Vec<PhotoEntry>,
    /// The selected one.
    pub selected: usize,
    /// Photos taken at or after this time (`YYYYMMDD-HHMMSS.mmm`, UTC) are this flight's.
    pub since: String,
    /// Why the folder or the selected photo could not be read, if so.
    pub problem: Option<String>,
    /// The selected photo's pixels, once read: (its index in `photos`, pixels).
    image: Option<(usize, Pixels)>,
}

impl Review {
    /// Lists `dir`; photos from `since` on are marked as this flight's.
    pub fn open(dir: &Path, since: &str) -> Review {
        let (photos, problem) = match catalogue::list(dir) {
            Ok(c) => {
                let broken = (!c.broken.is_empty())
                    .then(|| format!("{} sidecar(s) could not be read", c.broken.len()));
                (c.photos, broken)
            }
            Err(e) => (Vec::new(), Some(e.to_string())),
        };
        Review {
            dir: dir.to_path_buf(),
            photos,
            selected: 0,
            since: since.to_string(),
            problem,
            image: None,
        }
    }

    /// Whether `p` was taken this flight.
    pub fn this_flight(&self, p: &PhotoEntry) -> bool {
        p.time >= self.since
    }

    /// Photos this flight took.
    pub fn taken_now(&self) -> usize {
        self.photos.iter().filter(|p| self.this_flight(p)).count()
    }

    /// Moves the selection by `by` (negative: newer), within the list.
    pub fn select(&mut self, by: isize) {
        let last = self.photos.len().saturating_sub(1);
        self.selected = self.selected.saturating_add_signed(by).min(last);
    }

    /// The selected photo.
    pub fn current(&self) -> Option<&PhotoEntry> {
        self.photos.get(self.selected)
    }

    /// The number the selected photo goes to the preview encoder under (apart from the
    /// video's frame numbers, which count up from 0).
    pub fn frame_key(&self) -> u64 {
        u64::MAX - self.selected as u64
    }

    /// The selected photo's pixels, when read.
    pub fn image(&self) -> Option<&Pixels> {
        self.image
            .as_ref()
            .filter(|(i, _)| *i == self.selected)
            .map(|(_, p)| p)
    }

    /// Reads the selected photo if it is not read yet; a photo that cannot be read is
    /// the review's problem, and the list stays.
    pub fn load(&mut self) {
        let Some(entry) = self.current() else {
            return;
        };
        if self.image().is_some() {
            return;
        }
        match read(&entry.photo) {
            Ok(px) => {
                self.image = Some((self.selected, px));
                self.problem = None;
            }
            Err(why) => {
                self.image = None;
                self.problem = Some(why.to_string());
            }
        }
    }
}

/// Why the selected photo could not be shown.
#[derive(Debug, thiserror::Error)]
pub enum PhotoError {
    /// Its file could not be read.
    #[error("{}: {source}", path.display())]
    Read {
        /// The photo.
        path: PathBuf,
        /// What the file system said.
        source: std::io::Error,
    },
    /// It is not an image OpenCV decodes.
    #[error(transparent)]
    Decode(#[from] crate::vision::VisionError),
}

fn read(path: &Path) -> Result<Pixels, PhotoError> {
    use crate::config::input_file;
    let bytes =
        input_file::read(path, input_file::IMAGE_MAX).map_err(|source| PhotoError::Read {
            path: path.to_path_buf(),
            source,
        })?;
    let mat = crate::vision::image_file::decode(path, &bytes)?;
    Ok(crate::vision::mat::from_mat(&mat)?.into())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn photo(dir: &Path, stamp: &str, e: f64) {
        let name = format!("skyframe-{stamp}-f000001");
        let img = opencv::core::Mat::new_rows_cols_with_default(
            36,
            64,
            opencv::core::CV_8UC3,
            opencv::core::Scalar::new(40.0, 160.0, 90.0, 0.0),
        )
        .unwrap();
        let path = dir.join(format!("{name}.jpg"));
        opencv::imgcodecs::imwrite(path.to_str().unwrap(), &img, &opencv::core::Vector::new())
            .unwrap();
        std::fs::write(
            dir.join(format!("{name}.json")),
            format!(
                r#"{{"score": {{"E": {e}, "E_RT": 0.9, "E_VB": 1.0, "E_RS": 0.8}},
                    "style": "group", "strategy": "servo", "detector": "haar",
                    "wall_time": "{stamp}"}}"#
            ),
        )
        .unwrap();
    }

    #[test]
    fn the_review_lists_newest_first_marks_this_flight_and_reads_the_selected_photo() {
        let dir = tempfile::tempdir().unwrap();
        photo(dir.path(), "20261217-101500.000", 0.91);
        photo(dir.path(), "20261218-090000.000", 0.97);
        let mut r = Review::open(dir.path(), "20261218-080000.000");
        assert_eq!(r.photos.len(), 2);
        assert_eq!(r.current().unwrap().score.e, 0.97, "newest first");
        assert_eq!(r.taken_now(), 1);
        assert!(r.this_flight(&r.photos[0]) && !r.this_flight(&r.photos[1]));
        assert!(r.image().is_none());
        r.load();
        let px = r.image().expect("read");
        assert_eq!((px.width(), px.height()), (64, 36));
        r.select(5);
        assert_eq!(r.selected, 1, "stops at the oldest");
        assert!(r.image().is_none(), "the next photo is read afresh");
        r.select(-9);
        assert_eq!(r.selected, 0, "stops at the newest");
        // A photo that cannot be read says so, and the list stays.
        std::fs::write(&r.photos[1].photo, b"not a jpeg").unwrap();
        r.select(1);
        r.load();
        assert!(r.image().is_none());
        assert!(
            r.problem.as_deref().unwrap().contains("f000001.jpg"),
            "{:?}",
            r.problem
        );
        assert_eq!(r.photos.len(), 2);
    }

    #[test]
    fn an_empty_or_missing_folder_has_nothing_to_show() {
        let dir = tempfile::tempdir().unwrap();
        let mut r = Review::open(&dir.path().join("none"), "");
        assert!(r.photos.is_empty() && r.current().is_none() && r.problem.is_none());
        r.select(1);
        r.load();
        assert_eq!(r.selected, 0);
    }
}
