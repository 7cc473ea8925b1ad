"""The project-file vocabulary: formats, units, sections and fields, and the validated dataclasses
(Project, ModelProject, DatumChoice) in SI units."""
from dataclasses import dataclass, field
import math

from ..model.kinds import KIND_TABLE, KINDS

__all__ = ["PROJECT_FORMAT", "MODEL_FORMAT", "RESULT_FORMAT", "VERSION", "LENGTH_UNITS", "ANGLE_UNITS",
    "Units", "Photo", "ObjectPoint", "PhotoCoordinate", "Project", "DatumChoice", "ModelPoint",
    "ModelProject"]

PROJECT_FORMAT = "photolib-project"
MODEL_FORMAT = "photolib-model"
RESULT_FORMAT = "photolib-result"
VERSION = 1

#: metres per unit
LENGTH_UNITS = {"m": 1.0, "km": 1000.0, "cm": 0.01, "mm": 0.001, "um": 1e-6,
                "ft": 0.3048, "in": 0.0254}

#: radians per unit
ANGLE_UNITS = {"rad": 1.0, "mrad": 0.001, "deg": math.pi / 180.0, "gon": math.pi / 200.0,
               "arcsec": math.pi / 648000.0}

# the per-kind rules come from the table of control kinds (photolib.model.kinds)
#: the kinds whose ``value`` is a length, and those whose ``value`` is an angle
LENGTH_VALUED = tuple(k for k in KINDS if KIND_TABLE[k].unit == "length")
ANGLE_VALUED = tuple(k for k in KINDS if KIND_TABLE[k].unit == "angle")

#: kinds that need their value, and kinds that take none
VALUE_REQUIRED = tuple(k for k in LENGTH_VALUED + ANGLE_VALUED if KIND_TABLE[k].value == "required")
NO_VALUE = tuple(k for k in KINDS if KIND_TABLE[k].value == "none")

#: kinds that may name camera stations (photo ids) among their points
CAMERA_KINDS = tuple(k for k in KINDS if KIND_TABLE[k].cameras)

#: the refinements ``axis`` may take, per kind (sequential system, Eq. (13)-(14), (23)-(25))
AXES = {k: KIND_TABLE[k].axes for k in KINDS if KIND_TABLE[k].axes}
EXTERIOR_ANGLES = ("omega", "phi", "kappa")
EXTERIOR_POSITION = ("X", "Y", "Z")


@dataclass(frozen=True)
class Units:
    """The units of a file and their factors to metres / radians."""
    length: str = "m"
    photo_length: str = "mm"
    angle: str = "deg"
    unknown: tuple = field(default=(), compare=False)   # keys whose unit was not recognised

    @property
    def to_m(self):
        return LENGTH_UNITS[self.length]

    @property
    def photo_to_m(self):
        return LENGTH_UNITS[self.photo_length]

    @property
    def to_rad(self):
        return ANGLE_UNITS[self.angle]

    def as_dict(self):
        return {"length": self.length, "photo_length": self.photo_length, "angle": self.angle}


@dataclass
class Photo:
    """A photo: known interior orientation, optional approximate exterior orientation.

    ``exterior`` holds (omega, phi, kappa) in radians and the camera station
    (X, Y, Z) in metres, or is None.
    """
    id: str
    focal_length: float
    principal_point: tuple = (0.0, 0.0)
    exterior: dict = None
    index: int = 0
    camera: str = None            # a calibrated camera (Project.cameras), None: the interior orientation is known


@dataclass
class ObjectPoint:
    """An object point; ``approximate`` (X, Y, Z) in metres or None."""
    id: str
    approximate: tuple = None
    index: int = 0


@dataclass
class PhotoCoordinate:
    """One measured image point (x, y) in metres on the photo, with sigma (sx, sy)."""
    photo: str
    point: str
    xy: tuple
    sigma: tuple
    index: int = 0


@dataclass
class Project:
    """A validated ``photolib-project`` (simultaneous system), in SI units."""
    source: str
    units: Units
    photos: list
    points: list
    photo_coordinates: list
    control: list                    # ControlItem, points[].control included
    options: dict
    control_origin: list = field(default_factory=list)  # where each control item was written
    title: str = ""
    excluded: list = field(default_factory=list)        # project.exclusions.Exclusion: left out by "use": false
    checks: list = field(default_factory=list)          # check distances ("check": true), not adjusted
    check_origin: list = field(default_factory=list)    # where each check distance was written
    cameras: dict = field(default_factory=dict)         # calibrated cameras {id: {values (8,) SI, free, sigma}}

    def photo_ids(self):
        return [p.id for p in self.photos]

    def point_ids(self):
        return [p.id for p in self.points]


@dataclass
class ModelPoint:
    """A point of a relatively oriented model: model coordinates (x, y, z), their sigma."""
    id: str
    xyz: tuple
    sigma: float
    camera_station: bool = False
    index: int = 0


@dataclass
class ModelProject:
    """A validated ``photolib-model`` (sequential system), lengths converted by ``units``."""
    source: str
    units: Units
    model_points: list               # ModelPoint, camera stations included (camera_station=True)
    control: list
    options: dict
    control_origin: list = field(default_factory=list)
    title: str = ""
    sigma: float = None              # standard deviation of a model coordinate (metres)

    def ids(self):
        return [p.id for p in self.model_points]


CONTROL_FIELDS = ("type", "points", "value", "sigma", "name", "axis", "use", "check")
PROJECT_SECTIONS = ("format", "version", "title", "units", "cameras", "photos", "points", "photo_coordinates",
                    "control", "options")
PHOTO_FIELDS = ("id", "focal_length", "principal_point", "exterior", "use")
POINT_FIELDS = ("id", "approximate", "control")
PHOTO_COORDINATE_FIELDS = ("photo", "point", "x", "y", "sigma", "use")
PROJECT_OPTIONS = ("datum", "max_iterations", "tolerance", "photo_coordinate_sigma")

#: the accepted ranges of the iteration options (a tolerance below round-off can never be met;
#: the iterations stop earlier when the corrections stall, photolib.leastsquares.iterate.iterate)
MAX_ITERATIONS_RANGE = (1, 1000)
TOLERANCE_RANGE = (1e-16, 1e-2)
PHOTO_HOLD_PARTS = EXTERIOR_ANGLES + EXTERIOR_POSITION


@dataclass(frozen=True)
class DatumChoice:
    """How the free datum transformations are fixed.

    ``method`` "inner" (inner constraints on ``points``, None: all points) or
    "minimal" (``holds``: tuples (what, ids, parts) with what "point",
    "photo" or "distance", as in photolib.simultaneous.datum.Hold; photo parts use the
    file's names omega, phi, kappa, X, Y, Z).
    """
    method: str = "inner"
    points: tuple = None
    holds: tuple = ()

    def as_dict(self):
        if self.method == "inner":
            return "inner" if self.points is None else {"inner": list(self.points)}
        out = []
        for what, ids, parts in self.holds:
            if what == "distance":
                out.append({"distance": list(ids)})
            elif what == "point":
                out.append({"point": ids[0], "coordinates": "".join(parts)})
            else:
                out.append({"photo": ids[0], "parameters": list(parts)})
        return {"hold": out}


DEFAULT_OPTIONS = {"datum": DatumChoice(), "max_iterations": 20, "tolerance": 1e-8}
MODEL_SECTIONS = ("format", "version", "title", "units", "sigma", "model_points", "camera_stations",
                  "control", "options")
MODEL_POINT_FIELDS = ("id", "x", "y", "z", "control")
CAMERA_STATION_FIELDS = ("id", "x", "y", "z")
MODEL_OPTIONS = ("up",)
DEFAULT_MODEL_OPTIONS = {"up": None}
