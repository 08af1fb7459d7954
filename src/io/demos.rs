//! io::demos (to be written)
