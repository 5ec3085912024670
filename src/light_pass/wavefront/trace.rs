//! One wavefront vertex traced deterministically: from the light through every specular
//! branch (at a dielectric both the reflected and the refracted child, with their Fresnel
//! shares; no roulette), each branch ending in a landing on a diffuse patch or in one of the
//! ledger's losses. Each landing carries the branch's signature: the surfaces (facets, where
//! the normal jumps) and events on its way and the patch it lands on, so that vertices whose
//! branches agree can be joined into beams.

use crate::accel::NO_NORMALS;
use crate::geometry::{Shape, offset_origin};
use crate::lightmap::Layout;
use crate::sampling::mix64;
use crate::scatter::{Bounce, Transport, specular_branches};
use crate::scene::{Material, Scene};
use glam::DVec3;
use obvhs::ray::Ray;

/// The losses a vertex books, by column: absorbed (mirrors, glass, emitters), escaped,
/// dropped (direct light: a diffuse surface first), pruned (below the contribution
/// threshold) and capped (at the depth cap).
pub(super) const LOSSES: usize = 5;
pub(super) const ABSORBED: usize = 0;
pub(super) const ESCAPED: usize = 1;
pub(super) const DROPPED: usize = 2;
pub(super) const PRUNED: usize = 3;
pub(super) const CAPPED: usize = 4;

/// Where one branch of a vertex landed, and the flux density it brings (W per unit area of
/// the emission square, per channel).
#[derive(Clone, Copy, Debug)]
pub(super) struct Landing {
    /// The branch's signature.
    pub(super) sig: u64,
    pub(super) patch: usize,
    pub(super) local: u32,
    pub(super) u: f32,
    pub(super) v: f32,
    pub(super) flux: DVec3,
}

/// A traced vertex: where it lies on the emission domain (`WavefrontPoint::at`), its
/// landings (sorted by signature) and its losses, which add up to the flux density it left
/// the light with.
#[derive(Clone, Debug, Default)]
pub(super) struct Vertex {
    pub(super) at: DVec3,
    pub(super) landings: Vec<Landing>,
    pub(super) lost: [DVec3; LOSSES],
}

impl Vertex {
    /// The landing of the branch of signature `sig`, if it landed.
    pub(super) fn find(&self, sig: u64) -> Option<&Landing> {
        let i = self.landings.binary_search_by_key(&sig, |l| l.sig).ok()?;
        Some(&self.landings[i])
    }

    /// Whether `o` has branches of the same signatures.
    pub(super) fn agrees(&self, o: &Vertex) -> bool {
        self.landings.len() == o.landings.len()
            && self
                .landings
                .iter()
                .zip(&o.landings)
                .all(|(a, b)| a.sig == b.sig)
    }
}

/// Traces vertices of `scene`'s wavefronts into `layout`'s patches.
pub(super) struct Tracer<'a> {
    pub(super) scene: &'a Scene,
    pub(super) layout: &'a Layout,
}

impl Tracer<'_> {
    /// The vertex of a ray leaving the light with flux density `emitted`; `sig` starts its
    /// branches' signatures (the source and the number of cones that cover the direction).
    pub(super) fn vertex(&self, ray: Ray, emitted: DVec3, sig: u64) -> Vertex {
        let mut out = Vertex::default();
        let floor = self.scene.settings.threshold as f64 * emitted.max_element();
        self.branch(ray, emitted, floor, sig, 0, &mut out);
        out.landings.sort_unstable_by_key(|l| l.sig);
        out
    }

    /// Follows one branch carrying `flux` from its `depth`-th segment on.
    fn branch(&self, ray: Ray, flux: DVec3, floor: f64, sig: u64, depth: u32, out: &mut Vertex) {
        let scene = self.scene;
        if depth >= scene.light.max_depth {
            out.lost[CAPPED] += flux;
            return;
        }
        let Some(arrival) = scene.accel.arrive(&ray, 0.0) else {
            out.lost[ESCAPED] += flux;
            return;
        };
        let sh = &arrival.sh;
        let material = &scene.materials[sh.info.material as usize];
        let shape = scene.accel.shape(sh);
        match material {
            Material::Emitter { .. } => out.lost[ABSORBED] += flux,
            Material::Diffuse { .. } if depth == 0 => out.lost[DROPPED] += flux,
            Material::Diffuse { .. } => {
                match self
                    .layout
                    .coords(shape, &sh.info, sh.local_p, arrival.front)
                {
                    Some((patch, u, v)) => out.landings.push(Landing {
                        sig: mix64(sig ^ mix64(((patch as u64) << 32) | sh.info.local as u64)),
                        patch,
                        local: sh.info.local,
                        u,
                        v,
                        flux,
                    }),
                    None => out.lost[ESCAPED] += flux,
                }
            }
            _ => {
                let Some(b) =
                    specular_branches(material, &arrival, ray.direction, None, Transport::Flux)
                else {
                    return out.lost[ABSORBED] += flux;
                };
                let at = mix64(
                    sig ^ facet(
                        shape,
                        sh.info.object,
                        sh.info.normals,
                        sh.info.local,
                        arrival.ng,
                    ),
                );
                let ng = arrival.ng;
                let mut go = |bounce: Bounce, share: f64, event: u64| {
                    let w = bounce.weight.as_dvec3().clamp(DVec3::ZERO, DVec3::ONE);
                    let kept = flux * share * w;
                    out.lost[ABSORBED] += flux * share - kept;
                    if kept.max_element() < floor || kept.max_element() <= 0.0 {
                        out.lost[PRUNED] += kept;
                        return;
                    }
                    let side = if bounce.dir.dot(ng) > 0.0 { ng } else { -ng };
                    let next = Ray::new(offset_origin(sh.p, side), bounce.dir, 0.0, f32::INFINITY);
                    self.branch(next, kept, floor, mix64(at ^ event), depth + 1, out);
                };
                match b.refracted {
                    Some(t) => {
                        let f = b.fresnel as f64;
                        go(b.reflected, f, 1);
                        go(t, 1.0 - f, 2);
                    }
                    None => go(b.reflected, 1.0, 1),
                }
            }
        }
    }
}

/// What of a surface a signature names: its object and, where the normal jumps between
/// parts of it, the part (a flat-shaded mesh's triangle, a box's face), so one beam never
/// spans a crease.
fn facet(shape: &Shape, object: u32, normals: u32, local: u32, ng: glam::Vec3A) -> u64 {
    let part = match shape {
        Shape::Triangle(_) if normals == NO_NORMALS => local as u64 + 1,
        Shape::Box(_) => {
            let q = (ng * 64.0).round();
            1 + (((q.x as i64 + 64) << 16 | (q.y as i64 + 64) << 8 | (q.z as i64 + 64)) as u64)
        }
        _ => 0,
    };
    (object as u64) << 40 ^ part
}
