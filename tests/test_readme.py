"""README.md as a user reads it: the quick starts run as shown, every other ``topotrack`` command in a
shell block is one the CLI accepts, and nothing points outside the repository."""

from __future__ import annotations

import os
import re
import shlex
import shutil
from pathlib import Path

import pytest
import typer.main

from topotrack.cli.main import app

from _cli import EXE, run_cli

ROOT = Path(__file__).parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
HAS_AVR = all(shutil.which(t) for t in ("avr-gcc", "avr-objcopy", "avr-size", "make"))


def _blocks(text: str) -> list[str]:
    return re.findall(r"^```sh\n(.*?)^```", text, flags=re.S | re.M)


def _commands(block: str) -> list[list[str]]:
    """The block's commands as argument lists (comments dropped, backslash continuations joined)."""
    out = []
    for line in block.replace("\\\n", " ").splitlines():
        words = shlex.split(line, comments=True)
        if words:
            out.append(words)
    return out


def _quick_starts() -> str:
    return README[README.index("\n## Quick starts") : README.index("\n## Command line")]


def _parse(words: list[str]) -> None:
    """Parse a ``topotrack …`` command as the CLI would, without running it (the parser's usage error if
    not: typer carries its own click, so its classes are known here by what they do)."""
    cmd = typer.main.get_command(app)
    name, args = "topotrack", words[1:]
    while True:
        ctx = cmd.make_context(name, list(args), resilient_parsing=False)
        if not hasattr(cmd, "resolve_command"):  # a command, not a group
            return
        sub_name, sub, rest = cmd.resolve_command(ctx, ctx._protected_args + ctx.args)
        assert sub is not None, words
        cmd, name, args = sub, sub_name, rest


def test_every_topotrack_command_in_a_shell_block_is_one_the_cli_accepts():
    commands = [w for b in _blocks(README) for w in _commands(b) if w[0] == "topotrack"]
    assert len(commands) >= 25
    for words in commands:
        try:
            _parse(words)
        except Exception as err:  # the parser's UsageError (typer's own click)
            pytest.fail(f"README: {' '.join(words)}: {getattr(err, 'format_message', err.__str__)()}")
    others = {w[0] for b in _blocks(README) for w in _commands(b) if w[0] != "topotrack"}
    assert others <= {"make", "pip", "sudo", "stty", "cat", "ros2", "python"}, others


def test_nothing_in_the_readme_points_outside_the_repository():
    for needle in ("../shared", "SPEC.md", "structure-check", "thesis.txt"):
        assert needle not in README, needle
    for link in re.findall(r"\]\(([^)#]+)\)", README):
        if not link.startswith(("http://", "https://")):
            assert (ROOT / link).exists(), link


@pytest.mark.slow
def test_the_quick_starts_run_as_shown(tmp_path):
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    env = {**os.environ, "PATH": f"{EXE.parent}{os.pathsep}{os.environ['PATH']}"}
    blocks = _blocks(_quick_starts())
    assert len(blocks) == 4  # one per role
    skipped = []
    for block in blocks:
        for words in _commands(block):
            assert words[0] == "topotrack", words
            if "firmware" in words and "--build" in words and not HAS_AVR:
                skipped.append(" ".join(words))
                continue
            p = run_cli(*words[1:], cwd=tmp_path, env=env, timeout=600)
            assert p.returncode == 0, (words, p.stderr[-2000:])
            assert "Traceback" not in p.stderr
    for out in (
        "arcs.png",
        "run.png",
        "kr.png",
        "factory.geojson",
        "run.mcap",
        "layout.json",
        "kr/summary.png",
        "desk.pdf",
        "my_asuro.toml",
    ):
        assert (tmp_path / out).stat().st_size > 0, out
    if skipped:
        pytest.skip(
            "the AVR toolchain is not installed (apt-get install gcc-avr avr-libc binutils-avr; .ci/run "
            f"installs it): not run: {'; '.join(skipped)}"
        )
    assert (tmp_path / "fw" / "topotrack.hex").exists() and (tmp_path / "check" / "topotrack.hex").exists()
