//! sweep (to be written)
