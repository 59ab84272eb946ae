//! The one integration-test binary: physics oracles, invariants, problem
//! files, and the real binary end to end.

mod exact;
mod modes;
