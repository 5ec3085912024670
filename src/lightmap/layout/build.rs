//! Building a layout: patches and texel areas for every diffuse surface, and the coarsening
//! that keeps the texel count within a budget.

use super::lookup::cube_coords;
use super::{Layout, MAX_TRIANGLE_SPLIT, Mapping, Patch, face_axes, rect_solid_angle};
use crate::accel::PrimInfo;
use crate::geometry::{Quad, Shape};
use crate::lightmap::MAX_GRID_SIDE;
use glam::Vec3A;
use obvhs::aabb::Aabb;
use rayon::prelude::*;

/// Most texels x nodes of one distance-field chart (well under a second to measure).
const SDF_CHART_WORK: f64 = 2e5;

/// Names of the cube-map faces, in `lookup::cube_coords` order.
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
                    // measuring a chart sphere traces 9 rays a texel through every node: cap
                    // texels x nodes so a large field loads in seconds, with coarser charts
                    let most = (SDF_CHART_WORK / t.nodes.len() as f64).sqrt().max(4.0) as u32;
                    let sdf_side = |len: f32| side(len).min(most);
                    for (f, face) in CUBE_FACES.iter().enumerate() {
                        let chart = SdfChart::new(&b, f, &sdf_side);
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
        // rows in parallel (each texel's rays are its own: the same areas on any thread count)
        let row = |j: u32| {
            let mut out = Vec::with_capacity(self.w as usize);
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
            out
        };
        (0..self.h).into_par_iter().flat_map_iter(row).collect()
    }
}

/// Solid angle of texel (i, j) of an n x n cube-map face (exact).
pub(super) fn cube_texel_solid_angle(n: u32, i: u32, j: u32) -> f32 {
    let at = |k: u32| k as f64 / n as f64;
    rect_solid_angle([at(i), at(j), at(i + 1), at(j + 1)]) as f32
}
