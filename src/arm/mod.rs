//! arm (to be written)
