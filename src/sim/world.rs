//! The scene at one instant as things to draw: flat-shaded boxes, textured face quads,
//! the ring board. People are built from boxes (legs, torso, arms, neck, head) with the
//! portrait's face on a quad in front of the head, turned the way the scene says.

use super::camera::{lift, V2, V3};
use super::scene::{Scene, StructureKind, SubjectKind};
use crate::assets::PROFILE;
use crate::compose::Rect;
use crate::drone::body_axes;

/// What a quad shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Material {
    /// One colour (BGR), shaded by the quad's normal.
    Flat([u8; 3]),
    /// A face texture (index into the portraits), transparent outside its ellipse.
    Face(usize),
    /// Concentric black and white rings, `n` of them, on a white board.
    Rings(u32),
}

/// A flat four-cornered surface: `origin + s * edge_u + t * edge_v`, s and t in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quad {
    /// The corner at s = t = 0 (for textures: the image's top-left).
    pub origin: V3,
    /// Along the texture's width.
    pub edge_u: V3,
    /// Along the texture's height (downward on faces and boards).
    pub edge_v: V3,
    /// What it shows.
    pub material: Material,
    /// Drawn from both sides (boards), or only from the side its normal faces.
    pub two_sided: bool,
    /// A part of a head that shows a face, with where the person stands and the way
    /// they face: the frontal face shows only within `MAX_FACE_ANGLE_DEG` of the way
    /// they face, a profile on a side of the head only beyond it. A head shows one face
    /// from anywhere (a box would show the front and a profile side by side, two faces
    /// on one head).
    pub head: Option<(HeadView, V2, V2)>,
}

/// Which face of a head a quad shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HeadView {
    /// The frontal face.
    Front,
    /// A profile, on a side of the head.
    Side,
}

/// A face is seen frontal when the person faces within this angle of the camera, and
/// side-on beyond it, degrees.
pub(crate) const MAX_FACE_ANGLE_DEG: f64 = 60.0;

/// Whether a person at `at` facing `facing` faces within `max_deg` of `eye`.
pub(crate) fn faces_within(eye: V2, at: V2, facing: V2, max_deg: f64) -> bool {
    let to = eye - at;
    let len = to.norm();
    len > 1e-9 && facing.dot(&to) / len >= max_deg.to_radians().cos()
}

impl Quad {
    /// The outward normal, edge_v x edge_u (right-handed, facing the viewer who sees
    /// edge_u to the right and edge_v downward).
    pub fn normal(&self) -> V3 {
        self.edge_v.cross(&self.edge_u)
    }

    /// The four corners, in drawing order.
    pub fn corners(&self) -> [V3; 4] {
        let o = self.origin;
        let a = o + self.edge_u;
        let b = a + self.edge_v;
        let c = o + self.edge_v;
        [o, a, b, c]
    }

    /// The centre.
    pub fn center(&self) -> V3 {
        self.origin + (self.edge_u + self.edge_v) * 0.5
    }

    /// Whether a camera at `eye` sees it: from the side its normal faces (either, if
    /// two-sided), a head's frontal face only from near its front, and a profile only
    /// from well off it.
    pub fn seen_from(&self, eye: V3) -> bool {
        let facing_side = self.two_sided || self.normal().dot(&(eye - self.center())) > 0.0;
        facing_side
            && self.head.is_none_or(|(view, at, facing)| {
                let frontal = faces_within(eye.xy(), at, facing, MAX_FACE_ANGLE_DEG);
                frontal == (view == HeadView::Front)
            })
    }
}

/// Where a person is and where their face sits, for truth and tests.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PersonPose {
    /// Feet position (east, north), m.
    pub at: V2,
    /// Standing height, m.
    pub height: f64,
    /// Unit vector the person faces.
    pub facing: V2,
    /// The face quad (the face box is `FACE_BOX` of it).
    pub face_quad: Quad,
    /// The sides of the head, right then left, each showing a profile (the profile's
    /// face box is `profile_box` of it).
    pub side_quads: [Quad; 2],
}

/// A circle board, for truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoardPose {
    /// Centre of the rings.
    pub center: V3,
    /// Outer ring radius, m.
    pub radius: f64,
    /// Unit normal, the way the board faces.
    pub facing: V2,
}

/// Everything drawable at one instant.
#[derive(Debug, Clone, Default)]
pub struct World {
    /// Every surface.
    pub quads: Vec<Quad>,
    /// The people, in scene order.
    pub people: Vec<PersonPose>,
    /// The circle boards.
    pub boards: Vec<BoardPose>,
    /// Vertical edges of structures (bottom, top), for the oracle's lines.
    pub vertical_edges: Vec<(V3, V3)>,
}

/// Half the width of a person across the arms, m (2.6 face boxes across, as
/// `vision::body` estimates).
pub(crate) const PERSON_HALF_WIDTH: f64 = 0.26;
/// Half a person's depth, m.
pub(crate) const PERSON_HALF_DEPTH: f64 = 0.13;

/// Height of the face box the cascade finds, m (so a face 4 m away at 1280x720 and 80
/// degrees is about 38 px).
pub const FACE_BOX_M: f64 = 0.20;
/// The face quad, in face boxes: 1.4 wide, 1.7 tall, the face box 0.2 from the left and
/// 0.45 from the top.
pub(crate) const FACE_QUAD: (f64, f64, f64, f64) = (1.4, 1.7, 0.2, 0.45);
/// The face box within the face quad, as fractions (s0, t0, s1, t1).
pub(crate) const FACE_BOX: (f64, f64, f64, f64) = (
    FACE_QUAD.2 / FACE_QUAD.0,
    FACE_QUAD.3 / FACE_QUAD.1,
    (FACE_QUAD.2 + 1.0) / FACE_QUAD.0,
    (FACE_QUAD.3 + 1.0) / FACE_QUAD.1,
);

/// Face textures after the portraits: the profile facing the quad's +s edge (the right
/// side of a head), then its mirror (the left side).
pub(crate) const PROFILE_RIGHT: usize = 2;
/// The mirrored profile, for the left side of a head.
pub(crate) const PROFILE_LEFT: usize = 3;

/// The profile face box within a side quad, as fractions (s0, t0, s1, t1): on the right
/// side (`mirrored` false) the face looks toward s = 1, on the left toward s = 0.
pub(crate) fn profile_box(mirrored: bool) -> (f64, f64, f64, f64) {
    let [cx, cy, cw, ch] = PROFILE.crop;
    let [fx, fy, fw, fh] = PROFILE.face;
    let (s0, s1) = ((fx - cx) / cw, (fx + fw - cx) / cw);
    let (t0, t1) = ((fy - cy) / ch, (fy + fh - cy) / ch);
    if mirrored {
        (1.0 - s1, t0, 1.0 - s0, t1)
    } else {
        (s0, t0, s1, t1)
    }
}

/// The face box of a portrait's crop for the face quad, in source-image pixels.
pub(crate) fn face_crop(face: [f64; 4]) -> Rect {
    let [x, y, w, h] = face;
    Rect::new(
        x - FACE_QUAD.2 * w,
        y - FACE_QUAD.3 * h,
        FACE_QUAD.0 * w,
        FACE_QUAD.1 * h,
    )
}

const SHIRTS: [[u8; 3]; 4] = [[150, 60, 40], [40, 120, 170], [90, 90, 90], [60, 140, 60]];
const TROUSERS: [[u8; 3]; 3] = [[70, 40, 30], [50, 50, 50], [110, 90, 60]];
const SKIN: [u8; 3] = [120, 150, 200];
const HAIR: [[u8; 3]; 2] = [[30, 45, 70], [150, 150, 160]];

/// The profile quads on both sides of a head: the crop scaled so that its profile face
/// box is `FACE_BOX_M` tall, its top at the top of the head, the nose just ahead of the
/// face.
fn side_quads(at: V2, right: V2, fwd: V2, h: f64) -> [Quad; 2] {
    let [_, _, cw, ch] = PROFILE.crop;
    let m_per_px = FACE_BOX_M / PROFILE.face[3];
    let (qw, qh) = (cw * m_per_px, ch * m_per_px);
    let (side, nose) = (0.131, 0.14);
    let down = V3::new(0.0, 0.0, -qh);
    [
        Quad {
            origin: lift(at + right * side + fwd * (nose - qw), h),
            edge_u: lift(fwd * qw, 0.0),
            edge_v: down,
            material: Material::Face(PROFILE_RIGHT),
            two_sided: false,
            head: Some((HeadView::Side, at, fwd)),
        },
        Quad {
            origin: lift(at - right * side + fwd * nose, h),
            edge_u: lift(fwd * -qw, 0.0),
            edge_v: down,
            material: Material::Face(PROFILE_LEFT),
            two_sided: false,
            head: Some((HeadView::Side, at, fwd)),
        },
    ]
}

/// An upright box in a local frame (right, forward) around (cx, cy): x across, y along
/// `fwd`, z from z0 to z1, as six quads.
#[allow(clippy::too_many_arguments)]
fn oriented_box(
    out: &mut Vec<Quad>,
    c: V2,
    right: V2,
    fwd: V2,
    half_w: f64,
    half_d: f64,
    z0: f64,
    z1: f64,
    color: [u8; 3],
) {
    let p = |s: f64, t: f64, z: f64| -> V3 { lift(c + right * s + fwd * t, z) };
    let r3 = lift(right, 0.0);
    let f3 = lift(fwd, 0.0);
    let down = V3::new(0.0, 0.0, -(z1 - z0));
    let flat = Material::Flat(color);
    let w = 2.0 * half_w;
    let d = 2.0 * half_d;
    // Each face's edge_u runs to the right of a viewer outside it, edge_v downward, so
    // that edge_v x edge_u points out. Front (+fwd), back, right, left, top; the bottom
    // is never seen from above the ground.
    let quads = [
        (p(half_w, half_d, z1), r3 * -w, down),
        (p(-half_w, -half_d, z1), r3 * w, down),
        (p(half_w, -half_d, z1), f3 * d, down),
        (p(-half_w, half_d, z1), f3 * -d, down),
        (p(-half_w, half_d, z1), r3 * w, f3 * -d),
    ];
    for (origin, edge_u, edge_v) in quads {
        out.push(Quad {
            origin,
            edge_u,
            edge_v,
            material: flat,
            two_sided: false,
            head: None,
        });
    }
}

impl World {
    /// The scene at time `t` seconds (walkers have walked, until `walk_until`, and turners have
    /// turned as their `turns` say).
    pub fn at(scene: &Scene, t: f64) -> World {
        let mut w = World::default();
        let mut person_index = 0;
        for s in &scene.subjects {
            let at = V2::from(s.position_at(t));
            let (fwd, right) = body_axes(s.facing_at(t));
            match s.kind {
                SubjectKind::Person => {
                    let i = person_index;
                    person_index += 1;
                    let h = s.height;
                    let shirt = SHIRTS[i % SHIRTS.len()];
                    let q = &mut w.quads;
                    oriented_box(
                        q,
                        at,
                        right,
                        fwd,
                        0.17,
                        0.11,
                        0.0,
                        0.47 * h,
                        TROUSERS[i % TROUSERS.len()],
                    );
                    oriented_box(q, at, right, fwd, 0.17, 0.13, 0.47 * h, h - 0.40, shirt);
                    for side in [-1.0, 1.0] {
                        let c = at + right * (side * 0.215);
                        oriented_box(q, c, right, fwd, 0.045, 0.06, 0.46 * h, h - 0.42, shirt);
                    }
                    oriented_box(q, at, right, fwd, 0.06, 0.06, h - 0.41, h - 0.33, SKIN);
                    let face_idx = usize::from(s.face.as_deref() == Some("hopper"));
                    oriented_box(q, at, right, fwd, 0.13, 0.12, h - 0.34, h, HAIR[face_idx]);
                    let (qw, qh) = (FACE_QUAD.0 * FACE_BOX_M, FACE_QUAD.1 * FACE_BOX_M);
                    let front = 0.121;
                    let face_quad = Quad {
                        origin: lift(at + right * (qw / 2.0) + fwd * front, h),
                        edge_u: lift(right * -qw, 0.0),
                        edge_v: V3::new(0.0, 0.0, -qh),
                        material: Material::Face(face_idx),
                        two_sided: false,
                        head: Some((HeadView::Front, at, fwd)),
                    };
                    w.quads.push(face_quad);
                    let side_quads = side_quads(at, right, fwd, h);
                    w.quads.extend(side_quads);
                    w.people.push(PersonPose {
                        at,
                        height: h,
                        facing: fwd,
                        face_quad,
                        side_quads,
                    });
                }
                SubjectKind::Circles => {
                    let r = s.radius.unwrap_or(0.5);
                    let side = 2.3 * r;
                    let center = lift(at, s.height);
                    w.quads.push(Quad {
                        origin: center + lift(right * (side / 2.0), side / 2.0),
                        edge_u: lift(right * -side, 0.0),
                        edge_v: V3::new(0.0, 0.0, -side),
                        material: Material::Rings(4),
                        two_sided: true,
                        head: None,
                    });
                    oriented_box(
                        &mut w.quads,
                        at - fwd * 0.02,
                        right,
                        fwd,
                        0.03,
                        0.02,
                        0.0,
                        s.height - side / 2.0,
                        [60, 60, 60],
                    );
                    w.boards.push(BoardPose {
                        center,
                        radius: r,
                        facing: fwd,
                    });
                }
            }
        }
        for st in &scene.structures {
            let [cx, cy, cz] = st.center;
            let [sx, sy, sz] = st.size;
            let color = match st.kind {
                StructureKind::Box => [150, 160, 175],
                StructureKind::Pole => [55, 55, 60],
            };
            let z0 = (cz - sz / 2.0).max(0.0);
            let z1 = cz + sz / 2.0;
            oriented_box(
                &mut w.quads,
                V2::new(cx, cy),
                V2::new(1.0, 0.0),
                V2::new(0.0, 1.0),
                sx / 2.0,
                sy / 2.0,
                z0,
                z1,
                color,
            );
            for (dx, dy) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let x = cx + dx * sx / 2.0;
                let y = cy + dy * sy / 2.0;
                w.vertical_edges
                    .push((V3::new(x, y, z0), V3::new(x, y, z1)));
            }
        }
        w
    }
}
