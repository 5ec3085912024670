//! Patches: the 2D parameterisation of every diffuse surface into texels of known world-space
//! area. Quads, box faces, cylinders and plane regions are uniform (u, v) grids; spheres are
//! cube maps (no degenerate texels at the poles); meshes split each triangle into n^2 equal
//! sub-triangles. Every surface has a front and a back set of patches (the back after the
//! front), so light on one side never shows on the other. `build` makes a layout, `lookup`
//! finds the texel of a surface point.

mod build;
mod chart;
mod lookup;

use super::FINER;
pub use chart::{Chart, Domain};

use super::quadtree::Quadtree;
use crate::geometry::Quad;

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

impl Layout {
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
}

/// The two in-face axes of the box / cube faces perpendicular to `axis`.
pub(super) fn face_axes(axis: usize) -> (usize, usize) {
    ((axis + 1) % 3, (axis + 2) % 3)
}

/// Solid angle of the rectangle (u0, v0, u1, v1) of a cube-map face's [0, 1]^2 (exact).
pub(super) fn rect_solid_angle(r: [f64; 4]) -> f64 {
    let corner = |x: f64, y: f64| (x * y).atan2((x * x + y * y + 1.0).sqrt());
    let [x0, y0, x1, y1] = r.map(|c| 2.0 * c - 1.0);
    corner(x1, y1) - corner(x0, y1) - corner(x1, y0) + corner(x0, y0)
}

#[cfg(test)]
mod tests {
    use super::build::cube_texel_solid_angle;
    use super::lookup::sub_triangle;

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
