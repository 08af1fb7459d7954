//! The one situation-keyed cache of shared cover tables ([`SharedTables`]): a table is
//! built once per `(situation, settings)` and shared, behind an [`Arc`], by every ball
//! answered under them, whoever asks (the map's fallbacks, a many-target run).
//!
//! ```text
//! get(setup, cfg, make) = the table kept for (setup, cfg)       when there is one
//!                       = make(), kept for (setup, cfg)          else
//! ```

use std::sync::{Arc, Mutex};

use super::SharedCover;
use crate::engine::RolloutSetup;
use crate::sweep::SweepConfig;
use crate::Result;

/// One kept table and its key.
type Entry = (RolloutSetup, SweepConfig, Arc<SharedCover>);

/// The shared search's cover tables built so far, one per (situation, settings), kept
/// for the next ball under the same ones. Thread-safe: a table is made under the lock,
/// so parallel callers that need one wait for it rather than build it twice (callers
/// answering balls in parallel make the tables they need first, with all cores).
///
/// The key is `(setup, cfg)`: everything else a table depends on (the model, the arm,
/// its size) must be the same for every `get` of one cache, as a map's fallbacks
/// (`cfg.shared_samples()` styles of the map's model and arm) or one run's targets are.
#[derive(Default)]
pub struct SharedTables(Mutex<Vec<Entry>>);

impl SharedTables {
    /// An empty cache.
    pub fn new() -> SharedTables {
        SharedTables::default()
    }

    /// The table for `setup` and `cfg`, made by `make` on first need (a failed `make`
    /// keeps nothing and is tried again by the next `get`).
    pub fn get(
        &self,
        setup: &RolloutSetup,
        cfg: &SweepConfig,
        make: impl FnOnce() -> Result<SharedCover>,
    ) -> Result<Arc<SharedCover>> {
        let mut v = self.0.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, _, t)) = v.iter().find(|(s, c, _)| s == setup && c == cfg) {
            return Ok(t.clone());
        }
        let t = Arc::new(make()?);
        v.push((setup.clone(), cfg.clone(), t.clone()));
        Ok(t)
    }

    /// Tables kept.
    pub fn len(&self) -> usize {
        self.0.lock().map_or(0, |v| v.len())
    }

    /// Whether no table is kept.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl Clone for SharedTables {
    fn clone(&self) -> Self {
        let v = self.0.lock().unwrap_or_else(|e| e.into_inner());
        SharedTables(Mutex::new(v.clone()))
    }
}

impl std::fmt::Debug for SharedTables {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "SharedTables({})", self.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::Arm;
    use crate::Error;

    /// A table is made once per (situation, settings) and shared after; another key makes
    /// its own, and a failed make keeps nothing.
    #[test]
    fn a_table_is_made_once_per_key() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let model = crate::answer::learn_default(&root.join("examples/demos/swing")).unwrap();
        let arm = Arm::builtin();
        let setup = crate::sweep::default_setup(&model).unwrap();
        let cfg = SweepConfig::default();
        let tables = SharedTables::new();
        let mut made = 0;
        let mut make = |setup: &RolloutSetup, cfg: &SweepConfig| {
            made += 1;
            SharedCover::new(&model, &arm, setup, cfg, 8, false)
        };
        let failed = tables.get(&setup, &cfg, || Err(Error::invalid("table", "not now")));
        assert!(failed.is_err() && tables.is_empty());
        let a = tables.get(&setup, &cfg, || make(&setup, &cfg)).unwrap();
        let b = tables.get(&setup, &cfg, || make(&setup, &cfg)).unwrap();
        assert!(Arc::ptr_eq(&a, &b));
        let other = SweepConfig {
            seed: cfg.seed + 1,
            ..cfg.clone()
        };
        let c = tables.get(&setup, &other, || make(&setup, &other)).unwrap();
        assert!(!Arc::ptr_eq(&a, &c));
        assert_eq!((made, tables.len()), (2, 2));
        assert_eq!(format!("{:?}", tables.clone()), "SharedTables(2)");
    }
}
