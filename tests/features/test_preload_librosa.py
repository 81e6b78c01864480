"""librosa's gufuncs are compiled once, in the parent, before worker processes start.

Workers compiling them at the same time can leave mismatched cache files (numba/numba#10128) and
every later onset detection then segfaults; this happened in CI with a fresh virtualenv.
"""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

# Runs in a fresh process: NUMBA_CACHE_DIR is read once, when numba is imported.
_SCRIPT = textwrap.dedent(
    """
    import multiprocessing as mp
    import sys
    from pathlib import Path

    def files(root):
        return {p.name: p.stat().st_mtime_ns for p in Path(root).rglob("*") if p.is_file()}

    def worker(_):
        # What a preprocessing worker does first with audio: the modules defining gufuncs.
        import librosa.beat, librosa.core.audio, librosa.core.pitch, librosa.onset
        import librosa.util.utils  # noqa: F401

    if __name__ == "__main__":
        from cospeech.features.audio import preload_librosa

        preload_librosa()
        before = files(sys.argv[1])
        with mp.get_context("spawn").Pool(2) as pool:
            pool.map(worker, range(2))
        after = files(sys.argv[1])
        print(len(before), sum(1 for n in before if "peak_pick" in n), int(after == before))
    """
)


def test_preload_compiles_the_gufuncs_so_spawned_workers_compile_none(tmp_path: Path) -> None:
    script = tmp_path / "preload.py"
    script.write_text(_SCRIPT)
    numba_cache = tmp_path / "numba"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(numba_cache)}
    done = subprocess.run(
        [sys.executable, str(script), str(numba_cache)],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    n_files, n_peak_pick, unchanged = map(int, done.stdout.split())
    # The parent wrote the cache, peak picking's index and data files among it ...
    assert n_peak_pick >= 3
    assert n_files > n_peak_pick
    # ... and the workers found it complete: they wrote nothing.
    assert unchanged == 1
