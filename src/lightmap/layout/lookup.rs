//! Finding texels: a surface point's patch and (u, v), its texel, and the filtered value there.

use super::{Layout, Mapping, face_axes};
use crate::accel::{NO_PATCH, PrimInfo};
use crate::geometry::{Quad, Shape};
use crate::lightmap::quadtree::{Edge, Quadtree, SmoothCorners};
use crate::sampling::to_frame;
use glam::Vec3A;

impl Layout {
    /// The patch and (u, v) coordinates of point `p` on `shape` (barycentrics (b1, b2) for mesh
    /// triangles), on its `front` side (the one its geometric normal faces: the outside of closed
    /// shapes) or back, or None if it has no patch there.
    #[inline]
    pub fn coords(
        &self,
        shape: &Shape,
        info: &PrimInfo,
        p: Vec3A,
        front: bool,
    ) -> Option<(usize, f32, f32)> {
        if info.patch == NO_PATCH {
            return None;
        }
        let base = info.patch as usize;
        let (offset, u, v) = match shape {
            Shape::Sdf(t) => {
                let b = t.bounds?;
                let (face, _, _) = cube_coords(t.normal(p));
                let (a1, a2) = face_axes(face / 2);
                let (e, lo) = (b.max - b.min, b.min);
                (face, (p[a1] - lo[a1]) / e[a1], (p[a2] - lo[a2]) / e[a2])
            }
            Shape::Quad(q) => {
                let (a, b) = quad_coords(q, p);
                (0, a, b)
            }
            Shape::Plane(_) => {
                let q = self.patches[base].region?;
                let (a, b) = quad_coords(&q, p);
                if !((0.0..=1.0).contains(&a) && (0.0..=1.0).contains(&b)) {
                    return None;
                }
                (0, a, b)
            }
            Shape::Sphere(s) => {
                let (face, s_, t) = cube_coords(p - s.center);
                (face, 0.5 * (s_ + 1.0), 0.5 * (t + 1.0))
            }
            Shape::Box(b) => {
                let local =
                    Vec3A::from(b.rotation.inverse() * glam::Vec3::from(p - b.center)) / b.half;
                let (face, _, _) = cube_coords(local);
                let (a1, a2) = face_axes(face / 2);
                (face, 0.5 * (local[a1] + 1.0), 0.5 * (local[a2] + 1.0))
            }
            Shape::Cylinder(c) => {
                let q = p - c.base;
                let (t1, t2) = (to_frame(c.axis, Vec3A::X), to_frame(c.axis, Vec3A::Y));
                let phi = q.dot(t2).atan2(q.dot(t1));
                (
                    0,
                    (phi / std::f32::consts::TAU + 0.5),
                    q.dot(c.axis) / c.height,
                )
            }
            Shape::Triangle(t) => {
                let (b1, b2) = barycentrics(t, p);
                (0, b1, b2)
            }
        };
        let sides = match shape {
            Shape::Sphere(_) | Shape::Box(_) | Shape::Sdf(_) => 6,
            _ => 1,
        };
        Some((base + offset + if front { 0 } else { sides }, u, v))
    }

    /// `coords` of a point `p` in the plane of a flat primitive (quad, plane, triangle); None
    /// where `p` lies off the primitive, off its patch (a plane's region) or the primitive is
    /// not flat.
    #[inline]
    pub fn flat_coords(
        &self,
        shape: &Shape,
        info: &PrimInfo,
        p: Vec3A,
        front: bool,
    ) -> Option<(usize, f32, f32)> {
        // a quad's and a triangle's coords are their own (u, v) and barycentrics
        let (patch, u, v) = self.coords(shape, info, p, front)?;
        let on = match shape {
            Shape::Plane(_) => true,
            Shape::Quad(_) => (0.0..=1.0).contains(&u) && (0.0..=1.0).contains(&v),
            Shape::Triangle(_) => u >= 0.0 && v >= 0.0 && u + v <= 1.0,
            _ => false,
        };
        on.then_some((patch, u, v))
    }

    /// The texel holding (u, v) of patch `patch` (`local`: the triangle within a mesh patch).
    #[inline]
    pub fn texel(&self, patch: usize, local: u32, u: f32, v: f32) -> usize {
        let p = &self.patches[patch];
        if let Some(t) = &p.tree {
            return p.first + t.locate(u, v).0;
        }
        let cell = |x: f32, n: u32| ((x * n as f32) as i64).clamp(0, n as i64 - 1) as usize;
        p.first
            + match p.mapping {
                Mapping::Grid { w, h } => cell(v, h) * w as usize + cell(u, w),
                Mapping::CubeFace { n } => cell(v, n) * n as usize + cell(u, n),
                Mapping::Triangles { n, .. } => (local * n * n) as usize + sub_triangle(n, u, v),
            }
    }

    /// `filtered` at each of `points` into `out`, sharing the work between nearby points.
    pub fn filtered_near(
        &self,
        field: &[Vec3A],
        patch: usize,
        local: u32,
        points: &[(f32, f32)],
        out: &mut [Vec3A],
    ) {
        let p = &self.patches[patch];
        if let Some(t) = &p.tree {
            return t.filtered_near(&field[p.first..p.first + t.leaves()], points, out);
        }
        for (&(u, v), out) in points.iter().zip(out) {
            *out = self.filtered(field, patch, local, u, v);
        }
    }

    /// Value of a per-texel field at (u, v) of `patch`: bilinear between texel centres on grids
    /// and cube faces (clamped at the patch edges), the texel's own value on mesh triangles.
    /// Adaptive texels interpolate within a level only (`Quadtree::filtered`).
    #[inline]
    pub fn filtered(&self, field: &[Vec3A], patch: usize, local: u32, u: f32, v: f32) -> Vec3A {
        self.interpolated(field, patch, local, (u, v), Edge::Clamp, Quadtree::filtered)
    }

    /// `filtered` for a field that is smooth everywhere (indirect light): extended linearly
    /// toward the patch's edges (`Edge::Extend`), and adaptive texels interpolated across
    /// refinement boundaries too (`Quadtree::smooth`), a tree's corners read from `corners`
    /// where it holds them (one entry per patch, from `Quadtree::smooth_corners` on this field;
    /// the same values).
    #[inline]
    pub fn smooth(
        &self,
        field: &[Vec3A],
        corners: &[Option<SmoothCorners>],
        patch: usize,
        local: u32,
        (u, v): (f32, f32),
    ) -> Vec3A {
        let table = corners.get(patch).and_then(Option::as_ref);
        self.interpolated(
            field,
            patch,
            local,
            (u, v),
            Edge::Extend,
            |t, f, u, v| match table {
                Some(c) => t.smooth_with(f, c, u, v),
                None => t.smooth(f, u, v),
            },
        )
    }

    /// Bilinear between texel centres with `edge`'s rule at the patch's edges, adaptive
    /// texels read by `tree`.
    #[inline(always)]
    fn interpolated(
        &self,
        field: &[Vec3A],
        patch: usize,
        local: u32,
        (u, v): (f32, f32),
        edge: Edge,
        tree: impl Fn(&Quadtree, &[Vec3A], f32, f32) -> Vec3A,
    ) -> Vec3A {
        let p = &self.patches[patch];
        if let Some(t) = &p.tree {
            return tree(t, &field[p.first..p.first + t.leaves()], u, v);
        }
        let (w, h) = match p.mapping {
            Mapping::Grid { w, h } => (w, h),
            Mapping::CubeFace { n } => (n, n),
            Mapping::Triangles { .. } => return field[self.texel(patch, local, u, v)],
        };
        let ((x0, x1, tx), (y0, y1, ty)) = (edge.centres(u, w), edge.centres(v, h));
        let at = |x: u32, y: u32| field[p.first + (y * w + x) as usize];
        let top = at(x0, y0) * (1.0 - tx) + at(x1, y0) * tx;
        let bottom = at(x0, y1) * (1.0 - tx) + at(x1, y1) * tx;
        edge.finish(top * (1.0 - ty) + bottom * ty)
    }
}

/// Cube-map face (0..6 as `CUBE_FACES`) and in-face coordinates in [-1, 1] of direction `d`.
#[inline]
pub(super) fn cube_coords(d: Vec3A) -> (usize, f32, f32) {
    let a = d.abs();
    let axis = if a.x >= a.y && a.x >= a.z {
        0
    } else if a.y >= a.z {
        1
    } else {
        2
    };
    let face = 2 * axis + (d[axis] < 0.0) as usize;
    let (a1, a2) = face_axes(axis);
    let m = a[axis].max(f32::MIN_POSITIVE);
    (
        face,
        (d[a1] / m).clamp(-1.0, 1.0),
        (d[a2] / m).clamp(-1.0, 1.0),
    )
}

/// (a, b) of `p` along the quad's edges.
#[inline]
fn quad_coords(q: &Quad, p: Vec3A) -> (f32, f32) {
    let n = q.edge_u.cross(q.edge_v);
    let d = p - q.origin;
    let inv = 1.0 / n.length_squared();
    (
        d.cross(q.edge_v).dot(n) * inv,
        q.edge_u.cross(d).dot(n) * inv,
    )
}

/// Barycentrics (b1, b2) of `p` in the triangle's plane.
#[inline]
fn barycentrics(t: &crate::geometry::Triangle, p: Vec3A) -> (f32, f32) {
    let (e1, e2, d) = (t.v1 - t.v0, t.v2 - t.v0, p - t.v0);
    let (d00, d01, d11) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
    let (d20, d21) = (d.dot(e1), d.dot(e2));
    let inv = 1.0 / (d00 * d11 - d01 * d01);
    ((d11 * d20 - d01 * d21) * inv, (d00 * d21 - d01 * d20) * inv)
}

/// Index of the sub-triangle holding barycentrics (b1, b2) in the n^2 equal-area split:
/// "lower" cells first (n(n+1)/2 of them), then "upper" ones.
#[inline]
pub(super) fn sub_triangle(n: u32, b1: f32, b2: f32) -> usize {
    let n = n as i64;
    let (x, y) = (b1.max(0.0) * n as f32, b2.max(0.0) * n as f32);
    let i = (x as i64).clamp(0, n - 1);
    let j = (y as i64).clamp(0, n - 1 - i);
    let upper = (x - i as f32) + (y - j as f32) > 1.0 && i + j < n - 1;
    let row = |i: i64, len: i64| i * len - i * (i - 1) / 2;
    (if upper {
        n * (n + 1) / 2 + row(i, n - 1) + j
    } else {
        row(i, n) + j
    }) as usize
}
