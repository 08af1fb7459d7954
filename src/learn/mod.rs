//! learn (to be written)
