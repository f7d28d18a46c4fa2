//! `aeuav-eval`: the benchmark evaluator (the AE-UAV paper's section "Experimental Setup").
//!
//! Not built yet: SR-AUC, PR, NPR and ATQ as got10k and pytracking compute them arrive with the
//! evaluation issue. The crate exists so the workspace has its final shape; it re-exports the box
//! type the evaluator scores.

pub use fsft_core::BoundingBox;
