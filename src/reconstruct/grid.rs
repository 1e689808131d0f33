//! The voxel grids' keys and a fast hash for them (the integer coordinates
//! of a voxel are already well spread; SipHash would cost more than the rest
//! of placing a point).

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// A voxel's integer coordinates.
pub type VoxelKey = [i64; 3];

/// FxHash-style multiply-rotate hasher (as rustc's): fine for integer keys.
#[derive(Default, Clone, Copy)]
pub struct KeyHasher(u64);

impl Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.write_u64(u64::from(*b));
        }
    }

    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(5) ^ v).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }

    fn write_i64(&mut self, v: i64) {
        self.write_u64(v as u64);
    }

    fn write_usize(&mut self, v: usize) {
        self.write_u64(v as u64);
    }
}

/// A map keyed by voxel.
pub type VoxelMap<V> = HashMap<VoxelKey, V, BuildHasherDefault<KeyHasher>>;

/// The key of the voxel `size_m` wide holding `p`.
pub fn key_of(p: &[f64; 3], size_m: f64) -> VoxelKey {
    let k = |v: f64| (v / size_m).floor() as i64;
    [k(p[0]), k(p[1]), k(p[2])]
}

/// The 26 neighbours of a voxel.
pub fn neighbours(key: &VoxelKey) -> impl Iterator<Item = VoxelKey> + '_ {
    (-1..=1_i64).flat_map(move |dx| {
        (-1..=1_i64).flat_map(move |dy| {
            (-1..=1_i64)
                .filter(move |&dz| dx != 0 || dy != 0 || dz != 0)
                .map(move |dz| [key[0] + dx, key[1] + dy, key[2] + dz])
        })
    })
}
