//! The distance-field compiler: a scene file's expression tree to the flat nodes of an
//! `SdfTree`, every number checked.

use super::checks::{self, Checked, MAX_LENGTH, MIN_LENGTH, SCALE_RANGE};
use crate::geometry::{SdfNode, SdfTree};
use crate::scene::file::{SdfFile as F, Triple};
use glam::{Affine3A, Mat3A, Vec3A};

/// Compiles the distance field `f` (named `path` in messages).
pub fn compile(path: &str, f: &F) -> Checked<SdfTree> {
    let mut nodes = Vec::new();
    let root = node(path, f, &mut nodes)?;
    Ok(SdfTree::new(nodes, root))
}

/// Compiles a distance-field expression into `nodes`, children first; returns the index of its
/// root.
fn node(path: &str, f: &F, nodes: &mut Vec<SdfNode>) -> Checked<usize> {
    let field = |name: &str| format!("{path}.{name}");
    let child = |name: &str, c: &F, nodes: &mut Vec<SdfNode>| node(&field(name), c, nodes);
    let node = match f {
        F::Union { of } | F::Intersection { of } | F::SmoothUnion { of, .. } => {
            return combination(path, f, of, nodes);
        }
        F::Subtraction { from, remove } => {
            let (a, b) = (child("from", from, nodes)?, child("remove", remove, nodes)?);
            SdfNode::Subtraction(a, b)
        }
        F::Translate { offset, child: c } => {
            let t = checks::finite(&field("offset"), *offset)?;
            transform(
                child("child", c, nodes)?,
                Affine3A::from_translation(t.into()),
            )
        }
        F::Rotate { degrees, child: c } => {
            let q = checks::rotation(&field("degrees"), *degrees)?;
            transform(child("child", c, nodes)?, Affine3A::from_quat(q))
        }
        F::Scale { factor, child: c } => {
            let s = checks::non_zero3(&field("factor"), *factor)?;
            transform(child("child", c, nodes)?, Affine3A::from_scale(s.into()))
        }
        F::Affine { matrix, child: c } => {
            let a = affine(&field("matrix"), matrix)?;
            transform(child("child", c, nodes)?, a)
        }
        F::Repeat {
            period,
            count,
            child: c,
        } => {
            let period = repeat_period(&field("period"), *period)?;
            SdfNode::Repeat {
                child: child("child", c, nodes)?,
                period,
                count: *count,
            }
        }
        F::Displace {
            amplitude,
            frequency,
            child: c,
        } => {
            let (a, fq) = (*amplitude, *frequency);
            if !(a.abs() <= MAX_LENGTH && fq.abs() <= 1.0 / MIN_LENGTH) {
                return Err(format!(
                    "{path}: expected an amplitude within +-{} m and a frequency within +-{} per m",
                    checks::num(MAX_LENGTH),
                    checks::num(1.0 / MIN_LENGTH)
                ));
            }
            SdfNode::Displace {
                child: child("child", c, nodes)?,
                amplitude: a,
                frequency: fq,
            }
        }
        F::Twist { rate, child: c } | F::Bend { rate, child: c } => {
            let r = checks::finite_number(&field("rate"), *rate)?.to_radians();
            let i = child("child", c, nodes)?;
            if matches!(f, F::Twist { .. }) {
                SdfNode::Twist { child: i, rate: r }
            } else {
                SdfNode::Bend { child: i, rate: r }
            }
        }
        leaf => primitive(path, leaf)?,
    };
    nodes.push(node);
    Ok(nodes.len() - 1)
}

/// A field without children: a shape at the origin or a half-space.
fn primitive(path: &str, f: &F) -> Checked<SdfNode> {
    let field = |name: &str| format!("{path}.{name}");
    let pos = |name: &str, x: f32| checks::positive(&field(name), x);
    Ok(match f {
        F::Sphere { radius } => SdfNode::Sphere {
            radius: pos("radius", *radius)?,
        },
        F::Box { size } => SdfNode::Box {
            half: checks::positive3(&field("size"), *size)? * 0.5,
        },
        F::RoundBox { size, radius } => round_box(path, *size, *radius)?,
        F::Torus { major, minor } => SdfNode::Torus {
            major: pos("major", *major)?,
            minor: pos("minor", *minor)?,
        },
        F::Cylinder { radius } => SdfNode::Cylinder {
            radius: pos("radius", *radius)?,
        },
        F::CappedCylinder { radius, height } => SdfNode::CappedCylinder {
            radius: pos("radius", *radius)?,
            half_height: pos("height", *height)? * 0.5,
        },
        F::Cone { angle, height } => SdfNode::Cone {
            angle: checks::angle(&field("angle"), *angle, 89.0)?,
            height: pos("height", *height)?,
        },
        F::Plane { normal, offset } => {
            let offset = checks::finite_number(&field("offset"), *offset)?;
            SdfNode::Plane {
                normal: checks::direction(&field("normal"), *normal)?,
                offset,
            }
        }
        F::Capsule { a, b, radius } => SdfNode::Capsule {
            a: checks::finite(&field("a"), *a)?,
            b: checks::finite(&field("b"), *b)?,
            radius: pos("radius", *radius)?,
        },
        _ => unreachable!("{path}: an operator, compiled by node"),
    })
}

/// A box of full extents `size` with edges rounded by `radius`.
fn round_box(path: &str, size: Triple, radius: f32) -> Checked<SdfNode> {
    let half = checks::positive3(&format!("{path}.size"), size)? * 0.5;
    let r = checks::positive(&format!("{path}.radius"), radius)?;
    if r >= half.min_element() {
        return Err(format!(
            "{path}.radius: expected less than half the smallest size, got {r}"
        ));
    }
    Ok(SdfNode::RoundBox {
        half: half - Vec3A::splat(r),
        radius: r,
    })
}

/// The union, intersection or smooth union `f` of the fields `of`, as a balanced tree of
/// pairs (evaluation recurses log2(n) deep, not n); returns the index of its root.
fn combination(path: &str, f: &F, of: &[F], nodes: &mut Vec<SdfNode>) -> Checked<usize> {
    if of.is_empty() {
        return Err(format!("{path}.of: expected at least one field"));
    }
    let k = match f {
        F::SmoothUnion { radius, .. } => {
            Some(checks::positive(&format!("{path}.radius"), *radius)?)
        }
        _ => None,
    };
    let mut level = Vec::with_capacity(of.len());
    for (i, g) in of.iter().enumerate() {
        level.push(node(&format!("{path}.of[{i}]"), g, nodes)?);
    }
    while level.len() > 1 {
        let mut next = Vec::with_capacity(level.len().div_ceil(2));
        for pair in level.chunks(2) {
            let &[a, b] = pair else {
                next.push(pair[0]);
                continue;
            };
            nodes.push(match (f, k) {
                (F::Intersection { .. }, _) => SdfNode::Intersection(a, b),
                (_, Some(k)) => SdfNode::SmoothUnion(a, b, k),
                _ => SdfNode::Union(a, b),
            });
            next.push(nodes.len() - 1);
        }
        level = next;
    }
    Ok(level[0])
}

/// The map of a 3x4 row-major `matrix`, which must be finite and invertible.
fn affine(path: &str, matrix: &[[f32; 4]; 3]) -> Checked<Affine3A> {
    let column = |j: usize| Vec3A::new(matrix[0][j], matrix[1][j], matrix[2][j]);
    let (m, t) = (Mat3A::from_cols(column(0), column(1), column(2)), column(3));
    let (lo, hi) = SCALE_RANGE;
    let largest = m
        .x_axis
        .abs()
        .max(m.y_axis.abs())
        .max(m.z_axis.abs())
        .max_element();
    let entries_ok = largest <= hi && t.abs().max_element() <= MAX_LENGTH;
    if !(entries_ok && m.determinant().abs() >= lo * lo * lo) {
        return Err(format!(
            "{path}: expected an invertible map with entries within +-{} (translation +-{} m) and a determinant of at least {}",
            checks::num(hi),
            checks::num(MAX_LENGTH),
            checks::num(lo * lo * lo)
        ));
    }
    Ok(Affine3A {
        matrix3: m,
        translation: t,
    })
}

/// A repetition period: numbers >= 0 (0: no repetition along that axis), not all 0.
fn repeat_period(path: &str, period: Triple) -> Checked<Vec3A> {
    let p = Vec3A::from(period);
    let lengths_ok = p
        .to_array()
        .iter()
        .all(|&x| x == 0.0 || (MIN_LENGTH..=MAX_LENGTH).contains(&x));
    if !(lengths_ok && p.max_element() > 0.0) {
        return Err(format!(
            "{path}: expected 3 periods, each 0 or from {} to {} m, not all 0, got {}",
            checks::num(MIN_LENGTH),
            checks::num(MAX_LENGTH),
            checks::nums(p)
        ));
    }
    Ok(p)
}

/// The child moved by `to_world`, valued through the inverse and scaled to stay a distance
/// bound: by 1 / (the inverse's largest stretch, bounded by its Frobenius norm; exact for
/// rigid maps and uniform scales).
fn transform(child: usize, to_world: Affine3A) -> SdfNode {
    let inverse = to_world.inverse();
    let l = inverse.matrix3;
    let cols = [l.x_axis.length(), l.y_axis.length(), l.z_axis.length()];
    let uniform = (cols[0] - cols[1]).abs() < 1e-6 * cols[0]
        && (cols[1] - cols[2]).abs() < 1e-6 * cols[0]
        && (l.transpose() * l - Mat3A::from_diagonal(glam::Vec3::splat(cols[0] * cols[0])))
            .abs_diff_eq(Mat3A::ZERO, 1e-5 * cols[0] * cols[0]);
    let stretch = if uniform {
        cols[0]
    } else {
        cols.iter().map(|c| c * c).sum::<f32>().sqrt()
    };
    SdfNode::Transform {
        child,
        inverse,
        scale: 1.0 / stretch,
    }
}
