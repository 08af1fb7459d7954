//! task (to be written)
