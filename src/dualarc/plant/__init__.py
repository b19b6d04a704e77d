"""Truth models of the plant: aircraft, atmosphere, turbulence, simulation.

Submodules are imported where used (``from dualarc.plant.turbulence import ...``), so
``import dualarc.plant`` stays light.
"""
