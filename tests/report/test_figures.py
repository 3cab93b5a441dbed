"""The figures every command writes, inspected as matplotlib Figure objects after they are
drawn: every line named by a legend, no legend over a label, units on every axis, no tick
offsets or multipliers, counts on whole numbers, notes inside their axes, colour bars no
taller than their plot, geometry at one scale; and what makes them fast (no figure work
with --no-figures, a start-up that imports only its command, an animation that never
redraws its figure)."""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.figure import Figure

from cablesim.cli import COMMANDS, main, parser
from cablesim.cli.simulate import run_one
from cablesim.io import robot_file
from cablesim.report import plots, scene
from cablesim.report.workspace import write_workspace_report

# Axis labels that are counts or categories, which have no unit.
UNITLESS = ("runs", "cable", "parameter", "controller")
COUNTS = ("runs",)  # axes of whole numbers: no tick at 0.5 of a run


@pytest.fixture
def saved(monkeypatch):
    """Every Figure saved while the test runs, in order (whatever module saves it)."""
    figures: list[Figure] = []
    original = Figure.savefig

    def keep(self, *args, **kwargs):
        figures.append(self)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", keep)
    return figures


def _all_axes(figure: Figure) -> list:
    """The figure's axes and their insets (a colour bar on an inset is one)."""
    return [*figure.axes, *(child for ax in figure.axes for child in ax.child_axes)]


def _is_3d(ax) -> bool:
    return ax.name == "3d"


def _is_colourbar(ax) -> bool:
    return hasattr(ax, "_colorbar")


def _constant(line) -> bool:
    """A reference line (axhline, axvline, a limit): not a curve a legend must name."""
    x, y = (np.asarray(v, dtype=float) for v in line.get_data())
    return x.size < 2 or np.ptp(y) == 0 or np.ptp(x) == 0


def _style(line) -> tuple:
    from matplotlib.colors import to_rgba

    return to_rgba(line.get_color()), line.get_linestyle()


def _legend_styles(figure: Figure, ax) -> set:
    """The styles of the lines the figure's legends and the axes' own name, an error bar's
    data line among them (its legend handle is the bars' LineCollection)."""
    from matplotlib.container import ErrorbarContainer
    from matplotlib.lines import Line2D

    legends = [*figure.legends, *([ax.get_legend()] if ax.get_legend() else [])]
    named = {text.get_text() for legend in legends for text in legend.get_texts()}
    bars = [c.lines[0] for a in figure.axes for c in a.containers
            if isinstance(c, ErrorbarContainer) and c.get_label() in named and c.lines[0]]
    return {_style(handle) for legend in legends for handle in legend.legend_handles
            if isinstance(handle, Line2D)} | {_style(line) for line in bars}


def _texts(figure: Figure, renderer) -> list[tuple[str, object]]:
    """(what, bounding box) of every label, tick label and title of the figure."""
    found = []
    for ax in _all_axes(figure):
        if not ax.get_visible() or not ax.axison:
            continue
        axes = (ax.xaxis, ax.yaxis, *((ax.zaxis,) if _is_3d(ax) else ()))
        for axis in axes:
            if axis.label.get_text():
                found.append((f"label {axis.label.get_text()!r}", axis.label.get_window_extent(renderer)))
            for tick in axis.get_ticklabels():
                if tick.get_visible() and tick.get_text():
                    found.append((f"tick {tick.get_text()!r}", tick.get_window_extent(renderer)))
        for title in (ax.title, ax._left_title, ax._right_title):
            if title.get_text():
                found.append((f"title {title.get_text()!r}", title.get_window_extent(renderer)))
    if figure._suptitle is not None and figure._suptitle.get_text():
        found.append(("suptitle", figure._suptitle.get_window_extent(renderer)))
    return found


def check_figure(figure: Figure, name: str = "") -> None:
    """The standards of a figure fit for a paper, on the drawn figure."""
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    texts = _texts(figure, renderer)
    for ax in figure.axes:
        if not ax.get_visible() or not ax.axison or _is_colourbar(ax):
            continue
        where = f"{name}: axes {ax.get_title() or ax.get_ylabel()!r}"
        lines = [line for line in ax.get_lines() if not _constant(line)]
        if len(ax.get_lines()) > 1 and not _is_3d(ax):
            named = _legend_styles(figure, ax)
            unnamed = [line for line in lines if _style(line) not in named]
            assert not unnamed, f"{where}: {len(unnamed)} lines no legend names"
        box = ax.get_window_extent(renderer)
        for text in ax.texts:  # notes and annotations: inside their panel, not cut by its edge
            if text.get_visible() and text.get_text():
                extent = text.get_window_extent(renderer)
                assert box.x0 - 1 <= extent.x0 and extent.x1 <= box.x1 + 1 and box.y0 - 1 <= extent.y0 \
                    and extent.y1 <= box.y1 + 1, f"{where}: the note {text.get_text()!r} leaves the axes"
        for axis in (ax.xaxis, ax.yaxis):
            assert axis.get_offset_text().get_text() == "", f"{where}: offset {axis.get_offset_text()}"
            if axis.label.get_text() in COUNTS:
                ticks = [t for t in axis.get_majorticklocs() if _in_view(axis, t)]
                assert all(float(t).is_integer() for t in ticks), f"{where}: counts at {ticks}"
            shown = any(t.get_visible() and t.get_text() for t in axis.get_ticklabels())
            label = axis.label.get_text()
            if shown and not _categorical(axis):
                assert label, f"{where}: an axis with numbers and no label"
                assert "(" in label or label in UNITLESS, f"{where}: no unit in {label!r}"
    for legend in [*figure.legends, *(ax.get_legend() for ax in figure.axes if ax.get_legend())]:
        box = legend.get_window_extent(renderer)
        for what, extent in texts:
            assert not box.overlaps(extent), f"{name}: a legend lies over the {what}"
    plots_2d = [a for a in figure.axes if not _is_colourbar(a) and not _is_3d(a) and a.axison]
    for ax in _all_axes(figure):  # a colour bar no taller than the plot beside it
        if _is_colourbar(ax) and plots_2d:
            tallest = max(a.get_window_extent(renderer).height for a in plots_2d)
            assert ax.get_window_extent(renderer).height <= tallest + 1, f"{name}: colour bar too tall"


def _in_view(axis, value: float) -> bool:
    low, high = sorted(axis.get_view_interval())
    return low <= value <= high


def _categorical(axis) -> bool:
    """Tick labels that are names (parameters, controllers), not numbers."""
    labels = [t.get_text() for t in axis.get_ticklabels() if t.get_text()]
    number = r"[−\-+0-9.,e×^{}$\\a-z ]*[0-9⁰¹²³⁴⁵⁶⁷⁸⁹][0-9.⁰¹²³⁴⁵⁶⁷⁸⁹]*|10[⁻⁰¹²³⁴⁵⁶⁷⁸⁹]+"
    return bool(labels) and not all(re.fullmatch(number, t) for t in labels)


def _run(robot: str, estimate: str = "table2", duration: float = 1.0):
    cfg = robot_file.load(robot)
    options = argparse.Namespace(duration=duration, dt=1e-3, seed=0)
    return cfg, run_one(cfg, "adaptive", estimate, options, "x")


def _run_figures(cfg, result, tmp_path) -> list[tuple[str, object]]:
    return [
        ("tracking", lambda: plots.tracking([result], ["adaptive"], tmp_path / "t.png", "tracking")),
        ("errors", lambda: plots.errors([result], ["adaptive"], tmp_path / "e.png", "errors")),
        ("tensions", lambda: plots.tensions(result, tmp_path / "u.png", "tensions",
                                            (cfg.robot.tension_min, cfg.robot.tension_max))),
        ("estimates", lambda: plots.estimates(result, cfg.robot.params, tmp_path / "m.png", "estimates")),
    ]


@pytest.mark.compiler
@pytest.mark.parametrize("robot,estimate", [("default", "table2"), ("default", "table1"), ("fast", "table2"),
                                            ("cogiro", "table2"), ("suspended8", "table2")])
def test_the_figures_of_a_run_are_fit_for_a_paper(robot, estimate, saved, tmp_path):
    """Every line named (the angle panels too), units everywhere, no offset notation (FAST's
    z at 241.667 m, the errors of an exact run at 1e-14 m)."""
    cfg, result = _run(robot, estimate)
    for name, write in _run_figures(cfg, result, tmp_path):
        write()
        check_figure(saved[-1], f"{robot} {name}")


@pytest.mark.compiler
def test_tracking_shows_each_angle_against_its_desired_value(saved, tmp_path):
    cfg, result = _run("default")
    plots.tracking([result], ["adaptive"], tmp_path / "t.png", "tracking")
    labels = {ax.get_ylabel() for ax in saved[-1].axes}
    assert {"θ1 (°)", "θ2 (°)", "θ3 (°)", "x (m)", "y (m)", "z (m)"} <= labels
    top = next(ax for ax in saved[-1].axes if ax.get_title() == "path seen from above")
    assert top.get_aspect() == 1.0


def test_show_draws_cogiro_to_its_own_extent_at_one_scale(saved, tmp_path):
    """CoGiRo's frame is 15 × 11 × 5.4 m: its z axis spans the frame, not −4 … 10 m, and the
    side view's labels do not run into the plan's."""
    cfg = robot_file.load("cogiro")
    q = cfg.trajectory.evaluate(0.0)[0]
    scene.draw_robot(cfg.robot, q, tmp_path / "robot.png")
    figure = saved[-1]
    check_figure(figure, "show cogiro")
    side = next(ax for ax in figure.axes if _is_3d(ax))
    top = float(cfg.robot.base_anchors[:, 2].max())
    low, high = side.get_zlim()
    assert -0.05 * 15.0 <= low <= 0.0 and top <= high <= top + 0.05 * 15.0  # was −4 … 10 m
    spans = np.array([np.ptp(side.get_xlim()), np.ptp(side.get_ylim()), np.ptp(side.get_zlim())])
    aspect = np.asarray(side.get_box_aspect())
    assert aspect / aspect[0] == pytest.approx(spans / spans[0], rel=1e-6)  # one scale
    plan = next(ax for ax in figure.axes if ax.get_title() == "from above")
    assert plan.get_aspect() == 1.0
    renderer = figure.canvas.get_renderer()
    side_texts = [side.zaxis.label, side.yaxis.label, *side.zaxis.get_ticklabels()]
    for text in side_texts:
        assert not text.get_window_extent(renderer).overlaps(plan.yaxis.label.get_window_extent(renderer))


@pytest.mark.parametrize("robot", ["cogiro", "fast"])
def test_workspace_slices_are_fit_for_a_paper(robot, saved, tmp_path):
    """Colour bar as tall as the plot, legend clear of the x label, equal scales, and the
    slice's level as it is (FAST's z = 241.667 m, not 242), for the margin's slices and the
    map of the robot's method's tensions."""
    cfg = robot_file.load(robot)
    summary = write_workspace_report(cfg, tmp_path, resolution=4, trajectory=True)
    assert summary["figures"] == ["workspace_xy.png", "tensions_xy.png", "workspace_xz.png",
                                  "workspace_yz.png"]
    assert len(saved) == 4
    levels = np.load(tmp_path / "workspace.npz")
    for figure, name in zip(saved, summary["figures"], strict=True):
        plane = name.removesuffix(".png").split("_")[1]
        check_figure(figure, f"{robot} {name}")
        plot = next(ax for ax in figure.axes if not _is_colourbar(ax))
        assert plot.get_aspect() == 1.0
        level = float(levels[f"slice_{plane}_level"])
        assert f"= {level:.6g} m" in plot.get_title()
        renderer = figure.canvas.get_renderer()
        bar = next(ax for ax in _all_axes(figure) if _is_colourbar(ax))
        assert bar.get_window_extent(renderer).height <= plot.get_window_extent(renderer).height + 1


def test_sensitivity_axes_name_the_field_and_its_unit(saved, tmp_path):
    from cablesim.report import sweep as sweep_report

    noise = "sensors.pose_noise_std.0"
    vary = [SimpleNamespace(path=noise, also=("sensors.pose_noise_std.1", "sensors.pose_noise_std.2")),
            SimpleNamespace(path="events.0.mass", also=())]
    rng = np.random.default_rng(0)
    rows = [{"controller": c, "status": "ok", noise: rng.uniform(0, 1e-3),
             "events.0.mass": rng.uniform(0, 10), "final_position_error_m": rng.uniform(1e-6, 1e-2),
             "rms_position_error_m": rng.uniform(1e-6, 1e-2), "mass_convergence_time_s": rng.uniform(0, 1),
             "min_tension_N": rng.uniform(1, 10)}
            for c in ("adaptive", "slotine-li") for _ in range(40)]
    spec = SimpleNamespace(vary=vary, controllers=["adaptive", "slotine-li"], runs=40, duration=10.0,
                           estimate="table2", seed=1)
    sweep_report.sensitivity(SimpleNamespace(spec=spec, rows=rows), tmp_path / "sensitivity.png")
    figure = saved[-1]
    check_figure(figure, "sensitivity")
    labels = {ax.get_xlabel() for ax in figure.axes}
    assert labels == {"pose noise σ x, y, z (m)", "payload mass (kg)"}


def test_field_labels():
    from cablesim.report.sweep import field_label

    assert field_label("cables.2.base_anchor.0") == "cable 3 base anchor x (m)"
    assert field_label("platform.inertia.xy") == "platform I_xy (kg·m²)"
    assert field_label("sensors.pose_noise_std.4") == "pose noise σ θ2 (°)"
    assert field_label("no.such.field") == "no.such.field"


FIGURE_COMMANDS = ("reproduce", "simulate", "workspace", "retime", "show", "excite", "identify", "calibrate",
                   "sweep", "design")


@pytest.mark.parametrize("command", FIGURE_COMMANDS)
def test_every_command_that_writes_figures_takes_no_figures(command):
    p = parser(only=command)
    sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction)).choices[command]
    assert "--no-figures" in sub._option_string_actions
    assert sub._option_string_actions["--no-figures"].dest == "figures"


@pytest.mark.compiler
@pytest.mark.parametrize("args", [["simulate", "--controller", "adaptive", "--duration", "0.2"], ["show"],
                                  ["workspace", "--resolution", "3"], ["reproduce", "--duration", "0.1"],
                                  ["retime", "--grid", "50"]])
def test_no_figures_writes_no_figure(args, saved, tmp_path):
    import json

    out = tmp_path / "out"
    assert main([*args, "--no-figures", "--out", str(out)]) == 0
    assert saved == [] and not list(out.glob("*.png"))
    assert json.loads((out / "summary.json").read_text())["figures"] == []


def _imported_by(argv: list[str]) -> set[str]:
    code = (f"import sys\nfrom cablesim.cli import main\ntry:\n    main({argv!r})\nexcept SystemExit:\n"
            "    pass\nprint(' '.join(sorted(sys.modules)))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return set(done.stdout.splitlines()[-1].split())


def test_version_and_robots_import_only_what_they_need():
    """`--version` needs no NumPy; `robots` no SciPy, matplotlib or controllers."""
    version = _imported_by(["--version"])
    assert "numpy" not in version and "cablesim.io.robot_file" not in version
    robots = _imported_by(["robots"])
    assert not {"scipy", "matplotlib", "cablesim.control.laws", "cablesim.sim.simulator"} & robots
    assert set(COMMANDS) >= {"robots", "simulate"}


@pytest.mark.compiler
def test_animation_renders_its_figure_once(monkeypatch, tmp_path):
    """Frames are blitted onto one rendered background: a full draw per frame made 100
    frames take over a minute."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    draws = []
    original = FigureCanvasAgg.draw

    def counted(self, *args, **kwargs):
        draws.append(1)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(FigureCanvasAgg, "draw", counted)
    cfg, result = _run("default", duration=0.5)
    path = scene.animate_run(cfg.robot, result.times[:30], result.q[:30], result.tensions[:30],
                             tmp_path / "run.gif")
    assert len(draws) == 1
    with Image.open(path) as gif:
        assert gif.n_frames == 30 and gif.size == (600, 520)


def test_thinning_keeps_what_the_pixels_show():
    """A 10,001-point line is drawn from a few thousand points, its ends, peaks and dips
    among them; short lines and lines with markers are left alone."""
    from matplotlib.lines import Line2D

    t = np.linspace(0.0, 10.0, 10_001)
    y = np.sin(3 * t) * np.exp(-t / 5)
    y[1234] = 7.0  # a one-sample spike
    line = Line2D(t, y)
    plots.thin(line)
    x_kept, y_kept = line.get_data()
    assert len(x_kept) <= 5 * plots.THIN_BUCKETS + 2 and len(x_kept) < len(t) / 2
    assert x_kept[0] == t[0] and x_kept[-1] == t[-1] and np.all(np.diff(x_kept) > 0)
    assert y_kept.max() == 7.0 and y_kept.min() == y.min()
    short, marked = Line2D(t[:100], y[:100]), Line2D(t, y, marker="o")
    plots.thin(short)
    plots.thin(marked)
    assert len(short.get_xdata()) == 100 and len(marked.get_xdata()) == len(t)


def test_calibration_residuals_within_a_decade_are_bars_from_zero(saved, tmp_path):
    """Residuals all near the noise (100 µm): a log axis showed no decade, only labels like
    1.004×10⁻⁴; the bars start at 0 in µm instead, the legend below them."""
    from cablesim.cli.calibrate import plot_residuals

    result = SimpleNamespace(rms_per_cable=lambda after=True: np.full(6, 1.0e-4 if after else 1.004e-4))
    plot_residuals(result, tmp_path / "residuals.png", "calibration")
    figure = saved[-1]
    check_figure(figure, "residuals")
    ax = figure.axes[0]
    assert ax.get_yscale() == "linear" and ax.get_ylim()[0] == 0.0 and "(µm)" in ax.get_ylabel()


def test_decades_are_plain_text():
    assert [plots.decade(v) for v in (1e-12, 1e-2, 1.0, 10.0, 1e3, 2e-3, 0.0)] == [
        "10⁻¹²", "10⁻²", "10⁰", "10¹", "10³", "", ""]


def _figure_writer(path):
    def write():
        figure, ax = plots.subplots(figsize=(3.0, 2.0))
        ax.plot([0.0, 1.0], [0.0, 1.0])
        ax.set(xlabel="x (m)", ylabel="y (m)")
        return plots.save(figure, path)

    return write


def test_figures_drawn_in_parallel_come_back_in_order(tmp_path):
    paths = [tmp_path / f"f{k}.png" for k in range(5)]
    assert plots.write_all([_figure_writer(p) for p in paths]) == paths
    assert all(p.read_bytes().startswith(b"\x89PNG") for p in paths)


def test_a_figure_that_fails_in_another_process_fails_the_run(tmp_path):
    def broken():
        raise ValueError("no data for panel 3")

    writers = [_figure_writer(tmp_path / "a.png"), broken, _figure_writer(tmp_path / "c.png"), broken]
    with pytest.raises((RuntimeError, ValueError), match="no data for panel 3"):
        plots.write_all(writers)


@pytest.mark.parametrize("robot", ["default", "suspended8"])
def test_the_excitation_figure_is_fit_for_a_paper(robot, saved, tmp_path, monkeypatch):
    from cablesim.identification import excitation

    monkeypatch.setattr(excitation, "MAX_ITERATIONS", 3)  # the figure, not the optimum
    assert main(["excite", "--robot", robot, "--duration", "10", "--out", str(tmp_path / "exc")]) == 0
    (figure,) = saved
    check_figure(figure, f"{robot} excitation")


@pytest.mark.parametrize("options", [["--robot", "default"],
                                     ["--robot", "suspended8", "--cable-speed", "1.5"]])
def test_the_retime_figure_is_fit_for_a_paper(options, saved, tmp_path):
    assert main(["retime", *options, "--grid", "200", "--out", str(tmp_path / "fast")]) == 0
    (figure,) = saved
    check_figure(figure, f"{options[1]} retime")


@pytest.mark.parametrize("rotate", [True, False], ids=["identified", "inertia not identifiable"])
def test_the_identification_figures_are_fit_for_a_paper(rotate, saved, tmp_path):
    """wrench.png and parameters.png of the default robot's multisine run; without rotation
    six parameters are marked "not identifiable" (the last one was cut by the axis' edge)."""
    from samples import multisine

    from cablesim.io import datafile

    robot = robot_file.load().robot
    t, q, qd, qdd = multisine(np.random.default_rng(1), rotate=rotate)
    run = datafile.record(t, q, robot.inverse_dynamics(q, qd, qdd), noise={"tensions": 0.5}, seed=1)
    data = datafile.write_run(tmp_path / "run.csv", run)
    assert main(["identify", "--data", str(data), "--out", str(tmp_path / "ident")]) == 0
    wrench, parameters = saved
    check_figure(wrench, "identify wrench")
    check_figure(parameters, "identify parameters")


@pytest.fixture(scope="module")
def small_sweep(tmp_path_factory):
    """tests/experiments/test_sweep.py's study (runs that finish, fail, stop and are refused), its rows
    computed here one at a time."""
    from cablesim.experiments import sweep
    from cablesim.experiments.spec import load_spec
    from tests.experiments.test_sweep import STUDY, write_spec

    spec = load_spec(write_spec(tmp_path_factory.mktemp("sweep"), STUDY))
    return SimpleNamespace(spec=spec, rows=[sweep.run_row(spec, k) for k in range(spec.total_runs)])


@pytest.mark.compiler
@pytest.mark.parametrize("name", ["distributions", "failures"])
def test_the_sweep_figures_are_fit_for_a_paper(name, small_sweep, saved, tmp_path):
    from cablesim.report import sweep as sweep_report

    assert {row["status"] for row in small_sweep.rows} > {"ok", "stopped"}  # failures of some kinds
    getattr(sweep_report, name)(small_sweep, tmp_path / f"{name}.png")
    check_figure(saved[-1], name)
    if name == "failures":  # each cause whole, or cut at a word (it was cut inside "mode")
        kinds = {sweep_report.failure_kind(row) for row in small_sweep.rows if row["status"] != "ok"}
        (legend,) = saved[-1].legends
        for label in (text.get_text() for text in legend.get_texts()):
            assert label in kinds or (label.endswith(" …") and any(
                kind.startswith(label[:-2] + " ") for kind in kinds)), label


@pytest.mark.parametrize("robot, kind", [("ipanema2", "closure"), ("cogiro", "static"),
                                         ("segesta", "interference"), ("fast", "closure")])
def test_the_workspace_kind_slices_are_fit_for_a_paper(robot, kind, saved, tmp_path):
    """The slices of every kind: units, colour bar as tall as the plot, one scale, the level
    in the title (the value shown where the kind holds, pale red where it does not)."""
    from cablesim.report.kinds import write_kind_report

    summary = write_kind_report(robot_file.load(robot), tmp_path, kind, resolution=4, trajectory=True)
    assert summary["figures"] == [f"{kind}_xy.png", f"{kind}_xz.png", f"{kind}_yz.png"]
    assert len(saved) == 3
    levels = np.load(tmp_path / f"{kind}.npz")
    for figure, name in zip(saved, summary["figures"], strict=True):
        check_figure(figure, f"{robot} {name}")
        plot = next(ax for ax in figure.axes if not _is_colourbar(ax))
        assert plot.get_aspect() == 1.0
        assert f"= {float(levels[f'slice_{name[-6:-4]}_level']):.6g} m" in plot.get_title()


@pytest.mark.parametrize("spins", [5, 1])
def test_the_orientation_workspace_is_fit_for_a_paper(spins, saved, tmp_path):
    from cablesim.report.kinds import write_orientation_report

    summary = write_orientation_report(robot_file.load("ipanema2"), tmp_path, "wrench-feasible", resolution=9,
                                       spins=spins)
    assert summary["figures"] == ["orientation.png"]
    (figure,) = saved
    check_figure(figure, "ipanema2 orientation")
    panels = [ax for ax in figure.axes if not _is_colourbar(ax)]
    assert len(panels) == spins and all(ax.get_aspect() == 1.0 for ax in panels)
