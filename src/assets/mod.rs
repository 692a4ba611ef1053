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
