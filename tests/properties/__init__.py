"""Property-based (hypothesis) tests of the theory side."""
