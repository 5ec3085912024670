//! The live cells of a square grid across a directional light's beam: where the beam's lines
//! may meet a bound of some object (`Piece`), so that indirect photons from the light go only
//! where there is something to hit (see `directions.rs`, which does the same from a point).

use super::directions::{Piece, parallelogram_radius};
use crate::geometry::Sphere;
use glam::{DVec3, Vec3A};
use rand::{RngExt, rngs::SmallRng};

/// Cells per side of a beam's square grid.
const BEAM_CELLS: u32 = 64;
/// Tiles per edge a quad is cut into across a beam.
const BEAM_TILES: u32 = 16;

/// The live cells of a square grid across a directional light's beam (`BEAM_CELLS` per
/// side over the disc that covers a sphere): a cell is live where the beam's lines through
/// it may meet one of the pieces. Points are uniform in the live cells.
#[derive(Clone, Debug)]
pub struct Beam {
    /// The grid's corner, across the beam.
    corner: DVec3,
    /// The grid's two unit sides.
    sides: (DVec3, DVec3),
    /// A cell's side (m).
    cell: f64,
    /// Live cells (`row * BEAM_CELLS + column`).
    cells: Vec<u32>,
}

impl Beam {
    /// The cells across a beam along the unit `d` over the disc that covers `s`, where the
    /// beam's lines may meet one of `pieces`.
    pub fn new(d: Vec3A, s: &Sphere, pieces: &[Piece]) -> Self {
        let d = d.as_dvec3().normalize();
        let t1 = d.any_orthonormal_vector();
        let t2 = d.cross(t1);
        let r = s.radius as f64;
        let corner = s.center.as_dvec3() - r * (t1 + t2);
        let cell = 2.0 * r / BEAM_CELLS as f64;
        let mut live = vec![false; (BEAM_CELLS * BEAM_CELLS) as usize];
        // each ball marks the cells its shadow across the beam (a disc) may touch, within the
        // disc the beam is cut to
        let half = 0.5 * std::f64::consts::SQRT_2 * cell;
        let disc = (r + half) / cell;
        let centre = 0.5 * BEAM_CELLS as f64;
        for (c, radius) in pieces.iter().flat_map(|p| beam_tiles(p, s)) {
            let (x, y) = ((c - corner).dot(t1) / cell, (c - corner).dot(t2) / cell);
            let reach = (radius + half) / cell;
            let span = |at: f64| {
                let lo = (at - reach).floor().max(0.0) as u32;
                let hi = ((at + reach).ceil().max(0.0) as u32).min(BEAM_CELLS);
                lo..hi
            };
            for j in span(y) {
                for i in span(x) {
                    let (dx, dy) = (i as f64 + 0.5 - x, j as f64 + 0.5 - y);
                    let (ox, oy) = (i as f64 + 0.5 - centre, j as f64 + 0.5 - centre);
                    let on_disc = ox.hypot(oy) <= disc * (1.0 + 1e-9);
                    if on_disc && dx.hypot(dy) <= reach * (1.0 + 1e-9) {
                        live[(j * BEAM_CELLS + i) as usize] = true;
                    }
                }
            }
        }
        let cells = (0..BEAM_CELLS * BEAM_CELLS)
            .filter(|&k| live[k as usize])
            .collect();
        Beam {
            corner,
            sides: (t1, t2),
            cell,
            cells,
        }
    }

    /// Area of the live cells (m^2).
    pub fn area(&self) -> f64 {
        self.cells.len() as f64 * self.cell * self.cell
    }

    /// A point uniform in the live cells (on the plane across the beam through the covered
    /// sphere's centre) and its weight 1 / pdf (their area, m^2); None if none is live.
    pub fn sample(&self, rng: &mut SmallRng) -> Option<(Vec3A, f64)> {
        if self.cells.is_empty() {
            return None;
        }
        let k =
            ((rng.random::<f64>() * self.cells.len() as f64) as usize).min(self.cells.len() - 1);
        let (i, j) = (self.cells[k] % BEAM_CELLS, self.cells[k] / BEAM_CELLS);
        let x = (i as f64 + rng.random::<f64>()) * self.cell;
        let y = (j as f64 + rng.random::<f64>()) * self.cell;
        let p = self.corner + x * self.sides.0 + y * self.sides.1;
        Some((p.as_vec3a(), self.area()))
    }
}

/// Bounding spheres covering `piece` across a beam over the disc that covers `s`: a ball as
/// it is, a quad cut into `BEAM_TILES` x `BEAM_TILES` tiles; a plane or an unbounded object
/// as a sphere holding the whole disc (almost every line meets a plane).
fn beam_tiles(piece: &Piece, s: &Sphere) -> Vec<(DVec3, f64)> {
    match *piece {
        Piece::Ball(b) => vec![(b.center.as_dvec3(), b.radius as f64)],
        Piece::Plane(_) | Piece::Everywhere => {
            vec![(s.center.as_dvec3(), 2.0 * s.radius as f64)]
        }
        Piece::Quad(q) => {
            let n = BEAM_TILES;
            let (du, dv) = (
                q.edge_u.as_dvec3() / n as f64,
                q.edge_v.as_dvec3() / n as f64,
            );
            let r = parallelogram_radius(du, dv);
            (0..n * n)
                .map(|k| {
                    let (i, j) = ((k % n) as f64, (k / n) as f64);
                    (q.origin.as_dvec3() + (i + 0.5) * du + (j + 0.5) * dv, r)
                })
                .collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Quad;
    use obvhs::ray::Ray;
    use rand::SeedableRng;

    #[test]
    fn every_line_of_a_beam_that_meets_a_piece_starts_in_a_live_cell() {
        let floor = Quad {
            origin: Vec3A::new(-2.0, 0.0, 2.0),
            edge_u: Vec3A::new(4.0, 0.0, 0.0),
            edge_v: Vec3A::new(0.0, 0.0, -4.0),
        };
        let ball = Sphere {
            center: Vec3A::new(0.5, 0.8, 0.0),
            radius: 0.4,
        };
        let around = Sphere {
            center: Vec3A::new(0.0, 0.5, 0.0),
            radius: 3.2,
        };
        let pieces = [Piece::Quad(floor), Piece::Ball(ball)];
        let d = Vec3A::new(0.15, -1.0, 0.1).normalize();
        let beam = Beam::new(d, &around, &pieces);
        let mut rng = SmallRng::seed_from_u64(5);
        let cell_of = |p: DVec3| {
            let q = p - beam.corner;
            let at = |x: f64| (x / beam.cell).floor() as i64;
            (at(q.dot(beam.sides.0)), at(q.dot(beam.sides.1)))
        };
        let live = |(i, j): (i64, i64)| {
            (0..BEAM_CELLS as i64).contains(&i)
                && (0..BEAM_CELLS as i64).contains(&j)
                && beam.cells.contains(&((j * BEAM_CELLS as i64 + i) as u32))
        };
        let side = 2.0 * around.radius as f64;
        let mut hits = 0;
        for _ in 0..200_000 {
            let (x, y) = (side * rng.random::<f64>(), side * rng.random::<f64>());
            let p = beam.corner + x * beam.sides.0 + y * beam.sides.1;
            let ray = Ray::new(p.as_vec3a() - 10.0 * d, d, 0.0, f32::INFINITY);
            if floor.intersect(&ray).is_finite() || ball.intersect(&ray).is_finite() {
                hits += 1;
                assert!(live(cell_of(p)), "the line through {p} meets a piece");
            }
            let (q, w) = beam.sample(&mut rng).unwrap();
            assert!(live(cell_of(q.as_dvec3())) && w == beam.area());
        }
        assert!(hits > 10_000);
        // the floor's shadow across the beam, about 16 m^2, and a rim of cells: not the
        // whole square (41 m^2)
        assert!(beam.area() < 0.6 * side * side, "{} m^2", beam.area());
    }
}
