"""Markdown tables of results: run comparisons and sweep summaries."""

from __future__ import annotations

from typing import Any

from legvs.core.stats import rate_text


def comparison_table(rows: list[dict[str, object]]) -> str:
    """Markdown table of run summaries, one row per feature set."""

    def f(v: object, scale: float = 1.0) -> str:
        return "n/a" if v is None else f"{float(v) * scale:.3g}"  # type: ignore[arg-type]

    out = [
        "| features | status | iterations | sim time [s] | final |e| | translation [mm] "
        "| rotation [deg] | cond(L^) min..max |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        out.append(
            f"| {r['features']} | {r['status']} | {r['iterations']} | "
            f"{f(r['sim_time_s'])} | {f(r['final_feature_error'])} | "
            f"{f(r['final_translation_error_m'], 1e3)} | {f(r['final_rotation_error_deg'])} | "
            f"{f(r['min_condition_number'])}..{f(r['max_condition_number'])} |"
        )
    return "\n".join(out) + "\n"


def _iterations(s: dict[str, Any]) -> str:
    """``"312 / 401, 10.4 s"``: iterations to reach the goal for good (median / p95) and
    the median simulated time; ``-`` where no run reached it (a summary without them)."""
    med, p95 = s.get("median_goal_iteration"), s.get("p95_goal_iteration")
    if med is None or p95 is None:
        return "-"
    return f"{med:.0f} / {p95:.0f}, {s['median_goal_time_s']:.3g} s"


def summary_markdown(summary: list[dict[str, Any]], noise: str = "noise [px]") -> str:
    """The summary as a Markdown table (``noise``: the header of the noise column)."""

    def f(v: Any, scale: float = 1.0) -> str:
        return "n/a" if v is None else f"{v * scale:.3g}"

    lines = [
        f"| features | {noise} | runs | converged [95 % interval] | "
        "median / p95 translation [mm] | median / p95 rotation [deg] | "
        "velocity noise v [mm/s], w [mrad/s] | iterations to the goal (median / p95), "
        "simulated s | statuses |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for s in summary:
        st = ", ".join(f"{k} {v}" for k, v in sorted(s["statuses"].items()))
        lines.append(
            f"| {s['features']} | {s['noise_px']:g} | {s['runs']} | "
            f"{rate_text(round(s['convergence_rate'] * s['runs']), s['runs'])} | "
            f"{f(s['median_translation_error_m'], 1e3)} / {f(s['p95_translation_error_m'], 1e3)} | "
            f"{f(s['median_rotation_error_deg'])} / {f(s['p95_rotation_error_deg'])} | "
            f"{f(s['median_velocity_noise_linear_m_s'], 1e3)}, "
            f"{f(s['median_velocity_noise_angular_rad_s'], 1e3)} | "
            f"{_iterations(s)} | {st} |"
        )
    return "\n".join(lines) + "\n"
