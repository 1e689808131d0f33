//! The closed-form calibration of Chen et al., made robust.
