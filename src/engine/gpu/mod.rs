//! engine::gpu (to be written)
