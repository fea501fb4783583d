"""numba's on-disk cache, kept in step with the sources of the compiled modules.

numba checks a cached function against its own source file only. The compiled runs inline
functions of other modules (a run of :mod:`feedback_ik._compiled_run` holds the steps of
:mod:`feedback_ik._compiled`), so an edit of one module alone, such as a ``git pull`` into an
editable install, would leave the other modules' cached code as it was: the old step, reading
tables laid out anew. :func:`drop_stale_cache` keeps a digest of every compiled module's source
beside the cache, and deletes the cached functions when it changes; numba then compiles them
again on first use (or ``feedback-ik precompile`` does).
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Sequence
from pathlib import Path

#: The file, in the cache directory, that holds the digest of the sources the cache was made from.
STAMP = "feedback_ik-compiled-sources.sha256"
#: The files numba writes for a cached function (its index and its code).
CACHE_SUFFIXES = (".nbi", ".nbc")


def sources_digest(sources: Sequence[Path]) -> str:
    """The SHA-256 of the sources' names and contents, in the order given."""
    digest = hashlib.sha256()
    for source in sources:
        digest.update(source.name.encode())
        digest.update(b"\0")
        digest.update(source.read_bytes())
        digest.update(b"\0")
    return digest.hexdigest()


def drop_stale_cache(cache: Path, sources: Sequence[Path]) -> bool:
    """Delete the cached functions of ``sources`` in ``cache`` unless the stamp there holds the
    sources' digest, then write that digest.

    Args:
        cache: numba's cache directory for the sources (``__pycache__`` beside them).
        sources: The compiled modules' source files.

    Returns:
        Whether the stamp was missing or stale (and the functions cached were deleted). A
        cache directory that cannot be made or written is left alone: numba does not cache
        there either.
    """
    digest = sources_digest(sources)
    stamp = cache / STAMP
    try:
        if stamp.read_text().strip() == digest:
            return False
    except OSError:
        pass  # no stamp yet: whatever is cached predates it
    try:
        cache.mkdir(exist_ok=True)  # numba would make it: the stamp must be there first
    except OSError:
        return False
    if not os.access(cache, os.W_OK):
        return False
    stems = {source.stem for source in sources}
    for path in cache.iterdir():
        if path.suffix in CACHE_SUFFIXES and path.name.split(".", 1)[0] in stems:
            path.unlink(missing_ok=True)
    partial = cache / f"{STAMP}.{os.getpid()}"
    partial.write_text(digest + "\n")
    os.replace(partial, stamp)
    return True


#: Set (to any value) by ``feedback-ik precompile`` for itself and its workers, which compile
#: on purpose and need no word about it.
PRECOMPILING = "FEEDBACK_IK_PRECOMPILING"


def cache_is_empty(cache: Path, sources: Sequence[Path]) -> bool:
    """Whether ``cache`` holds no compiled function of ``sources`` (a fresh install, or one
    whose cache :func:`drop_stale_cache` just emptied)."""
    stems = {source.stem for source in sources}
    try:
        return not any(path.suffix == ".nbi" and path.name.split(".", 1)[0] in stems for path in cache.iterdir())
    except OSError:
        return True


def first_compile_notice(cache: Path) -> str:
    """The one line a process with an empty cache says before it compiles."""
    return (
        "numba's cache of feedback-ik's compiled stages is empty (" + str(cache) + "): this first run compiles "
        "the ones it uses for this machine, one to five minutes before its first step, once; "
        "`feedback-ik precompile` compiles them all ahead, on every core"
    )
