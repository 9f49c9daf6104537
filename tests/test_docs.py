"""The documentation's code blocks are commands that really run (docs/architecture.md, "About
these docs").

- Every ```` ```python ```` block of README.md and docs/*.md runs, in a temporary folder that
  holds quick-preset policies under the names the pages use (``mu.npz``, ``gamma.npz``,
  ``quick.npz``), unless the line before it is ``<!-- not-tested: REASON -->``.
- Every ``uavtrack`` command of the ```` ```sh ```` and ```` ```console ```` blocks parses with the
  CLI's own parser (:func:`uavtrack.cli.build_parser`): bash runs each block with nothing on
  its PATH but a stub ``uavtrack`` that records its arguments, so loops, quoting and variables
  expand as a reader's shell expands them, and nothing else runs.
- Every inline ``uavtrack ...`` code span (the command tables, the prose) names a command that
  exists, with options that command has.
- The shell blocks marked ``<!-- test: run -->`` (the quick-preset walk-through of Getting
  started) run for real.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

import uavtrack
from uavtrack.cli import build_parser

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
NOT_TESTED = re.compile(r"<!--\s*not-tested:\s*\S.*-->")
RUN = re.compile(r"<!--\s*test:\s*run\s*-->")
FENCE = re.compile(r"^(\s*)(`{3,}|~{3,})\s*([\w+-]*)")
SHELLS = {"sh", "bash", "shell", "console"}
INLINE = re.compile(r"(?<!`)`(uavtrack [^`]+)`(?!`)")
END = "\x1e"  # the stub's end-of-command mark
COMMAND_LINE = re.compile(r"(^|[;&|]\s*|\bdo\s+)uavtrack\s", re.M)


@dataclass(frozen=True)
class Block:
    page: Path
    line: int  # of the opening fence, 1-based
    lang: str
    code: str
    marker: str  # the HTML comment on the line before the fence, or ""

    @property
    def where(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"


def blocks(page: Path) -> list[Block]:
    """The fenced code blocks of ``page``, with the marker comment before each."""
    lines = page.read_text(encoding="utf-8").splitlines()
    out, i = [], 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        indent, fence, lang = m.groups()
        prev = next((x.strip() for x in reversed(lines[:i]) if x.strip()), "")
        body, j = [], i + 1
        while j < len(lines) and not lines[j].strip().startswith(fence):
            body.append(lines[j][len(indent) :] if lines[j].startswith(indent) else lines[j])
            j += 1
        marker = prev if prev.startswith("<!--") else ""
        out.append(Block(page, i + 1, lang.lower(), "\n".join(body) + "\n", marker))
        i = j + 1
    return out


def prose(page: Path) -> str:
    """The text of ``page`` outside its fenced code blocks."""
    text, inside = [], None
    for line in page.read_text(encoding="utf-8").splitlines():
        m = FENCE.match(line)
        if inside is None and m:
            inside = m.group(2)
        elif inside is not None and line.strip().startswith(inside):
            inside = None
        elif inside is None:
            text.append(line)
    return "\n".join(text)


ALL = [b for page in PAGES for b in blocks(page)]
PYTHON = [b for b in ALL if b.lang in {"python", "py"}]
SHELL = [b for b in ALL if b.lang in SHELLS]


def test_the_pages_have_examples() -> None:
    """The extraction finds what the pages hold (a broken fence pattern would pass everything)."""
    assert len(PYTHON) >= 6, [b.where for b in PYTHON]
    assert len(SHELL) >= 15, [b.where for b in SHELL]
    assert any(RUN.fullmatch(b.marker) for b in SHELL)
    for b in PYTHON + SHELL:
        assert not b.marker or NOT_TESTED.fullmatch(b.marker) or RUN.fullmatch(b.marker), (
            f"{b.where}: unknown marker {b.marker!r}"
        )


# -- the Python blocks -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def policies(
    tmp_path_factory: pytest.TempPathFactory, mu: uavtrack.Policy, gamma: uavtrack.Policy
) -> Path:
    """A folder with the session's quick policies under the names the pages load."""
    folder = tmp_path_factory.mktemp("docs-policies")
    mu.save(folder / "mu.npz")
    mu.save(folder / "quick.npz")
    gamma.save(folder / "gamma.npz")
    return folder


def _fresh_folder(tmp_path: Path, policies: Path) -> Path:
    for f in policies.iterdir():
        shutil.copy(f, tmp_path / f.name)
    return tmp_path


@pytest.mark.parametrize("block", PYTHON, ids=[b.where for b in PYTHON])
def test_python_block_runs(
    block: Block, tmp_path: Path, policies: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    if NOT_TESTED.fullmatch(block.marker):
        pytest.skip(block.marker)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.chdir(_fresh_folder(tmp_path, policies))
    code = compile(block.code, block.where, "exec")
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        exec(code, {"__name__": "__main__"})


# -- the shell blocks ------------------------------------------------------------------------


def recorded_commands(block: Block, tmp_path: Path) -> list[list[str]]:
    """The argument lists of every ``uavtrack`` command ``block`` runs, as bash expands them."""
    stubs = tmp_path / "stub-bin"
    stubs.mkdir()
    stub = stubs / "uavtrack"
    stub.write_text(f'#!/bin/bash\nprintf "%s\\0" "$@" "{END}" >> "$UAVTRACK_ARGV_LOG"\n')
    stub.chmod(0o755)
    log = tmp_path / "argv.log"
    log.touch()
    code = block.code
    if block.lang == "console":  # only the prompt lines (and their continuations) are commands
        keep, going = [], False
        for line in code.splitlines():
            if line.startswith("$ ") or going:
                keep.append(line[2:] if line.startswith("$ ") else line)
                going = line.rstrip().endswith("\\")
        code = "\n".join(keep) + "\n"
    script = "command_not_found_handle() { return 0; }\n" + code
    subprocess.run(
        ["/bin/bash", "-c", script],
        cwd=tmp_path,
        timeout=30,
        check=False,
        capture_output=True,
        env={"PATH": str(stubs), "HOME": str(tmp_path), "UAVTRACK_ARGV_LOG": str(log)},
    )
    commands, current = [], []
    for arg in log.read_text(encoding="utf-8").split("\0")[:-1]:
        if arg == END:
            commands.append(current)
            current = []
        else:
            current.append(arg)
    return commands


def parse_error(argv: list[str]) -> str | None:
    """What the CLI's parser says against ``argv`` (None: it parses)."""
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            build_parser().parse_args(argv)
    except SystemExit as exc:
        if exc.code not in (0, None):
            return err.getvalue().strip().splitlines()[-1]
    return None


@pytest.mark.parametrize("block", SHELL, ids=[b.where for b in SHELL])
def test_shell_block_commands_parse(block: Block, tmp_path: Path) -> None:
    commands = recorded_commands(block, tmp_path)
    if COMMAND_LINE.search(block.code):
        assert commands, f"{block.where}: bash ran no uavtrack command of the block"
    for argv in commands:
        assert (error := parse_error(argv)) is None, (
            f"{block.where}: uavtrack {' '.join(argv)}\n{error}"
        )


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def _option(token: str) -> str | None:
    """``--option`` in a token of a synopsis such as ``[--preset NAME``, ``--wind=0,3``."""
    token = token.strip("[](){}.,;:'\"")
    if not re.fullmatch(r"--?[a-zA-Z][\w-]*(=.*)?", token):
        return None
    return token.split("=", 1)[0]


def inline_commands() -> list[tuple[str, str]]:
    out = []
    for page in PAGES:
        for m in INLINE.finditer(prose(page)):
            out.append((f"{page.relative_to(ROOT)}", m.group(1).replace("\\|", "|")))
    return out


INLINE_COMMANDS = inline_commands()


def test_inline_commands_exist() -> None:
    """Each ``uavtrack ...`` span names existing (sub)commands and options of theirs."""
    assert len(INLINE_COMMANDS) >= 20
    problems = []
    for where, span in INLINE_COMMANDS:
        words = span.split()[1:]
        parser = build_parser()
        if words and words[0].isupper():  # a placeholder: `uavtrack COMMAND --help`
            continue
        # walk down the sub-commands: `plot surface POLICY ...`; `a|b|c` lists alternatives
        while words and (subs := _subparsers(parser)) and not words[0].startswith("-"):
            names = [w for w in words[0].split("|") if w not in {"...", "…"}]
            missing = [n for n in names if n not in subs]
            if missing:
                problems.append(f"{where}: `{span}`: no command {', '.join(missing)}")
                break
            parser, words = subs[names[0]], words[1:]
        for token in " ".join(words).replace("|", " ").split():
            opt = _option(token)
            if opt and opt not in parser._option_string_actions:
                problems.append(f"{where}: `{span}`: {parser.prog} has no option {opt}")
    assert not problems, "\n".join(problems)


RUNNABLE = [b for b in SHELL if RUN.fullmatch(b.marker)]


@pytest.mark.parametrize("block", RUNNABLE, ids=[b.where for b in RUNNABLE])
def test_marked_shell_block_runs(block: Block, tmp_path: Path) -> None:
    """The block, run for real by bash with ``uavtrack`` the CLI of this interpreter."""
    shims = tmp_path / "shim-bin"
    shims.mkdir()
    shim = shims / "uavtrack"
    shim.write_text(f'#!/bin/sh\nexec "{sys.executable}" -m uavtrack "$@"\n')
    shim.chmod(0o755)
    work = tmp_path / "work"
    work.mkdir()
    package_root = str(Path(uavtrack.__file__).resolve().parents[1])
    env = dict(
        os.environ,
        PATH=f"{shims}{os.pathsep}{os.environ.get('PATH', '')}",
        MPLBACKEND="Agg",
        PYTHONPATH=os.pathsep.join([package_root, *filter(None, [os.environ.get("PYTHONPATH")])]),
    )
    done = subprocess.run(
        ["/bin/bash", "-e", "-c", block.code],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert done.returncode == 0, f"{block.where}: exit {done.returncode}\n{done.stderr[-3000:]}"


# -- the site's notation hook ----------------------------------------------------------------


def test_notation_hook_marks_up_symbols_not_identifiers() -> None:
    """docs/_ext/hooks.py: subscripts of one-letter symbols, in text only."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("docs_hooks", ROOT / "docs/_ext/hooks.py")
    assert spec and spec.loader
    hooks = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(hooks)
    html = (
        "V_{k+1}(q(ζ'_i)) over N_p, N_p^−0.5; G_ij, θ̇_d, σ_s², 2ζω_n; uav_step, n_states,"
        " a_b_c, JOB_RUNS"
        ' <code>μ_0</code> <h2 class="doc doc-heading">x_1</h2>'
    )
    assert hooks.math_html(html) == (
        "V<sub>k+1</sub>(q(ζ'<sub>i</sub>)) over N<sub>p</sub>, N<sub>p</sub><sup>−0.5</sup>; "
        "G<sub>ij</sub>, θ̇<sub>d</sub>, σ<sub>s</sub>², 2ζω<sub>n</sub>; uav_step, n_states,"
        " a_b_c, JOB_RUNS"
        ' <code>μ_0</code> <h2 class="doc doc-heading">x_1</h2>'
    )
