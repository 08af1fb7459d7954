//! engine::cpu (to be written)
