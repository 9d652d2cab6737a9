//! Integration tests: fcmac.
