"""What ``run`` and ``inspect`` write and print: the exported files (MCAP, rosbag2, Foxglove layout),
the drawing and the animation, and the text or JSON report."""

from __future__ import annotations

from pathlib import Path

from ..errors import printable
from .common import err_console, out_console, print_json, start_time_ns, with_feature_ids

# Imported inside the command functions, for start-up time: `topotrack --help` and the other commands start
# without loading this command's work.

__all__ = ["check_exports", "export_run", "report_run", "print_mission"]

#: the wall time [ns since 1970] the command started its run (set by :func:`check_exports`)
_STARTED_NS: int | None = None


def check_exports(
    png: Path | None,
    gif: Path | None,
    mcap: Path | None,
    rosbag: Path | None,
    layout: Path | None,
    start_time: str | None = None,
) -> None:
    """Before any work: the outputs can be written, name distinct paths, and their extras are installed."""
    from ..export import require_mcap, require_ros
    from ..export.rosbag import ROSBAG_KIND
    from ..outputs import Output, check_outputs

    check_outputs(
        Output("--png", png),
        Output("--gif", gif),
        Output("--mcap", mcap),
        Output("--rosbag", rosbag, kind=ROSBAG_KIND),
        Output("--foxglove-layout", layout),
    )

    if mcap is not None:
        require_mcap()
    if rosbag is not None:
        require_ros()
    global _STARTED_NS
    _STARTED_NS = start_time_ns(start_time)  # the run's start (or --start-time): the files' log time of t = 0


def export_run(
    m,
    result,
    profile,
    mcap: Path | None,
    rosbag: Path | None,
    layout: Path | None,
    meta: dict,
    obstacles: dict | None = None,
    started_ns: int | None = None,
) -> None:
    from .. import __version__
    from ..export import foxglove_layout, write_missions

    if mcap is not None or rosbag is not None:
        write_missions(
            m,
            [result],
            mcap=mcap,
            rosbag=rosbag,
            profile=profile,
            obstacles=obstacles,
            start_ns=started_ns if started_ns is not None else _STARTED_NS,
            metadata=meta | {"seed": result.seed, "version": __version__, "profile": profile.name},
        )
        for kind, p in (("MCAP", mcap), ("rosbag2", rosbag)):
            if p is not None:
                err_console.print(f"{kind} -> {p}")
    if layout is not None:
        from ..outputs import atomic_text

        atomic_text(layout, foxglove_layout())
        err_console.print(f"Foxglove layout -> {layout}")


def report_run(m, result, obstacles, png, gif, json_out, extra: dict | None = None, profile=None) -> None:
    if png is not None:
        from ..plotting.maps import save_map_png
        from ..plotting.missions import draw_mission

        save_map_png(draw_mission(m, result, obstacles), png)
        err_console.print(f"drawing -> {png}")
    if gif is not None:
        from ..plotting.missions import animate_mission

        with err_console.status("rendering the animation …"):
            animate_mission(m, result, gif, obstacles=obstacles, profile=profile)
        err_console.print(f"animation -> {gif}")
    d = with_feature_ids(m, result.to_dict()) | (extra or {})
    if json_out:
        print_json(d)
        return
    print_mission(m.name, d)
    if d["replans"] or d["blocked"]:
        out_console.print(f"re-plans {d['replans']}, blocked: {', '.join(map(printable, d['blocked'])) or '-'}")
    for ev in result.events:
        out_console.print(
            "  "
            + ", ".join(f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={printable(str(v))}" for k, v in ev.items())
        )


def print_mission(name: str, d: dict, how: str = "") -> None:
    """The three lines of a mission's text report from its ``run --json`` object ``d``."""
    out_console.print(f"{printable(name)}: {d['outcome']}{' — goal reached' if d['reached'] else ''}{how}")
    out_console.print(f"route driven: {' - '.join(map(printable, d['route']))}")
    out_console.print(
        f"time {d['time_s']:.2f} s, distance {d['distance_m']:.2f} m, max error "
        f"{d['max_error_m'] * 1000:.2f} mm, rms {d['lateral_rms_m'] * 1000:.2f} mm, eq. 4.1 error "
        f"{d['eq41_error_m'] * 1000:.4f} mm"
    )
