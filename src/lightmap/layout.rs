//! Patches: the 2D parameterisation of every diffuse surface into texels of known world-space
//! area. Quads, box faces, cylinders and plane regions are uniform (u, v) grids; spheres are
//! cube maps (no degenerate texels at the poles); meshes split each triangle into n^2 equal
//! sub-triangles. Every surface has a front and a back set of patches (the back after the
//! front), so light on one side never shows on the other.

use super::quadtree::Quadtree;
use super::{FINER, MAX_GRID_SIDE};
use crate::accel::{NO_PATCH, PrimInfo};
use crate::geometry::{Quad, Shape};
use crate::sampling::to_frame;
use glam::Vec3A;
use obvhs::aabb::Aabb;

/// Largest subdivision of one mesh triangle (n: n^2 sub-triangles).
pub const MAX_TRIANGLE_SPLIT: u32 = 16;

/// How a patch's texels cover its surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mapping {
    /// A `w` x `h` grid over (u, v) in [0, 1]^2, all texels of equal area.
    Grid {
        /// Texels along u.
        w: u32,
        /// Texels along v.
        h: u32,
    },
    /// One face of a sphere's cube map: `n` x `n` texels over the face's (s, t) in [-1, 1]^2.
    CubeFace {
        /// Texels per side.
        n: u32,
    },
    /// `count` triangles of a mesh, each split into `n` x `n` equal sub-triangles.
    Triangles {
        /// Subdivision per triangle edge.
        n: u32,
        /// Number of triangles.
        count: u32,
    },
}

impl Mapping {
    /// Texels in the patch.
    pub fn texels(&self) -> usize {
        match *self {
            Mapping::Grid { w, h } => w as usize * h as usize,
            Mapping::CubeFace { n } => n as usize * n as usize,
            Mapping::Triangles { n, count } => (n * n) as usize * count as usize,
        }
    }

    /// (width, height) of the patch's texel image: grids as they are, meshes one row per triangle.
    pub fn image_size(&self) -> (u32, u32) {
        match *self {
            Mapping::Grid { w, h } => (w, h),
            Mapping::CubeFace { n } => (n, n),
            Mapping::Triangles { n, count } => (n * n, count),
        }
    }

    /// A short name of the mapping, for headers and tables.
    pub fn describe(&self) -> String {
        match *self {
            Mapping::Grid { w, h } => format!("grid {w}x{h}"),
            Mapping::CubeFace { n } => format!("cube face {n}x{n}"),
            Mapping::Triangles { n, count } => format!("{count} triangles x {}", n * n),
        }
    }
}

/// One patch: a surface (or one face of it) and its texels.
#[derive(Clone, Debug)]
pub struct Patch {
    /// What it covers, e.g. `shapes[2] sphere, +x face`.
    pub surface: String,
    /// Texel arrangement.
    pub mapping: Mapping,
    /// Index of its first texel in the lightmap's texel arrays.
    pub first: usize,
    /// The bounded region of an infinite plane (planes only).
    pub region: Option<Quad>,
    /// Its texels may be refined (uniform-area grids and cube faces).
    pub refinable: bool,
    /// Adaptive texels over the mapping's (u, v) square, replacing the mapping's own.
    pub tree: Option<Quadtree>,
}

impl Patch {
    /// Texels in the patch.
    pub fn texels(&self) -> usize {
        match &self.tree {
            Some(t) => t.leaves(),
            None => self.mapping.texels(),
        }
    }

    /// A short name of its texel arrangement, for headers and tables.
    pub fn describe(&self) -> String {
        match &self.tree {
            Some(t) => format!(
                "adaptive {}x{} roots, {} texels, depth {}, over {}",
                t.w,
                t.h,
                t.leaves(),
                t.depth(),
                self.mapping.describe()
            ),
            None => self.mapping.describe(),
        }
    }

    /// (width, height) of its texel image: the mapping's, or for adaptive texels the
    /// smallest near-square image that holds them (row-major, zero-padded).
    pub fn image_size(&self) -> (u32, u32) {
        match &self.tree {
            Some(t) => padded_size(t.leaves()),
            None => self.mapping.image_size(),
        }
    }

    /// Root cells (w, h) and the level of the mapping's own texel size for adaptive texels
    /// over this patch (None: not refinable): as few roots as keep texels near square.
    pub fn root_grid(&self) -> Option<(u32, u32, u32)> {
        let (w, h) = match self.mapping {
            _ if !self.refinable => return None,
            Mapping::Grid { w, h } => (w, h),
            Mapping::CubeFace { n } => (n, n),
            Mapping::Triangles { .. } => return None,
        };
        let level = w.min(h).ilog2();
        Some((w.div_ceil(1 << level), h.div_ceil(1 << level), level))
    }
}

/// The near-square image size that holds `n` texels.
pub fn padded_size(n: usize) -> (u32, u32) {
    let w = (n as f64).sqrt().ceil().max(1.0) as usize;
    (w as u32, n.div_ceil(w).max(1) as u32)
}

/// Every patch of a scene and the area of every texel.
#[derive(Clone, Debug, Default)]
pub struct Layout {
    /// Patches in order; a primitive's `PrimInfo::patch` is its first patch.
    pub patches: Vec<Patch>,
    /// World-space area of each texel (m^2).
    pub areas: Vec<f32>,
    /// Target texel edge length (m).
    pub texel_size: f32,
}

const CUBE_FACES: [&str; 6] = ["+x", "-x", "+y", "-y", "+z", "-z"];

impl Layout {
    /// `build`, coarser where `texel_size` would need more than `max_texels` texels (then
    /// with a warning saying so).
    pub fn build_within(
        prims: &mut [(Shape, PrimInfo)],
        is_diffuse: impl Fn(u32) -> bool + Copy,
        texel_size: f32,
        region: impl Fn(&crate::geometry::Plane) -> Quad + Copy,
        max_texels: usize,
    ) -> Result<(Layout, Option<String>), String> {
        let build = |prims: &mut [(Shape, PrimInfo)], size: f32| {
            Layout::build(prims, is_diffuse, size, region)
        };
        let mut layout = build(prims, texel_size);
        if layout.texels() <= max_texels {
            return Ok((layout, None));
        }
        // coarsen to the budget: texel count scales with 1 / size^2 (less where sides clamp)
        let mut size = texel_size * (layout.texels() as f32 / max_texels as f32).sqrt();
        for _ in 0..64 {
            layout = build(prims, size);
            if layout.texels() <= max_texels {
                break;
            }
            size *= 1.25;
        }
        if layout.texels() > max_texels {
            // every patch keeps at least one texel: too many diffuse triangles or shapes
            return Err(format!(
                "the diffuse surfaces need {} lightmap texels even at their coarsest; at most {max_texels} fit",
                layout.texels()
            ));
        }
        let warning = format!(
            "lightmap.texel_size {texel_size:.4} m would need more than {max_texels} texels: using {:.4} m",
            layout.texel_size
        );
        Ok((layout, Some(warning)))
    }

    /// Patches for the diffuse primitives of `prims` (grouped by object, in order), with
    /// texels about `texel_size` on a side; sets each primitive's `patch` and `local`.
    /// `is_diffuse` tells which materials receive lightmaps; `plane_region` bounds planes.
    pub fn build(
        prims: &mut [(Shape, PrimInfo)],
        is_diffuse: impl Fn(u32) -> bool,
        texel_size: f32,
        plane_region: impl Fn(&crate::geometry::Plane) -> Quad,
    ) -> Layout {
        let mut layout = Layout {
            texel_size,
            ..Layout::default()
        };
        let side = |len: f32| ((len / texel_size).ceil() as u32).clamp(1, MAX_GRID_SIDE);
        for run in crate::accel::object_runs(prims).collect::<Vec<_>>() {
            let (i, end) = (run.start, run.end);
            let object = prims[i].1.object;
            // unbounded distance fields have no chart: they receive no lightmap
            let unbounded_sdf = matches!(prims[i].0, Shape::Sdf(t) if t.bounds.is_none());
            if !is_diffuse(prims[i].1.material) || unbounded_sdf {
                continue;
            }
            let base = layout.patches.len() as u32;
            let name = format!("shapes[{object}]");
            match prims[i].0 {
                Shape::Sphere(s) => {
                    let n = side(std::f32::consts::FRAC_PI_2 * s.radius);
                    for face in CUBE_FACES {
                        let first = layout.areas.len();
                        for t in 0..n {
                            for u in 0..n {
                                layout
                                    .areas
                                    .push(cube_texel_solid_angle(n, u, t) * s.radius * s.radius);
                            }
                        }
                        layout.patches.push(Patch {
                            surface: format!("{name} sphere, {face} face"),
                            mapping: Mapping::CubeFace { n },
                            first,
                            region: None,
                            refinable: true,
                            tree: None,
                        });
                    }
                }
                Shape::Quad(q) => layout.push_grid(
                    format!("{name} quad"),
                    side(q.edge_u.length()),
                    side(q.edge_v.length()),
                    q.area(),
                    None,
                ),
                Shape::Plane(p) => {
                    let q = plane_region(&p);
                    layout.push_grid(
                        format!("{name} plane region"),
                        side(q.edge_u.length()),
                        side(q.edge_v.length()),
                        q.area(),
                        Some(q),
                    );
                }
                Shape::Box(b) => {
                    for (f, face) in CUBE_FACES.iter().enumerate() {
                        let (a1, a2) = face_axes(f / 2);
                        let (l1, l2) = (2.0 * b.half[a1], 2.0 * b.half[a2]);
                        layout.push_grid(
                            format!("{name} box, {face} face"),
                            side(l1),
                            side(l2),
                            l1 * l2,
                            None,
                        );
                    }
                }
                Shape::Cylinder(c) => layout.push_grid(
                    format!("{name} cylinder"),
                    side(c.radius * std::f32::consts::TAU),
                    side(c.height),
                    c.area(),
                    None,
                ),
                // (unbounded fields were skipped above)
                Shape::Sdf(t) if let Some(b) = t.bounds => {
                    for (f, face) in CUBE_FACES.iter().enumerate() {
                        let chart = SdfChart::new(&b, f, &side);
                        let first = layout.areas.len();
                        layout.areas.extend(chart.areas(t, &b));
                        let mapping = Mapping::Grid {
                            w: chart.w,
                            h: chart.h,
                        };
                        layout.patches.push(Patch {
                            surface: format!("{name} distance field, {face} chart"),
                            mapping,
                            first,
                            region: None,
                            refinable: false,
                            tree: None,
                        });
                    }
                }
                Shape::Sdf(_) => {}
                Shape::Triangle(_) => {
                    let count = (end - i) as u32;
                    let mean_area =
                        prims[i..end].iter().map(|p| p.0.area() as f64).sum::<f64>() / count as f64;
                    let n = ((mean_area.sqrt() as f32 / texel_size).ceil() as u32)
                        .clamp(1, MAX_TRIANGLE_SPLIT);
                    let first = layout.areas.len();
                    for (k, p) in prims[i..end].iter_mut().enumerate() {
                        let a = p.0.area() / (n * n) as f32;
                        layout
                            .areas
                            .extend(std::iter::repeat_n(a, (n * n) as usize));
                        p.1.local = k as u32;
                    }
                    layout.patches.push(Patch {
                        surface: format!("{name} mesh"),
                        mapping: Mapping::Triangles { n, count },
                        first,
                        region: None,
                        refinable: false,
                        tree: None,
                    });
                }
            }
            layout.add_back_sides(base as usize);
            for p in &mut prims[i..end] {
                p.1.patch = base;
            }
        }
        layout
    }

    /// Copies the patches from `base` on as the surface's back sides: light landing on one side
    /// of a surface is not seen on the other.
    fn add_back_sides(&mut self, base: usize) {
        for j in base..self.patches.len() {
            let front = self.patches[j].clone();
            let first = self.areas.len();
            self.areas
                .extend_from_within(front.first..front.first + front.texels());
            self.patches.push(Patch {
                surface: format!("{}, back", front.surface),
                first,
                ..front
            });
            self.patches[j].surface += ", front";
        }
    }

    fn push_grid(&mut self, surface: String, w: u32, h: u32, area: f32, region: Option<Quad>) {
        let first = self.areas.len();
        let a = area / (w * h) as f32;
        self.areas.extend(std::iter::repeat_n(a, (w * h) as usize));
        self.patches.push(Patch {
            surface,
            mapping: Mapping::Grid { w, h },
            first,
            region,
            refinable: true,
            tree: None,
        });
    }

    /// This layout with `trees[i]` (where Some) as the texels of patch i; texel areas follow
    /// exactly from each leaf's share of its patch. Refused if a tree's patch is not
    /// refinable or its roots are not the patch's `root_grid`.
    pub fn refine(&self, trees: Vec<Option<Quadtree>>) -> Result<Layout, String> {
        let mut out = Layout {
            patches: Vec::with_capacity(self.patches.len()),
            areas: Vec::new(),
            texel_size: self.texel_size,
        };
        for (p, tree) in self.patches.iter().zip(trees) {
            let fixed = &self.areas[p.first..p.first + p.texels()];
            let first = out.areas.len();
            match &tree {
                None => out.areas.extend_from_slice(fixed),
                Some(t) => {
                    let fits = p.root_grid().is_some_and(|(w, h, level)| {
                        (w, h) == (t.w, t.h) && t.depth() <= level + FINER
                    });
                    if p.tree.is_some() || !fits {
                        return Err(format!(
                            "{}: no adaptive texels of {}x{} roots fit its {}",
                            p.surface,
                            t.w,
                            t.h,
                            p.describe()
                        ));
                    }
                    let total: f64 = fixed.iter().map(|&a| a as f64).sum();
                    let cube = matches!(p.mapping, Mapping::CubeFace { .. });
                    let radius2 = total / (2.0 * std::f64::consts::PI / 3.0);
                    out.areas.extend(t.leaf_cells().into_iter().map(|c| {
                        let r = c.rect(t.w, t.h);
                        (if cube {
                            radius2 * rect_solid_angle(r)
                        } else {
                            total * (r[2] - r[0]) * (r[3] - r[1])
                        }) as f32
                    }));
                }
            }
            out.patches.push(Patch {
                first,
                tree: tree.or_else(|| p.tree.clone()),
                ..p.clone()
            });
        }
        Ok(out)
    }

    /// Total texels.
    pub fn texels(&self) -> usize {
        self.areas.len()
    }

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

    /// Value of a per-texel field at (u, v) of `patch`: bilinear between texel centres on grids
    /// and cube faces (clamped at the patch edges), the texel's own value on mesh triangles.
    /// Adaptive texels interpolate within a level only (`Quadtree::filtered`).
    #[inline]
    pub fn filtered(&self, field: &[Vec3A], patch: usize, local: u32, u: f32, v: f32) -> Vec3A {
        let p = &self.patches[patch];
        if let Some(t) = &p.tree {
            return t.filtered(&field[p.first..p.first + t.leaves()], u, v);
        }
        let (w, h) = match p.mapping {
            Mapping::Grid { w, h } => (w, h),
            Mapping::CubeFace { n } => (n, n),
            Mapping::Triangles { .. } => return field[self.texel(patch, local, u, v)],
        };
        let fx = (u * w as f32 - 0.5).clamp(0.0, (w - 1) as f32);
        let fy = (v * h as f32 - 0.5).clamp(0.0, (h - 1) as f32);
        let (x0, y0) = (fx as usize, fy as usize);
        let (x1, y1) = ((x0 + 1).min(w as usize - 1), (y0 + 1).min(h as usize - 1));
        let (tx, ty) = (fx - x0 as f32, fy - y0 as f32);
        let at = |x: usize, y: usize| field[p.first + y * w as usize + x];
        let top = at(x0, y0) * (1.0 - tx) + at(x1, y0) * tx;
        let bottom = at(x0, y1) * (1.0 - tx) + at(x1, y1) * tx;
        top * (1.0 - ty) + bottom * ty
    }
}

/// One of a distance field's six charts: the face of its bounds that the surface points whose
/// normal leans most toward that face's axis project onto. Texel areas are measured by casting
/// 3 x 3 rays per texel from the face onto the surface: each hit whose normal picks this chart
/// adds its share of the texel's projected area over the normal's cosine to the axis.
struct SdfChart {
    face: usize,
    w: u32,
    h: u32,
}

impl SdfChart {
    fn new(b: &Aabb, face: usize, side: &impl Fn(f32) -> u32) -> Self {
        let (a1, a2) = face_axes(face / 2);
        let e = b.max - b.min;
        SdfChart {
            face,
            w: side(e[a1]),
            h: side(e[a2]),
        }
    }

    fn areas(&self, t: &crate::geometry::SdfTree, b: &Aabb) -> Vec<f32> {
        const K: u32 = 3;
        let (axis, negative) = (self.face / 2, self.face % 2 == 1);
        let (a1, a2) = face_axes(axis);
        let e = b.max - b.min;
        let (du, dv) = (e[a1] / self.w as f32, e[a2] / self.h as f32);
        let dir = Vec3A::AXES[axis] * if negative { 1.0 } else { -1.0 };
        let mut out = Vec::with_capacity((self.w * self.h) as usize);
        for j in 0..self.h {
            for i in 0..self.w {
                let mut area = 0.0;
                for s in 0..K * K {
                    let mut o = Vec3A::ZERO;
                    o[a1] = b.min[a1] + (i as f32 + ((s % K) as f32 + 0.5) / K as f32) * du;
                    o[a2] = b.min[a2] + (j as f32 + ((s / K) as f32 + 0.5) / K as f32) * dv;
                    o[axis] = if negative {
                        b.min[axis] - 1e-3
                    } else {
                        b.max[axis] + 1e-3
                    };
                    let hit = t.intersect(&obvhs::ray::Ray::new(o, dir, 0.0, f32::INFINITY));
                    if hit.is_finite() {
                        let n = t.normal(o + dir * hit);
                        if cube_coords(n).0 == self.face {
                            area += du * dv / (K * K) as f32 / n[axis].abs().max(1.0 / 3f32.sqrt());
                        }
                    }
                }
                // a texel no surface point maps to keeps its projected area (nothing lands there)
                out.push(if area > 0.0 { area } else { du * dv });
            }
        }
        out
    }
}

/// The two in-face axes of the box / cube faces perpendicular to `axis`.
fn face_axes(axis: usize) -> (usize, usize) {
    ((axis + 1) % 3, (axis + 2) % 3)
}

/// Cube-map face (0..6 as `CUBE_FACES`) and in-face coordinates in [-1, 1] of direction `d`.
#[inline]
fn cube_coords(d: Vec3A) -> (usize, f32, f32) {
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

/// Solid angle of texel (i, j) of an n x n cube-map face (exact).
fn cube_texel_solid_angle(n: u32, i: u32, j: u32) -> f32 {
    let at = |k: u32| k as f64 / n as f64;
    rect_solid_angle([at(i), at(j), at(i + 1), at(j + 1)]) as f32
}

/// Solid angle of the rectangle (u0, v0, u1, v1) of a cube-map face's [0, 1]^2 (exact).
fn rect_solid_angle(r: [f64; 4]) -> f64 {
    let corner = |x: f64, y: f64| (x * y).atan2((x * x + y * y + 1.0).sqrt());
    let [x0, y0, x1, y1] = r.map(|c| 2.0 * c - 1.0);
    corner(x1, y1) - corner(x0, y1) - corner(x1, y0) + corner(x0, y0)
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
fn sub_triangle(n: u32, b1: f32, b2: f32) -> usize {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cube_face_texels_cover_the_sphere() {
        let n = 7;
        let total: f64 = (0..n)
            .flat_map(|i| (0..n).map(move |j| cube_texel_solid_angle(n, i, j) as f64))
            .sum::<f64>()
            * 6.0;
        assert!((total - 4.0 * std::f64::consts::PI).abs() < 1e-5, "{total}");
    }

    #[test]
    fn sub_triangles_are_a_bijection() {
        for n in 1..6u32 {
            let mut seen = vec![0; (n * n) as usize];
            for i in 0..n {
                for j in 0..n - i {
                    for (du, dv, up) in [(0.3, 0.3, false), (0.7, 0.8, true)] {
                        if up && i + j == n - 1 {
                            continue;
                        }
                        let (b1, b2) = ((i as f32 + du) / n as f32, (j as f32 + dv) / n as f32);
                        seen[sub_triangle(n, b1, b2)] += 1;
                    }
                }
            }
            assert!(seen.iter().all(|&c| c == 1), "n = {n}: {seen:?}");
        }
    }
}
