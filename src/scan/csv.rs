//! The plain CSV scan file.
