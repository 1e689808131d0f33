//! Files: capture directories, rough pose, assignment and result files.
