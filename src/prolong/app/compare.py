"""``prolong compare``: a scenario's methods side by side
(:func:`~prolong.analysis.comparison.compare_methods` on what :func:`~prolong.app.build`
makes of it), here or on Dask through the sweep's client."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

from prolong.analysis.comparison import Comparison, Knobs, compare_methods, default_knobs
from prolong.app.builder import Built, build
from prolong.app.loop import Scenario
from prolong.errors import ConfigError
from prolong.supervision.supervisor import LowLevelSupervisor

__all__ = ["SupervisorFactory", "compare_scenario"]

LAWS = ("rul_tracking", "inflection")


@dataclass(frozen=True, eq=False)
class SupervisorFactory:
    """A new supervisor of ``law`` for a mission of ``t_mission_h`` hours (picklable: the
    points may run on Dask workers)."""

    built: Built
    law: str

    def __call__(self, t_mission_h: float) -> LowLevelSupervisor:
        sup = self.built.supervisor(law=self.law, t_mission_h=t_mission_h)
        if sup is None:  # pragma: no cover - law is never "off" here
            raise ConfigError(f"no supervisor for law {self.law!r}")
        return sup


def compare_scenario(
    s: Scenario,
    *,
    knobs: Knobs | None = None,
    workers: int = 1,
    scheduler: str | None = None,
    progress: Callable[[int, int], None] | None = None,
    missions: int = 0,
    seed: int = 0,
) -> Comparison:
    """Every method of :mod:`prolong.analysis.comparison` on scenario ``s``.

    ``supervised`` is the scenario's ``[supervisor] law`` (``rul_tracking`` when it is
    ``"off"``), ``supervised_<law>`` the other law; ``fixed_rho`` spans ``[supervisor]
    rho_min`` to ``rho_max`` at half decades. prolong's point is the scenario as ``prolong
    run`` runs it: the supervised point at ``[mission] t_mission_h``, or with ``law =
    "off"`` the MPC at ``[mpc] rho``. The points run here (``workers = 1``), on a
    ``LocalCluster`` of ``workers`` processes, or on the Dask scheduler at ``scheduler``;
    ``progress(done, total)`` is called as runs finish. ``missions > 0`` also counts each
    causal point's survival over that many whole missions of the same actuators drawn from
    ``seed`` (the scenario's ``prolong mission`` study: its population, PHM and sensors).
    """
    if not isinstance(s, Scenario):
        raise ConfigError(
            f"compare_scenario takes a Scenario (prolong.app.load_scenario); got {type(s).__name__}"
        )
    for name, v, low in (("missions", missions, 0), ("seed", seed, 0), ("workers", workers, 1)):
        if isinstance(v, bool) or not isinstance(v, int) or v < low:
            raise ConfigError(f"{name} must be a whole number >= {low}; got {v!r}")
    if s.hierarchy is not None:
        raise ConfigError(
            "prolong compare runs one loop: this scenario has [[channels]] or "
            "[[mission.phases]] (compare one channel's scenario)"
        )
    b = build(s)
    c = s.config
    own = c.supervisor.law if c.supervisor.law != "off" else "rul_tracking"
    other = next(law for law in LAWS if law != own)
    supervisors = {"supervised": SupervisorFactory(b, own),
                   f"supervised_{other}": SupervisorFactory(b, other)}  # fmt: skip
    if knobs is None:
        knobs = default_knobs(b.reference, (c.supervisor.rho_min, c.supervisor.rho_max))
    count = None
    if missions:
        from prolong.analysis.comparison import MissionCount
        from prolong.app.missions import mission_setup

        count = MissionCount(mission_setup(s), int(missions), int(seed))
    run = lambda mapper: compare_methods(  # noqa: E731
        b.system, b.reference, b.controller, b.phm, supervisors=supervisors, knobs=knobs,
        map_points=mapper, progress=progress, missions=count,
        rho=None if c.supervisor.law != "off" else c.mpc.rho, **b.run_conditions(),
    )  # fmt: skip
    if workers <= 1 and scheduler is None:
        out = run(None)
    else:
        from prolong.app.sweep import dask_client

        client, cluster = dask_client(scheduler, workers)
        try:
            out = run(_dask_map(client))
        finally:  # a Ctrl-C while it stops stops it as well, without the cluster's tracebacks
            with _quiet_dask():
                try:
                    client.close()
                    if cluster is not None:
                        cluster.close()
                except KeyboardInterrupt:
                    pass
    return _with_warnings(out, b.warnings)


def _dask_map(client: Any) -> Callable[[Callable[..., Any], Iterable[Any]], list[Any]]:
    """``map`` on the cluster, in order; a Ctrl-C cancels what is left (no task's exception
    is then left unread for the event loop to print)."""
    from distributed import wait

    def mapper(fn: Callable[..., Any], args: Iterable[Any]) -> list[Any]:
        items = list(args)
        if not items:
            return []
        futures = client.map(fn, items, pure=False)
        try:
            wait(futures)
            return list(client.gather(futures))
        except KeyboardInterrupt:
            with _quiet_dask():
                client.cancel(futures)
            raise

    return mapper


class _quiet_dask:
    """distributed's and asyncio's loggers silenced while a cluster is cancelled or stopped."""

    def __enter__(self) -> None:
        import logging

        self.saved = {n: logging.getLogger(n).level for n in ("distributed", "asyncio")}
        for n in self.saved:
            logging.getLogger(n).setLevel(logging.CRITICAL + 1)

    def __exit__(self, *exc: object) -> None:
        import logging

        for n, level in self.saved.items():
            logging.getLogger(n).setLevel(level)


def _with_warnings(out: Comparison, before: tuple[str, ...]) -> Comparison:
    import dataclasses

    return dataclasses.replace(out, warnings=(*before, *out.warnings))
