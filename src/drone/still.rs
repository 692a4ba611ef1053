//! A still from the vehicle's own camera, as a link hands it to the flight core: the
//! JPEG the camera took and what it said of it, or why there is none.

/// A still the camera took and the link downloaded.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Still {
    /// The camera's index of the image (CAMERA_IMAGE_CAPTURED's image_index).
    pub image_index: i32,
    /// When the camera took it, µs since the Unix epoch (0 where the camera did not say).
    pub time_utc_us: u64,
    /// Where the camera kept it (its file URL).
    pub file_url: String,
    /// The file's bytes, as downloaded.
    pub jpeg: Vec<u8>,
}

/// Why a still triggered did not come.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct StillFailure(pub String);

/// What became of one still asked for: its ticket (as `Link::trigger_still` gave it)
/// and the still, or why not.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StillResult {
    /// The ticket the trigger returned.
    pub ticket: u32,
    /// The still, or why there is none.
    pub outcome: Result<Still, StillFailure>,
}
