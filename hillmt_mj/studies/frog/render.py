"""Offscreen pictures: stills of the frog and of the pulley model, and a video of a swim.

    python -m hillmt_mj.studies.frog.render stills --out docs        # docs/frog/frog.png, docs/pulley.png
    python -m hillmt_mj.studies.frog.render video --run RUN.npz --out FILE.mp4

`hillmt swim --video` runs the second in a child process: MuJoCo picks its
OpenGL backend (MUJOCO_GL) when it is first imported, so the renderer gets a
process whose MUJOCO_GL is set before that (EGL where libEGL is found, else
OSMesa). Rendering replays recorded states in a model of its own (the same
`Frog` rebuilt on mjcf/frog_scene.xml), so it cannot change the physics; the
video replays every stroke of the run.

The muscle-tendon units are fixed tendons, which MuJoCo does not draw; each
frame draws every unit as two capsules (user geoms of the scene) from its
muscle's origin site to its insertion site (frog_{side}_{muscle}_origin and
_insertion): the CE, coloured from grey (activation 0) to red (1), and the
tendon (ivory). The skin is drawn translucent so that the muscles under it show.
"""

from __future__ import annotations

import argparse
import ctypes.util
import json
import os
import pathlib
import sys

#: Backends that render without a display.
OFFSCREEN_BACKENDS = ("egl", "osmesa")
VIDEO_SIZE = (640, 480)  # pixels (width, height): multiples of 16 for the encoder
STILL_SIZE = (960, 720)
#: The video plays the swim this many times slower than real time.
SLOWDOWN = 5
FPS = 30
#: Share of the origin-insertion line drawn as CE; the rest is tendon.
CE_SHARE = 0.6
CE_RADIUS_M, TENDON_RADIUS_M = 0.0012, 0.0005
REST_RGBA = (0.65, 0.6, 0.6, 1.0)
ACTIVE_RGBA = (0.85, 0.05, 0.05, 1.0)
TENDON_RGBA = (0.97, 0.95, 0.8, 1.0)
#: The skin's opacity in pictures (the muscles lie partly inside it).
SKIN_ALPHA = 0.45


class RenderError(RuntimeError):
    """No offscreen OpenGL, or no video encoder: one line for the user."""


def gl_backend() -> str:
    """The MUJOCO_GL to use: the environment's, else EGL where found, else OSMesa."""
    chosen = os.environ.get("MUJOCO_GL")
    if chosen:
        return chosen
    if ctypes.util.find_library("EGL"):
        return "egl"
    if ctypes.util.find_library("OSMesa"):
        return "osmesa"
    return "egl"


def open_renderer(model, *, size):
    """A mujoco.Renderer of (width, height) pixels, or a one-line RenderError."""
    import mujoco

    width, height = size
    # The offscreen framebuffer must hold the image (a render-only model: no physics here).
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    try:
        return mujoco.Renderer(model, height=height, width=width)
    except Exception as err:  # noqa: BLE001 - MuJoCo raises several kinds here
        detail = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise RenderError(
            f"no offscreen OpenGL for rendering (MUJOCO_GL={os.environ.get('MUJOCO_GL', '')!r};"
            f" it needs EGL or OSMesa): {detail}"
        ) from None


def _draw_capsule(scene, a, b, radius_m, rgba) -> None:
    import mujoco
    import numpy as np

    if scene.ngeom >= scene.maxgeom:
        return
    geom = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(
        geom, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), np.eye(3).ravel(), rgba
    )
    mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, radius_m, a, b)
    scene.ngeom += 1


def unit_sites(prefix: str) -> tuple[str, str]:
    """A unit's sites in mjcf/frog.xml: "left/plantaris/" -> frog_left_plantaris_origin, ..._insertion."""
    side, muscle = prefix.strip("/").split("/")[:2]
    return f"frog_{side}_{muscle}_origin", f"frog_{side}_{muscle}_insertion"


def draw_units(scene, model, data, *, activation: dict) -> None:
    """Draw each muscle-tendon unit (prefix -> activation): CE coloured by activation, then tendon."""
    import numpy as np

    for prefix, value in activation.items():
        origin_site, insertion_site = unit_sites(prefix)
        origin = data.site_xpos[model.site(origin_site).id].copy()
        insertion = data.site_xpos[model.site(insertion_site).id].copy()
        joint = origin + CE_SHARE * (insertion - origin)
        a = float(np.clip(value, 0.0, 1.0))
        rgba = np.array(REST_RGBA) + a * (np.array(ACTIVE_RGBA) - np.array(REST_RGBA))
        _draw_capsule(scene, origin, joint, CE_RADIUS_M, rgba)
        _draw_capsule(scene, joint, insertion, TENDON_RADIUS_M, np.array(TENDON_RGBA))


def save_run(swim, path) -> None:
    """Write what the renderer needs of a swim: the Frog's fields (to rebuild it), qpos and act per sample."""
    import dataclasses

    import numpy as np

    condition = dataclasses.asdict(swim.frog)
    np.savez(path, qpos=swim.qpos, act=swim.act, time_s=swim.time_s, condition=json.dumps(condition))


def load_run(path):
    """The (frog, time_s, qpos, act) that `save_run` wrote."""
    import numpy as np

    from hillmt_mj.studies.frog.frog import Frog

    with np.load(path) as run:
        condition = json.loads(str(run["condition"]))
        # JSON gives lists: the Frog's tuple fields (held, muscles) are tuples again.
        condition = {k: tuple(v) if isinstance(v, list) else v for k, v in condition.items()}
        return Frog(**condition), run["time_s"], run["qpos"], run["act"]


class FrogPainter:
    """Renders a frog's recorded states through the scene's following camera."""

    def __init__(self, frog, *, size):
        import mujoco
        import numpy as np

        from hillmt_mj.studies.frog import frog as frog_lib

        self.model = frog_lib.build(frog, path=frog_lib.FROG_SCENE_XML)
        on_frog = self.model.geom_bodyid != 0  # the pool floor is the world's
        self.model.geom_rgba[on_frog, 3] = np.minimum(self.model.geom_rgba[on_frog, 3], SKIN_ALPHA)
        self.data = mujoco.MjData(self.model)
        self.renderer = open_renderer(self.model, size=size)
        self.units = {u.prefix: u for u in mujoco_units(self.model)}

    def frame(self, qpos, act):
        import mujoco

        self.data.qpos[:] = qpos
        self.data.act[:] = act
        mujoco.mj_forward(self.model, self.data)
        self.renderer.update_scene(self.data, camera="frog_follow")
        draw_units(
            self.renderer.scene,
            self.model,
            self.data,
            activation={p: act[u.activation_adr] for p, u in self.units.items()},
        )
        return self.renderer.render()

    def close(self):
        self.renderer.close()


def mujoco_units(model):
    from hillmt_mj.model.readback import find_units

    return find_units(model)


def write_video(path, frog, time_s, qpos, act, *, size=VIDEO_SIZE, fps=FPS, slowdown=SLOWDOWN) -> int:
    """Render a swim as an mp4, `slowdown` times slower than real time; returns the frame count."""
    import numpy as np

    try:
        import imageio_ffmpeg
    except ImportError:
        raise RenderError("--video needs imageio-ffmpeg: pip install 'hillmt_mj[video]'") from None
    painter = FrogPainter(frog, size=size)
    frame_dt_s = 1.0 / (fps * slowdown)
    times = np.arange(0.0, time_s[-1] + 1e-12, frame_dt_s)
    samples = np.searchsorted(time_s, times - 1e-12)
    writer = imageio_ffmpeg.write_frames(str(path), size, fps=fps, quality=7, macro_block_size=16)
    writer.send(None)
    try:
        for k in samples:
            writer.send(np.ascontiguousarray(painter.frame(qpos[k], act[k])))
    finally:
        writer.close()
        painter.close()
    return len(samples)


def frog_still(path, *, at_s: float | None = None, size=STILL_SIZE) -> None:
    """A PNG of the Xenopus frog, body free, mid-stroke.

    at_s: when (s); default the end of the extensors' burst, their activation's peak, legs half out.
    """
    import matplotlib.image
    import numpy as np

    from hillmt_mj.studies.frog import frog as frog_lib

    swim = frog_lib.simulate(frog_lib.Frog(strokes=1))
    at_s = swim.frog.extensor_burst_s if at_s is None else at_s
    k = int(np.clip(np.searchsorted(swim.time_s, at_s - 1e-12), 0, len(swim.time_s) - 1))
    painter = FrogPainter(swim.frog, size=size)
    try:
        matplotlib.image.imsave(path, painter.frame(swim.qpos[k], swim.act[k]))
    finally:
        painter.close()


def pulley_still(path, *, size=STILL_SIZE) -> None:
    """A PNG of mjcf/scene.xml: the pulley pair, the plate, the CE and the tendon."""
    import matplotlib.image
    import mujoco

    from hillmt_mj.model.files import SCENE_XML

    m = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    renderer = open_renderer(m, size=size)
    try:
        renderer.update_scene(d, camera="hillmt_overview")
        matplotlib.image.imsave(path, renderer.render())
    finally:
        renderer.close()


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if "MUJOCO_GL" not in os.environ and "mujoco" in sys.modules:
        # MuJoCo has chosen its backend already: start again with one that works offscreen.
        env = {**os.environ, "MUJOCO_GL": gl_backend()}
        os.execve(sys.executable, [sys.executable, "-m", "hillmt_mj.studies.frog.render", *argv], env)
    parser = argparse.ArgumentParser(
        prog="python -m hillmt_mj.studies.frog.render", description=__doc__.splitlines()[0]
    )
    sub = parser.add_subparsers(dest="command", required=True)
    stills = sub.add_parser("stills", help="docs/frog/frog.png and docs/pulley.png under --out")
    stills.add_argument("--out", required=True, metavar="DIR")
    sub.add_parser(
        "probe", help="open an offscreen renderer and close it: exit 2 with the reason if none opens"
    )
    video = sub.add_parser("video", help="render a swim saved by hillmt swim")
    video.add_argument("--run", required=True, metavar="RUN.npz")
    video.add_argument("--out", required=True, metavar="FILE.mp4")
    args = parser.parse_args(argv)
    try:
        if args.command == "probe":
            import mujoco

            open_renderer(mujoco.MjModel.from_xml_string("<mujoco/>"), size=(16, 16)).close()
        elif args.command == "stills":
            out = pathlib.Path(args.out)
            (out / "frog").mkdir(parents=True, exist_ok=True)
            frog_still(out / "frog" / "frog.png")
            pulley_still(out / "pulley.png")
            print(f"wrote {out / 'frog' / 'frog.png'} and {out / 'pulley.png'}")
        else:
            frog, time_s, qpos, act = load_run(args.run)
            n = write_video(args.out, frog, time_s, qpos, act)
            print(f"wrote {args.out}: {n} frames")
    except RenderError as err:
        print(f"hillmt: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
