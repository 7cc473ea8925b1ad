"""Generated numeric code (numpy only). Do not edit: run `python -m photolib codegen`."""
from . import collinearity
from . import cameras
from . import distances
from . import planes
from . import lines
from . import angles
from . import shapes
from . import sequential
from . import datum

FAMILIES = ('collinearity', 'cameras', 'distances', 'planes', 'lines', 'angles', 'shapes', 'sequential', 'datum',)
SPECS = {name: spec for family in FAMILIES for name, spec in globals()[family].SPECS.items()}
