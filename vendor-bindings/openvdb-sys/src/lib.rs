//! Raw bindings to OpenVDB through a small C shim (being built).
