"""bcm — bonded-cell model for particle fracture, solved by contact dynamics.

Units are SI throughout (2D: forces are per unit thickness, N/m; stresses Pa;
lengths m; masses per unit thickness, kg/m).
"""

__version__ = "0.1.0"
