"""The compiled modules' cache is dropped when any of their sources changes
(feedback_ik._numba_cache): numba checks a cached function against its own file only, and the
compiled runs inline functions of other files."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from feedback_ik._numba_cache import STAMP, drop_stale_cache


def make_tree(tmp_path: Path) -> tuple[Path, list[Path]]:
    sources = [tmp_path / "_compiled.py", tmp_path / "_compiled_run.py"]
    sources[0].write_text("def step(): return 1\n")
    sources[1].write_text("from ._compiled import step\n")
    return tmp_path / "__pycache__", sources


def cached(cache: Path, stem: str) -> list[Path]:
    files = [cache / f"{stem}.run-12.py311.nbi", cache / f"{stem}.run-12.py311.1.nbc"]
    for path in files:
        path.write_bytes(b"compiled")
    return files


def test_an_edit_of_one_module_drops_every_compiled_modules_cache(tmp_path: Path) -> None:
    cache, sources = make_tree(tmp_path)
    assert drop_stale_cache(cache, sources)  # the first import: no stamp yet, the directory made
    assert (cache / STAMP).is_file()
    run_files, step_files = cached(cache, "_compiled_run"), cached(cache, "_compiled")
    other = cache / "unrelated.cpython-311.pyc"
    other.write_bytes(b"bytecode")
    assert not drop_stale_cache(cache, sources)  # the same sources: the cache stays
    assert all(path.exists() for path in run_files + step_files)
    sources[0].write_text("def step(): return 2\n")  # _compiled.py alone changes
    assert drop_stale_cache(cache, sources)
    assert not any(path.exists() for path in run_files + step_files)  # _compiled_run's too
    assert other.exists()  # files that are not the compiled modules' are left alone
    assert not drop_stale_cache(cache, sources)


def test_a_cache_made_before_the_stamp_is_dropped(tmp_path: Path) -> None:
    cache, sources = make_tree(tmp_path)
    cache.mkdir()
    files = cached(cache, "_compiled")
    assert drop_stale_cache(cache, sources)
    assert not any(path.exists() for path in files)


def test_the_installed_cache_carries_the_stamp_of_its_sources() -> None:
    """Importing the compiled stage stamps the package's cache with its sources' digest, so
    that a later import keeps what precompile compiled."""
    pytest.importorskip("numba", reason="the cache is numba's (the 'fast' extra)")
    import feedback_ik._compiled as compiled

    package = Path(compiled.__file__).parent
    sources = compiled.compiled_sources()
    names = {source.name for source in sources}
    assert names >= {"_compiled.py", "_compiled_run.py", "_compiled_poses.py", "checks.py"}
    assert not drop_stale_cache(package / "__pycache__", sources)


def test_a_first_run_with_an_empty_cache_says_it_will_compile_once(tmp_path) -> None:
    """On a fresh install, ``feedback-ik track`` printed nothing for 4 min 52 s while numba
    compiled. A process whose cache is empty now says so once, before compiling, with the
    precompile hint; ``feedback-ik precompile`` itself says nothing, and a warm cache nothing."""
    script = "import feedback_ik._compiled as c; print(c.CACHE_DIRECTORY)"
    cold = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=cold, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stderr.count("numba's cache of feedback-ik's compiled stages is empty") == 1
    assert "feedback-ik precompile" in done.stderr and str(tmp_path / "cache") in done.stdout
    quiet = {**cold, "FEEDBACK_IK_PRECOMPILING": "1"}
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=quiet, timeout=300)
    assert "cache" not in done.stderr
    help_text = [sys.executable, "-m", "feedback_ik.cli", "precompile", "--help"]  # builds every command's parser
    done = subprocess.run(help_text, capture_output=True, text=True, env=cold, timeout=300)
    assert done.returncode == 0 and "numba's cache" not in done.stderr, done.stderr
    warm = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=os.environ, timeout=300)
    assert "cache" not in warm.stderr  # the README's test line precompiles before the suite
