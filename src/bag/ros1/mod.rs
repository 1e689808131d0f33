//! ROS 1 bags (format 2.0): records, chunks (none, bz2, lz4), the index,
//! and a scan of the chunks when the index is broken.

// Temporary stand-in until the reader lands (replaced by the real one).
use std::path::Path;

/// A ROS 1 bag (stand-in).
pub struct Ros1Bag;

impl Ros1Bag {
    pub fn open(path: &Path) -> crate::Result<Box<dyn super::BagReader>> {
        Err(crate::Error::format(path, "ROS 1 bags: not yet"))
    }
}

/// Chunk compression (stand-in).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ros1Compression {
    None,
    Bz2,
    Lz4,
}

/// A ROS 1 bag writer (stand-in).
pub struct Ros1Writer;

impl Ros1Writer {
    pub fn create(path: &Path, _c: Ros1Compression, _t: usize) -> crate::Result<Ros1Writer> {
        Err(crate::Error::format(path, "ROS 1 bags: not yet"))
    }
    pub fn add_connection(&mut self, _: &str, _: &str, _: &str, _: &str) -> crate::Result<u32> {
        Ok(0)
    }
    pub fn write(&mut self, _: u32, _: u64, _: &[u8]) -> crate::Result<()> {
        Ok(())
    }
    pub fn finish(self) -> crate::Result<()> {
        Ok(())
    }
}
