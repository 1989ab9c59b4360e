"""Per-capture features: the paper's named 234-dimensional vector and what it is built from."""
