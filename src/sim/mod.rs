//! The paper's "simulation platform": ray-cast lidars in a room with the target.
