//! Binning items (points, cylinders) by the tiles they touch, so each tile
//! can gather its items in a fixed order: a parallel rasterizer that is
//! bit-identical for any thread count, because no two threads ever add
//! into the same voxel and every voxel sums its items in item order.
//!
//! A counting sort: a parallel pass finds each item's tiles, a serial one
//! records the (tile, item) pairs in item order, bins are ordered by tile
//! coordinate, and items land in each bin in ascending order. Owns its
//! scratch memory, so rebuilding every step reuses it.
//!
//! [`TileRuns`] does the same for items that come in spatially coherent
//! order, like the scattered points of a strand, and stores each tile's
//! items as runs of consecutive indices: the control field's cloud of
//! 456,000 points at 300 strands becomes about 97,000 runs, so only the
//! runs go through the serial sort.
//!
//! ```
//! use firehair::tools::tile_bins::TileBins;
//! use glam::IVec3;
//! let mut bins = TileBins::new();
//! // Item 0 touches tiles (1,0,0) and (0,0,0); item 1 touches (0,0,0).
//! bins.build(2, |item, out| {
//!     if item == 0 {
//!         out.extend([IVec3::X, IVec3::ZERO]);
//!     } else {
//!         out.push(IVec3::ZERO);
//!     }
//! });
//! assert_eq!(bins.tiles(), &[IVec3::ZERO, IVec3::X]);
//! assert_eq!(bins.items(0), &[0, 1]);
//! assert_eq!(bins.items(1), &[0]);
//! ```

use glam::IVec3;
use hashbrown::HashMap;
use rayon::prelude::*;

/// Items per task of the parallel first pass: large enough that a task's
/// bookkeeping is noise, small enough to spread over the cores.
const CHUNK: usize = 2048;

/// Items grouped by tile; tiles sorted by coordinate, items ascending.
#[derive(Debug, Default)]
pub struct TileBins {
    tiles: Vec<IVec3>,
    starts: Vec<usize>,
    items: Vec<u32>,
    // Scratch.
    index: HashMap<IVec3, u32>,
    /// Each chunk's (tile, item) pairs, from the parallel first pass.
    chunks: Vec<Vec<(IVec3, u32)>>,
    pairs: Vec<(u32, u32)>,
    seen: Vec<IVec3>,
    rank: Vec<u32>,
}

impl TileBins {
    /// Empty bins.
    pub fn new() -> Self {
        Self::default()
    }

    /// Rebuilds the bins for `count` items; `tiles_of(item, out)` pushes the
    /// tiles item touches (duplicates within one item are ignored). It is
    /// called from several threads, each item once; the bins do not depend
    /// on how many.
    pub fn build(&mut self, count: usize, tiles_of: impl Fn(usize, &mut Vec<IVec3>) + Sync) {
        self.index.clear();
        self.pairs.clear();
        self.seen.clear();
        // 1. In parallel, chunk by chunk: each item's tiles, sorted, once.
        let chunks = count.div_ceil(CHUNK);
        self.chunks.resize_with(chunks, Vec::new);
        self.chunks[..chunks]
            .par_iter_mut()
            .enumerate()
            .for_each_init(Vec::new, |scratch, (c, pairs)| {
                pairs.clear();
                if crate::signals::stop_requested() {
                    return; // given up: the caller discards what it builds
                }
                for item in c * CHUNK..((c + 1) * CHUNK).min(count) {
                    scratch.clear();
                    tiles_of(item, scratch);
                    if !scratch
                        .windows(2)
                        .all(|w| w[0].to_array() < w[1].to_array())
                    {
                        scratch.sort_unstable_by_key(|t| t.to_array());
                        scratch.dedup();
                    }
                    pairs.extend(scratch.iter().map(|&t| (t, item as u32)));
                }
            });
        // 2. In item order: bins numbered as first seen. Neighbouring items
        //    mostly touch the tile the last one did: check it before the
        //    hash map.
        let mut last: Option<(IVec3, u32)> = None;
        for &(t, item) in self.chunks[..chunks].iter().flatten() {
            let bin = match last {
                Some((lt, lb)) if lt == t => lb,
                _ => {
                    let next = self.seen.len() as u32;
                    let bin = *self.index.entry(t).or_insert(next);
                    if bin == next {
                        self.seen.push(t);
                    }
                    last = Some((t, bin));
                    bin
                }
            };
            self.pairs.push((bin, item));
        }
        if crate::signals::stop_requested() {
            self.index.clear();
            self.pairs.clear();
            self.seen.clear();
        }
        // Order bins by coordinate: rank[first-seen id] = sorted position.
        let mut order: Vec<u32> = (0..self.seen.len() as u32).collect();
        order.sort_unstable_by_key(|&b| self.seen[b as usize].to_array());
        self.rank.clear();
        self.rank.resize(order.len(), 0);
        for (pos, &b) in order.iter().enumerate() {
            self.rank[b as usize] = pos as u32;
        }
        self.tiles.clear();
        self.tiles
            .extend(order.iter().map(|&b| self.seen[b as usize]));
        // Counting sort of the pairs by rank, stable, so items stay ascending.
        self.starts.clear();
        self.starts.resize(order.len() + 1, 0);
        for &(bin, _) in &self.pairs {
            self.starts[self.rank[bin as usize] as usize + 1] += 1;
        }
        for i in 1..self.starts.len() {
            self.starts[i] += self.starts[i - 1];
        }
        self.items.clear();
        self.items.resize(self.pairs.len(), 0);
        let mut fill = self.starts.clone();
        for &(bin, item) in &self.pairs {
            let r = self.rank[bin as usize] as usize;
            self.items[fill[r]] = item;
            fill[r] += 1;
        }
    }

    /// Number of tiles touched.
    pub fn len(&self) -> usize {
        self.tiles.len()
    }

    /// No tile touched.
    pub fn is_empty(&self) -> bool {
        self.tiles.is_empty()
    }

    /// Tile coordinates, sorted.
    pub fn tiles(&self) -> &[IVec3] {
        &self.tiles
    }

    /// Items touching bin `i`, ascending.
    pub fn items(&self, i: usize) -> &[u32] {
        &self.items[self.starts[i]..self.starts[i + 1]]
    }

    /// Total (tile, item) pairs.
    pub fn pair_count(&self) -> usize {
        self.items.len()
    }
}

/// Items grouped by tile as runs of consecutive indices: for each tile
/// (sorted by coordinate) the ascending ranges of items that touch it.
/// The same item sets as [`TileBins`], stored compactly when neighbouring
/// items touch the same tiles.
///
/// ```
/// use firehair::tools::tile_bins::TileRuns;
/// use glam::IVec3;
/// let mut runs = TileRuns::new();
/// // Items 0–2 touch tile 0, items 3–4 the box from tile 0 to tile X,
/// // items 5–6 tile X.
/// runs.build(7, |i| match i {
///     0..=2 => Some((IVec3::ZERO, IVec3::ZERO)),
///     3..=4 => Some((IVec3::ZERO, IVec3::X)),
///     _ => Some((IVec3::X, IVec3::X)),
/// });
/// assert_eq!(runs.tiles(), &[IVec3::ZERO, IVec3::X]);
/// assert_eq!(runs.runs(0).collect::<Vec<_>>(), [0..5]);
/// assert_eq!(runs.runs(1).collect::<Vec<_>>(), [3..7]);
/// ```
#[derive(Debug, Default)]
pub struct TileRuns {
    /// The runs' bins: item `j` is run `j` of `runs`.
    bins: TileBins,
    /// Every run, `(tile, start, end)`, chunk by chunk.
    runs: Vec<(IVec3, u32, u32)>,
    // Scratch: each chunk's runs.
    chunks: Vec<Vec<(IVec3, u32, u32)>>,
}

impl TileRuns {
    /// Empty runs.
    pub fn new() -> Self {
        Self::default()
    }

    /// Rebuilds the runs for `count` items; `tile_box(item)` is the box of
    /// tiles the item touches, lowest and highest corner inclusive, or
    /// `None`. It is called from several threads, each item once; the runs
    /// do not depend on how many.
    pub fn build(
        &mut self,
        count: usize,
        tile_box: impl Fn(usize) -> Option<(IVec3, IVec3)> + Sync,
    ) {
        let chunks = count.div_ceil(CHUNK);
        self.chunks.resize_with(chunks, Vec::new);
        self.chunks[..chunks]
            .par_iter_mut()
            .enumerate()
            .for_each_init(Vec::new, |open, (c, runs)| {
                runs.clear();
                if crate::signals::stop_requested() {
                    return; // given up: the caller discards what it builds
                }
                let end = ((c + 1) * CHUNK).min(count);
                chunk_runs(c * CHUNK..end, &tile_box, open, runs);
            });
        self.runs.clear();
        for c in &self.chunks[..chunks] {
            self.runs.extend_from_slice(c);
        }
        // A tile's runs close in ascending order, so binning the runs in
        // this order keeps each tile's runs ascending.
        let runs = &self.runs;
        self.bins.build(runs.len(), |j, out| out.push(runs[j].0));
    }

    /// Number of tiles touched.
    pub fn len(&self) -> usize {
        self.bins.len()
    }

    /// No tile touched.
    pub fn is_empty(&self) -> bool {
        self.bins.is_empty()
    }

    /// Tile coordinates, sorted.
    pub fn tiles(&self) -> &[IVec3] {
        self.bins.tiles()
    }

    /// The runs of items touching tile `i`, ascending.
    pub fn runs(&self, i: usize) -> impl Iterator<Item = std::ops::Range<usize>> + '_ {
        (self.bins.items(i).iter()).map(|&j| {
            let (_, start, end) = self.runs[j as usize];
            start as usize..end as usize
        })
    }

    /// Total runs.
    pub fn run_count(&self) -> usize {
        self.runs.len()
    }
}

/// The runs of `items`: `open` holds the runs still growing (tile, start);
/// a run closes at the first item that does not touch its tile. An item
/// with its predecessor's box changes nothing, the common case.
fn chunk_runs(
    items: std::ops::Range<usize>,
    tile_box: &impl Fn(usize) -> Option<(IVec3, IVec3)>,
    open: &mut Vec<(IVec3, u32)>,
    runs: &mut Vec<(IVec3, u32, u32)>,
) {
    open.clear();
    let end = items.end as u32;
    let mut current = None;
    for item in items {
        let b = tile_box(item);
        if b == current {
            continue;
        }
        let inside = |t: IVec3| b.is_some_and(|(lo, hi)| t.cmpge(lo).all() && t.cmple(hi).all());
        open.retain(|&(t, start)| {
            let keep = inside(t);
            if !keep {
                runs.push((t, start, item as u32));
            }
            keep
        });
        if let Some((lo, hi)) = b {
            for x in lo.x..=hi.x {
                for y in lo.y..=hi.y {
                    for z in lo.z..=hi.z {
                        let t = IVec3::new(x, y, z);
                        if !open.iter().any(|o| o.0 == t) {
                            open.push((t, item as u32));
                        }
                    }
                }
            }
        }
        current = b;
    }
    runs.extend(open.drain(..).map(|(t, start)| (t, start, end)));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_pair_lands_once_in_order() {
        let mut bins = TileBins::new();
        let tile = |i: usize| IVec3::new((i % 3) as i32 - 1, (i % 5) as i32, 0);
        bins.build(40, |i, out| {
            out.push(tile(i));
            out.push(tile(i)); // duplicate ignored
        });
        assert_eq!(bins.pair_count(), 40);
        assert!(bins
            .tiles()
            .windows(2)
            .all(|w| w[0].to_array() < w[1].to_array()));
        for b in 0..bins.len() {
            let items = bins.items(b);
            assert!(items.windows(2).all(|w| w[0] < w[1]));
            assert!(items.iter().all(|&i| tile(i as usize) == bins.tiles()[b]));
        }
    }

    #[test]
    fn many_chunks_give_the_serial_bins_on_any_thread_count() {
        // Items over several chunks, each touching one to three tiles in
        // no order, some twice.
        let n = 5 * CHUNK + 77;
        let tiles = |i: usize, out: &mut Vec<IVec3>| {
            let t = IVec3::new((i / 300) as i32 % 7, (i % 11) as i32 - 5, 0);
            out.push(t);
            if i % 3 == 0 {
                out.extend([t + IVec3::Z, t]);
            }
            if i % 5 == 0 {
                out.insert(0, t - IVec3::X);
            }
        };
        // The reference: every item's distinct tiles, grouped by tile.
        let mut want: std::collections::BTreeMap<[i32; 3], Vec<u32>> = Default::default();
        for i in 0..n {
            let mut out = Vec::new();
            tiles(i, &mut out);
            out.sort_by_key(|t| t.to_array());
            out.dedup();
            for t in out {
                want.entry(t.to_array()).or_default().push(i as u32);
            }
        }
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut bins = TileBins::new();
            pool.install(|| bins.build(n, tiles));
            let got: Vec<([i32; 3], Vec<u32>)> = (0..bins.len())
                .map(|b| (bins.tiles()[b].to_array(), bins.items(b).to_vec()))
                .collect();
            assert_eq!(
                got,
                want.clone().into_iter().collect::<Vec<_>>(),
                "{threads} threads"
            );
        }
    }

    #[test]
    fn runs_hold_the_items_of_the_bins_on_any_thread_count() {
        // Items over several chunks whose tile boxes change every few items
        // and sometimes come back, two tiles for some, none for a few.
        let n = 4 * CHUNK + 123;
        let tile_box = |i: usize| {
            let t = IVec3::new((i / 37) as i32 % 5, (i / 500) as i32 % 3, 0);
            let hi = t + IVec3::Z * (i % 7 < 3) as i32;
            (i % 101 != 0).then_some((t, hi))
        };
        let tiles = |i: usize, out: &mut Vec<IVec3>| {
            if let Some((lo, hi)) = tile_box(i) {
                out.push(lo);
                if hi != lo {
                    out.push(hi);
                }
            }
        };
        let mut bins = TileBins::new();
        bins.build(n, tiles);
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut runs = TileRuns::new();
            pool.install(|| runs.build(n, tile_box));
            assert_eq!(runs.tiles(), bins.tiles(), "{threads} threads");
            for b in 0..bins.len() {
                let got: Vec<u32> = runs.runs(b).flatten().map(|i| i as u32).collect();
                assert_eq!(
                    got,
                    bins.items(b),
                    "tile {} on {threads} threads",
                    bins.tiles()[b]
                );
            }
            // Runs, not items: far fewer of them.
            assert!(
                runs.run_count() * 5 < bins.pair_count(),
                "{}",
                runs.run_count()
            );
        }
    }
}
