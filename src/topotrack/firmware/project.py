"""A firmware project on disk: the controller's and the hardware layer's sources (package data), the
generated plan, a Makefile; built with avr-gcc for the ATmega8, and its flash and RAM use."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import FirmwareError
from ..outputs import Output, atomic_folder
from .readme import project_readme
from .sources import plan_header, plan_source

if TYPE_CHECKING:
    from .tables import FirmwarePlan

__all__ = [
    "FIXED_SOURCES",
    "FLASH_LIMIT_BYTES",
    "RAM_LIMIT_BYTES",
    "TOOLCHAIN_HINT",
    "source_dir",
    "write_project",
    "build",
    "require_tools",
    "MANIFEST",
    "BUILD_OUTPUTS",
    "project_output",
]

#: the firmware's own sources, copied into every project
FIXED_SOURCES = ("main.c", "asuro.c", "asuro.h", "tt_controller.c", "tt_controller.h", "Makefile")
#: the ATmega8's 8 KB less the ASURO's 1 KB boot loader
FLASH_LIMIT_BYTES = 7 * 1024
#: the ATmega8's SRAM (.data + .bss must fit; the stack takes what is left)
RAM_LIMIT_BYTES = 1024
TOOLCHAIN_HINT = "apt-get install gcc-avr avr-libc binutils-avr"
#: what a project records about its mission (read back by --simulate)
MANIFEST = "topotrack-firmware.json"
#: what the project's own Makefile makes in its folder
BUILD_OUTPUTS = ("topotrack.elf", "topotrack.hex")


def source_dir() -> Path:
    """The folder of the firmware's fixed sources (package data)."""
    return Path(str(resources.files("topotrack") / "data" / "firmware"))


def project_output(out: Path, force: bool = False) -> Output:
    """The project folder as an output (:mod:`topotrack.outputs`): refused when it holds files
    topotrack did not write there, or edited since (unless ``force``); the Makefile's build is ours."""
    return Output("--out", out, kind="firmware", force=force, extra=BUILD_OUTPUTS)


def write_project(fp: FirmwarePlan, out: Path, manifest: dict[str, Any], force: bool = False) -> list[Path]:
    """Write the project for ``fp`` into ``out``, whole or not at all (created; the files of an
    earlier project of ours replaced, those unchanged kept so that make keeps the build). Returns
    the files written. :class:`~topotrack.errors.OutputError` for a folder with other files in it."""
    files = {name: (source_dir() / name).read_bytes() for name in FIXED_SOURCES}

    for name, text in (
        ("tt_plan.h", plan_header(fp)),
        ("tt_plan.c", plan_source(fp)),
        ("README.md", project_readme(fp)),
        (MANIFEST, json.dumps(manifest, indent=2) + "\n"),
    ):
        files[name] = text.encode("utf-8")
    with atomic_folder(project_output(out, force)) as stage:
        for name, data in files.items():
            (stage / name).write_bytes(data)
    return [out / name for name in files]


def require_tools(*tools: str) -> None:
    """FirmwareError naming the missing program and how to install it."""
    missing = [t for t in tools if shutil.which(t) is None]
    if missing:
        raise FirmwareError(f"{', '.join(missing)} not found: the AVR toolchain is needed ({TOOLCHAIN_HINT})")


def _sections(elf: Path) -> dict[str, int]:
    res = subprocess.run(["avr-size", "-A", str(elf)], capture_output=True, text=True, check=True)
    out = {}
    for line in res.stdout.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[0].startswith(".") and parts[1].isdigit():
            out[parts[0]] = int(parts[1])
    return out


def build(out: Path) -> dict[str, Any]:
    """Build the project in ``out`` with its Makefile (avr-gcc -mmcu=atmega8 -Os). Returns ``{"hex",
    "elf", "flash_bytes", "ram_bytes"}`` (flash = .text + .data, RAM = .data + .bss); FirmwareError
    when the toolchain is missing, the build fails, or the program is over 7 KB of flash or 1 KB of RAM."""
    require_tools("make", "avr-gcc", "avr-objcopy", "avr-size")
    res = subprocess.run(
        ["make", "-C", str(out), "--no-print-directory", "topotrack.hex"], capture_output=True, text=True
    )
    if res.returncode != 0:
        over = re.search(r"region `text' overflowed by (\d+) bytes", res.stderr)
        if over:
            _too_big(out, 8192 + int(over.group(1)), None)
        tail = "\n".join((res.stderr or res.stdout).strip().splitlines()[-12:])
        raise FirmwareError(f"{out}: the firmware build failed:\n{tail}")
    sec = _sections(out / "topotrack.elf")
    flash = sec.get(".text", 0) + sec.get(".data", 0)
    ram = sec.get(".data", 0) + sec.get(".bss", 0)
    info = {
        "hex": str(out / "topotrack.hex"),
        "elf": str(out / "topotrack.elf"),
        "flash_bytes": flash,
        "ram_bytes": ram,
    }
    if flash > FLASH_LIMIT_BYTES or ram > RAM_LIMIT_BYTES:
        _too_big(out, flash, ram)
    return info


def _too_big(out: Path, flash: int, ram: int | None) -> None:
    over = [
        f"flash {flash} of {FLASH_LIMIT_BYTES} bytes" if flash > FLASH_LIMIT_BYTES else "",
        f"RAM {ram} of {RAM_LIMIT_BYTES} bytes" if ram is not None and ram > RAM_LIMIT_BYTES else "",
    ]
    raise FirmwareError(
        f"{out}: the firmware does not fit the ATmega8: {', '.join(o for o in over if o)} (fewer "
        "plan segments: --precision high; or leave out --close-rotations, --approach, --recovery)"
    )
