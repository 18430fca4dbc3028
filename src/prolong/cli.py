"""The ``prolong`` command."""

from __future__ import annotations

import json
import sys
from typing import Annotated, Any

import numpy as np
import typer
from rich.console import Console
from rich.table import Table

from prolong._version import __version__
from prolong.errors import ProlongError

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


def _model_report() -> dict[str, Any]:
    from prolong.plants.ema import EMA_STATE_UNITS, ema_plant

    plant = ema_plant()
    per_rad, per_inlbf = plant.steady_state_gains()
    lam = plant.eigenvalues()
    return {
        "model": "X-38 rudder EMA (Appendix D, Table D.1)",
        "states": list(plant.state_names),
        "state_units": list(EMA_STATE_UNITS),
        "inputs": {
            "reference": list(plant.reference_names),
            "disturbance": list(plant.disturbance_names),
        },
        "A": plant.A.tolist(),
        "B_r": plant.B_r.tolist(),
        "B_v": plant.B_v.tolist(),
        "C": plant.C.tolist(),
        "eigenvalues": [[float(z.real), float(z.imag)] for z in lam],
        "stable": plant.is_stable(),
        "steady_state_per_rad": per_rad[:, 0].tolist(),
        "steady_state_per_inlbf": per_inlbf[:, 0].tolist(),
        "controllable": plant.is_controllable(),
        "observable": plant.is_observable(),
    }


def _matrix_table(title: str, M: np.ndarray, rows: list[str], cols: list[str]) -> Table:
    table = Table(title=title, title_justify="left")
    table.add_column("")
    for c in cols:
        table.add_column(c, justify="right")
    for name, row in zip(rows, M, strict=True):
        table.add_row(name, *(f"{v: .4g}" if v != 0 else "0" for v in row))
    return table


@app.command()
def model(as_json: JsonFlag = False) -> None:
    """Print the X-38 EMA model: matrices, eigenvalues, steady state, controllability."""
    rep = _model_report()
    if as_json:
        typer.echo(json.dumps(rep, indent=2))
        return
    con = Console() if sys.stdout.isatty() else Console(width=120)
    states = [f"{s} \\[{u}]" for s, u in zip(rep["states"], rep["state_units"], strict=True)]
    con.print(f"[bold]{rep['model']}[/bold]", f"x = \\[{', '.join(rep['states'])}]")
    con.print(_matrix_table("A_m (D.1)", np.array(rep["A"]), states, rep["states"]))
    B = np.hstack([np.array(rep["B_r"]), np.array(rep["B_v"])])
    con.print(_matrix_table("B_m,r | B_m,v", B, states, ["theta_ref [rad]", "T_load [in*lbf]"]))
    eig = Table(title="Eigenvalues of A_m \\[rad/s]", title_justify="left")
    eig.add_column("real", justify="right")
    eig.add_column("imag", justify="right")
    for re, im in rep["eigenvalues"]:
        eig.add_row(f"{re:.6g}", f"{im:.6g}")
    con.print(eig)
    G = np.column_stack([rep["steady_state_per_rad"], rep["steady_state_per_inlbf"]])
    G[np.abs(G) < 1e-12] = 0.0
    con.print(
        _matrix_table(
            "Steady state (7.18): x per unit input",
            G,
            states,
            ["per rad of theta_ref", "per in*lbf of T_load"],
        )
    )
    con.print(
        f"stable: {rep['stable']}   controllable (B.1): {rep['controllable']}   "
        f"observable (B.2): {rep['observable']}"
    )


def main(argv: list[str] | None = None) -> None:
    """Entry point: run the CLI; prolong's own errors become one line on stderr and exit 2."""
    try:
        app(args=argv)
    except ProlongError as exc:
        typer.echo(f"prolong: error: {exc}", err=True)
        sys.exit(2)


if __name__ == "__main__":
    main()
