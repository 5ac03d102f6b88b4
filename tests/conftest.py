"""Helpers shared by the test files."""
import re
import shutil
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PROJECT = ("Snakefile", "workflow", "config", "profiles", "bcm")  # what a workflow run needs


def copy_project(dest):
    """Copy the workflow and the engine it hashes into ``dest`` (a test's own project copy)."""
    for name in PROJECT:
        src = REPO / name
        if src.is_dir():
            shutil.copytree(src, dest / name, ignore=shutil.ignore_patterns("*.pyc"))
        else:
            shutil.copy2(src, dest / name)


def committed(rel):
    """The bytes of ``rel`` (a path under the project) as committed: from git's index in a git
    checkout, so that a run that writes over the committed file does not count; else the copy's."""
    if shutil.which("git") and (REPO / ".git").exists():
        staged = subprocess.run(["git", "show", f":{rel}"], cwd=REPO, capture_output=True)
        assert staged.returncode == 0, f"{rel} is not committed"
        return staged.stdout
    return (REPO / rel).read_bytes()


def md_table_rows(text, header):
    """The rows of the Markdown table whose header line starts with ``header``, as lists of cells
    (split on unescaped pipes, as Markdown renders them; ``\\|`` inside a cell read back as ``|``)."""
    lines = text.splitlines()
    i = next(k for k, line in enumerate(lines) if line.startswith(header))
    rows = []
    for line in lines[i + 2:]:
        if not line.startswith("|"):
            break
        rows.append([c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", line.strip()[1:-1])])
    return rows
