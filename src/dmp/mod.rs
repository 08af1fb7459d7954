//! dmp (to be written)
