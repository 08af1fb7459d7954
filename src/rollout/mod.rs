//! rollout (to be written)
