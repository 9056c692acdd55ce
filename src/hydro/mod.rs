//! Hydrostatics (DESIGN.md §3).
