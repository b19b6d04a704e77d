"""Array design: observability, Cramer-Rao bounds, posterior bounds along a trajectory."""
