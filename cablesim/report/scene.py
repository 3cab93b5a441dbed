"""Drawings of a robot at a pose: frame, anchors, cables with their lengths, platform;
and the animation of a run.

Figures are built in the figure style of :mod:`cablesim.report.plots` (Agg canvas, no pyplot).
Every view draws x, y and z to one scale.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from cablesim import checks
from cablesim.io import output
from cablesim.model.robot import CableRobot
from cablesim.report import plots

__all__ = ["animate_run", "draw_robot"]

# (elevation, azimuth) of the two views (degrees): one from the side and above, one from
# straight above.
VIEWS = ((22.0, -58.0), (90.0, -90.0))
CABLE_COLOUR = "tab:orange"
BASE_COLOUR = "navy"
PLATFORM_COLOUR = "tab:green"


def _platform_faces(points: np.ndarray) -> list[np.ndarray]:
    """Polygons of the convex hull of the platform anchors (one polygon when they are coplanar,
    none when they are one point: a point mass)."""
    centre = points.mean(axis=0)
    _, singular, basis = np.linalg.svd(points - centre)
    if singular[0] <= 1e-12 * (1.0 + float(np.abs(points).max())):
        return []
    if singular.size < 3 or singular[2] < 1e-9 * singular[0]:
        flat = (points - centre) @ basis[:2].T
        order = np.argsort(np.arctan2(flat[:, 1], flat[:, 0]))
        return [points[order]]
    from scipy.spatial import ConvexHull

    return [points[simplex] for simplex in ConvexHull(points).simplices]


def _pulley_curves(base: np.ndarray, axis: np.ndarray, radius: float, anchor: np.ndarray,
                   wrap: float) -> tuple[np.ndarray, np.ndarray]:
    """The wheel (a circle of 73 points) and the cable's arc on it, from the base anchor
    through the wrap angle: the wheel lies in the plane of the swivel axis and the platform
    anchor, its centre one radius from the axis towards the anchor."""
    reach = anchor - base
    radial = reach - (reach @ axis) * axis
    towards = radial / np.linalg.norm(radial)
    centre = base + radius * towards

    def rim(angles: np.ndarray) -> np.ndarray:
        return centre - radius * (np.cos(angles)[:, None] * towards + np.sin(angles)[:, None] * axis)

    return rim(np.linspace(0.0, 2 * np.pi, 73)), rim(np.linspace(0.0, wrap, 25))


def _frame_edges(robot: CableRobot) -> list[np.ndarray]:
    """The 12 edges of the box spanned by the base anchors and the floor z = 0."""
    low = np.minimum(robot.base_anchors.min(axis=0), [np.inf, np.inf, 0.0])
    high = robot.base_anchors.max(axis=0)
    corners = np.array([[x, y, z] for x in (low[0], high[0]) for y in (low[1], high[1])
                        for z in (low[2], high[2])])
    return [corners[[i, j]] for i in range(8) for j in range(i + 1, 8)
            if np.count_nonzero(corners[i] != corners[j]) == 1]


def _draw(ax, robot: CableRobot, q: np.ndarray, numbered: bool, moving: bool = True,
          zoom: float = 1.0, paths: list[np.ndarray] | None = None) -> None:
    """The robot at q on a 3-D axes, its cables along ``paths`` (:func:`_cables_at`, made
    here if not given); with ``moving`` False only what stays put (the frame, the base
    anchors, the view), for an animation to draw the rest frame by frame."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    rotation = robot.rotation_matrix(q)
    platform = _centre(robot, q) + robot.platform_anchors @ rotation.T  # world positions of the a_i
    base = robot.base_anchors
    for k, edge in enumerate(_frame_edges(robot)):
        ax.plot(*edge.T, color="0.55", lw=0.9, ls="--", label="frame" if k == 0 else None)
    if moving:
        _draw_moving(ax, robot, q, platform, rotation, numbered, Poly3DCollection,
                     _cables_at(robot, q) if paths is None else paths)
    ax.scatter(*base.T, marker="s", s=22, color=BASE_COLOUR, depthshade=False, label="base anchors b_i")
    low, high = view_limits(robot, platform)
    ax.set(xlim=(low[0], high[0]), ylim=(low[1], high[1]), zlim=(low[2], high[2]),
           xlabel="x (m)", ylabel="y (m)", zlabel="z (m)")
    ax.set_box_aspect(tuple(high - low), zoom=zoom)  # one scale on every axis: the robot's own shape
    ax.grid(False)
    from matplotlib.ticker import MaxNLocator

    longest = float(np.max(high - low))
    for axis, extent in zip((ax.xaxis, ax.yaxis, ax.zaxis), high - low, strict=True):
        # ticks as far apart on every axis, a short one gets fewer (no labels piled up)
        axis.set_major_locator(MaxNLocator(max(3, int(round(6 * extent / longest))), min_n_ticks=3))
    ax.tick_params(labelsize=7, pad=0)


def view_limits(robot: CableRobot, platform: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) corners of the box a view shows: the frame (base anchors down to the
    floor z = 0, pulleys included) and the platform's anchors, a margin around them of 4 %
    of the largest extent on every side."""
    edges = np.vstack(_frame_edges(robot))
    reach = robot.pulley_radii[:, None]  # a wheel lies within its radius of its anchor
    points = np.vstack([edges, platform, robot.base_anchors + reach, robot.base_anchors - reach])
    low, high = points.min(axis=0), points.max(axis=0)
    pad = 0.04 * float(np.max(high - low) or 1.0)
    return low - pad, high + pad


def _cable_paths(robot: CableRobot, q: np.ndarray, platform: np.ndarray, leave: np.ndarray
                 ) -> list[np.ndarray]:
    """Each cable's points from its platform anchor to where it leaves its base: the chord, or
    for a catenary its curve on the lengths that hold the platform at rest at q
    (:func:`cablesim.model.statics.holding_lengths`; the chord where no such lengths exist)."""
    chords = [np.stack([platform[i], leave[i]]) for i in range(robot.n_cables)]
    if not any(m.kind == "catenary" for m in robot.cable_models):
        return chords
    from cablesim.model import statics

    try:
        shapes = statics.cable_shapes(robot, q, statics.holding_lengths(robot, q).lengths)
    except ValueError:
        return chords
    return [shape if model.kind == "catenary" else chord
            for shape, chord, model in zip(shapes, chords, robot.cable_models, strict=True)]


def _cables_at(robot: CableRobot, q: np.ndarray) -> list[np.ndarray]:
    """:func:`_cable_paths` at q: once per figure, its views share it (a catenary's holding
    lengths are a Newton solve)."""
    platform = _centre(robot, q) + robot.platform_anchors @ robot.rotation_matrix(q).T
    return _cable_paths(robot, q, platform, platform + robot.cable_vectors(q))


def _draw_moving(ax, robot: CableRobot, q: np.ndarray, platform: np.ndarray, rotation: np.ndarray,
                 numbered: bool, Poly3DCollection, paths: list[np.ndarray]) -> None:
    base = robot.base_anchors
    faces = _platform_faces(platform)
    if faces:
        ax.add_collection3d(Poly3DCollection(faces, facecolor=PLATFORM_COLOUR, edgecolor="darkgreen",
                                             alpha=0.35, lw=0.8))
    leave = platform + robot.cable_vectors(q)  # where each cable leaves its base anchor or pulley
    wraps = robot.pulley_wrap_angles(q)
    first_pulley = int(np.argmax(robot.pulley_radii > 0))
    for i, points in enumerate(paths):
        ax.plot(*points.T, color=CABLE_COLOUR, lw=1.4, label="cables" if i == 0 else None)
        if robot.pulley_radii[i] > 0:
            wheel, arc = _pulley_curves(base[i], robot.pulley_axes[i], robot.pulley_radii[i],
                                        platform[i], wraps[i])
            ax.plot(*wheel.T, color="0.35", lw=0.8, label="pulleys" if i == first_pulley else None)
            ax.plot(*arc.T, color=CABLE_COLOUR, lw=1.8)
        if numbered:
            # Numbers on the cables (two thirds of the way out, where they pile up less),
            # the lengths in the figure's table.
            where = platform[i] + 0.65 * (leave[i] - platform[i])
            ax.text(*where, f"{i + 1}", fontsize=7, color="saddlebrown")
    # One label per place: anchors stacked above each other (seen from above) share it.
    places: dict[tuple[float, float, float], list[int]] = {}
    for i, point in enumerate(base):
        key = tuple(np.round(point if numbered else [*point[:2], 0.0], 6))
        places.setdefault(key, []).append(i + 1)
    for numbers in places.values():
        point = base[numbers[0] - 1]
        ax.text(*point, " " + ", ".join(map(str, numbers)), fontsize=7, color=BASE_COLOUR)
    ax.scatter(*platform.T, marker="o", s=14, color="darkgreen", depthshade=False,
               label="platform anchors a_i" if robot.pattern.has_orientation else "the point mass")
    if robot.pattern.has_orientation:  # a point mass has no body frame to draw
        size = 0.25 * float(np.max(np.ptp(platform, axis=0)) or 0.2) + 0.1
        for axis, colour in zip(rotation.T, ("red", "green", "blue"), strict=True):  # body frame at C
            ax.quiver(*_centre(robot, q), *(size * axis), color=colour, lw=1.2, arrow_length_ratio=0.25)


def _hull_2d(points: np.ndarray) -> np.ndarray:
    """The convex hull (counter-clockwise) of 2-D points (k, 2): the platform seen from above."""
    ordered = sorted(map(tuple, np.round(points, 12)))
    if len(ordered) < 3:
        return np.array(ordered)

    def half(sequence: list) -> list:
        chain: list = []
        for p in sequence:
            while len(chain) >= 2 and ((chain[-1][0] - chain[-2][0]) * (p[1] - chain[-2][1])
                                       - (chain[-1][1] - chain[-2][1]) * (p[0] - chain[-2][0])) <= 0:
                chain.pop()
            chain.append(p)
        return chain

    return np.array(half(ordered)[:-1] + half(ordered[::-1])[:-1])


def _centre(robot: CableRobot, q: np.ndarray) -> np.ndarray:
    """The position (3,) of the platform's reference point at the robot's pose q."""
    return robot.pattern.embed_pose(q)[:3]


def _draw_plan(ax, robot: CableRobot, q: np.ndarray, plane: tuple[int, int] = (0, 1),
               paths: list[np.ndarray] | None = None) -> None:
    """The robot at q seen along the normal of ``plane`` (its two world axes) on a 2-D axes, to
    one scale: from straight above (x, y), or a planar robot in its own plane (x, z)."""
    from matplotlib.patches import Polygon

    dims = list(plane)
    rotation = robot.rotation_matrix(q)
    centre = _centre(robot, q)
    platform = centre + robot.platform_anchors @ rotation.T
    base = robot.base_anchors
    for k, edge in enumerate(_frame_edges(robot)):
        ax.plot(*edge[:, dims].T, color="0.55", lw=0.9, ls="--", label="frame" if k == 0 else None)
    wraps = robot.pulley_wrap_angles(q)
    for i, points in enumerate(_cables_at(robot, q) if paths is None else paths):
        ax.plot(*points[:, dims].T, color=CABLE_COLOUR, lw=1.4, label="cables" if i == 0 else None)
        if robot.pulley_radii[i] > 0:
            wheel, arc = _pulley_curves(base[i], robot.pulley_axes[i], robot.pulley_radii[i],
                                        platform[i], wraps[i])
            ax.plot(*wheel[:, dims].T, color="0.35", lw=0.8)
            ax.plot(*arc[:, dims].T, color=CABLE_COLOUR, lw=1.8)
    ax.add_patch(Polygon(_hull_2d(platform[:, dims]), closed=True, facecolor=PLATFORM_COLOUR,
                         edgecolor="darkgreen", alpha=0.35, lw=0.8))
    ax.scatter(*base[:, dims].T, marker="s", s=22, color=BASE_COLOUR, zorder=3,
               label="base anchors b_i")
    ax.scatter(*platform[:, dims].T, marker="o", s=14, color="darkgreen", zorder=3,
               label="platform anchors a_i" if robot.pattern.has_orientation else "the point mass")
    places: dict[tuple[float, float], list[int]] = {}
    for i, point in enumerate(base):  # anchors stacked along the line of sight share one label
        places.setdefault(tuple(np.round(point[dims], 6)), []).append(i + 1)
    for numbers in places.values():
        ax.annotate(", ".join(map(str, numbers)), base[numbers[0] - 1, dims], textcoords="offset points",
                    xytext=(4, 3), fontsize=7, color=BASE_COLOUR)
    if robot.pattern.has_orientation:
        size = 0.25 * float(np.max(np.ptp(platform, axis=0)) or 0.2) + 0.1
        colours = ("red", "green", "blue")
        for k in dims:  # the body axes along the plane's world axes' directions
            axis = rotation[:, k]
            ax.annotate("", centre[dims] + size * axis[dims], centre[dims],
                        arrowprops={"arrowstyle": "->", "color": colours[k], "lw": 1.2})
    low, high = view_limits(robot, platform)
    names = "xyz"
    ax.set(xlim=(low[dims[0]], high[dims[0]]), ylim=(low[dims[1]], high[dims[1]]),
           xlabel=f"{names[dims[0]]} (m)", ylabel=f"{names[dims[1]]} (m)", aspect="equal")


@plots.styled
def draw_robot(robot: CableRobot, q: ArrayLike, path: str | Path, title: str | None = None) -> Path:
    """A PNG of the robot at pose q (6,): a view from the side and above (3-D) and one from
    straight above (a plan), each to one scale on every axis, of the frame (the box of the
    base anchors down to the floor), base anchors, cables (numbered in the side view; their
    lengths in a table beside; a catenary as its curve on the lengths that hold the platform at
    q), the platform (the hull of its anchors) and its body axes at C (x red, y green, z
    blue). A robot of another motion pattern takes its own q (k,): a planar one is drawn in its
    x-z plane alone, a point mass as its point (no body axes). Returns the file's path."""
    from matplotlib.layout_engine import ConstrainedLayoutEngine
    from matplotlib.lines import Line2D

    shape = robot.pattern
    pose = checks.finite_array("q", q)
    if pose.shape != (shape.dof,):
        raise ValueError(f"q must be one pose {shape.describe_pose()} of shape ({shape.dof},), got "
                         f"{pose.shape}")
    if 1 not in shape.pose_axes:  # planar: its own plane, to one scale
        return _draw_planar(robot, pose, path, title)
    figure = plots.new_figure((13.0, 6.0))
    engine = figure.get_layout_engine()
    assert isinstance(engine, ConstrainedLayoutEngine)
    engine.set(wspace=0.12)  # room for the side view's z label, which the layout does not see
    grid = figure.add_gridspec(1, 3, width_ratios=(1.25, 1.0, 0.22))
    side = figure.add_subplot(grid[0, 0], projection="3d")
    side.set_proj_type("persp")
    paths = _cables_at(robot, pose)
    _draw(side, robot, pose, numbered=True, paths=paths)
    side.view_init(elev=VIEWS[0][0], azim=VIEWS[0][1])
    side.set_title("from the side, cables numbered")
    plan = figure.add_subplot(grid[0, 1])
    _draw_plan(plan, robot, pose, paths=paths)
    plan.set_title("from above")
    table = figure.add_subplot(grid[0, 2])
    table.axis("off")
    lengths = robot.cable_lengths(pose)
    rows = "\n".join(f"l{i + 1} = {v:.4f} m" for i, v in enumerate(lengths))
    table.text(0.0, 0.5, "cable lengths\n" + rows,
               ha="left", va="center", fontsize=8.5, family="monospace", color="saddlebrown",
               transform=table.transAxes)
    handles, labels = side.get_legend_handles_labels()
    names = ["body x", "body y", "body z"] if shape.has_orientation else []  # a point mass has no body axes
    axes = [Line2D([], [], color=c, lw=1.2) for c in ("red", "green", "blue")[:len(names)]]
    plots.legend_outside(figure, [*handles, *axes], [*labels, *names], ncols=len(labels) + len(axes))
    figure.suptitle(title or f"{robot.name} at {_pose_text(robot, pose)}")
    return plots.save(figure, path)


def _pose_text(robot: CableRobot, pose: np.ndarray) -> str:
    """The pose as a title names it: c and Θ for 3R3T, the pattern's coordinates otherwise."""
    shape = robot.pattern
    if shape.spatial:
        return f"c = {pose[:3].round(3).tolist()} m, Θ = {np.degrees(pose[3:]).round(2).tolist()}°"
    values = [round(float(np.degrees(v)), 2) if i in shape.angle_indices else round(float(v), 3)
              for i, v in enumerate(pose)]
    units = "m, degrees" if shape.angle_indices else "m"
    return f"{shape.describe_pose()} = {values} ({units})"


def _draw_planar(robot: CableRobot, pose: np.ndarray, path: str | Path, title: str | None) -> Path:
    """A planar robot (2T, 1R2T) at its pose in its vertical x-z plane, with the lengths."""
    figure = plots.new_figure((9.5, 6.0))
    grid = figure.add_gridspec(1, 2, width_ratios=(1.0, 0.3))
    view = figure.add_subplot(grid[0, 0])
    _draw_plan(view, robot, pose, plane=(0, 2))
    view.set_title(f"in its plane ({robot.pattern.name}: {robot.pattern.summary})", fontsize=9)
    table = figure.add_subplot(grid[0, 1])
    table.axis("off")
    rows = "\n".join(f"l{i + 1} = {v:.4f} m" for i, v in enumerate(robot.cable_lengths(pose)))
    table.text(0.0, 0.5, "cable lengths\n" + rows, ha="left", va="center", fontsize=8.5, family="monospace",
               color="saddlebrown", transform=table.transAxes)
    plots.legend_outside(figure, *view.get_legend_handles_labels(), ncols=4)
    figure.suptitle(title or f"{robot.name} at {_pose_text(robot, pose)}")
    return plots.save(figure, path)


# Frames of an animation at most: a 3-D frame costs tens of milliseconds to render.
MAX_FRAMES = 100
ANIMATION_FPS = 10


@plots.styled
def can_write_mp4() -> bool:
    """Whether :func:`animate_run` can write an MP4 here (matplotlib finds ffmpeg on PATH)."""
    from matplotlib import animation

    return bool(animation.FFMpegWriter.isAvailable())


def animate_run(robot: CableRobot, times: ArrayLike, q: ArrayLike, tensions: ArrayLike,
                path: str | Path, title: str | None = None,
                progress: Callable[[float], None] | None = None) -> Path:
    """An animation of a run from the side: the platform moving, each cable coloured by
    its tension (colour bar in N over the run's range), the path of C, and the time. A
    GIF, or an MP4 when the path ends in .mp4 and ffmpeg is installed. At most
    :data:`MAX_FRAMES` frames, evenly spaced in time; ``progress`` is told the fraction of
    frames rendered. Returns the file's path.

    What stays put (frame, anchors, path, colour bar, title) is rendered once; each frame
    restores that image and draws only the cables, the platform, its centre and the clock
    onto it (blitting), then hands the pixels to the encoder: no frame redraws the figure."""
    from matplotlib import animation, cm, colormaps, colors
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    t = checks.finite_array("times", times)
    poses = checks.vector_or_batch("q", q, 6, "one pose per sample")
    u = checks.finite_array("tensions", tensions)
    if poses.ndim != 2 or t.shape != (len(poses),) or u.shape != (len(poses), robot.n_cables):
        raise ValueError(f"times (K,), q (K, 6) and tensions (K, {robot.n_cables}) must describe the "
                         f"same samples, got {t.shape}, {poses.shape}, {u.shape}")
    path = Path(path)
    if path.suffix == ".mp4":
        if not animation.FFMpegWriter.isAvailable():
            raise ValueError(f"{path.name}: writing MP4 needs ffmpeg, which is not installed; use .gif")
    elif path.suffix != ".gif":
        raise ValueError(f"an animation is a .gif or .mp4 file, got {path.name!r}")
    frames = np.unique(np.linspace(0, len(t) - 1, min(MAX_FRAMES, len(t))).round().astype(int))

    figure = plots.new_figure((7.5, 6.5), dpi=ANIMATION_DPI)
    ax = figure.add_subplot(projection="3d")
    _draw(ax, robot, poses[0], numbered=False, moving=False)
    ax.view_init(elev=VIEWS[0][0], azim=VIEWS[0][1])
    ax.plot(*poses[:, :3].T, color="0.6", lw=0.8)
    low, high = float(u.min()), float(u.max())
    scale = colors.Normalize(vmin=low, vmax=high if high > low else low + 1.0)
    colormap = colormaps["viridis"]
    cables = [ax.plot([], [], [], lw=2.2, animated=True)[0] for _ in range(robot.n_cables)]
    faces = _platform_faces(robot.platform_anchors)  # in the body frame
    platform = Poly3DCollection([], facecolor=PLATFORM_COLOUR, edgecolor="darkgreen", alpha=0.4, lw=0.8,
                                animated=True)
    ax.add_collection3d(platform)
    (centre,) = ax.plot([], [], [], "o", color="darkgreen", ms=4, animated=True)
    clock = ax.text2D(0.02, 0.95, "", transform=ax.transAxes, fontsize=9, animated=True)
    figure.colorbar(cm.ScalarMappable(norm=scale, cmap=colormap), ax=ax, shrink=0.6, pad=0.1,
                    label="tension (N)")  # pad: clear of the z label
    ax.set_title(title or f"{robot.name}: cables coloured by tension", fontsize=10)
    canvas = figure.canvas
    canvas.draw()  # everything but the animated artists; fixes the layout and the projection
    figure.set_layout_engine("none")
    background = canvas.copy_from_bbox(figure.bbox)  # type: ignore[attr-defined]

    def render(k: int) -> np.ndarray:
        rotation = robot.rotation_matrix(poses[k])
        anchors = poses[k, :3] + robot.platform_anchors @ rotation.T
        leave = anchors + robot.cable_vectors(poses[k])
        for i, line in enumerate(cables):
            line.set_data_3d(*np.stack([anchors[i], leave[i]]).T)
            line.set_color(colormap(scale(u[k, i])))
        platform.set_verts([poses[k, :3] + face @ rotation.T for face in faces])
        centre.set_data_3d([poses[k, 0]], [poses[k, 1]], [poses[k, 2]])
        clock.set_text(f"t = {t[k]:5.2f} s   tensions {u[k].min():.1f}..{u[k].max():.1f} N")
        canvas.restore_region(background)  # type: ignore[attr-defined]
        platform.do_3d_projection()
        for artist in (platform, *cables, centre, clock):
            ax.draw_artist(artist)
        return np.asarray(canvas.buffer_rgba())  # type: ignore[attr-defined]

    if path.suffix == ".gif":
        _write_gif(path, (render(k) for k in frames), len(frames), progress)
    else:
        _write_mp4(path, (render(k) for k in frames), len(frames), progress,
                   animation.FFMpegWriter.bin_path())
    return path


ANIMATION_DPI = 80


def _write_gif(path: Path, frames: Iterator[np.ndarray], count: int,
               progress: Callable[[float], None] | None) -> None:
    """RGBA frames as a looping GIF at :data:`ANIMATION_FPS`, each reduced to its own
    palette by the fast octree quantiser (no dithering: flat colours stay flat); written
    whole or not at all (:func:`cablesim.io.output.atomic_file`)."""
    from PIL import Image

    images = []
    for k, rgba in enumerate(frames):
        image = Image.fromarray(rgba[..., :3].copy())
        images.append(image.quantize(colors=255, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE))
        if progress is not None:
            progress((k + 1) / count)
    with output.atomic_file(path) as staging:
        images[0].save(staging, save_all=True, append_images=images[1:],
                       duration=int(round(1000 / ANIMATION_FPS)), loop=0, optimize=False)


def _write_mp4(path: Path, frames: Iterator[np.ndarray], count: int,
               progress: Callable[[float], None] | None, ffmpeg: str) -> None:
    """RGBA frames piped to ffmpeg as raw video, encoded as H.264 at :data:`ANIMATION_FPS`;
    written whole or not at all (:func:`cablesim.io.output.atomic_file`)."""
    import subprocess

    process = None
    with output.atomic_file(path) as staging:
        try:
            for k, rgba in enumerate(frames):
                if process is None:
                    height, width = rgba.shape[:2]
                    process = subprocess.Popen(
                        [ffmpeg, "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgba",
                         "-s", f"{width}x{height}", "-r", str(ANIMATION_FPS), "-i", "-",
                         "-vcodec", "libx264", "-pix_fmt", "yuv420p", str(staging)], stdin=subprocess.PIPE)
                assert process.stdin is not None
                process.stdin.write(rgba.tobytes())
                if progress is not None:
                    progress((k + 1) / count)
        finally:
            if process is not None:
                assert process.stdin is not None
                process.stdin.close()
                if process.wait() != 0:
                    raise ValueError(f"{path.name}: ffmpeg failed (exit status {process.returncode})")
