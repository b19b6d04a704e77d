"""Studies: the thesis's feasibility study (Chapter 4) and its sensitivity and sensor studies."""
