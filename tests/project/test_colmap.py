"""COLMAP text models in and out: the pixel and pose conventions, the round trips, relative control added."""
import json
from pathlib import Path
import math

import numpy as np
import pytest

import photolib
from photolib.cli import main
from photolib.commands.simulate import scene_dict
from photolib.generated.cameras import brown_collinearity
from photolib.model.rotation import rotation_opk
from photolib.project.colmap import (ColmapFileError, colmap_texts, quaternion_from_rotation, read_colmap,
                                     rotation_from_quaternion, write_colmap)
from photolib.project.colmap_convert import colmap_from_project, project_from_colmap
from photolib.project.validate import validate_project

PITCH = 0.001                  # mm per pixel of the imported projects (the default)


def random_rotation(rng):
    q = rng.normal(size=4)
    return rotation_from_quaternion(q / np.linalg.norm(q))


def test_quaternions_round_trip(rng):
    for _ in range(200):
        R = random_rotation(rng)
        q = quaternion_from_rotation(R)
        assert q[0] >= 0 and abs(np.linalg.norm(q) - 1) < 1e-15
        np.testing.assert_allclose(rotation_from_quaternion(q), R, atol=2e-15)
    # Hamilton convention: (cos a/2, 0, 0, sin a/2) turns x towards y
    a = 0.3
    np.testing.assert_allclose(rotation_from_quaternion([math.cos(a / 2), 0, 0, math.sin(a / 2)]) @ [1, 0, 0],
                               [math.cos(a), math.sin(a), 0], atol=1e-15)


# --- a hand-written model with one camera of each type, projected by COLMAP's own equations (models.h) ---

CAMERAS = [  # id, model, width, height, params (COLMAP pixels: top-left pixel centre at (0.5, 0.5))
    (1, "SIMPLE_PINHOLE", 3072, 2304, (2559.81, 1536.0, 1152.0)),
    (2, "PINHOLE", 3072, 2304, (2560.56, 2560.56, 1530.25, 1160.5)),
    (3, "SIMPLE_RADIAL", 3072, 2304, (2559.69, 1541.0, 1149.0, -0.0218531)),
    (4, "RADIAL", 4000, 3000, (3100.0, 2003.5, 1498.25, -0.031, 0.0042)),
    (5, "OPENCV", 4000, 3000, (3050.0, 3050.0, 1990.0, 1510.0, -0.045, 0.011, 0.0007, -0.0004)),
]


def colmap_distortion(model, params, uu, vv):
    """COLMAP's Distortion() of models.h (du, dv) on normalized coordinates."""
    r2 = uu * uu + vv * vv
    if model == "SIMPLE_RADIAL":
        return uu * params[3] * r2, vv * params[3] * r2
    if model == "RADIAL":
        radial = params[3] * r2 + params[4] * r2 * r2
        return uu * radial, vv * radial
    if model == "OPENCV":
        k1, k2, p1, p2 = params[4:]
        radial = k1 * r2 + k2 * r2 * r2
        return (uu * radial + 2 * p1 * uu * vv + p2 * (r2 + 2 * uu * uu),
                vv * radial + 2 * p2 * uu * vv + p1 * (r2 + 2 * vv * vv))
    return 0.0 * uu, 0.0 * vv


def colmap_project(camera, R, t, X):
    """COLMAP's ImgFromCam of x_cam = R X + t (pixels, top-left pixel centre at (0.5, 0.5))."""
    _, model, _, _, params = camera
    p = R @ X + t
    uu, vv = p[0] / p[2], p[1] / p[2]
    du, dv = colmap_distortion(model, params, uu, vv)
    if model in ("PINHOLE", "OPENCV"):
        fx, fy, cx, cy = params[:4]
    else:
        (fx, cx, cy), fy = params[:3], params[0]
    return np.array([fx * (uu + du) + cx, fy * (vv + dv) + cy])


def r(value):
    return repr(float(value))


def hand_written_model(folder, rng):
    """cameras.txt, images.txt, points3D.txt written by hand (not by the exporter): 5 images round 12 points."""
    points = {100 + k: rng.uniform([-1.5, -1.0, 4.0], [1.5, 1.0, 6.0]) for k in range(12)}
    images = []
    for k, camera in enumerate(CAMERAS):
        angle = math.radians(-20 + 10 * k)            # stations on an arc, all looking at the points
        R = np.array([[math.cos(angle), 0, -math.sin(angle)], [0, 1, 0], [math.sin(angle), 0, math.cos(angle)]])
        R = R @ rotation_from_quaternion([1, 0.02 * k, -0.01, 0.015])
        centre = np.array([5 * math.sin(angle), 0.1 * k, 5 - 5 * math.cos(angle)])
        images.append((10 + k, R, -R @ centre, camera, f"IMG_{k}.JPG"))
    lines = ["# Camera list", *(f"{c[0]} {c[1]} {c[2]} {c[3]} " + " ".join(map(r, c[4])) for c in CAMERAS)]
    (folder / "cameras.txt").write_text("\n".join(lines) + "\n")
    lines, tracks = ["# Image list with two lines of data per image:"], {pid: [] for pid in points}
    for iid, R, t, camera, name in images:
        q = quaternion_from_rotation(R)
        lines.append(f"{iid} " + " ".join(map(r, (*q, *t))) + f" {camera[0]} {name}")
        observed = [(*colmap_project(camera, R, t, X), pid) for pid, X in points.items()]
        observed.insert(2, (17.5, 33.25, -1))          # a keypoint without a 3-D point
        for idx, (_, _, pid) in enumerate(observed):
            if pid != -1:
                tracks[pid].append((iid, idx))
        lines.append(" ".join(f"{r(x)} {r(y)} {pid}" for x, y, pid in observed))
    (folder / "images.txt").write_text("\n".join(lines) + "\n")
    lines = ["# 3D point list"] + [f"{pid} " + " ".join(map(r, X)) + " 10 20 30 0.5 "
                                   + " ".join(f"{i} {j}" for i, j in tracks[pid]) for pid, X in points.items()]
    (folder / "points3D.txt").write_text("\n".join(lines) + "\n")
    return points, images


def test_hand_written_model_projects_the_same_both_ways(tmp_path, rng):
    """photolib's collinearity with the imported cameras and poses reproduces COLMAP's pixels to 1e-9 px."""
    points, images = hand_written_model(tmp_path, rng)
    data = project_from_colmap(read_colmap(tmp_path), sigma=0.7)
    project = validate_project(data, source="imported")
    assert [c["model"] for c in data["cameras"]] == ["pinhole", "opencv", "opencv", "opencv", "opencv"]
    exterior = {p.id: p for p in project.photos}
    pitch_m = PITCH * 1e-3
    worst_ideal = worst_forward = 0.0
    blocks = {c["id"]: c for c in data["cameras"]}
    camera_of = {p["id"]: blocks[p["camera"]] for p in data["photos"]}
    for pc in project.photo_coordinates:
        photo = exterior[pc.photo]
        e = photo.exterior
        R = rotation_opk(e["omega"], e["phi"], e["kappa"])
        U, V, W = R @ (points[int(pc.point)] - np.array([e["X"], e["Y"], e["Z"]]))
        x0, y0 = photo.principal_point
        # (1) COLMAP -> photolib: the undistorted measurement lies on the ideal ray of Eq. (26)
        ideal = np.array([x0 - photo.focal_length * U / W, y0 - photo.focal_length * V / W])
        worst_ideal = max(worst_ideal, np.max(np.abs(np.array(pc.xy) - ideal)) / pitch_m)
        # (2) photolib -> COLMAP: the generated Brown model in photo units, then pixels, then COLMAP's +0.5
        camera = camera_of[pc.photo]
        raw = next(m for m in data["photo_coordinates"] if m["photo"] == pc.photo and m["point"] == pc.point)
        brown = _brown(camera)
        F, _ = brown_collinearity(np.r_[0, 0, 0, e["X"], e["Y"], e["Z"]] / [1, 1, 1, 1e-3, 1e-3, 1e-3],
                                  points[int(pc.point)] * 1e3, np.zeros(2),
                                  np.r_[photo.focal_length * 1e3, x0 * 1e3, y0 * 1e3, brown], R.ravel())
        x, y = -F / PITCH                                 # pixels from the image centre, y up
        u, v = x + (camera["width"] - 1) / 2 + 0.5, -y + (camera["height"] - 1) / 2 + 0.5
        worst_forward = max(worst_forward, abs(u - (raw["x"] + 0.5)), abs(v - (raw["y"] + 0.5)))
    assert worst_ideal < 1e-9 and worst_forward < 1e-9, (worst_ideal, worst_forward)
    # the keypoint without a 3-D point is not a measurement; sigma is in pixels
    assert len(data["photo_coordinates"]) == 5 * 12 and {m["sigma"] for m in data["photo_coordinates"]} == {0.7}


def _brown(camera):
    """Brown's coefficients (mm) of an imported opencv camera (docs: OpenCV -> Brown)."""
    d = camera.get("distortion", {})
    f = camera["principal_distance"] * PITCH
    k1, k2, p1, p2, k3 = (d.get(k, 0.0) for k in ("k1", "k2", "p1", "p2", "k3"))
    return np.array([k1 / f**2, k2 / f**4, k3 / f**6, p2 / f, -p1 / f])


def assert_same(a, b, tol=1e-12, where="project"):
    """Nested dicts and lists equal, numbers to ``tol`` (absolute)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and sorted(a) == sorted(b), (where, sorted(a), sorted(b) if isinstance(b, dict) else b)
        for k in a:
            assert_same(a[k], b[k], tol, f"{where}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), where
        for k, (x, y) in enumerate(zip(a, b)):
            assert_same(x, y, tol, f"{where}[{k}]")
    elif isinstance(a, float) or isinstance(b, float):
        assert abs(a - b) <= tol, (where, a, b)
    else:
        assert a == b, (where, a, b)


def largest_difference(a, b):
    if isinstance(a, dict):
        return max([largest_difference(a[k], b[k]) for k in a] or [0.0])
    if isinstance(a, list):
        return max([largest_difference(x, y) for x, y in zip(a, b)] or [0.0])
    return abs(a - b) if isinstance(a, float) else 0.0


def round_trip(data, folder):
    """The project imported again from the COLMAP model the exporter writes of ``data``."""
    write_colmap(folder, colmap_from_project(data))
    return project_from_colmap(read_colmap(folder), sigma=0.7)


def test_hand_written_model_round_trips(tmp_path, rng):
    (tmp_path / "in").mkdir()
    hand_written_model(tmp_path / "in", rng)
    first = project_from_colmap(read_colmap(tmp_path / "in"), sigma=0.7)
    again = round_trip(first, tmp_path / "out")
    first["title"] = again["title"]
    assert_same(first, again)
    assert largest_difference(first, again) < 1e-12
    # every camera goes back as the model it came from, with the same numbers
    written = read_colmap(tmp_path / "out")
    assert [(c.model, c.width, c.height) for c in written.cameras.values()] == [c[1:4] for c in CAMERAS]
    for camera, (_, _, _, _, params) in zip(written.cameras.values(), CAMERAS):
        np.testing.assert_allclose(camera.params, params, rtol=1e-15, atol=1e-12)


@pytest.fixture(scope="module")
def adjusted_surface(tmp_path_factory):
    """The simulated surface scene, adjusted: (project dict, result dict, folder)."""
    folder = tmp_path_factory.mktemp("surface")
    data = scene_dict("surface_free")
    (folder / "project.json").write_text(json.dumps(data))
    assert main(["adjust", str(folder / "project.json"), "--out", str(folder / "result.json"), "-q"]) == 0
    return data, json.loads((folder / "result.json").read_text()), folder


def test_model_written_from_a_simulated_result_round_trips(adjusted_surface, tmp_path):
    data, result, folder = adjusted_surface
    assert main(["export", "colmap", str(folder / "result.json"), str(tmp_path / "m1"), "--pixel-pitch", "0.005"]) == 0
    model = read_colmap(tmp_path / "m1")
    # the written poses are the adjusted ones: the camera centre -R^T t and the photolib rotation
    for image, photo in zip(model.images.values(), result["photos"]):
        R_c = rotation_from_quaternion(image.quaternion)
        e = photo["exterior"]
        np.testing.assert_allclose(-R_c.T @ image.translation, [e["X"], e["Y"], e["Z"]], atol=1e-12)
        R = rotation_opk(*np.radians([e["omega"], e["phi"], e["kappa"]]))
        np.testing.assert_allclose(np.diag([1, -1, -1]) @ R_c, R, atol=1e-14)
    first = project_from_colmap(model)
    again = round_trip(first, tmp_path / "m2")
    again["title"], again["photo_coordinates"] = first["title"], [dict(m, sigma=1.0) for m in again["photo_coordinates"]]
    assert_same(first, again)
    assert largest_difference(first, again) < 1e-12
    validate_project(first, source="imported")
    # the measurements are the project's, in COLMAP pixels: (x / pitch + (w - 1)/2 + 0.5, -y / pitch + ...)
    camera = next(iter(model.cameras.values()))
    pc = data["photo_coordinates"][0]
    image = model.images[1]
    np.testing.assert_allclose(image.points2d[0][:2], [pc["x"] / 0.005 + (camera.width - 1) / 2 + 0.5,
                                                        -pc["y"] / 0.005 + (camera.height - 1) / 2 + 0.5], atol=1e-9)


def test_colmap_reconstruction_with_a_scale_bar_and_a_level_plane_adjusts(adjusted_surface, tmp_path):
    """A free-network reconstruction (arbitrary scale, attitude, position, as COLMAP gives) in COLMAP's format;
    a scale bar and a level deck added to the imported project; adjusted; exported; imported again."""
    data, _, folder = adjusted_surface
    assert main(["export", "colmap", str(folder / "result.json"), str(tmp_path / "sfm"), "--pixel-pitch", "0.005"]) == 0
    project = project_from_colmap(read_colmap(tmp_path / "sfm"))
    number = {p["id"]: str(k) for k, p in enumerate(data["points"], start=1)}   # point ids become 1, 2, ...
    deck = [number[f"deck_{k}"] for k in range(1, 7)]
    project["control"] = [
        {"type": "distance", "points": [number["gnomon_base"], number["gnomon_top"]], "value": 0.5,
         "sigma": 0.0005, "name": "scale bar"},
        {"type": "horizontal_plane", "points": deck, "name": "level deck"}]
    (tmp_path / "with_control.json").write_text(json.dumps(project))
    out = tmp_path / "adjusted.json"
    assert main(["adjust", str(tmp_path / "with_control.json"), "--out", str(out), "-q"]) == 0
    result = json.loads(out.read_text())
    assert result["converged"]
    xyz = {p["id"]: np.array([p["X"], p["Y"], p["Z"]]) for p in result["points"]}
    assert abs(np.linalg.norm(xyz[number["gnomon_top"]] - xyz[number["gnomon_base"]]) - 0.5) < 0.002
    heights = [xyz[q][2] for q in deck]
    assert max(heights) - min(heights) < 1e-9                       # the deck is level
    assert main(["export", "colmap", str(out), str(tmp_path / "adjusted_model")]) == 0
    again = project_from_colmap(read_colmap(tmp_path / "adjusted_model"))
    assert len(again["photos"]) == 6 and len(again["points"]) == len(data["points"])
    for p in again["points"]:
        np.testing.assert_allclose(p["approximate"], xyz[p["id"]], atol=1e-12)


def test_camera_photolib_cannot_represent_is_refused(tmp_path, rng, capsys):
    hand_written_model(tmp_path, rng)
    text = (tmp_path / "cameras.txt").read_text().replace("2560.56 2560.56", "2560.56 2561.0")
    (tmp_path / "cameras.txt").write_text(text)
    assert main(["import", "colmap", str(tmp_path), "--out", str(tmp_path / "p.json")]) == 2
    err = capsys.readouterr().err
    assert "cameras.txt: line 3" in err and "fx = 2560.56 != fy = 2561.0" in err and "square pixels" in err
    assert not (tmp_path / "p.json").exists()


@pytest.mark.parametrize("file, change, message", [
    ("points3D.txt", None, "points3D.txt: missing"),
    ("cameras.txt", ("1 SIMPLE_PINHOLE 3072 2304 2559.81 1536.0", "1 SIMPLE_PINHOLE 3072 2304 2559.81"),
     "cameras.txt: line 2: camera 1: a SIMPLE_PINHOLE camera has 7 columns"),
    ("cameras.txt", ("3 SIMPLE_RADIAL", "3 SIMPLE_RADIAL_FISHEYE"),
     "cameras.txt: line 4: camera 3: camera model 'SIMPLE_RADIAL_FISHEYE' is not supported"),
    ("images.txt", (" 104", " 999"), "images.txt: line 3: image 10 (IMG_0.JPG): 2-D point 5 names POINT3D_ID 999"),
    ("images.txt", (" 1 IMG_0.JPG", " 1 IMG_0.JPG extra"), "images.txt: line 2: expected IMAGE_ID"),
    ("points3D.txt", (" 10 20 30 0.5", " 10 20 30 zero"), "points3D.txt: line 2: ERROR: 'zero' is not a finite"),
])
def test_bad_models_exit_2_naming_file_and_line(tmp_path, rng, capsys, file, change, message):
    hand_written_model(tmp_path, rng)
    if change is None:
        (tmp_path / file).unlink()
    else:
        text = (tmp_path / file).read_text()
        assert change[0] in text
        (tmp_path / file).write_text(text.replace(change[0], change[1], 1))
    assert main(["import", "colmap", str(tmp_path), "--out", str(tmp_path / "p.json")]) == 2
    assert message in capsys.readouterr().err


def test_exporting_a_project_without_orientations_is_an_error(tmp_path, capsys):
    (tmp_path / "p.json").write_text(json.dumps(scene_dict("surface")))
    assert main(["export", "colmap", str(tmp_path / "p.json"), str(tmp_path / "m"), "--pixel-pitch", "0.005"]) == 2
    assert "has no exterior orientation" in capsys.readouterr().err


def test_texts_round_trip_bit_for_bit(tmp_path, rng):
    hand_written_model(tmp_path, rng)
    model = read_colmap(tmp_path)
    write_colmap(tmp_path / "copy", model)
    assert colmap_texts(read_colmap(tmp_path / "copy")) == colmap_texts(model)
    with pytest.raises(ColmapFileError, match="not a folder"):
        read_colmap(tmp_path / "nowhere")


def documented_pixel_project():
    """The complete project in pixels of docs/project-format.md (a Brown camera with distortion)."""
    text = (Path(__file__).resolve().parents[2] / "docs" / "project-format.md").read_text()
    blocks = [json.loads(b.split("```", 1)[0]) for b in text.split("```json\n")[1:]
              if b.lstrip().startswith("{") and '"photolib-project"' in b[:80] and "..." not in b.split("```", 1)[0]]
    return next(b for b in blocks if "cameras" in b)


def test_a_brown_camera_goes_to_colmap_as_its_opencv_equivalent(tmp_path):
    """Exported (approximations) and imported again, the Brown camera measures the same ideal image points."""
    data = documented_pixel_project()
    write_colmap(tmp_path, colmap_from_project(data))
    camera = next(iter(read_colmap(tmp_path).cameras.values()))
    assert camera.model == "OPENCV"                     # k1, k2, p1, p2 (k3 = 0)
    again = project_from_colmap(read_colmap(tmp_path))
    pitch = data["cameras"][0]["pixel_pitch"]
    before, after = validate_project(data, "docs"), validate_project(again, "again")
    ideal = [np.array([o.xy for o in p.photo_coordinates]) / (s * 1e-3) for p, s in ((before, pitch), (after, PITCH))]
    np.testing.assert_allclose(ideal[1], ideal[0], rtol=0, atol=1e-9)          # pixels
    assert [m["x"] for m in again["photo_coordinates"]] == [m["x"] for m in data["photo_coordinates"]]


def test_the_import_command_writes_the_project(tmp_path, rng, capsys):
    hand_written_model(tmp_path, rng)
    out = tmp_path / "project.json"
    assert main(["import", "colmap", str(tmp_path), "--out", str(out), "--sigma", "0.5", "--pixel-pitch", "0.004"]) == 0
    assert "5 cameras, 5 photos, 12 points, 60 photo coordinates" in capsys.readouterr().err
    written = json.loads(out.read_text())
    assert written == project_from_colmap(read_colmap(tmp_path), sigma=0.5, pixel_pitch=0.004)
    assert main(["import", "colmap", str(tmp_path), "--out", str(out), "--sigma", "0"]) == 2


def test_full_opencv_without_rational_terms_is_opencv_with_k3(tmp_path, rng, capsys):
    hand_written_model(tmp_path, rng)
    cameras = (tmp_path / "cameras.txt").read_text()
    full = "5 FULL_OPENCV 4000 3000 3050.0 3050.0 1990.0 1510.0 -0.045 0.011 0.0007 -0.0004 0.002 0.0 0.0 0.0"
    (tmp_path / "cameras.txt").write_text(cameras.replace(cameras.splitlines()[5], full))
    block = project_from_colmap(read_colmap(tmp_path))["cameras"][4]
    assert block["model"] == "opencv" and block["distortion"] == {"k1": -0.045, "k2": 0.011, "p1": 0.0007,
                                                                  "p2": -0.0004, "k3": 0.002}
    assert block["principal_point"] == [1989.5, 1509.5]          # COLMAP's (0.5, 0.5) centre to photolib's (0, 0)
    (tmp_path / "cameras.txt").write_text(cameras.replace(cameras.splitlines()[5], full[:-3] + "0.1"))
    assert main(["import", "colmap", str(tmp_path), "--out", str(tmp_path / "p.json")]) == 2
    assert "cameras.txt: line 6: camera 5 (FULL_OPENCV) has the rational terms" in capsys.readouterr().err
