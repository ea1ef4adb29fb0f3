"""Problem data: the generalized plant (1), the target pattern (Π, Λ), the assumptions,
the exact normalization of a regular plant, LQG weights, the regulator equations (9) and
(25), sampling (c2d), and nonlinear plants for simulation."""
