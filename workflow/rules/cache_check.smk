# A damaged between-workflow cache entry is recomputed, never read as a result.
#
# How Snakemake 9 (caching/local.py) stores an entry: one file per output, named
# <sha256 provenance hash><ext> in $SNAKEMAKE_OUTPUT_CACHE (a crush: <h>.summary.json,
# <h>.series.parquet, <h>.network.parquet, <h>.bonds.parquet; a tessellation <h>.parquet; a
# limit bound <h>.json). Each file is moved into a tmp<random>/ directory of the cache, then
# renamed onto its final name: one file is atomic, an entry of several files is not (they land
# one by one). An entry counts as cached when all its files exist; their content is never
# checked, and results/ holds symlinks into the cache. So a file truncated or overwritten after
# it was stored (a full disk, a copy of the cache cut short, a stray write) would be read by
# every later job and every other workflow sharing the cache.
#
# This check runs here, while the Snakefile is parsed, i.e. before the DAG is built: an entry
# moved away now is a cache miss for this very run, and its results/ symlinks dangle, so the job
# is planned again (a dry run shows it). An `onstart:` handler would be too late: it runs after
# the plan, which would already count on the entry. It runs whether or not --cache is on, since
# the results/ symlinks of an earlier run read the cache either way.
#
# Checked, per file: a .parquet starts and ends with the magic b"PAR1", its footer length fits
# the file and pyarrow.parquet.read_metadata parses the footer (no data page is read); a .json
# parses. A file of any other suffix is not ours and is left alone. A bad file's whole entry
# (every file with its hash) is moved into quarantine/ of the cache, with one warning line
# naming the file and what is wrong; nothing is deleted. An entry that cannot be moved (a
# read-only cache) stops the run with an error naming it, rather than be read. The check cannot
# see damage that keeps a valid footer (bytes overwritten inside a data page): that needs a full
# read.
#
# Speed: the cache holds thousands of files, so a file verified once is not opened again while
# its (size, mtime_ns, ctime_ns, inode) is unchanged, from an index .cache_check_index.json in
# the cache. Any write, truncation or rename of the file changes its ctime, which no user-space
# call can set back, so a file changed after its check is always checked again; a second run
# stats the files and reads the index only (tens of ms for thousands of files). The index is an
# optimisation only: it is written atomically (temp + rename), an unreadable one is ignored, and
# two workflows writing it at once lose at worst some entries, which are then checked again.
#
# A Snakemake killed while storing leaves its tmp<random>/ directory in the cache (never read
# by Snakemake); one older than a day cannot belong to a running store and is moved into
# quarantine/ too.
#
# Only the main Snakemake process checks (not jobs re-parsing the Snakefile on a cluster node).
import contextlib as _cc_contextlib
import json as _cc_json
import os as _cc_os
import re as _cc_re
import time as _cc_time

from snakemake.exceptions import WorkflowError
from snakemake.logging import logger as _cc_logger

CACHE_CHECK_INDEX = ".cache_check_index.json"
CACHE_CHECK_QUARANTINE = "quarantine"
_CC_ENTRY = _cc_re.compile(r"^([0-9a-f]{64})([._].+)$")
_CC_STALE_TMP_S = 86400.0


def _cc_parquet_problem(path):
    with open(path, "rb") as f:
        size = f.seek(0, 2)
        if size < 12:
            return f"truncated: {size} bytes, no Parquet header and footer"
        f.seek(0)
        head = f.read(4)
        f.seek(size - 8)
        tail = f.read(8)
    if head != b"PAR1" or tail[4:] != b"PAR1":
        return "no Parquet magic PAR1 at its start and end (truncated or overwritten)"
    footer = int.from_bytes(tail[:4], "little")
    if footer + 12 > size:
        return (
            f"Parquet footer of {footer} bytes does not fit in the file's {size} bytes"
        )
    import pyarrow.parquet as pq  # only when there is a file to check (import ~0.3 s)

    try:
        pq.read_metadata(path)
    except Exception as e:
        return f"unreadable Parquet footer ({type(e).__name__}: {' '.join(str(e).split())})"
    return None


def _cc_json_problem(path):
    try:
        with open(path, "rb") as f:
            _cc_json.loads(f.read())
    except ValueError as e:  # JSONDecodeError and UnicodeDecodeError
        return f"not valid JSON ({' '.join(str(e).split())})"
    return None


def cache_entry_problem(path):
    """What is wrong with cache file ``path`` (a string), or None (fine or not ours to judge)."""
    if path.endswith(".parquet"):
        return _cc_parquet_problem(path)
    if path.endswith(".json"):
        return _cc_json_problem(path)
    return None


def _cc_quarantine(cache, names):
    """Move ``names`` into quarantine/ (same filesystem: atomic renames); OSError if one of
    them cannot be moved."""
    qdir = _cc_os.path.join(cache, CACHE_CHECK_QUARANTINE)
    _cc_os.makedirs(qdir, exist_ok=True)
    for name in names:
        dest = _cc_os.path.join(qdir, name)
        if _cc_os.path.lexists(dest):
            dest += f".{_cc_time.strftime('%Y%m%dT%H%M%S')}.{_cc_os.getpid()}"
        try:
            _cc_os.replace(_cc_os.path.join(cache, name), dest)
        except FileNotFoundError:
            pass  # moved away by another workflow's check meanwhile


def check_output_cache(cache):
    """Verify every entry of the local cache directory ``cache``; move the bad ones into
    quarantine/. Returns the names of the files found bad."""
    if not _cc_os.path.isdir(cache):
        return []
    index_path = _cc_os.path.join(cache, CACHE_CHECK_INDEX)
    try:
        with open(index_path) as f:
            index = _cc_json.load(f)
        assert isinstance(index, dict)
    except (OSError, ValueError, AssertionError):
        index = {}
    seen, bad, entries, stale = {}, {}, {}, []
    now = _cc_time.time()
    with _cc_os.scandir(cache) as it:
        for e in it:
            if e.is_dir(follow_symlinks=False):
                if (
                    e.name.startswith("tmp")
                    and now - e.stat().st_mtime > _CC_STALE_TMP_S
                ):
                    stale.append(e.name)
                continue
            m = _CC_ENTRY.match(e.name)
            if m is None or not e.is_file(follow_symlinks=False):
                continue
            entries.setdefault(m.group(1), []).append(e.name)
            st = e.stat(follow_symlinks=False)
            stamp = [st.st_size, st.st_mtime_ns, st.st_ctime_ns, st.st_ino]
            if index.get(e.name) == stamp:
                seen[e.name] = stamp
                continue
            try:
                problem = cache_entry_problem(e.path)
            except FileNotFoundError:
                continue  # quarantined or replaced by a concurrent workflow
            except OSError as exc:
                problem = f"unreadable ({' '.join(str(exc).split())})"
            if problem is None:
                seen[e.name] = stamp
            else:
                bad[e.name] = problem
    by_entry = {}
    for name in sorted(bad):
        by_entry.setdefault(_CC_ENTRY.match(name).group(1), []).append(name)
    for h, names in by_entry.items():
        entry = sorted(entries[h])
        for name in names:
            _cc_logger.warning(
                f"Cache check: {_cc_os.path.join(cache, name)} is damaged: {bad[name]}; "
                f"its entry ({len(entry)} file(s)) is moved into {CACHE_CHECK_QUARANTINE}/ and "
                "the job is recomputed."
            )
        try:
            _cc_quarantine(cache, entry)
        except OSError as exc:  # e.g. a read-only shared cache: never go on to read it
            raise WorkflowError(
                f"Cache check: cannot move the damaged entry {h} out of {cache} ({exc}); "
                "remove its files by hand, or run with another SNAKEMAKE_OUTPUT_CACHE."
            )
        for n in entry:
            seen.pop(n, None)
    if stale:
        _cc_logger.warning(
            f"Cache check: moved {len(stale)} store directory(ies) left by a killed Snakemake "
            f"({', '.join(stale)}) into {CACHE_CHECK_QUARANTINE}/."
        )
        try:
            _cc_quarantine(cache, stale)
        except OSError as exc:  # never read by Snakemake: harmless where it is
            _cc_logger.warning(f"Cache check: could not move them ({exc}).")
    if seen != index:
        tmp = f"{index_path}.tmp-{_cc_os.getpid()}"
        try:
            with open(tmp, "w") as f:
                _cc_json.dump(seen, f, separators=(",", ":"))
            _cc_os.replace(tmp, index_path)
        except OSError as exc:  # a read-only cache: checked anyway, just not remembered
            _cc_logger.debug(f"Cache check: index not written ({exc})")
            with _cc_contextlib.suppress(OSError):
                _cc_os.remove(tmp)
    return sorted(bad)


_cc_cache = _cc_os.environ.get("SNAKEMAKE_OUTPUT_CACHE", "")
if workflow.is_main_process and _cc_cache and "://" not in _cc_cache:
    check_output_cache(_cc_cache)
