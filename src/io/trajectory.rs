//! io::trajectory (to be written)
