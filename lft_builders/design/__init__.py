"""Flutter-constrained design optimisation of beam wings (design variables, constraints, objectives)."""
