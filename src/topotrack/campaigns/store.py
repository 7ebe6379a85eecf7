"""A sweep's folder: the campaign copy, one Parquet part per finished batch, and the assembled table.

A part is written to a temporary name and renamed into place (atomic on one file system), so a
run killed at any moment — even ``kill -9`` — leaves whole parts only; a rerun skips the batches
whose part exists and runs the rest. ``runs.parquet`` is assembled from the parts in the
campaign's order, so it is the same whichever batches ran first, on whichever backend.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any

from ..outputs import atomic_text
from .campaign import Campaign, CampaignError
from .runs import COLUMNS, Batch

# Imported inside the functions that use them: the optional extra topotrack[sweep] (pyarrow) only where used.

__all__ = ["SweepStore", "require_pyarrow"]


def require_pyarrow():
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        raise CampaignError("topotrack sweep needs the sweep extra: pip install 'topotrack[sweep]'") from None
    return pa, pq


class SweepStore:
    """The output folder ``out`` of a campaign."""

    def __init__(self, out: str | Path, campaign: Campaign):
        self.out = Path(out)
        self.parts = self.out / "parts"
        self.campaign = campaign

    def prepare(self, force: bool, log=None) -> None:
        """Make the folder (a folder of other files is refused). An earlier campaign's results stay: its runs
        are reused where this campaign runs the same mission, cell, inputs and seed (``force``: discarded)."""
        stamp = self.out / "campaign.json"
        if not stamp.exists() and self.out.is_dir() and any(self.out.iterdir()):
            raise CampaignError(
                f"{self.out}: the folder holds files that are not a sweep's results; give an empty or new --out"
            )
        if stamp.exists():
            try:
                old = json.loads(stamp.read_text(encoding="utf-8"))
            except (OSError, ValueError):
                old = {}
            if force:  # every earlier run discarded, this campaign's or another's
                shutil.rmtree(self.parts, ignore_errors=True)
                (self.out / "runs.parquet").unlink(missing_ok=True)
            elif old.get("canonical") != self.campaign.canonical:
                if log:
                    log(
                        f"{self.out}: held {self._what_differs(old)}; the runs this campaign makes again are "
                        "reused, the others run (--force discards them all)"
                    )
        self.parts.mkdir(parents=True, exist_ok=True)
        for tmp in self.parts.glob("*.tmp"):  # what a killed run was writing
            tmp.unlink(missing_ok=True)
        c = self.campaign
        atomic_text(
            stamp,
            json.dumps({"name": c.name, "runs": c.runs, "digest": c.digest(), "canonical": c.canonical}, indent=1),
        )
        if c.source is not None:
            atomic_text(self.out / "campaign.toml", c.source.read_text(encoding="utf-8"))

    def _what_differs(self, old: dict[str, Any]) -> str:
        try:
            before = json.loads(old.get("canonical", ""))
            now = json.loads(self.campaign.canonical)
        except (TypeError, ValueError):
            before, now = {}, {}
        changed = [k for k, v in now.get("inputs", {}).items() if before.get("inputs", {}).get(k, v) != v]
        same_runs = {k: v for k, v in before.items() if k != "inputs"} == {
            k: v for k, v in now.items() if k != "inputs"
        }
        if same_runs and changed:
            return (
                f"this campaign before {', '.join(changed)} changed (its content hash differs), so they no "
                "longer match it"
            )
        return f"a different campaign ({old.get('name', '?')!r}, {old.get('runs', '?')} runs)"

    def covered(self, log=None) -> dict[str, set[int]]:
        """The seeds the whole parts hold, by their runs' base (:class:`~.runs.Batch`); a damaged part (a disk
        fault, a copy cut short) is dropped, said through ``log``, and its runs are made again."""
        _, pq = require_pyarrow()
        out: dict[str, set[int]] = {}
        for p in self.parts.glob("*.parquet"):
            try:
                seeds = pq.read_table(p, columns=["seed"]).column("seed").to_pylist()
            except Exception as err:  # pyarrow raises its own ArrowInvalid/OSError kinds for a bad footer
                p.unlink(missing_ok=True)
                if log:
                    log(f"{p}: damaged ({str(err).splitlines()[0][:120]}); dropped, its runs are made again")
                continue
            out.setdefault(p.stem.rsplit("-s", 1)[0], set()).update(int(s) for s in seeds)
        return out

    def write_part(self, b: Batch, rows: list[dict[str, Any]]) -> None:
        pa, pq = require_pyarrow()
        tmp = self.parts / f"{b.key}.parquet.tmp"
        # written whole, then renamed: a killed process leaves the part or nothing. (No fsync: it guards
        # against a power cut, not a kill, and costs more than a small batch's simulation.)
        columns = {k: [r[k] for r in rows] for k in rows[0]}  # by column: ~20× faster than from_pylist
        pq.write_table(pa.Table.from_pydict(columns), tmp, compression="none")
        os.replace(tmp, self.parts / f"{b.key}.parquet")

    def assemble(self, batches: list[Batch]) -> Path | None:
        """``runs.parquet`` from the parts that hold ``batches``' runs (each seed once, this campaign's seeds
        only, placed where this campaign has them), in campaign order; returns its path."""
        pa, pq = require_pyarrow()
        import pyarrow.compute as pc

        tables = []
        for b in batches:
            taken: set[int] = set()
            for p in sorted(self.parts.glob(f"{b.base}-s*.parquet")):
                t = pq.read_table(p)
                keep = [s in b.seeds and s not in taken for s in t.column("seed").to_pylist()]
                taken.update(s for s, k in zip(t.column("seed").to_pylist(), keep) if k)
                t = t.filter(pa.array(keep))
                for name, value in (("mission_index", b.mission_index), ("cell_index", b.cell_index)):
                    t = t.set_column(
                        t.schema.get_field_index(name),
                        name,
                        pc.cast(pa.array([value] * t.num_rows), t.schema.field(name).type),
                    )
                if t.num_rows:
                    tables.append(t)
        if not tables:
            return None
        table = pa.concat_tables(tables, promote_options="default")
        names = [c for c in COLUMNS if c in table.column_names]
        names += [c for c in table.column_names if c not in names]
        table = table.select(names).sort_by(
            [("mission_index", "ascending"), ("cell_index", "ascending"), ("seed", "ascending")]
        )
        path = self.out / "runs.parquet"
        tmp = path.with_name("runs.parquet.tmp")
        pq.write_table(table, tmp)
        os.replace(tmp, path)
        return path
