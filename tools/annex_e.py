"""Parse the annex E tables of the thesis text (as printed, errors included).

Used by ``tools/make_builtin_maps.py``; kept so that the built-in maps can be
regenerated from the source and every correction stays reviewable.
"""

from __future__ import annotations

import re
from pathlib import Path


def _num(text: str) -> float:
    return float(text.replace(",", "."))


def _section(lines: list[str], start: str, stop: str) -> list[str]:
    i = next(k for k, line in enumerate(lines) if line.startswith(start))
    j = next(k for k, line in enumerate(lines) if k > i and line.startswith(stop))
    return [line for line in lines[i + 1 : j] if line.strip()]


def parse_nodes(lines: list[str], table: str, nxt: str) -> list[tuple[str, float, float]]:
    rows = _section(lines, table, nxt)
    out = []
    for row in rows[1:]:  # header "N x y"
        name, x, y = row.split("\t")[:3]
        out.append((name.strip(), _num(x), _num(y)))
    return out


def parse_weights(lines: list[str], table: str, nxt: str) -> list[dict]:
    rows = _section(lines, table, nxt)
    out = []
    for row in rows[1:]:
        cells = [c.strip() for c in row.split("\t")]
        pair, start, end, wf, wb, tid = cells[:6]
        out.append(
            {"pair": pair, "start": start, "end": end, "forward": _num(wf), "backward": _num(wb), "printed_id": tid}
        )
    return out


def parse_points(lines: list[str], table: str, nxt: str) -> dict[str, list[tuple[float, float]]]:
    rows = _section(lines, table, nxt)
    out: dict[str, list[tuple[float, float]]] = {}
    pending: tuple[str, list[float]] | None = None
    for row in rows:
        cells = [c.strip() for c in row.split("\t")]
        m = re.fullmatch(r"T\d+", cells[0])
        if m and len(cells) > 1 and cells[1] == "x":
            xs = [_num(c) for c in cells[2:] if c]
            pending = (cells[0], xs)
        elif cells[0] == "" and len(cells) > 1 and cells[1] == "y":
            assert pending is not None, row
            ys = [_num(c) for c in cells[2:] if c]
            name, xs = pending
            assert len(xs) == len(ys), (name, xs, ys)
            out[name] = list(zip(xs, ys))
            pending = None
    return out


def parse_annex_e(thesis: Path) -> dict[str, dict]:
    lines = thesis.read_text(encoding="utf-8").splitlines()
    return {
        "factory": {
            "nodes": parse_nodes(lines, "Tabela E.1 ", "Tabela E.2 "),
            "weights": parse_weights(lines, "Tabela E.2 ", "Tabela E.3 "),
            "points": parse_points(lines, "Tabela E.3 ", "Tabela E.4 "),
        },
        "office": {
            "nodes": parse_nodes(lines, "Tabela E.5 ", "Tabela E.6 "),
            "weights": parse_weights(lines, "Tabela E.6 ", "Tabela E.7 "),
            "points": parse_points(lines, "Tabela E.7 ", "Tabela E.8 "),
        },
        "piping": {
            "nodes": parse_nodes(lines, "Tabela E.9 ", "Tabela E.10 "),
            "weights": parse_weights(lines, "Tabela E.10 ", "Tabela E.11 "),
            "points": parse_points(lines, "Tabela E.11 ", "Tabela E.12 "),
        },
    }


if __name__ == "__main__":
    import json
    import sys

    data = parse_annex_e(Path(sys.argv[1]))
    for name, d in data.items():
        print(name, len(d["nodes"]), "nodes", len(d["weights"]), "weights", len(d["points"]), "tracks")
    json.dump(data, sys.stdout if len(sys.argv) < 3 else open(sys.argv[2], "w"), indent=1)
