//! Cross-crate integration and property tests, one binary with a module per area.

mod control;
mod dynamics;
mod fcmac;
mod sim;
