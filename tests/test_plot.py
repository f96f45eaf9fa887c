"""bomac.plot on plants of the tests' own: one signature shape
``f(result, case=None, *, ax=None, ...)``, labels from the plant's own names
and units, a stopped run marked where it stopped, and the sweep heatmap's
diverged markers on their cells."""

import ast
import inspect
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from matplotlib.figure import Figure

import bomac
import bomac.plot
import bomac.turbofan.figures
from builders import tank_design, tank_plant

DT = 0.01


def _tank(Lambda=None):
    """The tests' tank with names, units and trims of its own, and its design."""
    plant = tank_plant(
        Lambda=Lambda,
        output_names=["level", "temperature"],
        output_units=["mm", "degC"],
        output_trim=[400.0, 60.0],
        output_scale=[50.0, 20.0],
        input_names=["pump", "heater"],
        input_units=["l/min", "kW"],
        input_scale=[10.0, 2.0],
    )
    return plant, tank_design()


@pytest.fixture(scope="module")
def tank():
    plant, design = _tank()
    t, r = bomac.commands.step(dt=DT, t_end=4.0, t_step=0.5, amplitude=[0.1, -0.05])
    case = bomac.Case(plant=plant, controller=bomac.Bomac(**design), dt=DT, t=t, r=r, name="tank")
    return case, case.simulate()


@pytest.fixture(scope="module")
def stopped():
    """A run that diverged (the input effectiveness reversed): its partial result."""
    plant, design = _tank(Lambda=-3.0)
    _, r = bomac.commands.step(dt=DT, t_end=20.0, t_step=0.1, amplitude=[0.1, -0.05])
    with pytest.raises(bomac.SimulationDiverged) as info:
        bomac.simulate(plant, bomac.Fixed(**design), r, dt=DT)
    return info.value.result


def test_every_run_figure_takes_result_then_case_positionally(tank):
    case, res = tank
    for f, panels in (
        (bomac.plot.response, 4),
        (bomac.plot.actuators, 2),
        (bomac.plot.adaptation, 6),
        (bomac.plot.comparison, 4),
    ):
        assert len(f(res, case).axes) == panels, f.__name__
        assert len(f(res).axes) == panels, f.__name__  # the case is optional
        params = list(inspect.signature(f).parameters.values())
        assert [p.name for p in params[:3]] == [params[0].name, "case", "ax"]
        assert params[1].default is None and params[2].kind is inspect.Parameter.KEYWORD_ONLY


def test_axes_go_in_ax_and_a_positional_axes_says_so(tank):
    case, res = tank
    fig = Figure()
    axes = fig.subplots(3, 2)
    assert bomac.plot.adaptation(res, case, ax=axes) is fig
    with pytest.raises(TypeError, match="ax="):
        bomac.plot.adaptation(res, axes)
    fig2 = Figure()
    assert bomac.plot.response(res, ax=fig2.subplots(2, 1), output="temperature") is fig2


def test_figures_use_the_plants_own_names_and_units(tank):
    case, res = tank
    fig = bomac.plot.response(res, case)
    assert [a.get_ylabel() for a in fig.axes[:2]] == ["level (mm)", "temperature (degC)"]
    top = fig.axes[0]
    command = next(ln for ln in top.get_lines() if ln.get_label() == "command")
    np.testing.assert_allclose(command.get_ydata(), 400.0 + 50.0 * res.r[:, 0])
    labels = [a.get_ylabel() for a in bomac.plot.actuators(res, case).axes]
    assert labels == ["pump (l/min)", "heater (kW)"]


def test_the_actuator_reference_uses_the_cases_own_actuator(tank):
    case, res = tank
    top = bomac.plot.response(res, case).axes[0]
    (line,) = [ln for ln in top.get_lines() if ln.get_label() == "actuator reference"]
    expect = bomac.plot.actuator_reference(res.t, res.r, 0.3, -20.0)  # the controller's ε, M
    np.testing.assert_allclose(line.get_ydata(), 400.0 + 50.0 * expect[:, 0])
    # A result alone has no controller to take ε, M from: no actuator reference.
    bare = bomac.plot.response(res).axes[0]
    assert "actuator reference" not in [ln.get_label() for ln in bare.get_lines()]


def test_the_generic_plot_module_does_not_import_the_papers_preset():
    tree = ast.parse(Path(bomac.plot.__file__).read_text())
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            imported.add(node.module or "")
            imported.update(a.name for a in node.names)
        elif isinstance(node, ast.Import):
            imported.update(a.name for a in node.names)
    assert not {"presets", "bomac.turbofan.presets", "turbofan_model"} & imported
    for name in ("response", "actuators", "adaptation", "comparison", "monitored"):
        doc = getattr(bomac.plot, name).__doc__
        assert "TurbofanCase" not in doc and "ΔN" not in doc and "kg/s" not in doc, name


def test_comparison_takes_a_sequence_labelled_from_each_result_or_a_mapping(tank):
    case, res = tank
    plant, design = _tank()
    other = bomac.simulate(plant, bomac.Fixed(**design), case.r, dt=DT)
    seq = bomac.plot.comparison([res, other, other], case)
    texts = [t.get_text() for t in seq.axes[0].get_legend().get_texts()]
    assert texts == ["command", "BOMAC", "fixed gain (1)", "fixed gain (2)"]
    colours = [ln.get_color() for ln in seq.axes[0].get_lines()[1:]]
    assert len(set(colours)) == 3  # two runs of one controller get their own colours
    labelled = bomac.plot.comparison({"adaptive": res, "fixed gains": other})
    texts = [t.get_text() for t in labelled.axes[0].get_legend().get_texts()]
    assert texts == ["command", "adaptive", "fixed gains"]
    with pytest.raises(ValueError, match="results"):
        bomac.plot.comparison([])


def _stop_marks(ax, t):
    vertical = [
        ln
        for ln in ax.get_lines()
        if np.size(ln.get_xdata()) == 2 and np.allclose(ln.get_xdata(), t)
    ]
    texts = [tx.get_text() for tx in ax.texts if "stopped at t = " in tx.get_text()]
    return vertical, texts


def test_a_stopped_run_is_marked_where_it_stopped(stopped):
    t = stopped.meta["diverged_at"]
    assert stopped.meta["diverged_step"] >= 1 and stopped.meta["diverged_reason"]
    for f in (bomac.plot.response, bomac.plot.actuators, bomac.plot.adaptation,
              bomac.plot.comparison):  # fmt: skip
        ax = f(stopped).axes[0]
        vertical, texts = _stop_marks(ax, t)
        assert vertical, f.__name__
        assert len(texts) == 1, f.__name__
        assert texts[0].replace("\n", " ").startswith(f"stopped at t = {t:.4g} s: ")
        assert "divergence bound" in texts[0].replace("\n", " ")


def test_a_finished_run_has_no_stop_mark(tank):
    _, res = tank
    ax = bomac.plot.response(res).axes[0]
    assert not [tx for tx in ax.texts if "stopped" in tx.get_text()]


def test_sweep_heatmap_marks_diverged_cases_on_their_cells():
    plant, design = _tank()
    _, r = bomac.commands.step(dt=DT, t_end=20.0, t_step=0.1, amplitude=[0.1, -0.05])
    lam, eps = [-3.0, 1.0, 2.0], [0.1, 0.2, 0.5]
    sw = bomac.sweep(plant, bomac.Fixed(**design), r, DT, progress=False,
                     grid={"plant.Lambda": lam, "plant.eps": eps})  # fmt: skip
    assert sw.diverged.any() and not sw.diverged.all()
    fig = bomac.plot.sweep_heatmap(sw, "plant.Lambda", "plant.eps")
    ax = fig.axes[0]
    (marks,) = [ln for ln in ax.get_lines() if ln.get_label() == "diverged"]
    cells = set(zip(np.asarray(marks.get_xdata()).tolist(), np.asarray(marks.get_ydata()).tolist()))
    lam_i = np.searchsorted(lam, sw.params["plant.Lambda"][sw.diverged])
    eps_i = np.searchsorted(eps, sw.params["plant.eps"][sw.diverged])
    assert cells == set(zip(lam_i.tolist(), eps_i.tolist()))
    # ... which are exactly the blank (NaN) cells of the mesh.
    values = np.asarray(ax.collections[0].get_array()).reshape(len(eps), len(lam))
    assert {(j, i) for i, j in zip(*np.nonzero(np.isnan(values)))} == cells


def test_heatmaps_and_the_engine_region_accept_axes():
    fig = Figure()
    ax = fig.subplots()
    out = bomac.plot.grid_heatmap([0.0, 1.0], [1.0, 2.0], np.ones((2, 2)), "a", "b", "c", ax=ax)
    assert out is fig
    fig2 = Figure()
    axes = fig2.subplots(1, 1, squeeze=False)[0]
    out = bomac.turbofan.figures.reachable_region(
        ["slc"], N_f=np.array([0.7, 1.0]), A_8=np.array([0.9, 1.0]), ax=axes
    )
    assert out is fig2
