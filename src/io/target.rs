//! io::target (to be written)
