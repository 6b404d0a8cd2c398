//! Shared fixtures for the integration tests (none yet).
