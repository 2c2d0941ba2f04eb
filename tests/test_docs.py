"""The README and docs/ are accurate: the quickstart's commands exist, every relative link resolves,
the README stays short, and project files describe the code rather than the history of its work."""
from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = sorted((ROOT / "docs").glob("*.md"))
README_MAX_LINES = 200

_FENCE = re.compile(r"^```(\w*)[^\n]*\n(.*?)^```", re.S | re.M)
_LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")


def _sections(text: str, pattern: str) -> list[str]:
    """The bodies of the level-2 sections whose heading matches ``pattern`` (case-insensitive)."""
    parts = re.split(r"^## ", text, flags=re.M)
    return [p for p in parts[1:] if re.match(pattern, p.splitlines()[0], re.I)]


def _bash_blocks(text: str) -> list[str]:
    return [body for lang, body in _FENCE.findall(text) if lang in ("bash", "sh", "shell", "console")]


def _prism_commands(block: str) -> list[list[str]]:
    """Every `prism ...` invocation in a shell block, as its arguments after the executable."""
    out = []
    for line in block.replace("\\\n", " ").splitlines():
        line = line.split(" #", 1)[0].strip()
        if not line or line.startswith("#"):
            continue
        for segment in re.split(r"&&|\|\||;|\|", line):
            try:
                words = shlex.split(segment)
            except ValueError:
                continue
            for i, w in enumerate(words):
                if w == "prism" or w.endswith("/prism"):
                    out.append(words[i + 1:])
                    break
    return out


def _prism_executable() -> list[str]:
    exe = Path(sys.executable).parent / "prism"
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "prism.cli"]


def _quickstart_commands() -> list[list[str]]:
    text = README.read_text()
    sections = _sections(text, r"(quick ?start|try it)")
    assert sections, "README.md has no Quickstart / Try it section"
    cmds = [c for s in sections for b in _bash_blocks(s) for c in _prism_commands(b)]
    assert cmds, "the README's quickstart shows no prism command"
    return cmds


def test_quickstart_keeps_the_setup_and_test_commands():
    text = "\n".join(_sections(README.read_text(), r"(quick ?start|try it)"))
    assert "bash scripts/setup.sh && .venv/bin/prism run\n" in text
    assert "bash scripts/setup.sh && .venv/bin/python -m pytest -q\n" in text
    assert "--preset quick" in text and "PRISM_SKIP_APT=1" in text and "report.html" in text


@pytest.mark.parametrize("args", _quickstart_commands(), ids=lambda a: " ".join(["prism", *a]) or "prism")
def test_quickstart_command_exists(args):
    """Each quickstart command parses: run with --help, it prints its usage and exits 0."""
    res = subprocess.run([*_prism_executable(), *args, "--help"], capture_output=True, text=True,
                         timeout=120, cwd=ROOT)
    assert res.returncode == 0, f"prism {' '.join(args)} --help: {res.stderr[-2000:]}"
    assert "usage: prism" in res.stdout


def _other_readme_commands() -> list[list[str]]:
    quick = _quickstart_commands()
    cmds = []
    for c in (c for b in _bash_blocks(README.read_text()) for c in _prism_commands(b)):
        if c not in quick and c not in cmds:
            cmds.append(c)
    return cmds


@pytest.mark.parametrize("args", _other_readme_commands(), ids=lambda a: " ".join(["prism", *a]) or "prism")
def test_readme_command_parses(args):
    """The README's other shell examples parse too (their options exist, their choices are valid)."""
    res = subprocess.run([*_prism_executable(), *args, "--help"], capture_output=True, text=True,
                         timeout=120, cwd=ROOT)
    assert res.returncode == 0, f"prism {' '.join(args)} --help: {res.stderr[-2000:]}"


def test_every_readme_command_is_a_prism_subcommand():
    """Every `prism <command>` shown anywhere in the README names a subcommand that exists."""
    from prism.cli import build_parser
    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    text = README.read_text()
    shown = {c[0] for b in _bash_blocks(text) for c in _prism_commands(b) if c}
    shown |= set(re.findall(r"`prism ([a-z][a-z-]*)", text))
    shown -= {"--version", "--help"}
    missing = sorted(shown - set(sub.choices))
    assert not missing, f"README shows prism commands that do not exist: {missing}"


def _links(path: Path) -> list[str]:
    text = _FENCE.sub("", path.read_text())          # links inside code blocks are not links
    text = re.sub(r"`[^`\n]*`", "", text)
    return _LINK.findall(text)


def _anchor(heading: str) -> str:
    """GitHub's anchor for a heading."""
    h = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return h.replace(" ", "-")


def _anchors(path: Path) -> set[str]:
    text = _FENCE.sub("", path.read_text())
    return {_anchor(m) for m in re.findall(r"^#{1,6} +(.+?) *$", text, flags=re.M)}


@pytest.mark.parametrize("path", [README, *DOCS], ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(path):
    broken = []
    for target in _links(path):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.I):    # http:, https:, mailto:
            continue
        file_part, _, frag = target.partition("#")
        dest = (path.parent / file_part).resolve() if file_part else path
        if not dest.exists():
            broken.append(target)
        elif frag and dest.suffix == ".md" and frag not in _anchors(dest):
            broken.append(target)
    assert not broken, f"{path.relative_to(ROOT)}: links to nothing: {broken}"


def test_readme_is_short():
    n = len(README.read_text().splitlines())
    assert n <= README_MAX_LINES, f"README.md has {n} lines (at most {README_MAX_LINES}); move detail to docs/"


def test_no_work_history_in_project_files():
    """Project files state what the code does; they do not narrate the sessions it was written in."""
    ordinals = "|".join(["first", "second", "third", "fourth", "fifth", "sixth", "seventh", "eighth", "ninth"])
    pattern = re.compile(r"(" + ordinals + r") " + "session" + r"|" + "session" + r" [0-9]", re.I)
    hits = []
    files = [README, *(ROOT / "docs").rglob("*"), *(ROOT / "prism").rglob("*"), *(ROOT / "tests").rglob("*")]
    for f in files:
        if not f.is_file() or f.suffix in (".png", ".pt", ".hdf5", ".npz", ".pyc") or "__pycache__" in f.parts:
            continue
        try:
            text = f.read_text()
        except UnicodeDecodeError:
            continue
        for no, line in enumerate(text.splitlines(), 1):
            if pattern.search(line):
                hits.append(f"{f.relative_to(ROOT)}:{no}: {line.strip()[:120]}")
    assert not hits, "work history in project files:\n" + "\n".join(hits)
