//! The schema of distance-field expressions (`[shapes.sdf]`, `op = "..."`).

use super::Triple;
use serde::Deserialize;

/// One node of a distance-field expression (`op = "..."`); lengths in metres, angles in
/// degrees.
#[derive(Debug, Deserialize)]
#[serde(tag = "op", rename_all = "snake_case", deny_unknown_fields)]
pub enum SdfFile {
    /// Sphere at the origin.
    Sphere {
        /// Radius.
        radius: f32,
    },
    /// Box centred at the origin.
    Box {
        /// Full extents.
        size: Triple,
    },
    /// Box with rounded edges; `size` is the outer size.
    RoundBox {
        /// Full outer extents.
        size: Triple,
        /// Edge radius.
        radius: f32,
    },
    /// Torus in the xz plane.
    Torus {
        /// Ring radius.
        major: f32,
        /// Tube radius.
        minor: f32,
    },
    /// Infinite cylinder along y.
    Cylinder {
        /// Radius.
        radius: f32,
    },
    /// Cylinder along y, centred.
    CappedCylinder {
        /// Radius.
        radius: f32,
        /// Full height.
        height: f32,
    },
    /// Cone, apex at the origin, opening down -y.
    Cone {
        /// Half-angle (degrees).
        angle: f32,
        /// Height.
        height: f32,
    },
    /// Half-space below a plane.
    Plane {
        /// Normal.
        normal: Triple,
        /// Distance of the plane from the origin along the normal.
        #[serde(default)]
        offset: f32,
    },
    /// Segment a-b swept by a sphere.
    Capsule {
        /// One end.
        a: Triple,
        /// Other end.
        b: Triple,
        /// Radius.
        radius: f32,
    },
    /// Union of several fields.
    Union {
        /// The fields.
        of: Vec<SdfFile>,
    },
    /// Intersection of several fields.
    Intersection {
        /// The fields.
        of: Vec<SdfFile>,
    },
    /// `from` minus `remove`.
    Subtraction {
        /// The field cut from.
        from: Box<SdfFile>,
        /// The field cut away.
        remove: Box<SdfFile>,
    },
    /// Smooth union (blend) of several fields.
    SmoothUnion {
        /// Blend radius.
        radius: f32,
        /// The fields.
        of: Vec<SdfFile>,
    },
    /// Moved by `offset`.
    Translate {
        /// Offset.
        offset: Triple,
        /// The field.
        child: Box<SdfFile>,
    },
    /// Rotated about x, then y, then z.
    Rotate {
        /// Angles (degrees).
        degrees: Triple,
        /// The field.
        child: Box<SdfFile>,
    },
    /// Scaled per axis (equal factors: an exact distance; unequal: a safe bound).
    Scale {
        /// Factors, all non-zero.
        factor: Triple,
        /// The field.
        child: Box<SdfFile>,
    },
    /// Any affine map, as 3 rows of 4 numbers (linear part and translation).
    Affine {
        /// Row-major 3x4 matrix.
        matrix: [[f32; 4]; 3],
        /// The field.
        child: Box<SdfFile>,
    },
    /// Repetition every `period` (0: none on that axis), `count` copies each side (absent:
    /// unbounded).
    Repeat {
        /// Period per axis.
        period: Triple,
        /// Copies each side of the original, per axis.
        count: Option<[u32; 3]>,
        /// The field.
        child: Box<SdfFile>,
    },
    /// Surface displaced by amplitude sin(f x) sin(f y) sin(f z).
    Displace {
        /// Amplitude.
        amplitude: f32,
        /// Spatial frequency (radians per metre).
        frequency: f32,
        /// The field.
        child: Box<SdfFile>,
    },
    /// Twisted about y.
    Twist {
        /// Degrees per metre along y.
        rate: f32,
        /// The field.
        child: Box<SdfFile>,
    },
    /// Bent in the xy plane.
    Bend {
        /// Degrees per metre along x.
        rate: f32,
        /// The field.
        child: Box<SdfFile>,
    },
}
