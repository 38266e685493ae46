"""Metadata sidecar ``<out>.meta.json``: spec, versions, times, seed policy."""

from __future__ import annotations

import json
import os
import platform
import sys
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from selftrig import _env, _json

__all__ = ["meta_path_for", "package_versions", "update_meta", "utc_now"]

_PACKAGES = ("selftrig", "numpy", "scipy")


def utc_now() -> str:
    """Current time as an ISO-8601 UTC string with seconds precision."""
    return datetime.now(UTC).isoformat(timespec="seconds")


def package_versions(packages: tuple[str, ...] = _PACKAGES) -> dict[str, str]:
    """Installed versions of ``packages`` plus the Python version ("absent" if missing)."""
    return _env.package_versions(packages)


def meta_path_for(out_path: Path) -> Path:
    """The sidecar path of a records file: ``<out>.meta.json``."""
    return out_path.with_name(out_path.name + ".meta.json")


def update_meta(path: Path, spec: dict[str, Any], run: dict[str, Any], *, run_index: int | None,
                manifest: dict[str, Any] | None = None) -> int:
    """Create or update the sidecar atomically and return the index of ``run`` in ``runs``.

    The spec and the manifest are written on creation and kept on resume (a resume must not
    rewrite the history of what was asked; a sidecar of an older version without a manifest
    gets one); every invocation of :func:`run_campaign` appends one ``runs`` entry,
    which is replaced in place when ``run_index`` is given (the end-of-run update).
    """
    if path.exists():
        doc = json.loads(path.read_text(encoding="utf-8"))
    else:
        doc = {
            "format": "selftrig-campaign/1",
            "created": run.get("started", utc_now()),
            "spec": spec,
            "seed_policy": spec.get("seed_policy", ""),
            "runs": [],
        }
    if manifest is not None:
        doc.setdefault("manifest", manifest)
    runs = doc.setdefault("runs", [])
    if run_index is None:
        runs.append(run)
        run_index = len(runs) - 1
    else:
        runs[run_index] = run
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    tmp.write_text(_json.dumps(doc, indent=1), encoding="utf-8")
    with open(tmp, "rb") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    return run_index


def host_info() -> dict[str, Any]:
    """Machine description for the metadata (no user names or environment variables)."""
    return {
        "node": platform.node(),
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpu_count": os.cpu_count(),
        "argv0": Path(sys.argv[0]).name if sys.argv and sys.argv[0] else "",
    }
