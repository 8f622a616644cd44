"""Theory tests: kinmix against the paper, a reference implementation and known limits."""
