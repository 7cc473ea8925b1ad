"""``python -m photolib simulate SCENE --out FILE [--seed N]``: the notebooks' scenes as project files.

Bundle scenes (``photolib-project``, for ``adjust``) come from
:func:`photolib.simulation.mission.simulate_mission` (written without approximations
by default, ``--approximations rough`` adds rough ones); stereo-model scenes
(``photolib-model``, for ``orient``) from :mod:`photolib.simulation.stereo`, one per
case of the paper.  ``--list`` lists them.  The file is validated before it
is written, and written completely or not at all.
"""
from dataclasses import replace
import sys

import numpy as np

from ..model.control import ControlItem
from ..project.checks import ProjectError
from ..project.convert import model_from_stereo, model_to_dict, project_from_mission, project_to_dict
from ..project.files import format_json
from ..project.format import DatumChoice
from ..project.outputs import OutputError, plan_outputs, write_planned
from ..project.validate import validate_model, validate_project
from ..simulation.calibration import calibration_project_dict
from ..simulation.mission import simulate_mission
from ..simulation.stereo import CASES, case_scene, stereo_model, surface_scene

HELP = "write a simulated scene as a project file (--list lists the scenes)"

#: model-coordinate noise of the written stereo models (photo coordinates: photolib.simulation.mission.SIGMA_PHOTO)
MODEL_NOISE = 0.001            # model units (the models are about 5 to 50 units across)

# each bundle scene: description, the control kinds it keeps (None: all), and what it adds
BUNDLE_SCENES = {
    "surface": ("6 photos of a lander site with every kind of relative control (Eq. 26-54)", None, ()),
    "surface_free": ("the same photos without any control: datum defect 7, inner constraints", (), ()),
    "surface_distances": ("distances only: the base and the gnomon (Eq. 27-32)", ("distance",), ()),
    "surface_planes": ("vertical, horizontal and inclined planes (Eq. 33-38)",
                       ("vertical_plane", "horizontal_plane", "plane"), ()),
    "surface_lines": ("vertical, horizontal and inclined lines (Eq. 39-46)",
                      ("vertical_line", "horizontal_line", "line"), ()),
    "surface_angles": ("known angles (Eq. 47-49)", ("angle", "horizontal_angle", "vertical_angle"), ()),
    "surface_shapes": ("spheres and a circle with their shape parameters (Eq. 50-54)", ("sphere", "circle"), ()),
    "surface_blunder": ("every kind of relative control, one photo coordinate displaced by 20 sigma", None,
                        ("blunder",)),
    "surface_control_points": ("every kind of relative control and three survey markers of known height "
                               "(partial control points)", None, ("heights",)),
    "surface_held": ("every kind of relative control, the free datum fixed by minimal constraints (holds)",
                     None, ("holds",)),
}

#: the holds of "surface_held": camera station P1 (translations) and the Y of P6, about 14 m east of P1
#: (rotation about Z); the relative control fixes the scale and the levelling
HELD_DATUM = (("photo", ("P1",), ("X", "Y", "Z")), ("photo", ("P6",), ("Y",)))
MARKER_HEIGHT_SIGMA = 0.002    # m


def _with_vertical_angle(control, points):
    """The rock face split into a vertical plane and a known vertical angle on it (Eq. (33), (47)).

    The angle at rock_3 between rock_1 and rock_2 lies in the face; with the
    plane kept on the other points, the two items say together exactly what
    the single plane said, and add the measured angle.
    """
    out = []
    for item in control:
        if item.kind == "vertical_plane" and len(item.points) >= 5:
            apex, first, second = item.points[2], item.points[0], item.points[1]
            a, b = points[first] - points[apex], points[second] - points[apex]
            theta = float(np.arccos(a @ b / np.linalg.norm(a) / np.linalg.norm(b)))
            out.append(replace(item, points=tuple(p for p in item.points if p != apex)))
            out.append(ControlItem("vertical_angle", (apex, first, second), value=theta, sigma=0.002,
                                   name=f"{item.name} angle"))
        else:
            out.append(item)
    return out


#: the relative control of the whole-scene model: a mix of every family that fixes all seven parameters
MODEL_SURFACE_CONTROL = ("base", "gnomon_length", "gnomon", "leg_1", "rock_face_1", "rock_face_2",
                         "deck_corner_along_Y", "slab", "strut", "boulder_sized", "crater_rim_sized",
                         "terrain_angle", "apex_origin")


def _model_scenes():
    scenes = {"model_surface": "the lander scene as one stereo model: distances, lines, planes, a horizontal angle "
                               "with a side along Y, shapes, an angle and the apex as origin"}
    scenes.update({f"model_{name}": f"{name.replace('_', ' ')}: {what}" for name, (what, _) in CASES.items()})
    return scenes


def scenes():
    """{scene name: (form, description)} of every scene ``simulate`` writes."""
    out = {name: ("photolib-project", what) for name, (what, _, _) in BUNDLE_SCENES.items()}
    out["calibration"] = ("photolib-project", CALIBRATION_SCENE)
    out.update({name: ("photolib-model", what) for name, what in _model_scenes().items()})
    return out


CALIBRATION_SCENE = ("14 convergent photos with rolls, one shared Brown camera in pixels whose f, principal point "
                     "and distortion are free (self-calibration)")


def add_arguments(parser):
    parser.add_argument("scene", nargs="?", help="scene name (see --list)")
    parser.add_argument("--out", help="project file to write (JSON)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    parser.add_argument("--approximations", choices=("none", "rough"), default="none",
                        help="bundle scenes: write no approximations (default: the adjustment finds its own, "
                             "the paper's way), or rough approximate orientations and points")
    parser.add_argument("--list", action="store_true", help="list the scenes and exit")


#: errors of the "rough" approximations: as from a rover's navigation and a rough intersection
ROUGH_ANGLE = 0.006            # rad (about 0.3 degree)
ROUGH_STATION = 0.03           # m
ROUGH_POINT = 0.015            # m


def rough_approximations(mission, seed=0):
    """Seeded approximate exterior orientations and points: the truth with errors of a rough start.

    Returns ({photo_id: (6,)}, {point_id: (3,)}).
    """
    rng = np.random.default_rng([int(seed), 1970, 5])
    scale = np.r_[[ROUGH_ANGLE] * 3, [ROUGH_STATION] * 3]
    photos = {pid: mission.photos[pid].exterior + scale * rng.standard_normal(6) for pid in mission.photo_ids}
    points = {qid: mission.object_points[qid] + ROUGH_POINT * rng.standard_normal(3) for qid in mission.point_ids}
    return photos, points


def bundle_mission(name, seed=0):
    """The simulated Mission of bundle scene ``name`` and the control items it keeps."""
    _, kinds, extras = BUNDLE_SCENES[name]
    mission = simulate_mission(seed=seed, n_photos=6, n_points=60)
    if "blunder" in extras:
        mission, _ = mission.with_blunder()
    control = _with_vertical_angle(mission.control, mission.object_points)
    control = control if kinds is None else [c for c in control if c.kind in kinds]
    if "heights" in extras:
        control += [ControlItem("control_point", (p,), value=(None, None, float(mission.object_points[p][2])),
                                sigma=MARKER_HEIGHT_SIGMA, name=f"control point {p}")
                    for p in mission.point_ids if p.startswith("marker_")]
    return mission, control


def bundle_project(name, seed=0, approximations="none"):
    """The :class:`photolib.project.format.Project` of bundle scene ``name`` and its Mission.

    ``approximations`` "none" (the adjustment finds its own, the paper's
    way: relative orientation, sequential absolute orientation, resection,
    intersection) or "rough" (:func:`rough_approximations`).
    """
    mission, control = bundle_mission(name, seed)
    what, _, extras = BUNDLE_SCENES[name]
    title = f"simulated scene {name!r} (seed {seed}): {what}"
    photos, points = rough_approximations(mission, seed) if approximations == "rough" else (None, None)
    options = {"datum": DatumChoice("minimal", holds=HELD_DATUM)} if "holds" in extras else None
    project = project_from_mission(mission, control=control, title=title, exterior=photos, approximate=points,
                                   options=options)
    return project, mission


def model_project(name, seed=0):
    """The :class:`photolib.project.format.ModelProject` of model scene ``name``."""
    case = name[len("model_"):]
    if case == "surface":
        scene = surface_scene(seed)
        stereo = stereo_model(seed, MODEL_NOISE, scene=scene, items=[scene.control[k] for k in MODEL_SURFACE_CONTROL])
    else:
        stereo = case_scene(case, seed, MODEL_NOISE)
    title = f"simulated stereo model {name!r} (seed {seed}): {_model_scenes()[name]}"
    return model_from_stereo(stereo, title=title), stereo


def scene_dict(name, seed=0, approximations="none"):
    """The JSON-ready dict of scene ``name``, validated."""
    if name in BUNDLE_SCENES or name == "calibration":
        data = project_to_dict(bundle_project(name, seed, approximations)[0]) if name in BUNDLE_SCENES \
            else calibration_project_dict(seed, approximations=approximations == "rough")
        validate_project(data, source=f"scene {name}")
    else:
        data = model_to_dict(model_project(name, seed)[0])
        validate_model(data, source=f"scene {name}")
    return data


def run(args):
    known = scenes()
    if args.list:
        width = max(len(n) for n in known)
        for name, (form, what) in known.items():
            print(f"{name.ljust(width)}  {form:16s}  {what}")
        return 0
    if not args.scene or args.scene not in known:
        problem = "no scene given" if not args.scene else f"unknown scene {args.scene!r}"
        print(f"simulate: {problem}; `python -m photolib simulate --list` lists them", file=sys.stderr)
        return 2
    if not args.out:
        print("simulate: --out FILE is required", file=sys.stderr)
        return 2
    try:
        plan = plan_outputs({"--out": args.out})
    except OutputError as exc:
        print(f"simulate: error: {exc}", file=sys.stderr)
        return 2
    try:
        data = scene_dict(args.scene, args.seed, args.approximations)
        text = format_json(data)
        if plan.to_stdout:
            sys.stdout.write(text)
            return 0
        write_planned(plan, {"--out": text})
    except (ValueError, OSError) as exc:   # ProjectError is a ValueError
        kind = "the simulated scene is not a valid project" if isinstance(exc, ProjectError) else "failed"
        print(f"simulate {args.scene}: {kind}: {exc}", file=sys.stderr)
        return 1
    counts = {k: len(v) for k, v in data.items() if isinstance(v, list)}
    print(f"wrote {args.out} ({data['format']}): " + ", ".join(f"{n} {k.replace('_', ' ')}{' items' if k == 'control' else ''}"
                                                                 for k, n in counts.items()))
    return 0
