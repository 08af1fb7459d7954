//! io::plot (to be written)
