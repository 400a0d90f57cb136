//! The model: parameters, force terms, the state vector, the contact rules and the right-hand
//! side (docs/model.md). Nothing here integrates or knows about tasks.

pub mod contact;
pub mod forces;
pub mod params;
pub mod rhs;
pub mod state;
