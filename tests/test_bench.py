"""The benchmark harness runs, and the accuracy it claims holds (speed itself is not asserted)."""

from prolong.bench import bench_controller, bench_guarded, bench_rul


def test_rul_monte_carlo_matches_brute_force_integration():
    rep = bench_rul(samples=200, repeats=1)
    assert rep["rul_mc_error_vs_brute_force"] < 0.005
    assert 0 < rep["rul_mc_t_lb_h"] < rep["rul_mc_t_ub_h"]


def test_controller_bench_reports_every_key():
    rep = bench_controller((5,), steps=60, peer_steps=6)
    for key in (
        "mpc_step_us_p5",
        "qp_floor_us_p5",
        "slsqp_step_us_p5",
        "mpc_step_speedup_vs_slsqp_p5",
    ):
        assert rep[key] > 0


def test_guarded_bench_reports_its_key():
    assert bench_guarded(steps=200)["guarded_step_us_p5"] > 0


def test_hierarchy_bench_reports_its_keys():
    from prolong.bench import bench_hierarchy

    rep = bench_hierarchy(duration_s=6.0)
    assert rep["hierarchy_decision_s"] > 0 and rep["hierarchy_run_over_single"] > 1
    assert rep["hierarchy_level"] in ("none", "reconfiguration", "redistribution",
                                      "mission_adaptation", "infeasible")  # fmt: skip


def test_the_c_export_bench_reports_its_keys():
    """The keys of the exported C step (docs/embedded.md), measured on the same steps as
    the numba step (speed itself is not asserted: benchmarks/ compares it)."""
    from prolong.codegen.bench import bench_c

    rep = bench_c(steps=300, repeats=1)
    for key in ("c_step_us_p5", "numba_step_us_p5", "c_over_numba_p5", "daqp_c_solve_us_p5",
                "c_over_daqp_p5", "c_text_bytes", "c_data_bytes", "c_ram_bytes"):  # fmt: skip
        assert rep[key] > 0, key
    assert 0 < rep["c_worst_iterations_p5"] < 100
