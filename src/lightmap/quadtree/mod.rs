//! Variable-resolution texels: a `w` x `h` grid of root cells over a patch's (u, v) square,
//! each the root of a quadtree whose leaves are the texels. Leaves are numbered in preorder,
//! so the tree is stored as one split bit per node (`to_hex` / `from_hex`).

mod filter;

pub use filter::{Edge, SmoothCorners};

/// Flag of a node that is a leaf (its low bits: the leaf's texel index).
const LEAF: u32 = 1 << 31;

/// Deepest level a tree may have below its roots.
pub const MAX_DEPTH: u32 = 20;

/// A patch's quadtree texels.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Quadtree {
    /// Root cells along u.
    pub w: u32,
    /// Root cells along v.
    pub h: u32,
    /// Roots first (row-major), then children four at a time ((0,0), (1,0), (0,1), (1,1));
    /// a node is `LEAF | texel` or the index of its first child.
    nodes: Vec<u32>,
    leaves: u32,
    depth: u32,
}

/// What a node is: a leaf and its texel, or an inner node and the index of its first child
/// (children follow in the order (0,0), (1,0), (0,1), (1,1) of their cells).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Node {
    /// A leaf holding this texel.
    Leaf(usize),
    /// An inner node whose four children start at this node index.
    Inner(usize),
}

/// A node: its level below the roots and its cell (x, y) on that level's `w 2^d` x `h 2^d` grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Cell {
    /// Level (0: a root).
    pub depth: u32,
    /// Column on its level.
    pub x: u32,
    /// Row on its level.
    pub y: u32,
}

impl Cell {
    /// Its four children, in node order.
    pub fn children(self) -> [Cell; 4] {
        std::array::from_fn(|q| self.child(q))
    }

    /// Its child `q` in node order (0 to 3: (0,0), (1,0), (0,1), (1,1)).
    #[inline]
    pub fn child(self, q: usize) -> Cell {
        Cell {
            depth: self.depth + 1,
            x: 2 * self.x + (q as u32 & 1),
            y: 2 * self.y + (q as u32 >> 1),
        }
    }

    /// Its (u0, v0, u1, v1) rectangle in a tree with `w` x `h` roots.
    pub fn rect(self, w: u32, h: u32) -> [f64; 4] {
        // 2^depth exactly, from its exponent bits (a hostile file's tree may be deeper than
        // 63 levels; past f64's range it is infinite, as powi's)
        let scale = match self.depth {
            0..=1023 => f64::from_bits((1023 + self.depth as u64) << 52),
            _ => f64::INFINITY,
        };
        let (sx, sy) = (w as f64 * scale, h as f64 * scale);
        [
            self.x as f64 / sx,
            self.y as f64 / sy,
            (self.x + 1) as f64 / sx,
            (self.y + 1) as f64 / sy,
        ]
    }
}

impl Quadtree {
    /// The tree with `w` x `h` roots whose cells `split` says to divide, built in preorder.
    pub fn from_splits(w: u32, h: u32, mut split: impl FnMut(Cell) -> bool) -> Quadtree {
        let mut t = Quadtree {
            w,
            h,
            nodes: vec![0; (w * h) as usize],
            leaves: 0,
            depth: 0,
        };
        for r in 0..w * h {
            let root = Cell {
                depth: 0,
                x: r % w,
                y: r / w,
            };
            t.grow(r as usize, root, &mut split);
        }
        t
    }

    fn grow(&mut self, slot: usize, cell: Cell, split: &mut impl FnMut(Cell) -> bool) {
        if split(cell) && cell.depth < MAX_DEPTH {
            let first = self.nodes.len();
            self.nodes.extend([0; 4]);
            self.nodes[slot] = first as u32;
            for (q, child) in cell.children().into_iter().enumerate() {
                self.grow(first + q, child, split);
            }
        } else {
            self.nodes[slot] = LEAF | self.leaves;
            self.leaves += 1;
            self.depth = self.depth.max(cell.depth);
        }
    }

    /// Node `i` (the roots are nodes 0..w h, row-major).
    #[inline]
    pub fn node(&self, i: usize) -> Node {
        let n = self.nodes[i];
        if n & LEAF != 0 {
            Node::Leaf((n & !LEAF) as usize)
        } else {
            Node::Inner(n as usize)
        }
    }

    /// Texels (leaves).
    pub fn leaves(&self) -> usize {
        self.leaves as usize
    }

    /// Nodes (inner and leaves).
    pub fn nodes(&self) -> usize {
        self.nodes.len()
    }

    /// Deepest leaf level.
    pub fn depth(&self) -> u32 {
        self.depth
    }

    /// Walks the tree below one node (`node`, its entry in `nodes`, at `cell`), parents
    /// first: `enter(cell, leaf)` gets each node's cell and, for a leaf, its index; where it
    /// returns false the node's children are skipped.
    fn walk(&self, node: u32, cell: Cell, enter: &mut impl FnMut(Cell, Option<usize>) -> bool) {
        let leaf = (node & LEAF != 0).then_some((node & !LEAF) as usize);
        if enter(cell, leaf) && leaf.is_none() {
            for (q, child) in cell.children().into_iter().enumerate() {
                self.walk(self.nodes[node as usize + q], child, enter);
            }
        }
    }

    /// Every leaf's cell, in texel order.
    pub fn leaf_cells(&self) -> Vec<Cell> {
        let mut out = vec![
            Cell {
                depth: 0,
                x: 0,
                y: 0
            };
            self.leaves()
        ];
        for r in 0..self.w * self.h {
            let root = Cell {
                depth: 0,
                x: r % self.w,
                y: r / self.w,
            };
            self.walk(self.nodes[r as usize], root, &mut |cell, leaf| {
                if let Some(l) = leaf {
                    out[l] = cell;
                }
                true
            });
        }
        out
    }

    /// The leaf holding (u, v) (clamped into the patch) and its level.
    #[inline]
    pub fn locate(&self, u: f32, v: f32) -> (usize, u32) {
        let (node, depth) = self.descend(u, v);
        ((self.nodes[node] & !LEAF) as usize, depth)
    }

    /// The leaf holding (u, v) (clamped into the patch) and its rect (u0, v0, u1, v1).
    #[inline]
    pub fn leaf_rect(&self, u: f32, v: f32) -> (usize, [f64; 4]) {
        let (leaf, depth) = self.locate(u, v);
        let (x, y) = self.level_cell(u, v, depth);
        (leaf, Cell { depth, x, y }.rect(self.w, self.h))
    }

    /// The leaf node holding (u, v) and its level.
    #[inline]
    fn descend(&self, u: f32, v: f32) -> (usize, u32) {
        self.descend_to(u, v, u32::MAX)
    }

    /// The node holding (u, v) on level `max_depth`, or the leaf above it, and its level.
    #[inline]
    fn descend_to(&self, u: f32, v: f32, max_depth: u32) -> (usize, u32) {
        // the root cell, and the first 32 binary digits of the position within it (exact:
        // f - c is, and so is its product with 2^32), one digit per level down (a fraction of
        // 1 at the far edge: all ones); trees are at most MAX_DEPTH < 32 levels deep
        let root = |x: f32, n: u32| {
            let f = (x * n as f32).clamp(0.0, n as f32);
            let c = (f as u32).min(n - 1);
            let digits = ((f - c as f32).clamp(0.0, 1.0) as f64 * 4294967296.0) as u64;
            (c, digits.min(u32::MAX as u64) as u32)
        };
        const { assert!(MAX_DEPTH < 32) };
        let ((cx, du), (cy, dv)) = (root(u, self.w), root(v, self.h));
        let mut slot = (cy * self.w + cx) as usize;
        let mut depth = 0;
        while self.nodes[slot] & LEAF == 0 && depth < max_depth {
            let (bx, by) = (du >> (31 - depth) & 1, dv >> (31 - depth) & 1);
            slot = (self.nodes[slot] + bx + 2 * by) as usize;
            depth += 1;
        }
        (slot, depth)
    }

    /// The split bits in preorder (root by root, row-major), as hexadecimal.
    pub fn to_hex(&self) -> String {
        let mut bits = Vec::with_capacity(self.nodes.len());
        let mut stack: Vec<u32> = (0..self.w * self.h)
            .rev()
            .map(|r| self.nodes[r as usize])
            .collect();
        while let Some(node) = stack.pop() {
            bits.push(node & LEAF == 0);
            if node & LEAF == 0 {
                for q in (0..4).rev() {
                    stack.push(self.nodes[(node + q) as usize]);
                }
            }
        }
        bits.chunks(4)
            .map(|c| {
                let nibble = c
                    .iter()
                    .enumerate()
                    .fold(0u32, |a, (i, &b)| a | (b as u32) << i);
                char::from_digit(nibble, 16).unwrap_or('0')
            })
            .collect()
    }

    /// The tree with `w` x `h` roots (at most `MAX_ROOTS` a side) whose split bits `to_hex`
    /// wrote, with at most `max_leaves` leaves, or why it is not one. Stops as soon as the
    /// bits run out or the tree outgrows `max_leaves`, so a hostile string costs no more
    /// than the tree it claims.
    pub fn from_hex(w: u32, h: u32, hex: &str, max_leaves: usize) -> Result<Quadtree, String> {
        if !(1..=MAX_ROOTS).contains(&w) || !(1..=MAX_ROOTS).contains(&h) {
            return Err(format!(
                "quadtree of {w}x{h} roots (expected 1 to {MAX_ROOTS} a side)"
            ));
        }
        let bad = || {
            format!(
                "quadtree bits: {} hex digits do not describe a tree of {w}x{h} roots with at most {max_leaves} leaves",
                hex.len()
            )
        };
        if hex.len() * 4 < (w * h) as usize || (w * h) as usize > max_leaves {
            return Err(bad());
        }
        let digits: Vec<u32> = hex
            .chars()
            .map(|c| c.to_digit(16).ok_or("quadtree bits: not hexadecimal"))
            .collect::<Result<_, _>>()?;
        let limit = digits.len() * 4;
        let (mut next, mut leaves) = (0usize, (w * h) as usize);
        let mut overrun = false;
        let tree = Quadtree::from_splits(w, h, |cell| {
            if overrun || next >= limit {
                overrun = true;
                return false;
            }
            let bit = digits[next / 4] >> (next % 4) & 1 == 1;
            next += 1;
            if bit {
                leaves += 3;
                overrun |= cell.depth >= MAX_DEPTH || leaves > max_leaves;
            }
            bit && !overrun
        });
        if overrun || next.div_ceil(4) != digits.len() {
            return Err(bad());
        }
        Ok(tree)
    }
}

/// Most root cells along a side of a tree (a fixed grid's largest side).
pub const MAX_ROOTS: u32 = super::MAX_GRID_SIDE;

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Quadtree {
        // split root 1, and its child (1, 0) at level 1... its (3, 1) child at level 2
        Quadtree::from_splits(2, 1, |c| {
            matches!((c.depth, c.x, c.y), (0, 1, 0) | (1, 3, 0) | (2, 7, 1))
        })
    }

    #[test]
    fn leaves_cover_the_square_once_and_locate_finds_them() {
        let t = sample();
        assert_eq!(t.leaves(), 1 + 3 + 3 + 4);
        let cells = t.leaf_cells();
        let area: f64 = cells
            .iter()
            .map(|c| {
                let r = c.rect(t.w, t.h);
                (r[2] - r[0]) * (r[3] - r[1])
            })
            .sum();
        assert!((area - 1.0).abs() < 1e-12, "{area}");
        for (i, c) in cells.iter().enumerate() {
            let r = c.rect(t.w, t.h);
            let (u, v) = (0.5 * (r[0] + r[2]) as f32, 0.5 * (r[1] + r[3]) as f32);
            assert_eq!(t.locate(u, v), (i, c.depth), "leaf {i} {c:?}");
        }
    }

    #[test]
    fn locate_finds_the_leaf_holding_a_point_at_every_depth() {
        // leaves down to the deepest level around one point of two roots
        let p = [0.3141592f64, 0.7182818];
        let t = Quadtree::from_splits(2, 1, |c| {
            let r = c.rect(2, 1);
            let (du, dv) = (r[2] - r[0], r[3] - r[1]);
            let near = |x: f64, lo: f64, d: f64| lo - d <= x && x <= lo + 2.0 * d;
            near(p[0], r[0], du) && near(p[1], r[1], dv) && c.depth < MAX_DEPTH
        });
        let cells = t.leaf_cells();
        let holding = |u: f32, v: f32| {
            let (u, v) = (u.clamp(0.0, 1.0) as f64, v.clamp(0.0, 1.0) as f64);
            let inside = |x: f64, lo: f64, hi: f64| lo <= x && (x < hi || (hi == 1.0 && x == 1.0));
            cells
                .iter()
                .position(|c| {
                    let r = c.rect(t.w, t.h);
                    inside(u, r[0], r[2]) && inside(v, r[1], r[3])
                })
                .unwrap()
        };
        use rand::{RngExt, SeedableRng};
        let mut rng = rand::rngs::SmallRng::seed_from_u64(5);
        let around = (0..4000).map(|i| {
            let d = 0.5f64.powi(i % 24);
            let mut at = |c: f64| (c + (rng.random::<f64>() - 0.5) * d) as f32;
            (at(p[0]), at(p[1]))
        });
        let edges = [
            (0.0, 0.0),
            (1.0, 1.0),
            (0.5, 1.0),
            (1.0, 0.0),
            (-0.5, 1.5),
            (0.75, 0.5),
        ];
        for (u, v) in around.chain(edges) {
            let (leaf, depth) = t.locate(u, v);
            assert_eq!(leaf, holding(u, v), "({u}, {v})");
            assert_eq!(depth, cells[leaf].depth);
        }
        assert!(cells.iter().any(|c| c.depth == MAX_DEPTH));
    }

    #[test]
    fn hex_round_trips_and_refuses_garbage() {
        let t = sample();
        let hex = t.to_hex();
        assert_eq!(Quadtree::from_hex(2, 1, &hex, 11).unwrap(), t);
        assert!(
            Quadtree::from_hex(2, 1, &hex, 10).is_err(),
            "more leaves than allowed"
        );
        assert!(Quadtree::from_hex(2, 1, "zz", 100).is_err());
        assert!(Quadtree::from_hex(2, 1, "", 100).is_err());
        assert!(Quadtree::from_hex(2, 1, &format!("{hex}0"), 100).is_err());
        assert!(Quadtree::from_hex(2, 1, "ffff", 100).is_err());
        assert!(Quadtree::from_hex(1 << 24, 1, "0", 100).is_err());
        // all ones: the tree would grow without end; it stops at the leaf limit
        assert!(Quadtree::from_hex(1, 1, &"f".repeat(100_000), 1000).is_err());
    }
}
