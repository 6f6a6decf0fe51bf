"""ibis_pin: a bird in flapping flight as a musculoskeletal multibody system on Pinocchio.

>>> import ibis_pin
>>> bird = ibis_pin.load_bird()                       # Northern Bald Ibis, Euler base
>>> geo = ibis_pin.muscle_geometry(bird, bird.q_ref)  # lengths, rates, moment arms
"""

from ibis_pin.exceptions import IbisPinError, ParameterError, SolverError, TrimError
from ibis_pin.model import Bird, load_bird
from ibis_pin.params import BirdParams, load_params
from ibis_pin.paths import MuscleGeometry, muscle_geometry

__all__ = [
    "Bird",
    "BirdParams",
    "IbisPinError",
    "MuscleGeometry",
    "ParameterError",
    "SolverError",
    "TrimError",
    "load_bird",
    "load_params",
    "muscle_geometry",
]
__version__ = "0.1.0"
