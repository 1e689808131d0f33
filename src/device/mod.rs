//! Live lidars (issue 10, begun): the protocol decoders, kept apart from
//! any transport so they are tested on recorded bytes. `scip.rs`: Hokuyo
//! SCIP 2.0 replies (checksums, character decoding, scans, identity).

pub mod scip;
