//! Data files compiled into the binary, so that every command works from any folder.
//!
//! Imports: none.

/// A public-domain portrait and the face box OpenCV's frontal cascade finds in it.
#[derive(Debug, Clone, Copy)]
pub struct PortraitFile {
    /// Short name, as scene files say it (`face = "astronaut"`).
    pub name: &'static str,
    /// The encoded image.
    pub bytes: &'static [u8],
    /// The face box (x, y, w, h) in the image, from `assets/faces/PROVENANCE.md`.
    pub face: [f64; 4],
}

/// The two portraits of `assets/faces/` (see PROVENANCE.md there).
pub const PORTRAITS: [PortraitFile; 2] = [
    PortraitFile {
        name: "astronaut",
        bytes: include_bytes!("faces/astronaut.png"),
        face: [177.0, 66.0, 95.0, 95.0],
    },
    PortraitFile {
        name: "hopper",
        bytes: include_bytes!("faces/grace_hopper.jpg"),
        face: [155.0, 105.0, 222.0, 222.0],
    },
];

/// A face seen side-on, for the sides of the simulator's heads (PROVENANCE.md).
#[derive(Debug, Clone, Copy)]
pub struct ProfileFile {
    /// The encoded image (grey).
    pub bytes: &'static [u8],
    /// The crop around the head, (x, y, w, h), the nose toward the crop's right edge.
    pub crop: [f64; 4],
    /// The profile face box OpenCV's profile cascade finds, in the image.
    pub face: [f64; 4],
}

/// The cameraman of `assets/faces/cameraman.png`, facing right.
pub const PROFILE: ProfileFile = ProfileFile {
    bytes: include_bytes!("faces/cameraman.png"),
    crop: [165.0, 58.0, 97.0, 147.0],
    face: [185.0, 100.0, 75.0, 95.0],
};
