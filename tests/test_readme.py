"""The README stays true: its Python example runs, its commands exist in the Makefile and the CLI."""

from __future__ import annotations

import re
from pathlib import Path

from jumpbot_pin.cli import get_argument_parser

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def test_python_example_runs():
    blocks = re.findall(r"```python\n(.*?)```", README, flags=re.S)
    assert blocks
    for block in blocks:
        exec(compile(block, "README.md", "exec"), {})


def test_the_two_commands_are_make_targets_and_ci_runs_the_test_one():
    first_screen = "\n".join(README.splitlines()[:20])
    assert "make jump" in first_screen and "make test" in first_screen
    makefile = (ROOT / "Makefile").read_text(encoding="utf-8")
    assert re.search(r"^jump:", makefile, flags=re.M) and re.search(r"^test:", makefile, flags=re.M)
    assert "make test" in (ROOT / ".ci" / "run").read_text(encoding="utf-8")


def test_documented_cli_commands_parse():
    parser = get_argument_parser()
    lines = re.findall(r"^\.venv/bin/jumpbot (.*?)(?:\s{2,}#.*)?$", README, flags=re.M)
    assert len(lines) >= 4, lines
    for line in lines:  # argparse raises SystemExit on anything it does not accept
        args = parser.parse_args(line.split())
        assert args.command == line.split()[0]
