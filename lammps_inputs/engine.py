"""Finding and starting the LAMMPS of the PyPI wheel, with its MPI library made loadable.

The ``lammps`` wheel links ``libmpi.so.12``, which the ``mpich`` wheel installs in ``<venv>/lib``,
a folder that is not on the loader path. :func:`ensure_mpi_loadable` preloads it (``RTLD_GLOBAL``)
so that ``import lammps`` works; :func:`lammps_env` gives subprocesses a loader path with it.
Every project module that starts LAMMPS goes through here, so no user sees the loader error.
"""
from __future__ import annotations

import ctypes
import functools
import os
import shlex
import shutil
import sys
from pathlib import Path


@functools.lru_cache(maxsize=None)
def mpi_library_dir() -> Path | None:
    """Folder holding the mpich wheel's ``libmpi.so.12`` (None if mpich is not installed)."""
    try:
        from importlib import metadata

        for f in metadata.files("mpich") or []:
            if str(f).endswith("libmpi.so.12"):
                return Path(f.locate()).resolve().parent
    except Exception:  # mpich not installed: the lammps wheel may be a non-MPI build
        pass
    cand = Path(sys.prefix) / "lib" / "libmpi.so.12"
    return cand.parent if cand.exists() else None


@functools.lru_cache(maxsize=None)
def ensure_mpi_loadable() -> None:
    """Preload libmpi.so.12 globally so that the lammps shared library resolves it."""
    d = mpi_library_dir()
    if d is not None:
        ctypes.CDLL(str(d / "libmpi.so.12"), mode=ctypes.RTLD_GLOBAL)


def lammps(*cmdargs: str):
    """A ``lammps.lammps`` instance (in-process), quiet by default."""
    ensure_mpi_loadable()
    from lammps import lammps as _lammps

    args = list(cmdargs) if cmdargs else ["-log", "none", "-screen", "none", "-nocite"]
    return _lammps(cmdargs=args)


def lammps_env(threads: int = 1) -> dict[str, str]:
    """Environment for a LAMMPS subprocess: MPI library on the loader path, OpenMP threads set."""
    env = dict(os.environ)
    d = mpi_library_dir()
    if d is not None:
        old = env.get("LD_LIBRARY_PATH", "")
        env["LD_LIBRARY_PATH"] = f"{d}:{old}" if old else str(d)
    env["OMP_NUM_THREADS"] = str(int(threads))
    return env


def lmp_command(ranks: int = 1, threads: int = 1, launcher: str | None = None) -> list[str]:
    """argv prefix that runs the wheel's ``lmp`` with ``ranks`` MPI ranks and ``threads`` OpenMP threads.

    ``launcher``: the MPI launcher command (Snakemake's ``mpi`` resource), e.g. ``srun`` inside a SLURM job
    (then ``srun -n R --cpus-per-task T lmp ...``: the job's tasks and cpus per task); None or ``mpiexec``:
    the wheel's mpiexec (``mpiexec -n R lmp ...``)."""
    if ranks < 1 or threads < 1:
        raise ValueError(f"ranks and threads must be >= 1 (got ranks={ranks}, threads={threads})")
    bindir = Path(sys.executable).parent
    lmp = shutil.which("lmp", path=str(bindir)) or shutil.which("lmp")
    cmd = [lmp] if lmp else [sys.executable, "-c", "import sys; from lammps.executable import lmp; sys.exit(lmp())"]
    if launcher and Path(shlex.split(launcher)[0]).name == "srun":
        cmd = shlex.split(launcher) + ["-n", str(int(ranks)), "--cpus-per-task", str(int(threads))] + cmd
    elif launcher and Path(shlex.split(launcher)[0]).name != "mpiexec":
        cmd = shlex.split(launcher) + ["-n", str(int(ranks))] + cmd
    elif ranks > 1:
        mpiexec = shutil.which("mpiexec", path=str(bindir)) or shutil.which("mpiexec")
        if mpiexec is None:
            raise RuntimeError("ranks > 1 needs mpiexec (pip install 'lammps[mpi]' provides it)")
        cmd = [mpiexec, "-n", str(int(ranks))] + cmd
    if threads > 1:
        cmd += ["-sf", "omp", "-pk", "omp", str(int(threads))]
    return cmd


def version() -> str:
    """LAMMPS version string of the wheel, e.g. '22 Jul 2025 - Update 4' (as integer date via lmp.version())."""
    lmp = lammps()
    try:
        return str(lmp.version())
    finally:
        lmp.close()
