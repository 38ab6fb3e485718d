"""Every benchmark's documented usage, ``./run python benchmarks/NAME.py ...``, imports: ``--help`` through the
repository's own ``run`` wrapper (which puts the repository root on the import path) exits 0."""
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = sorted(p for p in (ROOT / "benchmarks").glob("*.py")
                 if not p.name.startswith("_") and 'if __name__ == "__main__":' in p.read_text())


def _help(script: Path):
    r = subprocess.run(["bash", str(ROOT / "run"), "python", str(script.relative_to(ROOT)), "--help"], cwd=ROOT,
                       capture_output=True, text=True, timeout=300)
    return script.name, r.returncode, r.stderr[-400:]


def test_every_benchmark_script_runs_from_the_wrapper():
    assert len(SCRIPTS) >= 20
    with ThreadPoolExecutor(2) as ex:
        bad = [(n, err) for n, rc, err in ex.map(_help, SCRIPTS) if rc != 0]
    assert not bad, bad
