//! The photos in a folder, read back from their sidecars: E and its terms, the style,
//! the strategy and the detector, when, newest first (`skyframe list photos`).

use crate::compose::Score;
use serde::Serialize;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// One photo and what its sidecar says of it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PhotoEntry {
    /// The JPEG.
    pub photo: PathBuf,
    /// When it was taken, UTC, `YYYYMMDD-HHMMSS.mmm` (from the sidecar, else the name).
    pub time: String,
    /// E and its terms (`E`, `E_RT`, ...; `null` where not defined).
    #[serde(flatten)]
    pub score: Score,
    /// The style it was scored in.
    pub style: String,
    /// The strategy that flew to it (none for a frame `score VIDEO` kept).
    pub strategy: Option<String>,
    /// Where its subjects came from.
    pub detector: Option<String>,
    /// The link it came over, or the video it was taken from.
    pub source: Option<String>,
    /// Seconds since take-off (flights only).
    pub flight_time_s: Option<f64>,
}

/// A folder's photos, newest first, and the sidecars that could not be read.
#[derive(Debug, Default)]
pub struct Catalogue {
    /// The photos, newest first.
    pub photos: Vec<PhotoEntry>,
    /// Sidecars that could not be read, with why.
    pub broken: Vec<(PathBuf, SidecarError)>,
}

/// Why a photo's sidecar could not be read.
#[derive(Debug, thiserror::Error)]
pub enum SidecarError {
    /// The file could not be read.
    #[error("{0}")]
    Read(#[from] std::io::Error),
    /// The file is not JSON.
    #[error("not JSON: {0}")]
    NotJson(#[source] serde_json::Error),
    /// Its `score` is not one skyframe writes.
    #[error("its score is not a skyframe score: {0}")]
    NotAScore(#[source] serde_json::Error),
}

/// Why a folder could not be listed.
#[derive(Debug, thiserror::Error)]
#[error("cannot read the photo folder {}: {source}", dir.display())]
pub struct CatalogueError {
    /// The folder.
    pub dir: PathBuf,
    /// Why.
    pub source: std::io::Error,
}

/// The photos in `dir` that have a sidecar, newest first; a folder that does not exist
/// has none.
pub fn list(dir: &Path) -> Result<Catalogue, CatalogueError> {
    let mut cat = Catalogue::default();
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(cat),
        Err(source) => {
            return Err(CatalogueError {
                dir: dir.to_path_buf(),
                source,
            })
        }
    };
    for entry in entries.flatten() {
        let photo = entry.path();
        let is_photo = photo.extension().is_some_and(|x| x == "jpg")
            && !photo
                .file_stem()
                .is_some_and(|s| s.to_string_lossy().ends_with(".still"));
        if !is_photo {
            continue;
        }
        let side = photo.with_extension("json");
        if !side.is_file() {
            continue;
        }
        match read_entry(&photo, &side) {
            Ok(e) => cat.photos.push(e),
            Err(why) => cat.broken.push((side, why)),
        }
    }
    cat.photos
        .sort_by(|a, b| (&b.time, &b.photo).cmp(&(&a.time, &a.photo)));
    cat.broken.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(cat)
}

fn read_entry(photo: &Path, side: &Path) -> Result<PhotoEntry, SidecarError> {
    let text = crate::config::input_file::read_text(side, crate::config::input_file::CONFIG_MAX)?;
    let v: Value = serde_json::from_str(&text).map_err(SidecarError::NotJson)?;
    let score = &v["score"];
    let terms: Score = serde_json::from_value(score.clone()).map_err(SidecarError::NotAScore)?;
    let text_of = |k: &str| v[k].as_str().map(str::to_string);
    let name_time = photo
        .file_stem()
        .and_then(|s| s.to_str())
        .and_then(|s| s.strip_prefix("skyframe-"))
        .map(|s| s.split("-f").next().unwrap_or(s).to_string());
    Ok(PhotoEntry {
        photo: photo.to_path_buf(),
        time: text_of("wall_time").or(name_time).unwrap_or_default(),
        score: terms,
        style: text_of("style")
            .or_else(|| score["style"].as_str().map(str::to_string))
            .unwrap_or_default(),
        strategy: text_of("strategy"),
        detector: text_of("detector"),
        source: text_of("link").or_else(|| text_of("video")),
        flight_time_s: v["flight_time_s"].as_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, sidecar: &str) {
        std::fs::write(dir.join(format!("{name}.jpg")), b"\xff\xd8").unwrap();
        std::fs::write(dir.join(format!("{name}.json")), sidecar).unwrap();
    }

    #[test]
    fn photos_come_newest_first_with_their_scores_and_broken_sidecars_apart() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        write(
            d,
            "skyframe-20261217-101500.000-f000010",
            r#"{"score": {"E": 0.9, "E_RT": 0.8, "E_point": 0.8, "E_line": null, "E_VB": 1.0, "E_RS": 0.95},
                "style": "single-thirds", "strategy": "servo", "detector": "yunet",
                "link": "sim:portrait", "flight_time_s": 7.5, "wall_time": "20261217-101500.000"}"#,
        );
        write(
            d,
            "skyframe-20261218-090000.000-f000412",
            r#"{"score": {"E": 0.7, "style": "group"}, "style": "group", "video": "clip.mp4"}"#,
        );
        write(d, "skyframe-20261218-100000.000-f000001", "{not json");
        // A photo with no sidecar, a MAVLink camera's still, and another file: not listed.
        std::fs::write(d.join("lonely.jpg"), b"\xff\xd8").unwrap();
        write(d, "skyframe-20261217-101500.000-f000010.still", "{}");
        std::fs::write(d.join("notes.txt"), b"hi").unwrap();
        let cat = list(d).unwrap();
        let names: Vec<String> = cat
            .photos
            .iter()
            .map(|p| p.photo.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(
            names,
            [
                "skyframe-20261218-090000.000-f000412.jpg",
                "skyframe-20261217-101500.000-f000010.jpg"
            ]
        );
        let video = &cat.photos[0];
        assert_eq!(video.time, "20261218-090000.000", "from the name");
        assert_eq!((video.strategy.as_deref(), video.score.e_rt), (None, None));
        assert_eq!(video.source.as_deref(), Some("clip.mp4"));
        let flight = &cat.photos[1];
        assert_eq!(
            (flight.score.e, flight.score.e_line, flight.score.e_rs),
            (0.9, None, Some(0.95))
        );
        assert_eq!(flight.strategy.as_deref(), Some("servo"));
        assert_eq!(flight.detector.as_deref(), Some("yunet"));
        assert_eq!(cat.broken.len(), 1);
        assert!(
            cat.broken[0].1.to_string().starts_with("not JSON"),
            "{:?}",
            cat.broken
        );
    }

    #[test]
    fn a_folder_that_is_not_there_has_no_photos() {
        let dir = tempfile::tempdir().unwrap();
        let cat = list(&dir.path().join("none")).unwrap();
        assert!(cat.photos.is_empty() && cat.broken.is_empty());
    }
}
