//! The feasibility check of §3.4 (in progress).
