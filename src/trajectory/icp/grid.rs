//! Points binned in a dense grid over their bounding box (cells stored
//! contiguously, compressed-row style), for fixed-radius neighbour queries;
//! and the voxel downsampling of a scan's points.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// The most cells a grid allocates; a wider map gets coarser cells.
const MAX_CELLS: usize = 1 << 22;

/// Points sorted by cell: the points of cell `c` are
/// `order[start[c]..start[c + 1]]`.
#[derive(Debug, Clone, Default)]
pub struct Grid {
    origin: [f64; 2],
    cell_m: f64,
    nx: usize,
    ny: usize,
    start: Vec<u32>,
    order: Vec<u32>,
}

impl Grid {
    /// Bins `points` in cells of (at least) `cell_m`.
    pub fn build(points: &[[f64; 2]], cell_m: f64) -> Grid {
        if points.is_empty() || !(cell_m > 0.0) {
            return Grid::default();
        }
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in points {
            for a in 0..2 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        let mut cell_m = cell_m;
        let (mut nx, mut ny);
        loop {
            nx = ((hi[0] - lo[0]) / cell_m) as usize + 1;
            ny = ((hi[1] - lo[1]) / cell_m) as usize + 1;
            if nx.saturating_mul(ny) <= MAX_CELLS {
                break;
            }
            cell_m *= 2.0;
        }
        let mut grid = Grid {
            origin: lo,
            cell_m,
            nx,
            ny,
            start: vec![0; nx * ny + 1],
            order: vec![0; points.len()],
        };
        let cells: Vec<usize> = points.iter().map(|p| grid.cell_of(p)).collect();
        for &c in &cells {
            grid.start[c + 1] += 1;
        }
        for c in 0..nx * ny {
            grid.start[c + 1] += grid.start[c];
        }
        let mut fill = grid.start.clone();
        for (i, &c) in cells.iter().enumerate() {
            grid.order[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        grid
    }

    fn cell_of(&self, p: &[f64; 2]) -> usize {
        let ix = (((p[0] - self.origin[0]) / self.cell_m) as usize).min(self.nx - 1);
        let iy = (((p[1] - self.origin[1]) / self.cell_m) as usize).min(self.ny - 1);
        iy * self.nx + ix
    }

    /// Calls `visit(i)` for every point index in the cells that cover the
    /// disc of `radius_m` around `p` (a superset of the points inside it).
    #[inline]
    pub fn for_each_near(&self, p: &[f64; 2], radius_m: f64, mut visit: impl FnMut(usize)) {
        if self.nx == 0 {
            return;
        }
        let fx = (p[0] - self.origin[0]) / self.cell_m;
        let fy = (p[1] - self.origin[1]) / self.cell_m;
        let r = radius_m / self.cell_m;
        let (x0, x1) = ((fx - r).floor(), (fx + r).floor());
        let (y0, y1) = ((fy - r).floor(), (fy + r).floor());
        if x1 < 0.0 || y1 < 0.0 || x0 >= self.nx as f64 || y0 >= self.ny as f64 {
            return;
        }
        let (x0, x1) = (x0.max(0.0) as usize, (x1 as usize).min(self.nx - 1));
        let (y0, y1) = (y0.max(0.0) as usize, (y1 as usize).min(self.ny - 1));
        for iy in y0..=y1 {
            let row = iy * self.nx;
            let (a, b) = (
                self.start[row + x0] as usize,
                self.start[row + x1 + 1] as usize,
            );
            for &i in &self.order[a..b] {
                visit(i as usize);
            }
        }
    }
}

/// A multiplicative hash for packed cell keys (the std SipHash costs more
/// than the rest of the downsampling).
#[derive(Default)]
pub struct CellHasher(u64);

impl Hasher for CellHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ b as u64).wrapping_mul(0x100_0000_01b3);
        }
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = (v ^ (v >> 29)).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }
}

/// Reusable state of [`Voxels::downsample`].
#[derive(Default)]
pub struct Voxels {
    index: HashMap<u64, usize, BuildHasherDefault<CellHasher>>,
    sums: Vec<([f64; 2], u32)>,
}

impl Voxels {
    /// The centroid of the points in each square voxel of `voxel_m`, in the
    /// order the voxels are first met; `voxel_m <= 0` keeps every point.
    pub fn downsample(&mut self, points: &[[f64; 2]], voxel_m: f64, out: &mut Vec<[f64; 2]>) {
        out.clear();
        if !(voxel_m > 0.0) {
            out.extend_from_slice(points);
            return;
        }
        self.index.clear();
        self.sums.clear();
        for p in points {
            let ix = (p[0] / voxel_m).floor() as i64 as u64 & 0xffff_ffff;
            let iy = (p[1] / voxel_m).floor() as i64 as u64;
            let key = ix | (iy << 32);
            let sums = &mut self.sums;
            let k = *self.index.entry(key).or_insert_with(|| {
                sums.push(([0.0; 2], 0));
                sums.len() - 1
            });
            let s = &mut self.sums[k];
            s.0[0] += p[0];
            s.0[1] += p[1];
            s.1 += 1;
        }
        out.extend(
            self.sums
                .iter()
                .map(|(s, n)| [s[0] / *n as f64, s[1] / *n as f64]),
        );
    }
}
