"""Restart files: the whole state, its records and its parameters in one netCDF file.

Written atomically (temporary file in the same folder, fsync, rename, fsync of the folder) with
a SHA-256 checksum over every variable and a format version, so a file that was truncated by a
kill or corrupted later is detected on reading (`CheckpointError`) and the caller can fall back
to the previous one. Names: `<dir>/restart_<step:09d>.nc`.
"""
from __future__ import annotations

import glob
import hashlib
import os
import subprocess

import numpy as np
import xarray as xr
import yaml

FORMAT_VERSION = 3   # 2: prescribed fixed orbits and SPH profiles stored; 3: the star's position recorded
PREFIX = "restart_"


class CheckpointError(RuntimeError):
    """A restart file that cannot be used (missing, truncated, corrupted, incompatible)."""


def project_version() -> str:
    """The git commit of the sphcore source (with '-dirty' if modified), or 'unknown'."""
    here = os.path.dirname(os.path.abspath(__file__))
    try:
        commit = subprocess.run(["git", "-C", here, "rev-parse", "--short=12", "HEAD"],
                                capture_output=True, text=True, timeout=5).stdout.strip()
        dirty = subprocess.run(["git", "-C", here, "status", "--porcelain", "--", "."],
                               capture_output=True, text=True, timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    if not commit:
        return "unknown"
    return commit + ("-dirty" if dirty else "")


def _checksum(ds: xr.Dataset) -> str:
    digest = hashlib.sha256()
    for name in sorted(ds.variables):
        arr = np.ascontiguousarray(ds[name].values)
        digest.update(name.encode())
        digest.update(str(arr.dtype).encode())
        digest.update(str(arr.shape).encode())
        digest.update(arr.tobytes())
    for key in sorted(ds.attrs):
        if key != "checksum":
            value = ds.attrs[key]
            value = value if isinstance(value, str) else np.asarray(value).tolist()
            digest.update(f"{key}={value!r}".encode())
    return digest.hexdigest()


def write_atomic(ds: xr.Dataset, path: str) -> None:
    """Write `ds` to `path` so that `path` is either the old file or the complete new one."""
    ds = ds.copy()
    ds.attrs["format_version"] = FORMAT_VERSION
    ds.attrs["checksum"] = _checksum(ds)
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    tmp = os.path.join(folder, f".{os.path.basename(path)}.tmp{os.getpid()}")
    try:
        ds.to_netcdf(tmp, engine="netcdf4")
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    dfd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(dfd)
    finally:
        os.close(dfd)


def read_verified(path: str) -> xr.Dataset:
    """Load a file written by `write_atomic`, checking format version and checksum."""
    try:
        with xr.open_dataset(path, engine="netcdf4") as handle:
            ds = handle.load()
    except FileNotFoundError:
        raise CheckpointError(f"{path}: no such restart file") from None
    except Exception as exc:  # netCDF/HDF5 raise many types for truncated files
        raise CheckpointError(f"{path}: unreadable ({type(exc).__name__}: {exc})") from None
    version = ds.attrs.get("format_version")
    if version != FORMAT_VERSION:
        raise CheckpointError(f"{path}: format version {version!r}, this code reads {FORMAT_VERSION}")
    stored = ds.attrs.get("checksum")
    if stored != _checksum(ds):
        raise CheckpointError(f"{path}: checksum mismatch (file corrupted)")
    return ds


def checkpoint_path(folder: str, step: int) -> str:
    return os.path.join(folder, f"{PREFIX}{step:09d}.nc")


def list_checkpoints(folder: str) -> list[str]:
    """Restart files in `folder`, oldest first."""
    return sorted(glob.glob(os.path.join(folder, f"{PREFIX}*.nc")))


def newest_good_checkpoint(folder: str, log=print):
    """(path, dataset) of the newest restart file that verifies, reporting the bad ones; or None."""
    for path in reversed(list_checkpoints(folder)):
        try:
            return path, read_verified(path)
        except CheckpointError as exc:
            log(f"warning: skipping bad restart file: {exc}")
    return None


def prune_checkpoints(folder: str, keep: int) -> None:
    """Delete all but the newest `keep` restart files."""
    files = list_checkpoints(folder)
    for path in files[:-keep] if keep > 0 else []:
        os.remove(path)


def config_to_attr(cfg: dict) -> str:
    return yaml.safe_dump(cfg, sort_keys=True)


def config_from_attr(text: str) -> dict:
    """The run's configuration stored in a file's `config` attribute, validated again, so that a
    file written before a section or field existed gets its default (e.g. `mfm.enabled: false`
    in a restart file from before the MFM scheme family): the stored values are kept as they are."""
    from .config import validate
    stored = yaml.safe_load(text)
    disc = stored.get("disc") if isinstance(stored, dict) else None
    if isinstance(disc, dict) and "inner_edge" not in disc:   # written before the edge conditions: held
        # annuli at both edges where there were any, their damping zones relaxing to the initial state
        disc.update(inner_edge="held", outer_edge="held", damping_target="initial")
    return validate(stored)
