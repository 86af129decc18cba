//! Recursive coordinate bisection of the global cell grid (as SPARTA and LIGGGHTS balance):
//! the grid is cut across its longest side into two blocks whose loads stand as the ranks
//! given to each, and each block again, until every rank has one block of whole cells. A
//! cell's load is its particles and spheres plus one (the sort and the cell lists visit
//! every cell, empty or not). The cuts follow from load profiles along an axis only, which
//! every rank can sum from its own cells, so no rank needs the whole grid's loads.

use serde::{Deserialize, Serialize};

/// A box of whole cells: `lo[a] <= i[a] < hi[a]` on each axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Block {
    pub lo: [usize; 3],
    pub hi: [usize; 3],
}

impl Block {
    pub fn cells(&self) -> usize {
        (0..3)
            .map(|a| self.hi[a].saturating_sub(self.lo[a]))
            .product()
    }

    pub fn contains(&self, i: [usize; 3]) -> bool {
        (0..3).all(|a| i[a] >= self.lo[a] && i[a] < self.hi[a])
    }
}

/// Each rank's block of the grid of `n` cells, and the owner of every cell.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Decomposition {
    pub n: [usize; 3],
    pub blocks: Vec<Block>,
    /// The rank that owns each cell, in the grid's cell order (x fastest).
    pub owner: Vec<u32>,
}

impl Decomposition {
    /// The whole grid on one rank.
    pub fn single(n: [usize; 3]) -> Decomposition {
        Decomposition::of_blocks(n, vec![Block { lo: [0; 3], hi: n }])
    }

    /// Bisect the grid among `ranks`. `profile(block, axis)` is the load of each layer of
    /// cells of `block` across `axis`, lowest first, summed over every rank (so the same on
    /// all): every rank calls it for the same blocks in the same order.
    pub fn bisect(
        n: [usize; 3],
        ranks: usize,
        profile: &mut dyn FnMut(&Block, usize) -> Vec<u64>,
    ) -> Decomposition {
        let mut blocks = vec![];
        split(
            Block { lo: [0; 3], hi: n },
            ranks.max(1),
            profile,
            &mut blocks,
        );
        Decomposition::of_blocks(n, blocks)
    }

    fn of_blocks(n: [usize; 3], blocks: Vec<Block>) -> Decomposition {
        let mut owner = vec![0u32; n[0] * n[1] * n[2]];
        for (r, b) in blocks.iter().enumerate() {
            for k in b.lo[2]..b.hi[2] {
                for j in b.lo[1]..b.hi[1] {
                    let row = (k * n[1] + j) * n[0];
                    owner[row + b.lo[0]..row + b.hi[0]].fill(r as u32);
                }
            }
        }
        Decomposition { n, blocks, owner }
    }

    pub fn ranks(&self) -> usize {
        self.blocks.len()
    }

    /// The rank that owns cell `c` (the grid's linear index).
    #[inline]
    pub fn owner_of(&self, c: usize) -> usize {
        self.owner[c] as usize
    }
}

/// Give `block` to the ranks `ranks` of the list `out` (appended in rank order): cut it
/// across its longest side (of those longer than one cell) where the load below the cut
/// comes nearest to `ranks / 2` of the block's, the lower part to the first half of the
/// ranks.
fn split(
    block: Block,
    ranks: usize,
    profile: &mut dyn FnMut(&Block, usize) -> Vec<u64>,
    out: &mut Vec<Block>,
) {
    if ranks == 1 {
        out.push(block);
        return;
    }
    let len = |a: usize| block.hi[a] - block.lo[a];
    // the longest side; the lowest axis among equals
    let axis = (0..3).fold(0, |best, a| if len(a) > len(best) { a } else { best });
    let lower_ranks = ranks / 2;
    let (lower, upper) = if len(axis) < 2 {
        // a single cell for several ranks: the lower ranks get it, the others nothing
        let mut empty = block;
        empty.lo[axis] = block.hi[axis];
        (block, empty)
    } else {
        let load = profile(&block, axis);
        let cut = cut_index(&load, lower_ranks as f64 / ranks as f64);
        let (mut a, mut b) = (block, block);
        a.hi[axis] = block.lo[axis] + cut;
        b.lo[axis] = block.lo[axis] + cut;
        (a, b)
    };
    split(lower, lower_ranks, profile, out);
    split(upper, ranks - lower_ranks, profile, out);
}

/// The number of layers (1 to `load.len() - 1`) below the cut whose load comes nearest to
/// `fraction` of the whole; the fewer layers among equals. Integer loads: the same cut on
/// every rank.
fn cut_index(load: &[u64], fraction: f64) -> usize {
    let total: u64 = load.iter().sum();
    let target = fraction * total as f64;
    let mut below = 0u64;
    let mut best = (f64::INFINITY, 1);
    for (k, &l) in load.iter().enumerate().take(load.len() - 1) {
        below += l;
        let miss = (below as f64 - target).abs();
        if miss < best.0 {
            best = (miss, k + 1);
        }
    }
    best.1
}

/// The load profile of `block` across `axis` from per-cell loads of the whole grid (one
/// rank, or loads already summed over the ranks).
pub fn profile_of(n: [usize; 3], load: &[u64], block: &Block, axis: usize) -> Vec<u64> {
    let mut p = vec![0u64; block.hi[axis] - block.lo[axis]];
    for k in block.lo[2]..block.hi[2] {
        for j in block.lo[1]..block.hi[1] {
            for i in block.lo[0]..block.hi[0] {
                let c = (k * n[1] + j) * n[0] + i;
                let at = [i, j, k][axis] - block.lo[axis];
                p[at] += load[c];
            }
        }
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    fn decompose(n: [usize; 3], load: &[u64], ranks: usize) -> Decomposition {
        Decomposition::bisect(n, ranks, &mut |b, a| profile_of(n, load, b, a))
    }

    /// Every cell has one owner, the blocks tile the grid, and with a uniform load each
    /// rank's share is within one layer of cells of the mean.
    #[test]
    fn blocks_tile_the_grid_and_share_a_uniform_load() {
        let n = [12, 10, 7];
        let load = vec![5u64; n.iter().product()];
        for ranks in 1..=9 {
            let d = decompose(n, &load, ranks);
            assert_eq!(d.ranks(), ranks);
            assert_eq!(d.blocks.iter().map(Block::cells).sum::<usize>(), load.len());
            let mut counted = vec![0usize; ranks];
            for c in 0..load.len() {
                let i = [c % n[0], (c / n[0]) % n[1], c / (n[0] * n[1])];
                let owners: Vec<usize> = (0..ranks).filter(|&r| d.blocks[r].contains(i)).collect();
                assert_eq!(owners, vec![d.owner_of(c)], "cell {c}");
                counted[d.owner_of(c)] += 1;
            }
            let mean = load.len() as f64 / ranks as f64;
            // the largest layer a cut can move is 10 x 7 cells
            for (r, &k) in counted.iter().enumerate() {
                assert!(
                    (k as f64 - mean).abs() <= 70.0,
                    "{ranks} ranks: rank {r} has {k} cells, mean {mean}"
                );
            }
        }
    }

    /// A load packed in one corner: the ranks share the particles, not the volume.
    #[test]
    fn the_cuts_follow_the_load() {
        let n = [16, 16, 16];
        let mut load = vec![1u64; n.iter().product()];
        for k in 0..4 {
            for j in 0..4 {
                for i in 0..4 {
                    load[(k * 16 + j) * 16 + i] = 1000;
                }
            }
        }
        let total: u64 = load.iter().sum();
        let d = decompose(n, &load, 4);
        for (r, b) in d.blocks.iter().enumerate() {
            let mine: u64 = (0..load.len())
                .filter(|&c| d.owner_of(c) == r)
                .map(|c| load[c])
                .sum();
            let share = mine as f64 / total as f64;
            assert!(
                (share - 0.25).abs() < 0.07,
                "rank {r} ({b:?}) holds {share:.3} of the load"
            );
        }
    }
}
