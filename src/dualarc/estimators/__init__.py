"""Estimators: the thesis's array algorithms, complementary filter, dead reckoning and
(later) the MEKF and peer baselines.  Submodules are imported where used."""
