//! Baseline controllers the paper's claim is measured against (SPEC §4), all through
//! [`crate::controller::Controller`].
