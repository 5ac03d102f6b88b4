"""Helpers shared by the test files."""
import shutil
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
