//! Integration tests: control.
