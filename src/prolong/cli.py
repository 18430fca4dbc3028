"""The ``prolong`` command."""

from __future__ import annotations

import json
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import numpy as np
import typer
from rich.console import Console
from rich.table import Table

from prolong._version import SCHEMA_VERSION, __version__
from prolong.errors import ConfigError, ProlongError

if TYPE_CHECKING:  # the command imports its libraries where a command uses them
    from prolong._io import OutputFolder
    from prolong.app.runner import ScenarioOutcome
    from prolong.app.scenario import Scenario

app = typer.Typer(
    name="prolong",
    help="Prognostics-based fault-tolerant control: trade bounded tracking performance "
    "for remaining useful life.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

JsonFlag = Annotated[bool, typer.Option("--json", help="Print one JSON object instead of tables.")]


def _version(value: bool) -> None:
    if value:
        typer.echo(f"prolong {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Show the version.")
    ] = False,
) -> None:
    """prolong: set-point reconfiguration MPC with a PHM supervisor."""


ScenarioArg = Annotated[
    str | None, typer.Argument(help="Scenario TOML file (default: the X-38 EMA case).")
]


def _scenario(path: str | None) -> Scenario:
    from prolong.app.scenario import default_scenario, load_scenario

    return load_scenario(path) if path else default_scenario()


def _at_precision(G: np.ndarray, A: np.ndarray) -> np.ndarray:
    """``G = -A^-1 B`` with the entries below the solve's error bound (``eps cond(A)`` times
    the column's largest) set to 0: they are round-off, not a gain (the EMA's current per
    unit set-point came out as 6.5e-12 A where the physics says 0)."""
    bound = np.finfo(float).eps * float(np.linalg.cond(A)) * np.max(np.abs(G), axis=0)
    return np.where(np.abs(G) <= bound[None, :], 0.0, G)


def _model_report(sc: Scenario) -> dict[str, Any]:
    system = sc.system
    plant = system.plant
    per_r, per_v = (_at_precision(G, plant.A) for G in plant.steady_state_gains())
    lam = plant.eigenvalues()
    rep: dict[str, Any] = {
        "schema_version": SCHEMA_VERSION,
        "model": system.description or system.name,
        "plant": system.name,
        "states": list(plant.state_names),
        "state_units": [system.unit(n) for n in plant.state_names],
        "tracked": system.roles.tracked,
        "inputs": {
            "reference": list(plant.reference_names),
            "disturbance": list(plant.disturbance_names),
        },
        "units": {n: system.unit(n) for n in system.signal_names},
        "A": plant.A.tolist(),
        "B_r": plant.B_r.tolist(),
        "B_v": plant.B_v.tolist(),
        "C": plant.C.tolist(),
        "eigenvalues": [[float(z.real), float(z.imag)] for z in lam],
        "stable": plant.is_stable(),
        "steady_state_per_setpoint": per_r[:, 0].tolist(),
        "steady_state_per_disturbance": {
            n: per_v[:, i].tolist() for i, n in enumerate(plant.disturbance_names)
        },
        "controllable": plant.is_controllable(),
        "observable": plant.is_observable(),
        "faults": [
            {"name": f.name, "model": type(f).__name__, "driver": f.driver} for f in sc.faults
        ],
    }
    return rep


def _matrix_table(title: str, M: np.ndarray, rows: list[str], cols: list[str]) -> Table:
    table = Table(title=title, title_justify="left")
    table.add_column("")
    for c in cols:
        table.add_column(c, justify="right")
    for name, row in zip(rows, M, strict=True):
        table.add_row(name, *(f"{v: .4g}" if v != 0 else "0" for v in row))
    return table


def _console() -> Console:
    return Console() if sys.stdout.isatty() else Console(width=120)


def _between(low: int, high: int | None = None) -> Any:
    """A flag's range check, one way for every numeric flag: the usage line names the flag,
    the range and the value given."""

    def check(value: int | None) -> int | None:
        if value is not None and (value < low or (high is not None and value > high)):
            span = f"in [{low:,}, {high:,}]" if high is not None else f">= {low:,}"
            given = str(value) if len(str(value)) <= 20 else str(value)[:17] + "..."
            raise typer.BadParameter(f"must be a whole number {span}; got {given}")
        return value

    return check


WorkersOption = Annotated[
    int,
    typer.Option(
        "--workers",
        callback=_between(1, os.cpu_count() or 1),
        help="Local Dask worker processes (at most the CPUs here).",
    ),
]
SchedulerOption = Annotated[
    str | None,
    typer.Option("--scheduler", help="Address of a running Dask scheduler (tcp://...)."),
]
QuietFlag = Annotated[
    bool, typer.Option("--quiet", "-q", help="No progress bar (none is shown on a pipe either).")
]


class _Progress:
    """A progress bar with ETA on stderr when it is a terminal (and not ``--quiet``);
    nothing otherwise. ``update(done, description)``."""

    def __init__(self, title: str, total: int, quiet: bool) -> None:
        self.title, self.total = title, total
        self.on = not quiet and sys.stderr.isatty()
        self._bar: Any = None

    def __enter__(self) -> _Progress:
        if self.on:
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )

            self._bar = Progress(
                TextColumn("[bold]{task.description:<20}"),
                BarColumn(),
                MofNCompleteColumn(),
                TimeElapsedColumn(),
                TextColumn("ETA"),
                TimeRemainingColumn(),
                console=Console(stderr=True),
                transient=True,
            )
            self._bar.__enter__()
            self._task = self._bar.add_task(self.title, total=self.total)
        return self

    def update(self, done: int, description: str | None = None) -> None:
        if self._bar is not None:
            kw = {} if description is None else {"description": description}
            self._bar.update(self._task, completed=done, **kw)

    def __exit__(self, *exc: object) -> None:
        if self._bar is not None:
            self._bar.__exit__(None, None, None)


def _interrupted(what: str) -> SystemExit:
    """One line on stderr for a study stopped by Ctrl-C after its partial result is out
    (raised: it leaves as exit code 130 without a second line from ``main``)."""
    typer.echo(f"prolong: interrupted: {what}", err=True)
    return SystemExit(130)


@app.command()
def model(scenario: ScenarioArg = None, as_json: JsonFlag = False) -> None:
    """Print a scenario's plant: matrices, eigenvalues, steady state, controllability."""
    rep = _model_report(_scenario(scenario))
    if as_json:
        typer.echo(json.dumps(rep, indent=2))
        return
    con = _console()
    units = rep["units"]
    states = [
        f"{s} \\[{u}]" if u else s for s, u in zip(rep["states"], rep["state_units"], strict=True)
    ]
    con.print(f"[bold]{rep['model']}[/bold]", f"x = \\[{', '.join(rep['states'])}]")
    con.print(f"tracked state: {rep['tracked']}")
    con.print(_matrix_table("A_m (5.2)", np.array(rep["A"]), states, rep["states"]))
    inputs = rep["inputs"]["reference"] + rep["inputs"]["disturbance"]
    cols = [f"{n} \\[{units.get(n, '')}]" if units.get(n) else n for n in inputs]
    B = np.hstack([np.array(rep["B_r"]), np.array(rep["B_v"]).reshape(len(states), -1)])
    con.print(_matrix_table("B_m,r | B_m,v", B, states, cols))
    eig = Table(title="Eigenvalues of A_m \\[rad/s]", title_justify="left")
    eig.add_column("real", justify="right")
    eig.add_column("imag", justify="right")
    for re, im in rep["eigenvalues"]:
        eig.add_row(f"{re:.6g}", f"{im:.6g}")
    con.print(eig)
    G = np.column_stack(
        [rep["steady_state_per_setpoint"], *rep["steady_state_per_disturbance"].values()]
    )
    con.print(
        _matrix_table(
            "Steady state (7.18): x per unit input", G, states, [f"per unit of {c}" for c in inputs]
        )
    )
    con.print(
        f"stable: {rep['stable']}   controllable (B.1): {rep['controllable']}   "
        f"observable (B.2): {rep['observable']}"
    )
    for f in rep["faults"]:
        con.print(f"fault mode {f['name']} ({f['model']}), driven by {f['driver']}")


def _fixed(value: float, scale: float) -> str:
    """Two decimals for quantities of order one and more, three significant digits below."""
    return f"{value:.2f}" if abs(scale) >= 1.0 else f"{value:.3g}"


def _print_run(outcome: ScenarioOutcome, files: list[str]) -> None:
    from prolong.simulation.labels import SignalLabels

    m = outcome.metrics
    con = _console()
    s = outcome.scenario
    system = s.system
    lab = SignalLabels.of(outcome.reconfigured, system)
    sp, sp_unit = lab.setpoint()
    driver = s.driver
    dv, d_unit = lab.scale(system.unit(driver))
    ref = s.config.reference
    sp_text = f" {sp_unit}" if sp_unit else ""
    law = s.config.supervisor.law
    rho_text = f"{s.config.mpc.rho:g}" if law == "off" else f"adapted ({law})"
    what = (
        f"{ref.kind} {ref.frequency_hz:g} Hz, {(ref.amplitude or 0.0) * sp:g}{sp_text}"
        if ref.kind == "sine"
        else ref.kind
    )
    loads = ", ".join(
        f"{n} {v * lab.scale(system.unit(n))[0]:g} {lab.scale(system.unit(n))[1]}".rstrip()
        for n, v in s.config.load.items()
    )
    con.print(
        f"[bold]Scenario[/bold] {s.source} ({system.name}): {what}, load {loads or 'none'}, "
        f"p = {s.config.mpc.horizon}, Ts = {s.config.mpc.Ts:g} s, "
        f"rho = {rho_text}, "
        f"{outcome.reconfigured.mode.value} plant, "
        f"hold {outcome.reconfigured.hold.value}, cost {s.config.mpc.cost}"
    )
    table = Table(title_justify="left")
    table.add_column("quantity", overflow="fold")
    table.add_column("nominal (Δu = 0)", justify="right")
    table.add_column("reconfigured", justify="right")
    table.add_column("limit", justify="right")
    from prolong.app.builder import build_limits

    lim = build_limits(s)  # the set-point's limits (Table 7.1)
    u = f" \\[{sp_unit}]" if sp_unit else ""
    dlim = s.config.constraints.state_max.get(driver)
    d_scale = (dlim if dlim else m.max_abs_driver_nominal) * dv  # sets the digits shown
    head = lab.head(driver)
    du_ = f" \\[{d_unit}]" if d_unit else ""
    table.add_row(
        f"RMS {head}{du_}",
        f"{m.rms_driver_nominal * dv:.3f}",
        f"{m.rms_driver_reconfigured * dv:.3f}",
        "",
    )
    table.add_row(
        f"max |{head}|{du_}",
        _fixed(m.max_abs_driver_nominal * dv, d_scale),
        _fixed(m.max_abs_driver_reconfigured * dv, d_scale),
        "" if dlim is None else f"{dlim * dv:g}",
    )
    table.add_row(
        f"max |tracking error| ({system.roles.tracked}){u}",
        _fixed(m.tracking_error_max_nominal * sp, lim.u_max * sp),
        _fixed(m.tracking_error_max * sp, lim.u_max * sp),
        "",
    )
    table.add_row(
        f"max |u|{u}",
        "",
        _fixed(m.max_abs_u * sp, lim.u_max * sp),
        f"{lim.u_max * sp:g}",
    )
    table.add_row(
        f"max |Δu|{u}",
        "0",
        _fixed(m.max_abs_delta_u * sp, lim.du_max * sp),
        f"{lim.du_max * sp:g}",
    )
    table.add_row(
        f"max |Δu change per sample|{u}",
        "0",
        _fixed(m.max_abs_delta_u_step * sp, lim.delta_max * sp),
        f"{lim.delta_max * sp:g}",
    )
    con.print(table)
    sc = outcome.reconfigured.status_counts()
    clipped = sc.pop("setpoint_clipped", 0)  # a flag beside the statuses, not one of them
    counts = ", ".join(f"{k} {v}" for k, v in sc.items())
    if clipped:
        counts += f"; set-point clipped in {clipped}"
    eta = "undefined" if m.eta is None else f"{m.eta:.3f}"
    sat = "   [red]saturated[/red]" if m.saturated else ""
    con.print(
        f"reconfiguration efficiency eta (7.4) = [bold]{eta}[/bold]{sat}   MPC steps: {counts}"
    )
    rep = outcome.constraints
    con.print(
        "every limit of \\[constraints] (Table 7.1's roles) held at every grid point"
        if rep.ok
        else f"[red]the limit {rep.worst_limit} was exceeded by {rep.violation:.3g}[/red]"
    )
    _print_rul(con, outcome)
    for f in files:
        con.print(f"wrote {f}")


def _print_rul(con: Console, outcome: ScenarioOutcome) -> None:
    s, g, m = outcome.scenario, outcome.prognostics, outcome.metrics
    faults = ", ".join(f"{f.name} ({f.driver})" for f in s.faults)
    preset = getattr(s.config.prognostics, "preset", None)  # a plant's built-in fault
    extra = f", {preset}" if preset is not None else ""
    temperatures = (getattr(f, "ambient_K", None) for f in s.faults)
    ambient = sorted({a for a in temperatures if isinstance(a, float)})
    if ambient:
        extra += ", T_a = " + ", ".join(f"{a:g}" for a in ambient) + " K"
    rul = Table(
        title=f"Remaining useful life ({faults}{extra}, |e| <= {g.driver_error_bound:.3f} x "
        f"{s.driver})",
        title_justify="left",
    )
    rul.add_column("")
    rul.add_column("nominal", justify="right")
    rul.add_column("reconfigured", justify="right")
    rows = [
        ("t_RUL(lb) \\[h]", g.t_rul_lb_nominal_h, g.t_rul_lb_reconfigured_h),
        ("t_RUL(ub) \\[h]", g.t_rul_ub_nominal_h, g.t_rul_ub_reconfigured_h),
        ("eps_RUL \\[h]", g.eps_rul_nominal_h, g.eps_rul_reconfigured_h),
    ]
    if len(outcome.modes) > 1:
        for mode in outcome.modes:
            rows.append(
                (
                    f"  {mode.name}: t_RUL(lb) \\[h]",
                    mode.t_rul_lb_nominal_h,
                    mode.t_rul_lb_reconfigured_h,
                )
            )
    for name, a, b in rows:
        rul.add_row(name, f"{a:,.0f}", f"{b:,.0f}")
    rul.add_row(
        f"mission {g.t_mission_h:,.0f} h met",
        "yes" if g.mission_met_nominal else "no",
        "yes" if g.mission_met else "no",
    )
    con.print(rul)
    law = s.config.supervisor.law
    how = "fixed" if law == "off" else f"supervisor ({law})"
    rli_ = "undefined" if g.rli is None else f"{g.rli:.3f}"
    pui_ = "undefined" if g.pui is None else f"{g.pui:.3f}"
    con.print(
        f"delta t_RUL = {g.delta_t_rul_h:,.0f} h   RLI = [bold]{rli_}[/bold]   "
        f"PUI = {pui_}   rho {how}, final {m.rho_final:.4g}"
    )


@app.command()
def run(
    scenario: ScenarioArg = None,
    as_json: JsonFlag = False,
    out: Annotated[
        str, typer.Option("--out", help="Folder for plots and results.")
    ] = "prolong-run",
    plots: Annotated[bool, typer.Option("--plots/--no-plots", help="Write the figures.")] = True,
    timeseries: Annotated[
        str,
        typer.Option(
            "--timeseries",
            help="Write timeseries.nc (NetCDF) and timeseries.csv: samples (every MPC "
            "sample), fine (every point of the simulation grid) or none.",
        ),
    ] = "samples",
) -> None:
    """Run a scenario: the nominal and the reconfigured loop side by side."""
    from prolong._io import OutputFolder, write_json
    from prolong.app.runner import run_scenario

    if timeseries not in ("samples", "fine", "none"):
        raise ConfigError(f"--timeseries must be 'samples', 'fine' or 'none'; got {timeseries!r}")
    sc = _scenario(scenario)
    folder = OutputFolder(out)
    if sc.hierarchy is not None:
        _run_hierarchy(sc, folder, as_json=as_json, plots=plots)
        return
    with folder as outdir:  # refused before the run if --out is busy or not prolong's
        outcome = run_scenario(sc)
        for w in outcome.warnings:
            typer.echo(f"prolong: warning: {w}", err=True)
        written: list[Any] = [write_json(outdir / "results.json", outcome.to_json())]
        if plots:
            written += _write_plots(outcome, outdir)
        if timeseries != "none":
            written += _write_timeseries(outcome, outdir, fine=timeseries == "fine")
        seeds = {
            "reference": sc.config.reference.seed,
            "supervisor": sc.config.supervisor.seed,
        }
        seed = getattr(sc.config.prognostics, "seed", None)  # a plant's own Monte Carlo
        if seed is not None:
            seeds["prognostics"] = seed
        folder.seal(written, scenario=sc.as_dict(), seeds=seeds)
    files = folder.final(written)
    if as_json:
        typer.echo(json.dumps({**outcome.to_json(), "files": files}, indent=2))
        return
    _print_run(outcome, files)


def _run_hierarchy(sc: Scenario, folder: OutputFolder, *, as_json: bool, plots: bool) -> None:
    """``prolong run`` on a scenario with [[channels]] or [[mission.phases]]: the three
    tiers of §4.2 (results.json as docs/hierarchy.md describes, two figures)."""
    from prolong._io import write_json
    from prolong.app.hierarchy import run_hierarchy

    with folder as outdir:
        outcome = run_hierarchy(sc)
        for w in outcome.warnings:
            typer.echo(f"prolong: warning: {w}", err=True)
        written: list[Any] = [write_json(outdir / "results.json", outcome.to_json())]
        if plots:
            from prolong.plotting import save_figure

            for kind in ("channels", "allocation"):
                written.append(str(save_figure(outcome.plot(kind), outdir / f"{kind}.png")))
        folder.seal(written, scenario=sc.as_dict(), seeds={"supervisor": sc.config.supervisor.seed})
    files = folder.final(written)
    if as_json:
        typer.echo(json.dumps({**outcome.to_json(), "files": files}, indent=2))
        return
    con = _console()
    con.print(
        f"[bold]Scenario[/bold] {sc.source}: {len(outcome.channels)} channel(s), "
        f"{len(outcome.phases)} phase(s), mission {outcome.t_mission_h:,.0f} h"
    )
    from rich.markup import escape
    from rich.table import Table

    tab = Table(title=f"level: {outcome.level}")
    for col in ("channel", "damage", "share", "t_RUL(lb) [h]", "t_RUL(ub) [h]", "mission"):
        tab.add_column(col, justify="right")
    for c in outcome.channels:
        tab.add_row(
            escape(c.name),
            f"{c.initial_damage:g}",
            f"{c.share:.3f}",
            f"{c.t_rul_lb_h:,.0f}",
            f"{c.t_rul_ub_h:,.0f}",
            "met" if c.mission_met else "missed",
        )
    con.print(tab)
    if len(outcome.phases) > 1 or outcome.scales[0] != 1.0:
        con.print(
            "phases: "
            + ", ".join(
                f"{escape(p.phase.name)} (priority {p.phase.priority}) x{a:.3f}"
                for p, a in zip(outcome.phases, outcome.scales, strict=True)
            )
        )
    if not outcome.mission_met:
        con.print(f"mission infeasible by {outcome.infeasible_by_h:,.0f} h")
    for d in outcome.decisions:
        if d.tier != "reconfiguration" or d.action == "exhausted":
            con.print(f"  t = {d.t:g} s \\[{d.tier}] {d.action}: {escape(d.reason)}")
    for f in files:
        con.print(f"  {escape(f)}")


def _write_timeseries(outcome: ScenarioOutcome, outdir: Path, *, fine: bool) -> list[str]:
    """Both loops side by side: ``timeseries.nc`` (a ``loop`` dimension) and ``timeseries.csv``
    (``nominal.<signal>``, ``reconfigured.<signal>`` columns, units in the header), on the
    simulation grid (``fine``) or at the MPC samples."""
    from prolong._io import atomic_write
    from prolong.simulation.export import loops_to_xarray, on_samples

    loops = {"nominal": outcome.nominal, "reconfigured": outcome.reconfigured}
    if not fine:
        loops = {k: on_samples(v) for k, v in loops.items()}
    attrs = {
        "scenario": outcome.scenario.source,
        "plant": outcome.scenario.system.name,
        "grid": "fine" if fine else "samples",
    }
    ds = loops_to_xarray(loops, attrs)
    nc = atomic_write(outdir / "timeseries.nc", lambda p: ds.to_netcdf(p, engine="scipy"))
    frames = []
    for name, res in loops.items():
        df = res.to_pandas()
        units = df.attrs["units"]
        df.columns = [f"{name}.{c} [{units[c]}]" if units[c] else f"{name}.{c}" for c in df.columns]
        frames.append(df)
    import pandas as pd

    table = pd.concat(frames, axis=1)
    table.index.name = "t [s]"
    csv = atomic_write(outdir / "timeseries.csv", lambda p: table.to_csv(p, float_format="%.9g"))
    return [str(nc), str(csv)]


def _write_plots(outcome: ScenarioOutcome, outdir: Path) -> list[str]:
    from pathlib import Path

    from prolong.plotting import (
        plot_adaptation,
        plot_life_consumed,
        plot_reconfiguration,
        save_figure,
    )

    sc = outcome.scenario
    from prolong.app.builder import build_limits

    lim = build_limits(sc)
    files = []
    fig = plot_reconfiguration(
        outcome.nominal,
        outcome.reconfigured,
        driver=sc.driver,
        system=sc.system,
        title=f"{Path(sc.source).name if sc.source.endswith('.toml') else sc.source}: "
        + ("eta undefined" if outcome.metrics.eta is None else f"eta = {outcome.metrics.eta:.3f}"),
        setpoint_limit=lim.u_max,
        du_limit=lim.du_max,
        driver_limit=sc.config.constraints.state_max.get(sc.driver),
    )
    files.append(str(save_figure(fig, outdir / "reconfiguration.png")))
    fig = plot_life_consumed(
        outcome.rul_nominal,
        outcome.rul_reconfigured,
        t_mission_h=outcome.prognostics.t_mission_h,
        error=outcome.prognostics.driver_error_bound,
    )
    files.append(str(save_figure(fig, outdir / "life_consumed.png")))
    if outcome.supervisor_history:
        fig = plot_adaptation(
            outcome.reconfigured,
            outcome.supervisor_history,
            system=sc.system,
            title=f"supervisor: {sc.config.supervisor.law}",
        )
        files.append(str(save_figure(fig, outdir / "adaptation.png")))
    return files


@app.command()
def mission(
    scenario: ScenarioArg = None,
    as_json: JsonFlag = False,
    missions: Annotated[
        int,
        typer.Option("--missions", callback=_between(1, 100_000), help="Paired missions to draw."),
    ] = 10,
    seed: Annotated[
        int, typer.Option("--seed", callback=_between(0), help="Seed of the draws.")
    ] = 0,
    workers: WorkersOption = 1,
    scheduler: SchedulerOption = None,
    out: Annotated[
        str, typer.Option("--out", help="Folder for mission.json, missions.nc and the plots.")
    ] = "prolong-mission",
    plots: Annotated[bool, typer.Option("--plots/--no-plots", help="Write the figures.")] = True,
    quiet: QuietFlag = False,
) -> None:
    """Whole missions, counted: drawn actuators run to failure by two time scales, without
    and with reconfiguration, the PHM estimating from noisy sensors (docs/missions.md)."""
    from prolong._io import OutputFolder, write_json
    from prolong.app.missions import run_mission_study, write_records

    sc = _scenario(scenario)
    folder = OutputFolder(out)
    with folder as outdir:
        report = run_mission_study(
            sc, missions, seed, out=out, workers=workers, scheduler=scheduler,
            progress=None if as_json or quiet else _progress(missions),
        )  # fmt: skip
        rep = report.to_json()
        written = [write_json(outdir / "mission.json", rep),
                   write_records(report, outdir / "missions.nc")]  # fmt: skip
        if plots:
            written += _mission_plots(report, outdir)
        folder.seal(written, scenario=sc.as_dict(), seeds={"missions": seed})
    files = folder.final(written)
    if as_json:
        typer.echo(json.dumps({**rep, "files": files}, indent=2))
        return
    _print_missions(rep, sc.source, files)


def _count(what: str) -> Any:
    """A one-line count on stderr (``what`` done of the total)."""

    def show(done: int, n: int) -> None:
        typer.echo(f"\rprolong: {done}/{n} {what}", err=True, nl=done == n)

    return show


def _progress(total: int) -> Any:
    """A one-line progress count on stderr (missions done of the total)."""

    def show(done: int, n: int) -> None:
        typer.echo(f"\rprolong: {done}/{n} missions", err=True, nl=done == n)

    return show if total > 1 and sys.stderr.isatty() else None


def _mission_plots(report: Any, outdir: Any) -> list[Any]:
    from prolong.plotting import save_figure

    return [
        save_figure(report.plot(name), outdir / f"{name}.png")
        for name in ("survival", "rul_cone", "health")
    ]


def _print_missions(rep: dict[str, Any], source: str, files: list[str]) -> None:
    from rich.markup import escape

    con = _console()
    con.print(
        f"[bold]{rep['missions']} missions[/bold] of {rep['t_mission_h']:,.0f} h "
        f"({escape(source)}); PHM: {rep['estimator'].replace('_', ' ')}"
    )
    for name in ("nominal", "reconfigured"):
        lo, hi = rep[f"survival_ci_{name}"]
        q = rep[f"failure_time_quantiles_{name}_h"]
        qs = ", ".join("-" if v is None else f"{v:,.0f}" for v in q)
        con.print(
            f"  {name:13s} survival {rep[f'survival_{name}']:.3f} (95 % CI {lo:.3f}-{hi:.3f}); "
            f"failure time 5/50/95 %: {qs} h"
        )
    cov = rep["rul_coverage"]
    if cov is None:
        con.print("  no failure observed: the predictions' quality is undefined")
    else:
        con.print(
            f"  RUL interval holds the true remaining life in {cov:.1%} of the predictions "
            f"(1 - 2 beta = {1 - 2 * rep['beta']:.1%})"
        )
    if rep["alpha_lambda"] is not None:
        ph = rep["prognostic_horizon_h"]
        con.print(
            f"  alpha-lambda (0.2, 0.5) met in {rep['alpha_lambda']:.1%} of the "
            f"{rep['metrics_missions']} failed missions (both arms); RA "
            f"{rep['relative_accuracy']:.3f}; PH {'-' if ph is None else f'{ph:,.0f} h'}"
        )
    if rep["damage_error_rms"] is not None:
        within = rep["damage_within_2sigma"]
        con.print(
            f"  damage estimate: RMS error {rep['damage_error_rms']:.3f}"
            + ("" if within is None else f", truth within 2 sigma in {within:.1%} of windows")
        )
    for thm in ("5_3", "5_2"):
        b = rep[f"theorem_{thm}"]
        if b is not None:
            con.print(
                f"  Theorem {thm.replace('_', '.')}: bound as printed held in "
                f"{b['printed_held']:.1%}, corrected in {b['corrected_held']:.1%} of "
                f"{b['windows']} windows"
            )
    cal = [b for b in rep["calibration"] if b["miss_below_lb"] is not None]
    if cal:
        worst = max(cal, key=lambda b: b["miss_below_lb"] - b["margin"])
        bad = sum(1 for b in cal if not b["calibrated"])
        con.print(
            f"  t_RUL(lb) above the true life: at most {worst['miss_below_lb']:.1%} of the time "
            f"(at {worst['life_fraction_low']:.0%}-{worst['life_fraction_high']:.0%} of the "
            f"life; beta {rep['beta']:.1%} + margin {worst['margin']:.1%}); "
            + ("calibrated in every tenth" if not bad else f"[yellow]beyond beta in {bad} "
               f"tenth(s) of the life[/yellow]")
            + " (nominal arm; the table in mission.json)"
        )  # fmt: skip
        above = max(cal, key=lambda b: b["miss_above_ub"])
        if above["miss_above_ub"] > rep["beta"] + above["margin"]:
            con.print(
                f"  [yellow]t_RUL(ub) below the true life {above['miss_above_ub']:.1%} of the "
                f"time at {above['life_fraction_low']:.0%}-{above['life_fraction_high']:.0%} "
                "of the life[/yellow] (beyond beta and its margin)"
            )
    err = rep["two_scale_error"]
    con.print(
        f"  two-time-scale error {'-' if err is None else f'{err:.1e}'}; "
        f"{rep['windows_per_mission']:.0f} windows per mission; "
        f"{rep['lost_samples']} lost samples, {rep['guard_fallbacks']} guard fallbacks"
    )
    con.print(f"  {rep['verdict']}")
    for w in rep["warnings"]:
        con.print(f"  [yellow]warning:[/yellow] {escape(w)}")
    for f in files:
        con.print(f"  wrote {escape(f)}")


@app.command()
def compare(
    scenario: ScenarioArg = None,
    as_json: JsonFlag = False,
    out: Annotated[
        str, typer.Option("--out", help="Folder for compare.json and front.png.")
    ] = "prolong-compare",
    workers: WorkersOption = 1,
    scheduler: SchedulerOption = None,
    plots: Annotated[bool, typer.Option("--plots/--no-plots", help="Write the figure.")] = True,
    quiet: QuietFlag = False,
    missions: Annotated[
        int,
        typer.Option(
            "--missions",
            callback=_between(0, 100_000),
            help="Also count each point's survival over this many drawn actuators' whole "
            "missions (0: not counted).",
        ),
    ] = 0,
    seed: Annotated[
        int, typer.Option("--seed", callback=_between(0), help="Seed of the drawn actuators.")
    ] = 0,
) -> None:
    """Is reconfiguration worth it? prolong against derating, a pre-filter, a fixed rho,
    and the limit any set-point policy within the limits can reach (docs/compare.md)."""
    from prolong._io import OutputFolder, write_json
    from prolong.app.compare import compare_scenario

    sc = _scenario(scenario)
    folder = OutputFolder(out)
    with folder as outdir:
        show = None if as_json or quiet or not sys.stderr.isatty() else _count("runs")
        result = compare_scenario(sc, workers=workers, scheduler=scheduler, progress=show,
                                  missions=missions, seed=seed)  # fmt: skip
        rep = result.to_json()
        written: list[Any] = [write_json(outdir / "compare.json", rep)]
        if plots:
            from prolong.plotting import save_figure

            written.append(str(save_figure(result.plot(), outdir / "front.png")))
        seeds = {"supervisor": sc.config.supervisor.seed, "missions": seed}
        folder.seal(written, scenario=sc.as_dict(), seeds=seeds)
    files = folder.final(written)
    if as_json:
        typer.echo(json.dumps({**rep, "files": files}, indent=2))
        return
    _print_compare(rep, sc.source, files)


def _print_compare(rep: dict[str, Any], source: str, files: list[str]) -> None:
    from rich.markup import escape

    con = _console()
    say = lambda text: con.print(text, soft_wrap=True)  # noqa: E731 - a pipe gets whole lines
    unit, P = rep["units"]["tracked"], rep["prolong"]
    in_unit = f" \\[{unit}]" if unit else ""
    own = "the supervisor" if P["method"] == "supervised" else f"fixed rho = {P['knob']:g}"
    say(
        f"[bold]Compare[/bold] {escape(source)}: mission {rep['t_mission_h']:,.0f} h; tracking "
        f"loss = RMS error of {rep['tracked']} against the command{in_unit}, life = "
        "t_RUL(lb)"
    )
    say(
        f"  prolong ({own}): tracking {P['tracking_rms']:.4g}{' ' + unit if unit else ''}, "
        "t_RUL(lb) "
        f"{_hours(P['t_rul_lb_h'])}, t_RUL(ub) {_hours(P['t_rul_ub_h'])}"
    )
    tab = Table(show_edge=False)
    at = f"cost{in_unit}"
    cols = ["method", "knob", "points", "in limits", "life", "tracking", at]
    if rep["missions"]:
        cols.append("alive")
    for col in cols:
        tab.add_column(col, justify="left" if col in ("method", "knob") else "right",
                       no_wrap=True)  # fmt: skip
    summary = {s["name"]: s for s in rep["summary"]}
    ratio = lambda v, held: "-" if v is None else f"{v:.1%}" + ("" if held else "*")  # noqa: E731
    for m in rep["methods"]:
        knobs = [p["knob"] for p in m["points"] if p["knob"] is not None]
        fmt = ",.0f" if m["knob"] == "t_mission_h" else ".4g"
        span = "" if len(knobs) < 2 else f" {min(knobs):{fmt}}-{max(knobs):{fmt}}"
        s = summary[m["name"]]
        mine = m["name"] == P["method"]
        cost = s["tracking_at_mission"]
        tab.add_row(
            m["name"], "-" if m["knob"] == "-" else m["knob"].replace("rms_driver_budget",
            "driver RMS") + span, str(len(m["points"])),
            f"{sum(p['limits_held'] for p in m['points'])}/{len(m['points'])}",
            "(prolong)" if mine else ratio(s["life_ratio"], s["within_limits"][0]),
            "(prolong)" if mine else ratio(s["tracking_ratio"], s["within_limits"][1]),
            "-" if cost is None else f"{cost:.4g}" + ("" if s["within_limits"][2] else "*"),
            *([_alive(m)] if rep["missions"] else []),
        )  # fmt: skip
    con.print(tab)
    say(
        "  life: its t_RUL(lb) at prolong's tracking loss, over prolong's; tracking: its "
        "tracking loss at prolong's t_RUL(lb), over prolong's; cost: its tracking loss where "
        "its t_RUL(lb) reaches the mission (-: beyond its points; *: read off points that "
        "break a limit)"
        + (
            "; alive: the marked point's drawn actuators alive at the mission's end"
            if rep["missions"]
            else ""
        )
    )
    k = rep["derate_needed"]
    if k == 1.0:
        say("  the production loop alone meets the mission (no derating needed)")
    elif k is not None:
        derate = next(m for m in rep["methods"] if m["name"] == "derate")
        hit = [p for p in derate["points"] if p["knob"] == k]
        broke = ""
        if hit and not hit[0]["limits_held"]:
            broke = escape(f" (breaks [constraints] {hit[0]['limit_broken']})")
        say(f"  the mildest derating that meets the mission: k = {k:.4f}{broke}")
    else:
        say("  no derating k in (0, 1] meets the mission")
    say(f"  {escape(rep['verdict'])}")
    for w in rep["warnings"]:
        say(f"  [yellow]warning:[/yellow] {escape(w)}")
    for f in files:
        say(f"  wrote {escape(f)}")


def _alive(m: dict[str, Any]) -> str:
    """The survival of a method's marked point (its only one, for the production loop)."""
    i = m["marked"] if m["marked"] is not None else (0 if len(m["points"]) == 1 else None)
    v = None if i is None else m["points"][i]["survival"]
    return "-" if v is None else f"{v:.0%}"


def _hours(v: float | None) -> str:
    return "inf" if v is None else f"{v:,.0f} h"


@app.command(name="export")
def export_(
    scenario: ScenarioArg = None,
    target: Annotated[
        str, typer.Option("--target", help="What to generate: c (C99, no dependencies).")
    ] = "c",
    out: Annotated[
        str, typer.Option("--out", help="Folder for the sources, headers and Makefile.")
    ] = "prolong-export",
    as_json: JsonFlag = False,
) -> None:
    """The guarded set-point MPC as dependency-free C99 for a flight computer: the step,
    its data, a Makefile, a replay and a fuzz program (docs/embedded.md)."""
    from prolong._io import OutputFolder
    from prolong.app.export import export_scenario
    from prolong.codegen.export import PRODUCTS
    from prolong.codegen.load import code_size

    sc = _scenario(scenario)
    folder = OutputFolder(out, products=PRODUCTS)  # (a make's outputs may be replaced)
    with folder as outdir:
        exported = export_scenario(sc, outdir, target=target)
        try:
            sizes: dict[str, Any] = code_size(outdir)  # compiles it, warnings as errors
        except ConfigError as exc:
            if "did not compile" in str(exc):
                raise
            sizes = {"text": None, "data": None, "ram": None}
            typer.echo(f"prolong: warning: not compiled here: {exc}", err=True)
        written = [str(outdir / name) for name in exported.files]
        folder.seal(written, scenario=sc.as_dict(), seeds={})
    files = folder.final(written)
    for note in exported.notes:
        typer.echo(f"prolong: warning: {note}", err=True)
    rep = {
        "target": target,
        "horizon": exported.horizon,
        "n_x": exported.n_x,
        "n_v": exported.n_v,
        "text_bytes": sizes["text"],
        "data_bytes": sizes["data"],
        "ram_bytes": sizes["ram"],
        "folder": str(folder.given),
        "files": files,
    }
    if as_json:
        typer.echo(json.dumps(rep, indent=2))
        return
    con = _console()
    con.print(
        f"Scenario {sc.source}: the guarded step as C99, p = {exported.horizon}, "
        f"{exported.n_x} state{'s' * (exported.n_x != 1)}, {exported.n_v} "
        f"disturbance{'s' * (exported.n_v != 1)}",
        soft_wrap=True,
    )
    if sizes["text"] is not None:
        con.print(
            f"compiled here (-O2, warnings as errors): {sizes['text']:,} bytes of code, "
            f"{sizes['data']:,} of data, {sizes['ram']:,} of RAM per controller",
            soft_wrap=True,
        )
    con.print(f"wrote {folder.given}/ ({len(files)} files): make -C {folder.given} builds "
              "libprolong_mpc.a, replay and fuzz", soft_wrap=True)  # fmt: skip


@app.command()
def feasibility(
    scenario: ScenarioArg = None,
    as_json: JsonFlag = False,
    out: Annotated[
        str | None,
        typer.Option("--out", help="Folder for the feasibility map (PNG, CSV) and results."),
    ] = None,
    quiet: QuietFlag = False,
) -> None:
    """Fig. 7.1 before any supervised run: RUL stabilizable? authority? enough life?"""
    from rich.markup import escape

    from prolong.analysis.feasibility import round_up
    from prolong.app.feasibility import feasibility as study
    from prolong.simulation.labels import SignalLabels

    sc = _scenario(scenario)
    rep = study(sc)
    data = rep.to_json()
    files: list[str] = []
    sp, sp_unit = SignalLabels.for_system(sc.system).setpoint()
    if out:
        files = _write_feasibility(sc, data, out, sp, sp_unit, quiet=quiet or as_json)
    if as_json:
        typer.echo(json.dumps({**data, "files": files}, indent=2))
        return
    con = _console()
    yes = lambda b: "yes" if b else "[red]no[/red]"  # noqa: E731
    con.print(f"[bold]Feasibility (Fig. 7.1)[/bold] of {sc.source} ({sc.system.name})")
    con.print(
        f"(a) RUL controllable: {yes(rep.rul_controllable)}   RUL observable: "
        f"{yes(rep.rul_observable)}   RUL stabilizable (Def. 4.3): {yes(rep.rul_stabilizable)}"
    )
    con.print(f"    observable (Def. 4.2): {escape(rep.observability)}")
    for r in rep.reach:
        unit = sc.system.unit(r.driver)
        con.print(
            f"    {r.fault}: |G(set-point -> {r.driver})| = {r.gain:.4g} "
            f"{unit}/{sc.system.setpoint_unit}"
            f" at the reference's frequency; du_max moves it by {r.driver_change:.4g} {unit}"
        )

    def pct(v: float | None) -> str:
        if v is None:
            return "n/a (constant reference)"
        return f"{100 * v:.1f} %" if 100 * v >= 1 else f"{100 * v:.2g} %"

    con.print(
        f"(b) authority: du_max = {pct(rep.du_authority)} of the reference amplitude, "
        f"rate_max = {pct(rep.rate_authority)} of its largest change per sample"
    )
    rli_ = "undefined" if rep.rli_max is None else f"{rep.rli_max:.3f}"
    con.print(
        f"(c) at rho high: eta = {rep.eta_high:.3f}, t_RUL(lb) {rep.t_rul_lb_nominal_h:,.0f} -> "
        f"{rep.t_rul_lb_high_h:,.0f} h (Δt_RUL max {rep.delta_t_rul_max_h:,.0f} h, RLI {rli_}); "
        f"the mission needs {rep.required_delta_t_rul_h:,.0f} h more"
    )
    verdict = (
        "[bold green]feasible[/bold green]" if rep.feasible else "[bold red]not feasible[/bold red]"
    )
    con.print(f"{verdict}: {escape(rep.reason)}")
    if rep.du_max_needed is not None:
        con.print(
            f"du_max needed {rep.held}: {round_up(rep.du_max_needed * sp):.4g} {sp_unit} "
            f"(now {rep.du_max * sp:.4g} {sp_unit}; rounded up, a run at it meets the mission)"
        )
    for w in rep.notes:
        con.print(f"note: {escape(w)}")
    for f in files:
        con.print(f"wrote {f}")


def _write_feasibility(
    sc: Any, data: dict[str, Any], out: str, sp: float, sp_unit: str, *, quiet: bool
) -> list[str]:
    """The feasibility map (CSV, PNG), ``feasibility.json`` and a manifest, as one folder."""

    from prolong._io import OutputFolder, atomic_write, write_json
    from prolong.app.feasibility import feasibility_map, map_centre
    from prolong.plotting import save_figure
    from prolong.plotting.feasibility import plot_feasibility_map

    folder = OutputFolder(out)
    with folder as outdir, _Progress("feasibility map", 16, quiet) as bar:
        f0, a0 = map_centre(sc)
        fmap = feasibility_map(
            sc,
            [f0 * k for k in (0.25, 0.5, 1.0, 2.0)],
            [a0 * k for k in (0.25, 0.5, 0.75, 1.0)],
            progress=lambda done, total: bar.update(done),
        )
        rows = ["frequency_hz,amplitude,eta_high,rli,mission_met"]
        for i, f in enumerate(fmap.frequency_hz):
            for k, a in enumerate(fmap.amplitude):
                rows.append(
                    f"{f:.6g},{a:.6g},{fmap.eta_high[i, k]:.6g},{fmap.rli[i, k]:.6g},"
                    f"{bool(fmap.mission_met[i, k])}"
                )

        def write_rows(p: Path) -> None:
            p.write_text("\n".join(rows) + "\n")

        written = [
            atomic_write(outdir / "feasibility_map.csv", write_rows),
            save_figure(
                plot_feasibility_map(fmap, scale=sp, unit=sp_unit), outdir / "feasibility_map.png"
            ),
            write_json(outdir / "feasibility.json", data),
        ]
        folder.seal(written, scenario=sc.as_dict(), seeds={})
    return folder.final(written)


@app.command()
def sweep(
    sweep_file: Annotated[str, typer.Argument(metavar="SWEEP", help="Sweep file (TOML).")],
    out: Annotated[
        str, typer.Option("--out", help="Folder for points/, sweep.nc and the plots.")
    ] = "prolong-sweep",
    scheduler: SchedulerOption = None,
    workers: Annotated[
        int | None,
        typer.Option(
            callback=_between(1, 1024), help="Local worker processes (default: the cores)."
        ),
    ] = None,
    plots: Annotated[bool, typer.Option("--plots/--no-plots", help="Write the figures.")] = True,
    as_json: JsonFlag = False,
    quiet: QuietFlag = False,
) -> None:
    """Run a scenario over a grid and/or Monte Carlo draws of its keys, on Dask; resumable."""
    import logging
    from pathlib import Path

    from prolong._io import folder_lock, sweep_folder, write_json
    from prolong.app.sweep import load_sweep, run_sweep
    from prolong.errors import Interrupted

    logging.getLogger("distributed").setLevel(logging.CRITICAL)  # its own noise on Ctrl-C
    sw = load_sweep(sweep_file)
    outdir = Path(out)
    sweep_folder(outdir)
    lock = folder_lock(outdir.absolute())  # one sweep at a time per folder
    try:
        stopped = None
        with _Progress("sweep", len(sw.points), quiet) as bar:
            try:
                run = run_sweep(
                    sw,
                    outdir,
                    scheduler=scheduler,
                    workers=workers,
                    progress=lambda d, t: bar.update(d),
                )
            except Interrupted as exc:
                run, stopped = exc.partial, exc
        files = [str(outdir / "sweep.nc")]
        if plots and run.missing < len(sw.points):
            from prolong.plotting import save_figure
            from prolong.plotting.sweep import plot_sweep

            files.append(str(save_figure(plot_sweep(run.dataset), outdir / "sweep.png")))
        summary: dict[str, Any] = {
            "complete": run.complete,
            "points": len(sw.points),
            "computed": run.computed,
            "reused": run.reused,
            "missing": run.missing,
            "dims": list(sw.dims) + (["draw"] if sw.draws else []),
            "errors": run.errors,
            "files": files,
        }
        files.append(str(write_json(outdir / "sweep.json", summary)))
    finally:
        lock.release()
    if as_json:
        typer.echo(json.dumps(summary, indent=2))
    else:
        con = _console()
        label = "" if run.complete else "[bold red]PARTIAL[/bold red] "
        con.print(
            f"{label}sweep of {len(sw.points)} points over {', '.join(summary['dims'])}: "
            f"{run.computed} computed, {run.reused} already done, {run.missing} missing"
        )
        for where, err in run.errors.items():
            con.print(f"failed ({where}): {err}", markup=False, style="red")
        for f in files:
            con.print(f"wrote {f}")
    if stopped is not None:
        raise _interrupted(
            f"{len(sw.points) - run.missing} of {len(sw.points)} points are in {outdir}; "
            "rerun the same command to finish the rest"
        )


def _invoke(args: Any, env: Any) -> tuple[int, str, str]:
    """``prolong ARGS`` in this process with ``env`` set: (exit code, stdout, stderr); an
    exception that escapes ``main`` is a traceback in stderr and exit code -1."""
    import contextlib
    import io
    import traceback

    from prolong._environ import environment

    out, err = io.StringIO(), io.StringIO()
    code = 0
    with environment(env):
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                main(list(args))
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else 1
            except Exception:  # what the corpus looks for
                err.write(traceback.format_exc())
                code = -1
    return code, out.getvalue(), err.getvalue()


def _input_corpus(quiet: bool, as_json: bool) -> None:
    """``prolong inject --inputs``: the bad-input corpus of :mod:`prolong.app.corpus`."""
    import shutil
    import tempfile
    from pathlib import Path

    from prolong.app.corpus import cases, check

    corpus = cases()
    problems: dict[str, str] = {}
    codes: dict[int, int] = {}
    root = Path(tempfile.mkdtemp(prefix="prolong-inputs-"))
    try:
        with _Progress("bad inputs", len(corpus), quiet) as bar:
            for i, case in enumerate(corpus):
                code, problem = check(case, root / f"case{i}", _invoke)
                codes[code] = codes.get(code, 0) + 1
                if problem:
                    problems[case.name] = problem
                shutil.rmtree(root / f"case{i}", ignore_errors=True)
                bar.update(i + 1)
    finally:
        shutil.rmtree(root, ignore_errors=True)
    rep = {
        "cases": len(corpus),
        "refused": codes.get(2, 0),
        "accepted": codes.get(0, 0),
        "problems": problems,
    }
    if as_json:
        typer.echo(json.dumps(rep, indent=2))
    else:
        typer.echo(
            f"{rep['cases']:,} bad inputs: {rep['refused']:,} refused with one line naming "
            f"the key or file; {rep['accepted']:,} accepted (extremes that are valid, e.g. a "
            "weight of 1e-12 or a load of -1: run to the end, checked for tracebacks); "
            f"{len(problems)} broke the contract"
        )
        for name, problem in problems.items():
            typer.echo(f"  {name}: {problem}")
    if problems:
        raise typer.Exit(1)


@app.command(
    "faults",
    hidden=True,
    add_help_option=False,
    context_settings={"ignore_unknown_options": True, "allow_extra_args": True},
)
def faults_renamed(ctx: typer.Context) -> None:
    """The old name of ``prolong inject``: refused with the new one (``--help`` too)."""
    import shlex

    again = shlex.join(["prolong", "inject", *ctx.args])
    raise ProlongError(
        "`prolong faults` is now `prolong inject` (the fault-injection campaign; in prolong a "
        f"fault is a degradation, such as the winding's): run `{again}`"
    )


@app.command()
def inject(
    runs: Annotated[int, typer.Option(callback=_between(1, 10_000), help="Closed-loop runs.")] = 40,
    steps: Annotated[
        int, typer.Option(callback=_between(10, 1_000_000), help="Samples per run.")
    ] = 2500,
    seed: Annotated[
        int, typer.Option(callback=_between(0), help="Seed of every random choice.")
    ] = 2026,
    mode: Annotated[str, typer.Option(help="Plant mode: discrete or continuous.")] = "discrete",
    inputs: Annotated[
        bool,
        typer.Option(
            "--inputs",
            help="Instead: feed the command its corpus of bad inputs (every key and file "
            "input: types, extremes, encodings, nesting, sizes, paths) and report any "
            "traceback or message that names neither key nor file.",
        ),
    ] = False,
    as_json: JsonFlag = False,
    quiet: QuietFlag = False,
) -> None:
    """Fault-injection campaign: the safety envelope under sensor, input and solver faults."""
    if inputs:
        _input_corpus(quiet, as_json)
        return
    from prolong.experiments import faults as campaign

    if mode not in ("discrete", "continuous"):
        raise ConfigError(f"--mode must be 'discrete' or 'continuous'; got {mode!r}")
    from prolong.errors import Interrupted

    stopped = None
    with _Progress("fault campaign", runs, quiet) as bar:
        try:
            res = campaign.run(
                campaign.FaultCampaignConfig(runs=runs, steps_per_run=steps, mode=mode),
                np.random.default_rng(seed),
                progress=bar.update,
            )
        except Interrupted as exc:
            res, stopped = exc.partial, exc
    rep = {
        "complete": res.complete,
        "runs": res.runs,
        "steps": res.steps,
        "counts": res.counts,
        "worst_violation": res.worst_violation,
        "runs_with_violation": res.runs_with_violation,
    }
    if as_json:
        typer.echo(json.dumps(rep, indent=2))
    else:
        con = Console() if sys.stdout.isatty() else Console(width=120)
        partial = "" if res.complete else f"PARTIAL (interrupted): {res.runs} of "
        table = Table(
            title=f"{res.steps:,} guarded steps ({partial}{runs} runs, seed {seed}, {mode})",
            title_justify="left",
        )
        table.add_column("step status")
        table.add_column("count", justify="right")
        for k, v in sorted(res.counts.items(), key=lambda kv: -kv[1]):
            if k != "setpoint_clipped":  # not a status: counted beside them
                table.add_row(k, f"{v:,}")
        con.print(table)
        if res.counts.get("setpoint_clipped"):
            con.print(
                f"and {res.counts['setpoint_clipped']:,} of those steps clipped the set-point "
                "to [u_min, u_max]"
            )
        con.print(
            "limits of Table 7.1 held at every grid point of every run"
            if res.runs_with_violation == 0
            else f"[red]{res.runs_with_violation} runs exceeded a limit (worst "
            f"{res.worst_violation:.3g})[/red]"
        )
    if stopped is not None:
        raise _interrupted(f"{res.runs} of {runs} runs finished (shown above)")
    if res.runs_with_violation:
        raise typer.Exit(1)


@app.command()
def reproduce(
    items: Annotated[
        list[str] | None,
        typer.Argument(help='Items to run, e.g. "Figure 7.6" "Table 7.3" (default: all).'),
    ] = None,
    out: Annotated[str, typer.Option("--out", help="Folder for the report.")] = "prolong-reproduce",
    quick: Annotated[bool, typer.Option("--quick", help="Short runs, fewer samples.")] = False,
    list_: Annotated[bool, typer.Option("--list", help="List the items and exit.")] = False,
    seed: Annotated[
        int, typer.Option(callback=_between(0), help="Seed of every random choice.")
    ] = 0,
    quiet: QuietFlag = False,
    as_json: JsonFlag = False,
) -> None:
    """Reproduce the figures and tables of Chapters 6 and 7, with a side-by-side report."""
    import time

    from prolong._io import OutputFolder
    from prolong.errors import Interrupted
    from prolong.experiments.registry import EXPERIMENTS, experiment, run_experiments
    from prolong.experiments.report import write_reports

    if list_:
        if as_json:
            rows = [
                {"id": i, "title": experiment(i).TITLE, "section": experiment(i).SECTION}
                for i in EXPERIMENTS
            ]
            typer.echo(json.dumps(rows, indent=2))
            return
        for ident, mod in EXPERIMENTS.items():
            m = experiment(ident)
            typer.echo(f"{ident:<16} {m.TITLE}  (§{m.SECTION}; module {mod})")
        return
    chosen = [experiment(i).ID for i in items] if items else list(EXPERIMENTS)
    t0 = time.perf_counter()
    stopped = None
    folder = OutputFolder(out)
    with folder as outdir, _Progress("reproducing", len(chosen), quiet or as_json) as bar:
        done = {"n": 0}

        def tick(name: str) -> None:
            bar.update(done["n"], name)
            done["n"] += 1

        try:
            outcomes = run_experiments(chosen, outdir, quick=quick, seed=seed, progress=tick)
        except Interrupted as exc:
            outcomes, stopped = exc.partial, exc
        if not outcomes:  # nothing to swap in: the previous report stays
            raise _interrupted(f"no item finished; {folder.out} is as it was")
        seconds = time.perf_counter() - t0
        written = write_reports(
            outcomes, outdir, quick=quick, seconds=seconds, complete=stopped is None
        )
        listed = [f for o in outcomes for f in o.files] + written
        folder.seal(listed, scenario={"items": chosen, "quick": quick}, seeds={"seed": seed})
        written.append(listed[-1])  # the manifest
    files = folder.final(written)
    if as_json:
        typer.echo(
            json.dumps(_reproduction_json(outcomes, seconds, stopped is None, files), indent=2)
        )
    if stopped is not None:
        if not as_json:
            typer.echo(f"PARTIAL report of {len(outcomes)} of {len(chosen)} items: {files[0]}")
        raise _interrupted(f"{len(outcomes)} of {len(chosen)} items finished")
    if not as_json:
        typer.echo(f"{len(outcomes)} items in {seconds:.1f} s; report: {files[0]} and {files[1]}")


def _reproduction_json(
    outcomes: Sequence[Any], seconds: float, complete: bool, files: list[str]
) -> dict[str, Any]:
    """``prolong reproduce --json``: every item's comparisons (ours beside the printed
    number, where the dissertation prints one), the time, whether every item finished."""

    def number(v: float | None) -> float | None:
        return None if v is None or not math.isfinite(v) else float(v)

    return {
        "items": [
            {
                "id": o.result.id,
                "title": o.result.title,
                "section": o.result.section,
                "seconds": o.seconds,
                "comparisons": [
                    {
                        "quantity": c.quantity,
                        "printed": number(c.printed),
                        "ours": number(c.ours),
                        "unit": c.unit,
                        "relative_difference": number(c.relative_difference),
                        "source": c.source,
                    }
                    for c in o.result.comparisons
                ],
            }
            for o in outcomes
        ],
        "seconds": seconds,
        "complete": complete,
        "files": files,
    }


@app.command()
def bench(
    quick: Annotated[bool, typer.Option("--quick", help="Fewer steps (noisier ratios).")] = False,
    as_json: JsonFlag = False,
    quiet: QuietFlag = False,
) -> None:
    """Speed against peers in the same run: MPC step, RUL Monte Carlo, closed loop, sweep."""
    from prolong.bench import run_bench
    from prolong.errors import Interrupted

    with _Progress("benchmarks", 8, quiet) as bar:
        try:
            rep = run_bench(quick=quick, progress=lambda name, i, n: bar.update(i, name))
        except Interrupted as exc:
            typer.echo(json.dumps(exc.partial, indent=2))
            raise _interrupted("the benchmarks above were measured (PARTIAL)") from None
    if as_json:
        typer.echo(json.dumps(rep, indent=2))
        return
    con = Console() if sys.stdout.isatty() else Console(width=120)
    table = Table(
        title="Controller step latency, median [µs] (same QPs for every solver)",
        title_justify="left",
    )
    for col in (
        "p",
        "prolong step",
        "bare daqp",
        "step / daqp",
        "cvxpy+OSQP",
        "speed-up",
        "SLSQP",
        "speed-up",
    ):
        table.add_column(col, justify="right")
    for p in (5, 10, 20, 50):
        cv = rep.get(f"cvxpy_step_us_p{p}")
        table.add_row(
            str(p),
            f"{rep[f'mpc_step_us_p{p}']:.1f}",
            f"{rep[f'qp_floor_us_p{p}']:.1f}",
            f"{rep[f'mpc_step_over_floor_p{p}']:.1f}x",
            "n/a" if cv is None else f"{cv:.0f}",
            "n/a" if cv is None else f"{rep[f'mpc_step_speedup_vs_cvxpy_p{p}']:.0f}x",
            f"{rep[f'slsqp_step_us_p{p}']:.0f}",
            f"{rep[f'mpc_step_speedup_vs_slsqp_p{p}']:.0f}x",
        )
    con.print(table)
    con.print(
        f"guarded step (safety envelope + MPC, p = 5, closed-loop use): "
        f"{rep['guarded_step_us_p5']:.1f} µs"
    )
    con.print(
        f"RUL Monte Carlo, {rep['rul_mc_samples']} actuators to failure: "
        f"{1e3 * rep['rul_mc_1000_s']:.1f} ms (error vs brute force "
        f"{100 * rep['rul_mc_error_vs_brute_force']:.3f}%)"
    )
    con.print(
        f"closed loop, continuous plant: {rep['closed_loop_sim_s_per_wall_s']:.0f} "
        "simulated s per wall s"
    )
    con.print(
        f"batched closed loop: {rep['batch_plants']} uncertain plants x "
        f"{rep['batch_duration_s']:g} s in {rep['batch_wall_s']:.1f} s "
        f"({rep['batch_workers']} worker(s)); 1000 x 10 s: "
        f"~{rep['batch_1000x10s_estimate_s']:.1f} s"
    )
    con.print(
        f"sweep of {rep['sweep_points']} scenario runs on Dask: 2 workers "
        f"{rep['sweep_speedup_2_workers']:.2f}x faster than 1 ({rep['sweep_1_worker_s']:.1f} s "
        f"-> {rep['sweep_2_workers_s']:.1f} s)"
    )
    con.print(f"import prolong: {rep['import_s']:.2f} s; prolong --help: {rep['help_s']:.2f} s")
    if "rul_mc_speedup_vs_progpy" in rep:
        con.print(
            f"ProgPy MonteCarlo, {rep['progpy_samples']} samples (cycle-averaged, one-day "
            f"steps): {rep['progpy_mc_s']:.2f} s, {rep['rul_mc_speedup_vs_progpy']:.0f}x "
            f"slower; lives differ by at most "
            f"{100 * rep['progpy_max_relative_difference']:.2f}%"
        )
    if "cvxpy_step_us_p5" not in rep:
        con.print(
            "cvxpy is not installed: pip install 'prolong\\[bench]' for that column (and ProgPy)"
        )


def _clipped(message: str, limit: int = 500) -> str:
    """A message cut in the middle when longer than ``limit`` (errors cut their values at
    200 characters; this is the last guard against echoing an input back)."""
    message = " ".join(message.splitlines())
    if len(message) <= limit:
        return message
    return f"{message[: limit - 160]} [...] {message[-150:]}"


def _raise_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def _unraisable(args: Any) -> None:
    """Ctrl-C that lands in a callback Python cannot raise from (numba's compiler calls back
    into Python while it loads its cache) is raised again 10 ms later, from an alarm,
    instead of being printed as "Exception ignored in ..." with a traceback and lost."""
    if args.exc_type is not None and issubclass(args.exc_type, KeyboardInterrupt):
        import signal

        try:
            signal.signal(signal.SIGALRM, _raise_interrupt)
            signal.setitimer(signal.ITIMER_REAL, 0.01)
            return
        except (ValueError, AttributeError, OSError):  # not the main thread; no alarms
            pass
    sys.__unraisablehook__(args)


def _unraisable_interrupted(args: Any) -> None:
    """The hook once Ctrl-C was pressed: a KeyboardInterrupt is raised again (as above);
    anything else is a finalizer of an object the interrupt left half-built (llvmlite's
    ``ObjectRef.__del__`` on a ``PipelineTuningOptions`` whose ``__init__`` it cut, say)
    and is not shown: the user asked to stop, and one line says that it did."""
    if args.exc_type is not None and issubclass(args.exc_type, KeyboardInterrupt):
        _unraisable(args)


_INTERRUPTED: list[bool] = []  # set once Ctrl-C arrived: what fails after it is its doing


def on_interrupt(signum: int, frame: Any) -> None:
    """The command's SIGINT handler: Python's own (raise KeyboardInterrupt), after muting
    what finalizers report from then on (see ``_unraisable_interrupted``)."""
    sys.unraisablehook = _unraisable_interrupted
    _INTERRUPTED.append(True)
    raise KeyboardInterrupt


def _interrupt_inside(exc: BaseException) -> bool:
    """Whether a KeyboardInterrupt is in ``exc``'s chain of causes and contexts."""
    seen: set[int] = set()
    e: BaseException | None = exc
    while e is not None and id(e) not in seen:
        if isinstance(e, KeyboardInterrupt):
            return True
        seen.add(id(e))
        e = e.__cause__ or e.__context__
    return False


def main(argv: list[str] | None = None) -> None:
    """Entry point: run the CLI; prolong's own errors become one line on stderr and exit 2.

    numpy's floating-point RuntimeWarnings are silenced here (not in the library): the runner
    turns a run whose numbers overflow into one error line of its own.
    """
    import warnings

    try:  # typer >= 0.2x carries its own click; older ones use click's exceptions
        from typer import TyperException as CliError
    except ImportError:  # pragma: no cover
        from click.exceptions import ClickException as CliError  # type: ignore[assignment]

    warnings.filterwarnings("ignore", category=RuntimeWarning)
    sys.unraisablehook = _unraisable
    try:
        code = app(args=argv, standalone_mode=False)
    except typer.Abort:
        typer.echo("prolong: interrupted", err=True)
        sys.exit(130)
    except CliError as exc:  # a usage error: one line, like every other error
        ctx = getattr(exc, "ctx", None)
        hint = f" (see: {ctx.command_path} --help)" if ctx is not None else ""
        message = exc.format_message()
        if message:  # (none when the help was printed for a bare `prolong`)
            typer.echo(f"prolong: error: {message}{hint}", err=True)
        sys.exit(getattr(exc, "exit_code", 2))
    except ProlongError as exc:
        typer.echo(f"prolong: error: {_clipped(str(exc))}", err=True)
        sys.exit(2)
    except KeyboardInterrupt:
        typer.echo("prolong: interrupted", err=True)
        sys.exit(130)
    except OSError as exc:  # an output folder that cannot be written, a full disk, ...
        where = f" {exc.filename!r}" if getattr(exc, "filename", None) else ""
        typer.echo(f"prolong: error: cannot write{where}: {exc.strerror or exc}", err=True)
        sys.exit(2)
    except Exception as exc:
        # Ctrl-C that numba swallowed while it compiled leaves its library half-built: the
        # next use raises "no compiled object yet for <Library ...>", not the interrupt
        if not (_interrupt_inside(exc) or _INTERRUPTED):
            raise
        # Ctrl-C that Python wrapped: in a class body being imported it comes out as
        # "RuntimeError: Error calling __set_name__ ..." with the KeyboardInterrupt as cause
        typer.echo("prolong: interrupted", err=True)
        sys.exit(130)
    if code == 130:  # typer turns Ctrl-C inside a command into exit code 130, silently
        typer.echo("prolong: interrupted", err=True)
    if isinstance(code, int) and code:
        sys.exit(code)


if __name__ == "__main__":
    main()
