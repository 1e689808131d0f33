//! ROS 1 bags (format 2.0): records, chunks (none, bz2, lz4), the index,
//! and a scan of the chunks when the index is broken.
