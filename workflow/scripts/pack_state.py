"""Pack the state of the study's runs into one archive, to continue them on another machine or later.

    python workflow/scripts/pack_state.py OUT.tar.gz [RUN ...]      (default: every run in results/runs)
    tar -xzf OUT.tar.gz                                              (in the workflow's folder: unpack)

For each run: its final state (results/runs/<run>/final.nc) if it has one, and in each of its
restart folders the parameters, the history of its attempts and the newest intact restart file
(the one the run resumes from); with them the runs' logs and benchmark files and the numba
warm-up's flag (the cache itself is rebuilt where it is missing). Nothing else: the
collected files, the figures and the summary are redrawn from these in seconds. tar keeps the
files' times, so after unpacking `snakemake` sees the finished runs as up to date, reruns the
unfinished ones from their restart files, and a changed run (other parameters, hence another
restart folder) starts anew. A final state is the hard link of its newest restart file; the
archive stores it once.
"""
import os
import sys
import tarfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent


def members(root, runs=None):
    """The files to pack, relative to root."""
    from sphcore import io

    run_root = root / "results" / "runs"
    if runs:
        names = runs
    else:
        names = sorted(p.name for p in run_root.iterdir() if p.is_dir()) if run_root.is_dir() else []
    files = []
    for name in names:
        run_dir = run_root / name
        if not run_dir.is_dir():
            raise SystemExit(f"error: RUN: no folder {run_dir}")
        if (run_dir / "final.nc").exists():
            files.append(run_dir / "final.nc")
        for key_dir in sorted((run_dir / "restart").glob("*/")):
            files += [p for p in (key_dir / "params.yaml", key_dir / "history.log") if p.exists()]
            newest = io.newest_good_checkpoint(str(key_dir), log=lambda msg: print(f"{name}: {msg}"))
            if newest:
                files.append(Path(newest[0]))
        for pattern in (f"results/logs/simulate/{name}.log", f"results/benchmarks/simulate/{name}.tsv"):
            files += [p for p in root.glob(pattern)]
    warm = root / "results" / ".numba_warm" / "warm.txt"   # the warm-up flag the run rules take (ancient)
    if warm.exists():
        files.append(warm)
    return [p.relative_to(root) for p in files]


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0].startswith("-"):
        print(__doc__)
        return 2
    out, runs = Path(argv[0]).resolve(), argv[1:]
    files = members(ROOT, runs)
    if not files:
        print("error: nothing to pack (no results/runs/*)", file=sys.stderr)
        return 2
    tmp = out.with_name(out.name + ".tmp")
    with tarfile.open(tmp, "w:gz") as tar:
        for rel in files:
            tar.add(ROOT / rel, arcname=str(rel), recursive=False)
    os.replace(tmp, out)
    print(f"packed {len(files)} files of {len({f.parts[2] for f in files if f.parts[:2] == ('results', 'runs')})} runs into {out} "
          f"({out.stat().st_size / 1e6:.1f} MB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
