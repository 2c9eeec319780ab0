//! Stage 2: the decomposition by greedy generator placement (paper §4).
//!
//! [`candidates`] builds one candidate generator per distinct metric with its covering set C and
//! vertex neighbourhood V₂; [`energy`] defines E = E_v + α·E_f; [`greedy`] minimises it with add,
//! delete and relocate operators through a modifiable priority queue, re-costing only the operators
//! whose neighbourhood an applied operator touched.

pub mod blockset;
pub mod candidates;
pub mod edit;
pub mod energy;
pub mod greedy;
pub mod orphans;
pub mod patches;

pub use candidates::{
    Candidate, CandidateSelection, Candidates, DecompositionInput, facet_corners,
};
pub use edit::SurfaceEdit;
pub use energy::{EnergyParams, Isolation};
pub use greedy::{
    Change, Cost, DecompositionParams, Greedy, LogEntry, Operator, OperatorCounts, Recosting,
    StepOutcome, energy_from_scratch,
};
