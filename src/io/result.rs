//! io::result (to be written)
