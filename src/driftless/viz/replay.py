"""A self-contained 3D replay of a recorded walk in the browser (``driftless animate PLAN --out walk.html``,
``driftless execute PLAN --replay walk.html``).

The page is MeshCat's viewer (three.js r132 with orbit controls and an animation panel, from the
``meshcat`` package that Pinocchio's ``MeshcatVisualizer`` uses) inlined into one HTML file with
the scene as MeshCat commands, so it opens from disk with no network and no server. It shows:

- the recorded walk (on our full-order model or in MuJoCo; the page renders the walk's own samples,
  it never simulates): tibias, femurs, pelvis and torso as solids, each leg in its own colour, the
  stance foot marked by a disc, the CoM as a ball;
- the obstacles extruded from the ground (their inflation by the robot radius drawn as outlines),
  moving ones moving in time with the robot, the bounds, a 1 m grid and the goal region;
- the plan's CoM at the stride starts (red points), the CoM points of the supervisor's replans
  (orange points), the executed CoM path (blue line) and each push (a purple arrow from the CoM at
  its stride's start along the impulse, 0.1 m per N s);
- MeshCat's Animations panel (play, pause, reset, the time slider, timeScale: the playback speed)
  and an orbiting camera that follows the robot (a checkbox turns following off);
- a heads-up line: the current stride, its primitive, the drift of the executed CoM from the
  followed plan at the end of that stride, and the replans and pushes of the walk.

The motion is one animation clip per moving object, with keys at the simulation's samples; its
tracks are float32 typed arrays (three.js ``KeyframeTrack`` times/values), 4 bytes a number, so
fig5's 65 strides fit in about a megabyte of scene.
"""

from __future__ import annotations

import base64
import html
import json
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
import umsgpack

from ..artifacts import atomic_write_text
from ..planning.environment import CircleObstacle
from ..policy import Execution
from .figure import format_length
from .walk import WalkFrames, walk_frames

with warnings.catch_warnings():  # its package imports its zmq server, which pyzmq calls deprecated
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat
    import meshcat.commands
    import meshcat.geometry
    import meshcat.path

LINK_RADIUS_M = 0.025
TORSO_RADIUS_M = 0.05
OBSTACLE_HEIGHT_M = 0.6
LEFT_COLOR, RIGHT_COLOR, BODY_COLOR = 0x1f77b4, 0xff7f0e, 0x7f7f7f
MAX_KEYS_PER_STRIDE = 40  # animation keys a stride at most (a MuJoCo walk records every 10 ms)
PUSH_ARROW_M_PER_NS = 0.1
Y_TO_Z = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], float)  # a cylinder's axis upright


@dataclass(frozen=True)
class ReplayPage:
    path: Path
    strides: int
    keys: int
    duration_s: float
    bytes: int


def _sphere(radius: float, segments: int = 12):
    """A MeshCat sphere of ``segments`` x ``segments / 2`` faces (MeshCat's own has 20 x 20: the
    plan's markers alone would then be 50,000 triangles, too many for a software renderer)."""
    g = meshcat.geometry

    class Sphere(g.Sphere):
        def lower(self, object_data):
            return super().lower(object_data) | {"widthSegments": segments, "heightSegments": segments // 2}
    return Sphere(radius)


def _cylinder(height: float, radius: float, segments: int = 24):
    """A MeshCat cylinder along y with ``segments`` sides (MeshCat's default is 50)."""
    c = meshcat.geometry.Cylinder(height, radius)
    c.radialSegments = segments
    return c


def _y_to(d: np.ndarray) -> np.ndarray:
    """Quaternions (x, y, z, w) turning the y axis (a three.js cylinder's) onto the directions d.

    Args:
        d: (n, 3) directions (any length > 0).
    Returns:
        (n, 4) unit quaternions.
    """
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    ey = np.array([0.0, 1.0, 0.0])
    q = np.column_stack([np.cross(ey, d), 1.0 + d @ ey])
    flip = q[:, 3] < 1e-9  # d = -y: half a turn about x
    q[flip] = [1.0, 0.0, 0.0, 0.0]
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def _extrusion(points: np.ndarray, height: float) -> tuple[np.ndarray, np.ndarray]:
    """A prism over a simple polygon: (vertices (2n, 3), faces (m, 3)) with outward normals."""
    pts = np.asarray(points, dtype=float)
    poly = shapely.Polygon(pts)
    if poly.exterior.is_ccw is False:
        pts = pts[::-1]
        poly = shapely.Polygon(pts)
    n = len(pts)
    verts = np.vstack([np.column_stack([pts, np.zeros(n)]), np.column_stack([pts, np.full(n, height)])])
    index = {tuple(p): i for i, p in enumerate(pts)}
    caps = []
    for tri in shapely.get_parts(shapely.constrained_delaunay_triangles(poly)):
        ids = [index[tuple(c)] for c in np.asarray(tri.exterior.coords)[:3]]
        if shapely.Polygon(pts[ids]).exterior.is_ccw is False:
            ids = ids[::-1]
        caps += [[i + n for i in ids], ids[::-1]]
    sides = []
    for i in range(n):
        j = (i + 1) % n
        sides += [[i, j, j + n], [i, j + n, i + n]]
    return verts, np.array(caps + sides)


class _Scene:
    """MeshCat commands (lowered dicts) under /meshcat/..."""

    def __init__(self):
        self.mc = meshcat
        self.commands: list[dict] = []
        self.clips: list[dict] = []

    def path(self, name):
        return self.mc.path.Path(("meshcat",) + tuple(name.split("/")))

    def add(self, name, geometry, material):
        self.commands.append(self.mc.commands.SetObject(geometry, material, self.path(name)).lower())

    def add_object(self, name, obj):
        self.commands.append(self.mc.commands.SetObject(obj, path=self.path(name)).lower())

    def place(self, name, matrix):
        self.commands.append(self.mc.commands.SetTransform(np.asarray(matrix, float), self.path(name)).lower())

    def prop(self, path, key, value):
        self.commands.append({"type": "set_property", "path": path, "property": key, "value": value})

    def animate(self, name, t, position, quaternion=None):
        """A clip moving object ``name``: keys at times t (s), positions (n, 3), quaternions (n, 4)."""
        f32 = self.mc.geometry.pack_numpy_array
        tracks = [{"name": ".position", "type": "vector3", "times": f32(np.asarray(t, np.float32))["array"],
                   "values": f32(np.asarray(position, np.float32).ravel())["array"]}]
        if quaternion is not None:
            tracks.append({"name": ".quaternion", "type": "quaternion",
                           "times": tracks[0]["times"],
                           "values": f32(np.asarray(quaternion, np.float32).ravel())["array"]})
        self.clips.append({"path": self.path(name).lower(), "clip": {"fps": 1.0, "name": "default", "tracks": tracks}})

    def payload(self) -> str:
        """The commands, each msgpack-packed and base64-encoded, as a JSON list of strings."""
        cmds = self.commands + [{"type": "set_animation", "animations": self.clips,
                                 "options": {"play": True, "repetitions": 1}}]
        return json.dumps([base64.b64encode(umsgpack.packb(c)).decode("ascii") for c in cmds])


def _translation(x, y, z):
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


def _static_scene(s: _Scene, env, plan, w: WalkFrames, ex: Execution):
    g = s.mc.geometry
    s.prop("/Grid", "visible", False)
    s.prop("/Axes", "visible", False)
    if env is not None:
        x0, x1, y0, y1 = env.bounds
    else:
        x0, x1 = float(w.com[:, 0].min()) - 2, float(w.com[:, 0].max()) + 2
        y0, y1 = float(w.com[:, 1].min()) - 2, float(w.com[:, 1].max()) + 2
    s.add("ground", g.Box([x1 - x0, y1 - y0, 0.01]), g.MeshBasicMaterial(color=0xe0e0e0))  # unlit: cheap to fill
    s.place("ground", _translation((x0 + x1) / 2, (y0 + y1) / 2, -0.006))
    xs, ys = np.arange(np.ceil(x0), np.floor(x1) + 1), np.arange(np.ceil(y0), np.floor(y1) + 1)
    seg = [[(x, y0, 0.0), (x, y1, 0.0)] for x in xs] + [[(x0, y, 0.0), (x1, y, 0.0)] for y in ys]
    seg += [[(x0, y0, 0), (x1, y0, 0)], [(x1, y0, 0), (x1, y1, 0)], [(x1, y1, 0), (x0, y1, 0)], [(x0, y1, 0), (x0, y0, 0)]]
    s.add_object("grid", g.LineSegments(g.PointsGeometry(np.array(seg, float).reshape(-1, 3).T),
                                        g.LineBasicMaterial(color=0xb0b0b0)))
    if env is not None:
        for i, (ob, infl) in enumerate(zip(env.obstacles, env.inflated)):
            shape = ob.shape(f"obstacles[{i}]")
            mat = g.MeshLambertMaterial(color=0x8c6d46)
            if isinstance(ob, CircleObstacle):
                s.add(f"obstacles/{i}", _cylinder(OBSTACLE_HEIGHT_M, ob.radius, 48), mat)
                s.place(f"obstacles/{i}", _translation(*ob.center, OBSTACLE_HEIGHT_M / 2) @ Y_TO_Z)
            else:
                v, f = _extrusion(np.asarray(shape.exterior.coords)[:-1], OBSTACLE_HEIGHT_M)
                s.add(f"obstacles/{i}", g.TriangularMeshGeometry(v, f), mat)
            ring = np.asarray(infl.exterior.coords)
            s.add_object(f"inflated/{i}", g.Line(g.PointsGeometry(np.column_stack([ring, np.full(len(ring), 0.005)]).T),
                                                 g.LineBasicMaterial(color=0xc04040)))
            if ob.motion is not None:  # it moves in time with the robot
                off = np.column_stack([ob.motion.offset(w.t), np.zeros(len(w.t))])
                base = np.array([*ob.center, OBSTACLE_HEIGHT_M / 2]) if isinstance(ob, CircleObstacle) else np.zeros(3)
                s.animate(f"obstacles/{i}", w.t, base + off)
                s.animate(f"inflated/{i}", w.t, off - np.append(ob.motion.offset(0.0), 0.0))
        s.add("goal", _cylinder(0.01, env.tolerance, 32), g.MeshLambertMaterial(color=0x2ca02c, opacity=0.5,
                                                                             transparent=True))
        s.place("goal", _translation(*env.goal, 0.005) @ Y_TO_Z)
    for k, (x, y) in enumerate(plan.poses[:w.strides + 1, :2]):
        s.add(f"plan/{k}", _sphere(0.03, 8), g.MeshLambertMaterial(color=0xd62728))
        s.place(f"plan/{k}", _translation(x, y, 0.03))
    for j, (_, replanned) in enumerate(ex.replans):
        pts = np.column_stack([replanned.poses[:, :2], np.full(len(replanned.poses), 0.02)])
        s.add_object(f"replans/{j}", g.Points(g.PointsGeometry(pts.T), g.PointsMaterial(size=0.05, color=0xff7f0e)))
    for k, push in sorted(ex.pushes.items()):
        if k < w.strides:
            a = np.append(ex.executed_xy[k], 0.3)
            b = a + PUSH_ARROW_M_PER_NS * push.vector
            s.add_object(f"pushes/{k}", g.LineSegments(g.PointsGeometry(np.array([a, b]).T),
                                                       g.LineBasicMaterial(color=0x9467bd, linewidth=3)))
    s.add_object("com_path", g.Line(g.PointsGeometry(w.com.T), g.LineBasicMaterial(color=0x1f4fd0)))


def _robot(s: _Scene, w: WalkFrames):
    g = s.mc.geometry
    left, right = w.legs()
    pelvis, top = w.torso[:, 0], w.torso[:, 1]
    links = {"left/tibia": (left[:, 0], left[:, 1], LEFT_COLOR), "left/femur": (left[:, 1], left[:, 2], LEFT_COLOR),
             "right/tibia": (right[:, 0], right[:, 1], RIGHT_COLOR), "right/femur": (right[:, 1], right[:, 2], RIGHT_COLOR),
             "hips": (left[:, 2], right[:, 2], BODY_COLOR)}
    for name, (a, b, color) in links.items():
        length = float(np.median(np.linalg.norm(b - a, axis=1)))
        s.add(f"robot/{name}", _cylinder(length, LINK_RADIUS_M, 12), g.MeshLambertMaterial(color=color))
        s.animate(f"robot/{name}", w.t, (a + b) / 2, _y_to(b - a))
    length = float(np.median(np.linalg.norm(top - pelvis, axis=1)))
    s.add("robot/torso", _cylinder(length, TORSO_RADIUS_M, 16), g.MeshLambertMaterial(color=BODY_COLOR))
    s.animate("robot/torso", w.t, (pelvis + top) / 2, _y_to(top - pelvis))
    for name, p, color in (("left/toe", left[:, 0], LEFT_COLOR), ("right/toe", right[:, 0], RIGHT_COLOR),
                           ("left/knee", left[:, 1], LEFT_COLOR), ("right/knee", right[:, 1], RIGHT_COLOR),
                           ("pelvis", pelvis, BODY_COLOR)):
        s.add(f"robot/{name}", _sphere(LINK_RADIUS_M * 1.3), g.MeshLambertMaterial(color=color))
        s.animate(f"robot/{name}", w.t, p)
    stance = np.where(w.right_stance[:, None], right[:, 0], left[:, 0]) * [1, 1, 0] + [0, 0, 0.004]
    s.add("robot/stance_foot", _cylinder(0.004, 0.08, 24), g.MeshLambertMaterial(color=0xd62728))
    s.place("robot/stance_foot", Y_TO_Z)  # the clip moves it; its orientation stays
    s.animate("robot/stance_foot", w.t, stance)
    s.add("robot/com", _sphere(0.04), g.MeshLambertMaterial(color=0x1f4fd0))
    s.animate("robot/com", w.t, w.com)


def replay_page(w: WalkFrames, ex: Execution, plan, env, names, title: str = "driftless walk") -> str:
    """The HTML of the 3D replay (see the module docstring).

    Args:
        w: the walk's frames; ex: the walk (its replans and pushes).
        plan: the first Plan it follows.
        env: the Environment (obstacles, bounds, goal), or None.
        names: the primitives' names.
        title: the page's title.
    Returns:
        The page (str), self-contained.
    """
    s = _Scene()
    _static_scene(s, env, plan, w, ex)
    _robot(s, w)
    pushes = {k: p for k, p in ex.pushes.items() if k < w.strides}
    strides = [{"t0": float(w.stride_start[k]), "t1": float(w.stride_start[k + 1]),
                "primitive": names[int(w.primitives[k])], "drift": format_length(float(w.drift_m[k])),
                "push": (f"{float(np.linalg.norm(pushes[k].vector)):.3g} N s" if k in pushes else "")}
               for k in range(w.strides)]
    engine = "MuJoCo's plant" if ex.mode.startswith("mujoco") else "the full-order model"
    info = {"strides": strides, "planned": int(plan.strides), "failure": w.failure, "engine": engine,
            "replans": len(ex.replans), "pushes": len(pushes),
            "final_drift": format_length(float(w.drift_m[-1])), "max_drift": format_length(float(w.drift_m.max()))}
    viewer_js = (Path(s.mc.viewer_assets_path()) / "dist" / "main.min.js").read_text()
    return (_PAGE.replace("%TITLE%", html.escape(title))
            .replace("%INFO%", json.dumps(info).replace("</", "<\\/"))
            .replace("%SCENE%", s.payload())
            .replace("%VIEWER%", viewer_js.replace("</script", "<\\/script")))


def write_replay(execution: Execution, plan, env, names, out: str | Path,
                 max_strides: int | None = None) -> ReplayPage:
    """Write the 3D replay page of a recorded walk.

    Args:
        execution: the walk (``policy.run``'s record).
        plan: the first Plan it follows; env: its Environment, or None.
        names: the primitives' names.
        out: the .html file (its folder must exist; written atomically).
        max_strides: replay only the first strides (None: all).
    Returns:
        ReplayPage (path, strides, animation keys, duration in s, size in bytes).
    Raises:
        DriftlessError: nothing to replay (no stride, or a fall in the first).
    """
    w = walk_frames(execution, max_strides, MAX_KEYS_PER_STRIDE)
    what = f"{plan.strides}-stride plan" if plan.strides else "walk"
    page = replay_page(w, execution, plan, env, names, f"driftless: {what}" + (f" in '{env.name}'" if env is not None else ""))
    path = atomic_write_text(out, page)
    return ReplayPage(Path(path), w.strides, len(w.t), float(w.t[-1]), len(page.encode()))


_PAGE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>%TITLE%</title>
<style>
body { margin: 0; font-family: sans-serif; }
#meshcat-pane { width: 100vw; height: 100vh; overflow: hidden; }
#hud { position: absolute; left: 10px; top: 10px; padding: 6px 10px; background: rgba(255,255,255,0.85);
       border-radius: 4px; font-size: 14px; line-height: 1.4; pointer-events: auto; max-width: 45vw; }
#hud .k { color: #555; }
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="hud">
  <div><b>%TITLE%</b></div>
  <div><span class="k">stride</span> <span id="hud-stride">-</span> <span class="k">primitive</span>
       <span id="hud-primitive">-</span></div>
  <div><span class="k">drift at the end of this stride</span> <span id="hud-drift">-</span>
       <span id="hud-push"></span></div>
  <div><span class="k">time</span> <span id="hud-time">0.00</span> s
       <label><input type="checkbox" id="hud-follow" checked> follow the robot</label></div>
  <div class="k" id="hud-summary"></div>
</div>
<script>
%VIEWER%
</script>
<script>
var INFO = %INFO%;
// no multisampling: the default view then draws at >= 30 fps on a software renderer
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"), true,
                                new MeshCat.THREE.WebGLRenderer({antialias: false, alpha: true}));
document.getElementById("meshcat-pane").appendChild(viewer.renderer.domElement);
%SCENE%.forEach(function (b64) {
  var raw = atob(b64), bytes = new Uint8Array(raw.length);
  for (var i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
  viewer.handle_command_bytearray(bytes);
});
viewer.gui.open();
// The camera and the orbit target are in three.js's y-up world (the scene's z-up frame turned by
// -90 deg about x): scene (x, y, z) is three.js (x, z, -y). Following moves both by the pelvis's motion.
viewer.scene.background = new MeshCat.THREE.Color(0xcfe3f5);  // flat: a gradient costs a textured pass
var cam = viewer.camera, target = viewer.controls.target;
target.set(0, 0.5, 0);
cam.position.set(-2.2, 1.9, 2.2);   // 2.2 m behind and beside, 1.4 m above the target
viewer.controls.update();
var pelvis = viewer.scene_tree.find(["meshcat", "robot", "pelvis"]).object;
var s = INFO.strides;
document.getElementById("hud-summary").textContent =
  INFO.strides.length + " strides (" + INFO.planned + " planned) walked on " + INFO.engine + "; final drift " +
  INFO.final_drift + ", max " + INFO.max_drift + "; " + INFO.replans + " replans, " + INFO.pushes + " pushes" +
  (INFO.failure ? "; ended: " + INFO.failure : "");
function strideAt(t) {
  var lo = 0, hi = s.length - 1;
  while (lo < hi) { var mid = (lo + hi + 1) >> 1; if (s[mid].t0 <= t) lo = mid; else hi = mid - 1; }
  return lo;
}
window.driftlessReplay = { frames: 0, renders: function () { return viewer.renderer.info.render.frame; },
                           info: INFO, pelvis: function () { return pelvis.position.toArray(); } };
function hud() {
  var t = viewer.animator.time, k = strideAt(t);
  document.getElementById("hud-stride").textContent = (k + 1) + " / " + s.length;
  document.getElementById("hud-primitive").textContent = s[k].primitive;
  document.getElementById("hud-drift").textContent = s[k].drift;
  document.getElementById("hud-push").textContent = s[k].push ? "pushed " + s[k].push : "";
  document.getElementById("hud-time").textContent = t.toFixed(2);
  var dx = pelvis.position.x - target.x, dz = -pelvis.position.y - target.z;
  if (document.getElementById("hud-follow").checked && (dx !== 0 || dz !== 0)) {
    target.x += dx; target.z += dz; cam.position.x += dx; cam.position.z += dz;
    viewer.set_dirty();
  }
  window.driftlessReplay.frames++;
  requestAnimationFrame(hud);
}
requestAnimationFrame(hud);
document.addEventListener("keydown", function (e) {
  if (e.code === "Space") { if (viewer.animator.playing) viewer.animator.pause(); else viewer.animator.play(); }
});
</script>
</body>
</html>
"""
