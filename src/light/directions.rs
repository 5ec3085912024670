//! Where indirect photons can reach the scene's geometry: from a point, the cells of a cube
//! map around it whose cones meet a bound of some object (`Piece`, `Directions`); across a
//! directional light's beam, the cells of a square grid whose lines do (`Beam`, in
//! `beam.rs`). So photons go only where there is something to hit. The tests are
//! conservative (against bounding spheres, half-spaces for infinite planes, everything for
//! unbounded objects), so every photon path that reaches geometry starts in a live cell and
//! the photons stay unbiased; what they skip is empty space. (A beam is cut to the disc that covers the bounded
//! geometry and the planes' lightmap regions, as the light pass has always cut it: an
//! infinite plane under a directional light would take infinite power.)

use crate::geometry::{Plane, Quad, Sphere};
use glam::{DVec3, Vec3A};
use rand::{RngExt, rngs::SmallRng};

/// A cell's side on its cube face (the face spans -1 to 1).
const SIDE: f64 = 2.0 / CELLS as f64;
/// Cells per side of each cube face (6 x 16 x 16 cells, each at most 10 degrees corner to
/// corner).
const CELLS: u32 = 16;
/// How wide (radius over distance) a quad's tile may look before it is cut (see `tiles`).
const MAX_SPREAD: f64 = 0.15;
/// Most times a quad's tiles are cut in four.
const MAX_SPLITS: u32 = 8;

/// A bound of one object, as indirect photons aim at it.
#[derive(Clone, Copy, Debug)]
pub enum Piece {
    /// A bounding sphere.
    Ball(Sphere),
    /// A parallelogram, exactly.
    Quad(Quad),
    /// An infinite plane: every direction toward it (across a beam: every line).
    Plane(Plane),
    /// An object without bounds (a distance field): every direction, every line.
    Everywhere,
}

/// The live cells of the cube map around a point, and how to draw a direction among them:
/// a cell by its solid angle, then a direction uniform in it.
#[derive(Clone, Debug)]
pub struct Directions {
    /// Live cells (`face * CELLS^2 + row * CELLS + column`).
    cells: Vec<u32>,
    /// Cumulative solid angle of the live cells (sr); the last is their total.
    cdf: Vec<f64>,
    /// For each of as many equal slices of the total as there are cells, the first cell
    /// whose cumulative solid angle passes the slice's start: where a draw's search starts.
    guide: Vec<u32>,
    /// Slices per steradian (their count over the total): a draw's slice by one product.
    slices_per_sr: f64,
    /// Each live cell's acceptance bound: (nearest len^2)^(3/2), the least len^3 over the
    /// cell, against which a draw's len^3 is judged (`sample`).
    bounds: Vec<f64>,
}

impl Directions {
    /// The cells around `x` whose cones may meet one of `pieces`, and `cone` (axis, half-angle
    /// in radians) where the light sends nothing outside it.
    pub fn new(x: Vec3A, pieces: &[Piece], cone: Option<(Vec3A, f32)>) -> Self {
        let x = x.as_dvec3();
        // every cell's cone is taken as wide as the widest (at a face's centre): one dot
        // product per cell and sphere, against the cosine of the widest angle that meets it
        let widest = (0..CELLS * CELLS)
            .map(|id| cell_cone(id).1)
            .fold(0.0, f64::max)
            + 1e-6;
        let within = |angle: f64| (angle + widest).min(std::f64::consts::PI).cos();
        let balls: Vec<(DVec3, f64)> = pieces
            .iter()
            .flat_map(|p| cones(p, x))
            .map(|(axis, angle)| (axis, within(angle)))
            .collect();
        let lit = cone.map(|(a, cut)| (a.as_dvec3().normalize(), within(cut as f64)));
        let (mut cells, mut cdf, mut total) = (Vec::new(), Vec::new(), 0.0);
        for id in 0..6 * CELLS * CELLS {
            let axis = cell_cone(id).0;
            let sees = |&(dir, cos): &(DVec3, f64)| axis.dot(dir) >= cos;
            if lit.is_none_or(|l| sees(&l)) && balls.iter().any(sees) {
                total += cell_solid_angle(id);
                cells.push(id);
                cdf.push(total);
            }
        }
        let n = cdf.len();
        let guide = (0..n)
            .map(|k| cdf.partition_point(|&c| c <= k as f64 * total / n as f64) as u32)
            .collect();
        let bounds = cells.iter().map(|&id| acceptance_bound(id)).collect();
        let slices_per_sr = if total > 0.0 { n as f64 / total } else { 0.0 };
        Directions {
            cells,
            cdf,
            guide,
            slices_per_sr,
            bounds,
        }
    }

    /// Solid angle of the live cells (sr).
    pub fn solid_angle(&self) -> f64 {
        self.cdf.last().copied().unwrap_or(0.0)
    }

    /// The first live cell whose cumulative solid angle passes `pick` (the last if none
    /// does), from `pick`'s slice's guide: a step or two where a binary search took eleven.
    /// (The walks from the guide find that cell from any start, so the slice's rounding
    /// does not matter.)
    fn cell_at(&self, pick: f64) -> usize {
        let last = self.cdf.len() - 1;
        let slice = (pick * self.slices_per_sr) as usize;
        let mut i = (self.guide[slice.min(last)] as usize).min(last);
        while i > 0 && self.cdf[i - 1] > pick {
            i -= 1;
        }
        while i < last && self.cdf[i] <= pick {
            i += 1;
        }
        i
    }

    /// A unit direction uniform in the solid angle of the live cells and its weight 1 / pdf
    /// (their solid angle, sr, the same for every direction); None if none is live.
    pub fn sample(&self, rng: &mut SmallRng) -> Option<(Vec3A, f64)> {
        let total = self.solid_angle();
        if total <= 0.0 {
            return None;
        }
        let i = self.cell_at(rng.random::<f64>() * total);
        let (face, a0, b0) = cell_corner(self.cells[i]);
        let bound = self.bounds[i];
        let (w, u, v) = FACES[face];
        loop {
            let a = a0 + SIDE * rng.random::<f64>();
            let b = b0 + SIDE * rng.random::<f64>();
            let len2 = 1.0 + a * a + b * b;
            if rng.random::<f64>() * (len2 * len2.sqrt()) <= bound {
                return Some((((w + a * u + b * v) / len2.sqrt()).as_vec3a(), total));
            }
        }
    }
}

/// The cube's faces: axis, then the directions of a and b across it.
const FACES: [(DVec3, DVec3, DVec3); 6] = [
    (DVec3::X, DVec3::Y, DVec3::Z),
    (DVec3::NEG_X, DVec3::Z, DVec3::Y),
    (DVec3::Y, DVec3::Z, DVec3::X),
    (DVec3::NEG_Y, DVec3::X, DVec3::Z),
    (DVec3::Z, DVec3::X, DVec3::Y),
    (DVec3::NEG_Z, DVec3::Y, DVec3::X),
];

/// Face of cell `id` and its lower corner (a, b) on the face, in [-1, 1].
fn cell_corner(id: u32) -> (usize, f64, f64) {
    let (face, rest) = (id / (CELLS * CELLS), id % (CELLS * CELLS));
    let at = |k: u32| -1.0 + k as f64 * SIDE;
    (face as usize, at(rest % CELLS), at(rest / CELLS))
}

/// The acceptance bound of cell `id`: uniform in (a, b) has dw = da db / len^3, so keeping a
/// point with probability (nearest len / len)^3 makes it uniform in solid angle; this is the
/// nearest len^3 (len^2 = 1 + a^2 + b^2 at the cell's point nearest the face's centre).
fn acceptance_bound(id: u32) -> f64 {
    let (_, a0, b0) = cell_corner(id);
    let nearest = |lo: f64| lo.max(-lo - SIDE).max(0.0);
    let least = 1.0 + nearest(a0).powi(2) + nearest(b0).powi(2);
    least * least.sqrt()
}

/// The unit direction through (a, b) of `face`.
fn face_direction(face: usize, a: f64, b: f64) -> DVec3 {
    let (w, u, v) = FACES[face];
    (w + a * u + b * v).normalize()
}

/// The cone around cell `id`: the direction through its centre and the angle to its
/// farthest corner (a cell is a convex spherical quadrilateral: no point lies farther).
fn cell_cone(id: u32) -> (DVec3, f64) {
    let (face, a0, b0) = cell_corner(id);
    let axis = face_direction(face, a0 + 0.5 * SIDE, b0 + 0.5 * SIDE);
    let half = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]
        .iter()
        .map(|&(i, j)| angle(axis, face_direction(face, a0 + i * SIDE, b0 + j * SIDE)))
        .fold(0.0, f64::max);
    (axis, half)
}

/// Solid angle of cell `id` (sr): of the rectangle [a0, a1] x [b0, b1] at unit distance.
fn cell_solid_angle(id: u32) -> f64 {
    let (_, a0, b0) = cell_corner(id);
    let f = |a: f64, b: f64| (a * b).atan2((a * a + b * b + 1.0).sqrt());
    let (a1, b1) = (a0 + SIDE, b0 + SIDE);
    f(a1, b1) - f(a0, b1) - f(a1, b0) + f(a0, b0)
}

/// Angle between unit vectors (radians).
fn angle(a: DVec3, b: DVec3) -> f64 {
    a.cross(b).length().atan2(a.dot(b))
}

/// Cones (unit axis, half-angle in radians; pi: every direction) from `x` that hold every
/// direction meeting `piece`: a ball's; a quad cut in four, and so on (at most `MAX_SPLITS`
/// times), until each part's sphere leaves `x` out and looks no wider than `MAX_SPREAD`
/// (radius over distance) from it, so that their cones hug the quad (fine near `x`, coarse
/// far from it); a plane's half of the directions.
fn cones(piece: &Piece, x: DVec3) -> Vec<(DVec3, f64)> {
    const ALL: (DVec3, f64) = (DVec3::Z, std::f64::consts::PI);
    let ball = |c: DVec3, r: f64| {
        let d = (c - x).length();
        match d <= r * (1.0 + 1e-6) {
            true => ALL,
            false => ((c - x) / d, (r / d).min(1.0).asin()),
        }
    };
    match *piece {
        Piece::Ball(s) => vec![ball(s.center.as_dvec3(), s.radius as f64)],
        Piece::Quad(q) => {
            let mut tiles = Vec::new();
            let (o, eu, ev) = (
                q.origin.as_dvec3(),
                q.edge_u.as_dvec3(),
                q.edge_v.as_dvec3(),
            );
            quad_tiles(o, eu, ev, x, 0, &mut tiles);
            tiles.into_iter().map(|(c, r)| ball(c, r)).collect()
        }
        Piece::Plane(p) => {
            let n = p.normal.as_dvec3().normalize();
            let h = (x - p.point.as_dvec3()).dot(n);
            match h.abs() <= 1e-9 {
                true => vec![ALL],
                false => vec![(-h.signum() * n, 0.5 * std::f64::consts::PI)],
            }
        }
        Piece::Everywhere => vec![ALL],
    }
}

/// The radius of the sphere around the parallelogram of edges `eu` and `ev` centred on its
/// centre: its farthest corners are half of its longer diagonal away.
pub(super) fn parallelogram_radius(eu: DVec3, ev: DVec3) -> f64 {
    0.5 * (eu + ev).length().max((eu - ev).length()) * (1.0 + 1e-6)
}

/// The tiles (centre, radius) of the parallelogram `o + a eu + b ev` (a, b in [0, 1]) as
/// `cones` cuts them, split `depth` times so far.
fn quad_tiles(o: DVec3, eu: DVec3, ev: DVec3, x: DVec3, depth: u32, out: &mut Vec<(DVec3, f64)>) {
    let c = o + 0.5 * (eu + ev);
    let r = parallelogram_radius(eu, ev);
    if depth < MAX_SPLITS && r > MAX_SPREAD * (c - x).length() {
        let (hu, hv) = (0.5 * eu, 0.5 * ev);
        for (i, j) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
            quad_tiles(o + i * hu + j * hv, hu, hv, x, depth + 1, out);
        }
    } else {
        out.push((c, r));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::uniform_sphere;
    use obvhs::ray::Ray;
    use rand::SeedableRng;

    /// The live cell that unit direction `d` falls in, if any.
    fn live(dirs: &Directions, d: DVec3) -> bool {
        let face = (0..6)
            .max_by(|&i, &j| FACES[i].0.dot(d).total_cmp(&FACES[j].0.dot(d)))
            .unwrap();
        let (w, u, v) = FACES[face];
        let (a, b) = (d.dot(u) / d.dot(w), d.dot(v) / d.dot(w));
        let at = |x: f64| (((x + 1.0) * 0.5 * CELLS as f64) as u32).min(CELLS - 1);
        let id = face as u32 * CELLS * CELLS + at(b) * CELLS + at(a);
        dirs.cells.contains(&id)
    }

    #[test]
    fn every_direction_that_meets_a_piece_is_in_a_live_cell() {
        let floor = Quad {
            origin: Vec3A::new(-4.0, 0.0, 3.0),
            edge_u: Vec3A::new(8.0, 0.0, 0.0),
            edge_v: Vec3A::new(0.0, 0.0, -7.0),
        };
        let wall = Quad {
            origin: Vec3A::new(-4.0, 0.0, -4.0),
            edge_u: Vec3A::new(8.0, 0.0, 0.0),
            edge_v: Vec3A::new(0.0, 4.0, 0.0),
        };
        let ball = Sphere {
            center: Vec3A::new(0.0, 0.5, 0.0),
            radius: 0.5,
        };
        let pieces = [Piece::Quad(floor), Piece::Quad(wall), Piece::Ball(ball)];
        let mut rng = SmallRng::seed_from_u64(7);
        for x in [
            Vec3A::new(-1.2, 2.6, 0.8),
            Vec3A::new(3.0, 0.3, 2.0),
            Vec3A::new(0.0, 6.0, 9.0),
        ] {
            let dirs = Directions::new(x, &pieces, None);
            let mut hits = 0;
            for _ in 0..200_000 {
                let d = uniform_sphere((rng.random(), rng.random()));
                let ray = Ray::new(x, d, 0.0, f32::INFINITY);
                let hit = floor.intersect(&ray).is_finite()
                    || wall.intersect(&ray).is_finite()
                    || ball.intersect(&ray).is_finite();
                if hit {
                    hits += 1;
                    assert!(live(&dirs, d.as_dvec3()), "{d} from {x} meets a piece");
                }
                let (d, _) = dirs.sample(&mut rng).unwrap();
                assert!(live(&dirs, d.as_dvec3()), "{d} drawn from a dead cell");
            }
            assert!(hits > 1000);
            // the empty sky above the floor and beside the wall is left out
            assert!(dirs.solid_angle() < 0.6 * 4.0 * std::f64::consts::PI);
        }
    }

    #[test]
    fn directions_are_uniform_in_solid_angle_with_one_weight() {
        // from inside a ball every cell is live: the whole sphere, each direction weighing
        // 4 pi
        let ball = |center: Vec3A, radius: f32| Piece::Ball(Sphere { center, radius });
        let inside = Directions::new(Vec3A::new(0.1, 0.2, 0.0), &[ball(Vec3A::ZERO, 1.0)], None);
        let four_pi = 4.0 * std::f64::consts::PI;
        assert!((inside.solid_angle() / four_pi - 1.0).abs() < 1e-12);
        // a far, small ball toward the cube's corner lights a few cells there; of the
        // directions drawn in the corner cell itself (where (a, b) stretches most), the half
        // nearer the face's centre holds the share of its solid angle (0.5 would be uniform
        // in (a, b))
        let dirs = Directions::new(Vec3A::ZERO, &[ball(Vec3A::splat(100.0), 0.01)], None);
        let corner = CELLS * CELLS - 1; // face +X, a and b in [1 - SIDE, 1]
        assert!(dirs.cells.contains(&corner) && dirs.cells.len() < 10);
        let f = |a: f64, b: f64| (a * b).atan2((a * a + b * b + 1.0).sqrt());
        let rect =
            |a0: f64, a1: f64| f(a1, 1.0) - f(a0, 1.0) - f(a1, 1.0 - SIDE) + f(a0, 1.0 - SIDE);
        let want = rect(1.0 - SIDE, 1.0 - 0.5 * SIDE) / rect(1.0 - SIDE, 1.0);
        let mut rng = SmallRng::seed_from_u64(11);
        let (mut cell, mut near) = (0u32, 0u32);
        for _ in 0..2_000_000 {
            let (d, w) = dirs.sample(&mut rng).unwrap();
            assert_eq!(w, dirs.solid_angle());
            let d = d.as_dvec3();
            let (a, b) = (d.y / d.x, d.z / d.x);
            if d.x > 0.0 && (1.0 - SIDE..=1.0).contains(&a) && (1.0 - SIDE..=1.0).contains(&b) {
                cell += 1;
                near += (a < 1.0 - 0.5 * SIDE) as u32;
            }
        }
        let share = near as f64 / cell as f64;
        // 5 standard deviations of the binomial share
        let sigma = (want * (1.0 - want) / cell as f64).sqrt();
        assert!(
            (want - 0.5).abs() > 10.0 * sigma,
            "{cell} directions in the cell, {} cells",
            dirs.cells.len()
        );
        assert!((share - want).abs() < 5.0 * sigma, "{share} against {want}");
    }

    #[test]
    fn a_plane_takes_the_half_of_the_directions_toward_it_and_a_boundless_object_all() {
        let plane = Plane {
            point: Vec3A::new(0.0, -0.5, 0.0),
            normal: Vec3A::new(0.1, 1.0, 0.0).normalize(),
        };
        let x = Vec3A::new(0.2, 1.0, -0.3);
        let dirs = Directions::new(x, &[Piece::Plane(plane)], None);
        let four_pi = 4.0 * std::f64::consts::PI;
        assert!(dirs.solid_angle() > 0.5 * four_pi && dirs.solid_angle() < 0.6 * four_pi);
        let mut rng = SmallRng::seed_from_u64(9);
        for _ in 0..100_000 {
            let d = uniform_sphere((rng.random(), rng.random()));
            if plane
                .intersect(&Ray::new(x, d, 0.0, f32::INFINITY))
                .is_finite()
            {
                assert!(live(&dirs, d.as_dvec3()), "{d} meets the plane");
            }
        }
        let all = Directions::new(x, &[Piece::Everywhere], None);
        assert!((all.solid_angle() / four_pi - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_spot_lights_cells_hold_its_cone_and_little_else() {
        // from inside a ball, a spot light's cone decides: every direction in it is live, and
        // no drawn direction strays further from the axis than the cutoff and a cell
        let ball = Sphere {
            center: Vec3A::ZERO,
            radius: 1.0,
        };
        let axis = Vec3A::new(0.3, -1.0, 0.2).normalize();
        let cutoff = 0.5f32;
        let dirs = Directions::new(Vec3A::ZERO, &[Piece::Ball(ball)], Some((axis, cutoff)));
        let cap = 2.0 * std::f64::consts::PI * (1.0 - (cutoff as f64).cos());
        assert!(dirs.solid_angle() > cap && dirs.solid_angle() < 2.0 * cap);
        let cell = 10f64.to_radians(); // a cell corner to corner, at most
        let mut rng = SmallRng::seed_from_u64(3);
        for _ in 0..100_000 {
            let d = uniform_sphere((rng.random(), rng.random()));
            if d.dot(axis) > cutoff.cos() {
                assert!(live(&dirs, d.as_dvec3()), "{d} lies in the spot's cone");
            }
            let (d, _) = dirs.sample(&mut rng).unwrap();
            let off = angle(d.as_dvec3(), axis.as_dvec3());
            assert!(
                off <= cutoff as f64 + 2.0 * cell,
                "{d}: {off} rad off the axis"
            );
        }
    }

    #[test]
    fn the_guided_search_finds_the_cell_a_binary_search_finds() {
        // every cell live (inside a ball) and a few (toward a small one): picks at random,
        // at each cell's bounds and just off them, and at both ends
        let ball = |center: Vec3A, radius: f32| Piece::Ball(Sphere { center, radius });
        let mut rng = SmallRng::seed_from_u64(3);
        for dirs in [
            Directions::new(Vec3A::new(0.1, 0.2, 0.0), &[ball(Vec3A::ZERO, 1.0)], None),
            Directions::new(Vec3A::ZERO, &[ball(Vec3A::new(3.0, 1.0, 0.5), 0.4)], None),
        ] {
            let total = dirs.solid_angle();
            let mut picks: Vec<f64> = (0..20_000).map(|_| rng.random::<f64>() * total).collect();
            for &c in &dirs.cdf {
                picks.extend([c, c.next_down(), c.next_up()]);
            }
            picks.extend([0.0, total]);
            // and from guides that start each search too far on, or too early
            let n = dirs.cdf.len() as u32;
            let over = Directions {
                guide: dirs.guide.iter().map(|&g| (g + 3).min(n - 1)).collect(),
                ..dirs.clone()
            };
            let under = Directions {
                guide: dirs.guide.iter().map(|&g| g.saturating_sub(3)).collect(),
                ..dirs.clone()
            };
            for pick in picks {
                let want = dirs
                    .cdf
                    .partition_point(|&c| c <= pick)
                    .min(dirs.cdf.len() - 1);
                for d in [&dirs, &over, &under] {
                    assert_eq!(d.cell_at(pick), want, "pick {pick} of {total}");
                }
            }
        }
    }
}
