//! PNG plots with an embedded font (no system fonts needed).
