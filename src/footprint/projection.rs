//! How a film cell's points reach a chart: through the camera (exact, projective) or after
//! mirrors and glass (first order, from ray differentials).

use super::polygon::Polygon;
use crate::lightmap::{Chart, Layout};
use crate::scene::FilmRays;
use glam::{DVec3, Vec3A};

/// How a film cell's points reach the chart: straight from the camera, or after mirrors and
/// glass, known to first order from the ray's differentials.
#[derive(Clone, Copy, Debug)]
pub enum Sight {
    /// Camera rays for one lens point.
    Camera(FilmRays),
    /// The hit of the ray through film point `at` moves by `dp[0]` per pixel in x and `dp[1]`
    /// in y (`ray_differential::Differential` at the hit).
    Chain {
        /// The sample's film point.
        at: (f32, f32),
        /// d hit / d x, d hit / d y (m per pixel).
        dp: [Vec3A; 2],
    },
}

/// The chart seen through `Sight`: film point -> homogeneous (U, V, W), affine.
pub(super) enum Projection {
    Camera {
        rays: FilmRays,
        normal: DVec3,
        du: DVec3,
        dv: DVec3,
        /// (p0 - o) . n: the plane's offset from the camera along its normal.
        offset: f64,
        /// u and v at the camera's foot on the plane: u0 + du . (o - p0).
        u_at_origin: f64,
        v_at_origin: f64,
    },
    /// (u, v) = uv + j (x - at.0, y - at.1), W = 1; `area`: plane area per film area.
    Affine {
        at: (f64, f64),
        uv: (f64, f64),
        j: [[f64; 2]; 2],
        area: f64,
    },
}

impl Projection {
    pub(super) fn new(chart: &Chart, sight: Sight) -> Option<Projection> {
        let (p0, normal) = (chart.origin.as_dvec3(), chart.normal.as_dvec3());
        let (du, dv) = (chart.du.as_dvec3(), chart.dv.as_dvec3());
        let rays = match sight {
            Sight::Camera(rays) => rays,
            Sight::Chain { at, dp } => {
                // a grazing hit on the way leaves no usable first-order footprint
                if !dp.iter().all(|d| d.is_finite()) {
                    return None;
                }
                let dp = dp.map(|d| d.as_dvec3());
                return Some(Projection::Affine {
                    at: (at.0 as f64, at.1 as f64),
                    uv: (chart.uv.0 as f64, chart.uv.1 as f64),
                    j: [
                        [du.dot(dp[0]), du.dot(dp[1])],
                        [dv.dot(dp[0]), dv.dot(dp[1])],
                    ],
                    area: dp[0].cross(dp[1]).length(),
                });
            }
        };
        let offset = (p0 - rays.origin).dot(normal);
        // a camera in the plane sees it edge-on: no area
        (offset.abs() > 1e-9).then(|| Projection::Camera {
            rays,
            normal,
            du,
            dv,
            offset,
            u_at_origin: chart.uv.0 as f64 + du.dot(rays.origin - p0),
            v_at_origin: chart.uv.1 as f64 + dv.dot(rays.origin - p0),
        })
    }

    /// (x, y, U, V, W) at film point (x, y).
    pub(super) fn vertex(&self, x: f64, y: f64) -> [f64; 5] {
        match self {
            Projection::Camera {
                rays,
                normal,
                du,
                dv,
                offset,
                u_at_origin,
                v_at_origin,
            } => {
                let d = rays.at(x, y);
                let w = d.dot(*normal) / offset;
                // u = u_at_origin + t du . d with t = 1 / W
                [
                    x,
                    y,
                    u_at_origin * w + du.dot(d),
                    v_at_origin * w + dv.dot(d),
                    w,
                ]
            }
            Projection::Affine { at, uv, j, .. } => {
                let (dx, dy) = (x - at.0, y - at.1);
                [
                    x,
                    y,
                    uv.0 + j[0][0] * dx + j[0][1] * dy,
                    uv.1 + j[1][0] * dx + j[1][1] * dy,
                    1.0,
                ]
            }
        }
    }

    /// The world area of the texel under film point (cx, cy) over the plane area of a film
    /// cell of side `side` there (the projection's Jacobian at that point); 0 where the point
    /// is beyond the plane's horizon.
    pub(super) fn texels_per_cell(
        &self,
        layout: &Layout,
        chart: &Chart,
        (cx, cy): (f64, f64),
        side: f64,
    ) -> f64 {
        let c = self.vertex(cx, cy);
        if c[4] <= 0.0 {
            return 0.0;
        }
        let per_film = match self {
            Projection::Camera {
                rays,
                normal,
                offset,
                ..
            } => {
                // X = o + offset d / (d . n): |dX/dx x dX/dy| = offset^2 |(dx x dy) . d| / |d . n|^3
                let d = rays.at(cx, cy);
                offset * offset * rays.dx.cross(rays.dy).dot(d).abs() / d.dot(*normal).abs().powi(3)
            }
            Projection::Affine { area, .. } => *area,
        };
        let (u, v) = ((c[2] / c[4]).clamp(0.0, 1.0), (c[3] / c[4]).clamp(0.0, 1.0));
        let texel = layout.texel(chart.patch, chart.local, u as f32, v as f32);
        layout.areas[texel] as f64 / (per_film * side * side)
    }

    /// The axis-aligned film rectangle at (x, y), `w` x `h` pixels.
    pub(super) fn rect(&self, x: f64, y: f64, w: f64, h: f64) -> Polygon {
        let mut p = Polygon::EMPTY;
        for (cx, cy) in [(x, y), (x + w, y), (x + w, y + h), (x, y + h)] {
            p.push(self.vertex(cx, cy));
        }
        p
    }

    /// The ray origin, unit direction and distance to the plane at film point (x, y), for
    /// camera rays; None after a chain (its visibility is not tested).
    pub(super) fn sight(&self, x: f64, y: f64) -> Option<(Vec3A, Vec3A, f32)> {
        let Projection::Camera {
            rays,
            normal,
            offset,
            ..
        } = self
        else {
            return None;
        };
        let d = rays.at(x, y);
        let t = offset / d.dot(*normal);
        let len = d.length();
        Some((
            rays.origin.as_vec3a(),
            (d / len).as_vec3a(),
            (t * len) as f32,
        ))
    }
}
