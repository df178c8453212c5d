//! Integration tests of the learner crate (one binary; one module per concern).

mod alloc_count;
mod checkpoint;
mod convergence;
mod grad_check;
mod sim_oracle;
