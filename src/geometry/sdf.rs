//! Signed distance fields (the lecture's raymarching): an expression tree of primitives, CSG,
//! transforms and domain operators, found by sphere tracing. Each node knows its bounds (for
//! the BVH) and divides its value by its own Lipschitz bound where an operator breaks the
//! distance property (non-uniform scale, displacement, twist, bend), so every step is safe.

use glam::{Affine3A, Vec2, Vec3A};
use obvhs::{aabb::Aabb, ray::Ray};

/// One node of a distance-field expression; children are indices into the tree's nodes.
#[derive(Clone, Debug, PartialEq)]
pub enum SdfNode {
    /// Sphere of `radius` at the origin.
    Sphere { radius: f32 },
    /// Box of half extents `half`.
    Box { half: Vec3A },
    /// Box of half extents `half` with edges rounded by `radius` (outer size half + radius).
    RoundBox { half: Vec3A, radius: f32 },
    /// Torus in the xz plane: ring radius `major`, tube radius `minor`.
    Torus { major: f32, minor: f32 },
    /// Infinite cylinder along y.
    Cylinder { radius: f32 },
    /// Cylinder along y from -half_height to half_height.
    CappedCylinder { radius: f32, half_height: f32 },
    /// Cone with its apex at the origin opening down the -y axis to `height`, half-angle `angle` (radians).
    Cone { angle: f32, height: f32 },
    /// Half-space below the plane through `offset * normal` with unit `normal`.
    Plane { normal: Vec3A, offset: f32 },
    /// Capsule: segment a-b swept by `radius`.
    Capsule { a: Vec3A, b: Vec3A, radius: f32 },
    /// Union (min).
    Union(usize, usize),
    /// Intersection (max).
    Intersection(usize, usize),
    /// The first minus the second.
    Subtraction(usize, usize),
    /// Smooth union with blend radius `k` (polynomial smooth minimum).
    SmoothUnion(usize, usize, f32),
    /// The child moved by `to_world` (any affine map), evaluated through its inverse; the value
    /// is scaled by 1 / (largest stretch of the inverse) to stay a distance bound.
    Transform {
        child: usize,
        inverse: Affine3A,
        scale: f32,
    },
    /// Repetition of the child every `period` (0 on an axis: no repetition there), `count`
    /// copies each side of the original when bounded.
    Repeat {
        child: usize,
        period: Vec3A,
        count: Option<[u32; 3]>,
    },
    /// The child's surface displaced by `amplitude sin(f x) sin(f y) sin(f z)`.
    Displace {
        child: usize,
        amplitude: f32,
        frequency: f32,
    },
    /// The child twisted about y by `rate` radians per metre.
    Twist { child: usize, rate: f32 },
    /// The child bent in the xy plane by `rate` radians per metre along x.
    Bend { child: usize, rate: f32 },
}

/// A distance-field object: the nodes, the root, and its bounds (None: unbounded).
#[derive(Clone, Debug, PartialEq)]
pub struct SdfTree {
    /// Nodes; children come before parents.
    pub nodes: Vec<SdfNode>,
    /// Index of the root node.
    pub root: usize,
    /// Bounds of the surface (slightly padded), if bounded.
    pub bounds: Option<Aabb>,
    /// Per node, the divisor that keeps its value a distance bound (1 where none is needed).
    divisors: Vec<f32>,
    /// Per node, its first child's bounds where it is a repetition of a bounded child.
    repeated: Vec<Option<Aabb>>,
}

/// Most sphere-tracing steps of one ray before it counts as a miss.
pub const MAX_STEPS: u32 = 1024;
/// A hit is a point closer to the surface than this times (1 + distance travelled).
pub const EPSILON: f32 = 5e-6;
/// Unbounded fields are marched at most this far (m).
const FAR: f32 = 1e4;

impl SdfTree {
    /// A tree over `nodes` with `root`, its bounds computed.
    pub fn new(nodes: Vec<SdfNode>, root: usize) -> Self {
        let mut t = SdfTree {
            divisors: vec![1.0; nodes.len()],
            repeated: vec![None; nodes.len()],
            nodes,
            root,
            bounds: None,
        };
        // children come before parents, so each divisor can use its child's bounds
        for i in 0..t.nodes.len() {
            t.divisors[i] = t.divisor(i);
            if let SdfNode::Repeat { child, .. } = t.nodes[i] {
                t.repeated[i] = t.node_bounds(child);
            }
        }
        // padded, so a ray never starts its march on a surface lying on the bounds
        t.bounds = t.node_bounds(root).map(|b| {
            let pad = Vec3A::splat(1e-4 * b.diagonal().length() + 1e-6);
            Aabb::new(b.min - pad, b.max + pad)
        });
        t
    }

    /// The (signed, lower-bound) distance from `p` to the surface.
    #[inline]
    pub fn eval(&self, p: Vec3A) -> f32 {
        self.eval_node(self.root, p)
    }

    fn eval_node(&self, i: usize, p: Vec3A) -> f32 {
        match &self.nodes[i] {
            SdfNode::Sphere { radius } => p.length() - radius,
            SdfNode::Box { half } => sd_box(p, *half),
            SdfNode::RoundBox { half, radius } => sd_box(p, *half) - radius,
            SdfNode::Torus { major, minor } => {
                Vec2::new(Vec2::new(p.x, p.z).length() - major, p.y).length() - minor
            }
            SdfNode::Cylinder { radius } => Vec2::new(p.x, p.z).length() - radius,
            SdfNode::CappedCylinder {
                radius,
                half_height,
            } => {
                let d = Vec2::new(
                    Vec2::new(p.x, p.z).length() - radius,
                    p.y.abs() - half_height,
                );
                d.x.max(d.y).min(0.0) + d.max(Vec2::ZERO).length()
            }
            SdfNode::Cone { angle, height } => sd_cone(p, *angle, *height),
            SdfNode::Plane { normal, offset } => p.dot(*normal) - offset,
            SdfNode::Capsule { a, b, radius } => {
                let (pa, ba) = (p - *a, *b - *a);
                let len2 = ba.dot(ba);
                let h = if len2 > 0.0 {
                    (pa.dot(ba) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                (pa - ba * h).length() - radius
            }
            SdfNode::Union(a, b) => self.eval_node(*a, p).min(self.eval_node(*b, p)),
            SdfNode::Intersection(a, b) => self.eval_node(*a, p).max(self.eval_node(*b, p)),
            SdfNode::Subtraction(a, b) => self.eval_node(*a, p).max(-self.eval_node(*b, p)),
            SdfNode::SmoothUnion(a, b, k) => {
                let (da, db) = (self.eval_node(*a, p), self.eval_node(*b, p));
                let h = (0.5 + 0.5 * (db - da) / k).clamp(0.0, 1.0);
                db + (da - db) * h - k * h * (1.0 - h)
            }
            SdfNode::Transform {
                child,
                inverse,
                scale,
            } => self.eval_node(*child, inverse.transform_point3a(p)) * scale,
            SdfNode::Repeat {
                child,
                period,
                count,
            } => {
                // the copy in the point's own cell and its neighbours: a child reaching past
                // half a period, or off-centre, may be nearer in the next cell
                let cells = |x: f32, c: f32, n: Option<u32>| -> [f32; 3] {
                    if c == 0.0 {
                        return [x; 3];
                    }
                    let k = (x / c).round();
                    let clamp = |k: f32| match n {
                        Some(n) => k.clamp(-(n as f32), n as f32),
                        None => k,
                    };
                    [
                        x - c * clamp(k - 1.0),
                        x - c * clamp(k),
                        x - c * clamp(k + 1.0),
                    ]
                };
                let n = |a: usize| count.map(|c| c[a]);
                let (xs, ys, zs) = (
                    cells(p.x, period.x, n(0)),
                    cells(p.y, period.y, n(1)),
                    cells(p.z, period.z, n(2)),
                );
                // the own copy first; a neighbour only where its bounds lie nearer than the
                // best value so far (its distance is at least theirs, so the minimum stays a
                // distance bound and keeps its sign)
                let axis = |c: f32| if c == 0.0 { 1 } else { 3 };
                let own = |c: f32| if c == 0.0 { 0 } else { 1 };
                let mut best = self.eval_node(
                    *child,
                    Vec3A::new(xs[own(period.x)], ys[own(period.y)], zs[own(period.z)]),
                );
                let bounds = self.repeated[i];
                for (a, x) in xs[..axis(period.x)].iter().enumerate() {
                    for (b, y) in ys[..axis(period.y)].iter().enumerate() {
                        for (c, z) in zs[..axis(period.z)].iter().enumerate() {
                            let q = Vec3A::new(*x, *y, *z);
                            let mine = (a, b, c) == (own(period.x), own(period.y), own(period.z));
                            let far = bounds.is_some_and(|bb| {
                                (bb.min - q).max(q - bb.max).max(Vec3A::ZERO).length() >= best
                            });
                            if !mine && !far {
                                best = best.min(self.eval_node(*child, q));
                            }
                        }
                    }
                }
                best
            }
            SdfNode::Displace {
                child,
                amplitude,
                frequency,
            } => {
                let d = amplitude
                    * (frequency * p.x).sin()
                    * (frequency * p.y).sin()
                    * (frequency * p.z).sin();
                (self.eval_node(*child, p) + d) / self.divisors[i]
            }
            SdfNode::Twist { child, rate } => {
                let (s, c) = (rate * p.y).sin_cos();
                let q = Vec3A::new(c * p.x - s * p.z, p.y, s * p.x + c * p.z);
                self.eval_node(*child, q) / self.divisors[i]
            }
            SdfNode::Bend { child, rate } => {
                let (s, c) = (rate * p.x).sin_cos();
                let q = Vec3A::new(c * p.x - s * p.y, s * p.x + c * p.y, p.z);
                self.eval_node(*child, q) / self.divisors[i]
            }
        }
    }

    /// The divisor of node `i`: its operator's Lipschitz bound. A twist or bend by `rate`
    /// stretches space by at most 1 + rate r (r: the child's largest distance from the axis it
    /// turns about); a displacement by 1 + a f sqrt(3).
    fn divisor(&self, i: usize) -> f32 {
        let radius = |child: usize, axes: [usize; 2]| match self.node_bounds(child) {
            Some(b) => axes
                .iter()
                .map(|&a| b.min[a].abs().max(b.max[a].abs()).powi(2))
                .sum::<f32>()
                .sqrt(),
            None => 1e3,
        };
        match &self.nodes[i] {
            SdfNode::Twist { child, rate } => 1.0 + rate.abs() * radius(*child, [0, 2]),
            SdfNode::Bend { child, rate } => 1.0 + rate.abs() * radius(*child, [0, 1]),
            SdfNode::Displace {
                amplitude,
                frequency,
                ..
            } => 1.0 + amplitude.abs() * frequency.abs() * 3f32.sqrt(),
            _ => 1.0,
        }
    }

    /// How much farther than its value the surface of node `i` can be (distance <= kappa x
    /// value): the product of the divisors and transform stretches below it.
    fn kappa(&self, i: usize) -> f32 {
        match &self.nodes[i] {
            SdfNode::Union(a, b)
            | SdfNode::Intersection(a, b)
            | SdfNode::Subtraction(a, b)
            | SdfNode::SmoothUnion(a, b, _) => self.kappa(*a).max(self.kappa(*b)),
            SdfNode::Transform {
                child,
                inverse,
                scale,
            } => {
                let m = inverse.inverse().matrix3;
                let frobenius = (m.x_axis.length_squared()
                    + m.y_axis.length_squared()
                    + m.z_axis.length_squared())
                .sqrt();
                self.kappa(*child) * frobenius / scale
            }
            SdfNode::Repeat { child, .. } => self.kappa(*child),
            SdfNode::Displace { child, .. }
            | SdfNode::Twist { child, .. }
            | SdfNode::Bend { child, .. } => self.kappa(*child) * self.divisor(i),
            _ => 1.0,
        }
    }

    fn node_bounds(&self, i: usize) -> Option<Aabb> {
        let cube = |r: f32| Some(Aabb::new(Vec3A::splat(-r), Vec3A::splat(r)));
        match &self.nodes[i] {
            SdfNode::Sphere { radius } => cube(*radius),
            SdfNode::Box { half } => Some(Aabb::new(-*half, *half)),
            SdfNode::RoundBox { half, radius } => Some(Aabb::new(
                -*half - Vec3A::splat(*radius),
                *half + Vec3A::splat(*radius),
            )),
            SdfNode::Torus { major, minor } => Some(Aabb::new(
                Vec3A::new(-major - minor, -minor, -major - minor),
                Vec3A::new(major + minor, *minor, major + minor),
            )),
            SdfNode::Cylinder { .. } | SdfNode::Plane { .. } => None,
            SdfNode::CappedCylinder {
                radius,
                half_height,
            } => Some(Aabb::new(
                Vec3A::new(-radius, -half_height, -radius),
                Vec3A::new(*radius, *half_height, *radius),
            )),
            SdfNode::Cone { angle, height } => {
                let r = height * angle.tan();
                Some(Aabb::new(
                    Vec3A::new(-r, -height, -r),
                    Vec3A::new(r, 0.0, r),
                ))
            }
            SdfNode::Capsule { a, b, radius } => Some(Aabb::new(
                a.min(*b) - Vec3A::splat(*radius),
                a.max(*b) + Vec3A::splat(*radius),
            )),
            SdfNode::Union(a, b) => Some(self.node_bounds(*a)?.union(&self.node_bounds(*b)?)),
            SdfNode::Intersection(a, b) => match (self.node_bounds(*a), self.node_bounds(*b)) {
                (Some(x), Some(y)) => Some(x.intersection(&y)),
                (x, y) => x.or(y),
            },
            SdfNode::Subtraction(a, _) => self.node_bounds(*a),
            SdfNode::SmoothUnion(a, b, k) => {
                let u = self.node_bounds(*a)?.union(&self.node_bounds(*b)?);
                let pad = Vec3A::splat(k * 0.25 * self.kappa(*a).max(self.kappa(*b)));
                Some(Aabb::new(u.min - pad, u.max + pad))
            }
            SdfNode::Transform { child, inverse, .. } => {
                let b = self.node_bounds(*child)?;
                let m = inverse.inverse();
                let mut out = Aabb::empty();
                for k in 0..8 {
                    out.extend(m.transform_point3a(Vec3A::new(
                        [b.min.x, b.max.x][k & 1],
                        [b.min.y, b.max.y][k >> 1 & 1],
                        [b.min.z, b.max.z][k >> 2],
                    )));
                }
                Some(out)
            }
            SdfNode::Repeat {
                child,
                period,
                count,
            } => {
                let b = self.node_bounds(*child)?;
                let n = Vec3A::from(count.as_ref()?.map(|c| c as f32));
                // an axis without repetition keeps the child's extent
                Some(Aabb::new(b.min - *period * n, b.max + *period * n))
            }
            SdfNode::Displace {
                child, amplitude, ..
            } => {
                let b = self.node_bounds(*child)?;
                let pad = Vec3A::splat(amplitude.abs() * self.kappa(*child));
                Some(Aabb::new(b.min - pad, b.max + pad))
            }
            SdfNode::Twist { child, .. } => {
                let b = self.node_bounds(*child)?;
                let r = Vec2::new(
                    b.min.x.abs().max(b.max.x.abs()),
                    b.min.z.abs().max(b.max.z.abs()),
                )
                .length();
                Some(Aabb::new(
                    Vec3A::new(-r, b.min.y, -r),
                    Vec3A::new(r, b.max.y, r),
                ))
            }
            SdfNode::Bend { child, .. } => {
                let b = self.node_bounds(*child)?;
                let r = b.min.abs().max(b.max.abs()).length();
                cube(r)
            }
        }
    }

    /// Nearest hit in the ray's interval by sphere tracing (from inside, on the negated field),
    /// or infinity: after `MAX_STEPS` steps, or past the bounds, the ray misses.
    pub fn intersect(&self, ray: &Ray) -> f32 {
        let (mut t, end) = match &self.bounds {
            Some(b) => {
                let (t0, t1) = slab(b, ray);
                if t0 > t1 || t1 < ray.tmin {
                    return f32::INFINITY;
                }
                (t0.max(ray.tmin), t1.min(ray.tmax))
            }
            None => (ray.tmin, ray.tmax.min(FAR)),
        };
        let at = |t: f32| ray.origin + ray.direction * t;
        let f = |t: f32| self.eval(at(t));
        let sign = if f(t) < 0.0 { -1.0 } else { 1.0 };
        let mut prev = t;
        for _ in 0..MAX_STEPS {
            let d = sign * f(t);
            let eps = EPSILON * (1.0 + t);
            if d < 0.0 && t > prev {
                // a step landed inside (a bound that was not quite one): bisect back to the
                // crossing between the last point outside and here
                let (mut lo, mut hi) = (prev, t);
                for _ in 0..32 {
                    let mid = 0.5 * (lo + hi);
                    if sign * f(mid) < 0.0 {
                        hi = mid
                    } else {
                        lo = mid
                    }
                }
                return if lo > ray.tmin && lo < ray.tmax {
                    lo
                } else {
                    f32::INFINITY
                };
            }
            if d < eps {
                // close: find where the field changes sign within a few eps; a touch without a
                // crossing (a tangent ray, or the zero set of |A| in A minus A) is no surface
                if let Some(hit) = self.crossing(&f, sign, t, eps, end) {
                    return if hit > ray.tmin && hit < ray.tmax {
                        hit
                    } else {
                        f32::INFINITY
                    };
                }
                prev = t;
                t += 4.0 * eps;
            } else {
                prev = t;
                t += d;
            }
            if t > end {
                return f32::INFINITY;
            }
        }
        f32::INFINITY
    }

    /// The surface crossing just past `t` (within 4 eps, probing in doubling steps) refined by
    /// bisection, or None if the field turns back without changing sign.
    fn crossing(
        &self,
        f: &impl Fn(f32) -> f32,
        sign: f32,
        t: f32,
        eps: f32,
        end: f32,
    ) -> Option<f32> {
        let mut lo = t;
        let mut h = 0.25 * eps;
        let mut hi = loop {
            let probe = t + h;
            if probe > end + 4.0 * eps {
                return None;
            }
            let v = sign * f(probe);
            if v < 0.0 {
                break probe;
            }
            if v > 4.0 * eps && h > eps {
                return None;
            }
            lo = probe;
            h *= 2.0;
            if h > 64.0 * eps {
                return None;
            }
        };
        for _ in 0..24 {
            let mid = 0.5 * (lo + hi);
            if sign * f(mid) < 0.0 {
                hi = mid
            } else {
                lo = mid
            }
        }
        Some(lo)
    }

    /// Unit outward normal at `p`: the field's gradient by the tetrahedral four-tap difference.
    pub fn normal(&self, p: Vec3A) -> Vec3A {
        let h = 1e-4 * (1.0 + p.abs().max_element());
        let k = [
            Vec3A::new(1.0, -1.0, -1.0),
            Vec3A::new(-1.0, -1.0, 1.0),
            Vec3A::new(-1.0, 1.0, -1.0),
            Vec3A::new(1.0, 1.0, 1.0),
        ];
        k.iter()
            .map(|&k| k * self.eval(p + k * h))
            .sum::<Vec3A>()
            .normalize_or(Vec3A::Y)
    }
}

fn sd_box(p: Vec3A, half: Vec3A) -> f32 {
    let q = p.abs() - half;
    q.max(Vec3A::ZERO).length() + q.max_element().min(0.0)
}

/// Capped cone, apex at the origin, axis -y, half-angle `angle`, height `height` (Quilez).
fn sd_cone(p: Vec3A, angle: f32, height: f32) -> f32 {
    let q = height * Vec2::new(angle.tan(), -1.0);
    let w = Vec2::new(Vec2::new(p.x, p.z).length(), p.y);
    let a = w - q * (w.dot(q) / q.dot(q)).clamp(0.0, 1.0);
    let b = w - q * Vec2::new((w.x / q.x).clamp(0.0, 1.0), 1.0);
    let k = q.y.signum();
    let d = a.dot(a).min(b.dot(b));
    let s = (k * (w.x * q.y - w.y * q.x)).max(k * (w.y - q.y));
    d.sqrt() * s.signum()
}

/// Entry and exit distances of a ray through a box (entry > exit: a miss).
fn slab(b: &Aabb, ray: &Ray) -> (f32, f32) {
    let t0 = (b.min - ray.origin) * ray.inv_direction;
    let t1 = (b.max - ray.origin) * ray.inv_direction;
    (t0.min(t1).max_element(), t0.max(t1).min_element())
}
