"""Theorem 2: the optimal pattern generator from two Riccati equations and one least
squares, for continuous and sampled-data plants."""
