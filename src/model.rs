//! The learned model (to be written)
