//! Partially observable models (thesis §2.4).
