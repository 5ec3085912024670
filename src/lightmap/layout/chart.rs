//! Charts: a patch's (u, v) as an affine function of position on the plane of a surface point,
//! exact on flat primitives (quads, plane regions, box faces, mesh triangles) and the tangent
//! plane's first-order map on curved ones (spheres, cylinders, distance fields).

use super::{Layout, face_axes};
use crate::accel::PrimInfo;
use crate::geometry::Shape;
use crate::sampling::to_frame;
use glam::Vec3A;

/// The part of (u, v) a patch covers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Domain {
    /// [0, 1]^2 (grids, cube faces, plane regions).
    Square,
    /// u, v >= 0, u + v <= 1 (a mesh triangle's barycentrics).
    Triangle,
}

/// (u, v) of `patch` near a surface point: u = u0 + du . (x - origin) for x on the plane
/// through `origin` with unit normal `normal` (v the same with `dv`).
#[derive(Clone, Copy, Debug)]
pub struct Chart {
    /// The patch.
    pub patch: usize,
    /// The triangle within a mesh patch (0 otherwise).
    pub local: u32,
    /// A point of the plane (the surface point).
    pub origin: Vec3A,
    /// Unit normal of the plane.
    pub normal: Vec3A,
    /// (u, v) at `origin`.
    pub uv: (f32, f32),
    /// Gradient of u along the plane (1/m).
    pub du: Vec3A,
    /// Gradient of v along the plane (1/m).
    pub dv: Vec3A,
    /// Where the patch's texels are.
    pub domain: Domain,
    /// True on flat primitives (the map is the patch's own); false on a tangent plane.
    pub exact: bool,
}

impl Layout {
    /// The chart of `shape`'s patch at surface point `p` (geometric normal `ng`) on its `front`
    /// side, whose `coords` are `(patch, u, v)`, or None where (curved shapes) the patch changes within
    /// the finite-difference step of the tangent map.
    pub fn chart(
        &self,
        shape: &Shape,
        info: &PrimInfo,
        p: Vec3A,
        ng: Vec3A,
        front: bool,
        (patch, u, v): (usize, f32, f32),
    ) -> Option<Chart> {
        let flat = |du, dv, domain| Some((du, dv, domain, true));
        let (du, dv, domain, exact) = match shape {
            Shape::Quad(q) => flat_quad(q.edge_u, q.edge_v),
            Shape::Plane(_) => {
                let r = self.patches[info.patch as usize].region?;
                flat_quad(r.edge_u, r.edge_v)
            }
            Shape::Triangle(t) => {
                let (e1, e2) = (t.v1 - t.v0, t.v2 - t.v0);
                let (d00, d01, d11) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
                let inv = 1.0 / (d00 * d11 - d01 * d01);
                flat(
                    (d11 * e1 - d01 * e2) * inv,
                    (d00 * e2 - d01 * e1) * inv,
                    Domain::Triangle,
                )
            }
            Shape::Box(b) => {
                // the face `coords` chose: patches run +x, -x, +y, -y, +z, -z on each side
                let face = (patch - info.patch as usize) % 6;
                let (a1, a2) = face_axes(face / 2);
                let world = |a: usize| {
                    Vec3A::from(b.rotation * glam::Vec3::from(Vec3A::AXES[a])) * 0.5 / b.half[a]
                };
                flat(world(a1), world(a2), Domain::Square)
            }
            Shape::Sphere(_) | Shape::Cylinder(_) | Shape::Sdf(_) => {
                let diagonal = shape.aabb().map_or(1.0, |b| (b.max - b.min).length());
                let h = 1e-3 * diagonal;
                let at = |d: Vec3A| {
                    self.coords(shape, info, p + d, front)
                        .filter(|c| c.0 == patch)
                        .map(|(_, u, v)| Vec3A::new(u, v, 0.0))
                };
                let (t1, t2) = (to_frame(ng, Vec3A::X), to_frame(ng, Vec3A::Y));
                let g1 = (at(h * t1)? - at(-h * t1)?) / (2.0 * h);
                let g2 = (at(h * t2)? - at(-h * t2)?) / (2.0 * h);
                Some((
                    g1.x * t1 + g2.x * t2,
                    g1.y * t1 + g2.y * t2,
                    Domain::Square,
                    false,
                ))
            }
        }?;
        Some(Chart {
            patch,
            local: info.local,
            origin: p,
            normal: ng,
            uv: (u, v),
            du,
            dv,
            domain,
            exact,
        })
    }
}

/// Gradients of a quad's (a, b) coordinates along its edges, for `Layout::chart`.
fn flat_quad(edge_u: Vec3A, edge_v: Vec3A) -> Option<(Vec3A, Vec3A, Domain, bool)> {
    let n = edge_u.cross(edge_v);
    let inv = 1.0 / n.length_squared();
    Some((
        edge_v.cross(n) * inv,
        n.cross(edge_u) * inv,
        Domain::Square,
        true,
    ))
}
