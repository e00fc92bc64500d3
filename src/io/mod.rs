//! Writing and reading results: the per-frame OpenVDB cache.
