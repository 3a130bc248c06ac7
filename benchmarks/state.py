"""Carry unfinished benchmark cells from one checkout to the next.

Run folders live under ``runs/`` (git-ignored), so a fresh checkout would start every cut cell
again. ``save`` packs what the unfinished cells need to resume into one committed archive,
``benchmarks/state/runs.tgz``: per ISL run folder its config, metrics and latest checkpoint (not
TensorBoard); EA's and OpenES's ``carry.pkl``; the gradient cells' finished seeds. Finished ISL
runs are left out (their records are in the results files), and so is a file over ``--max-mb``
(10 MB: EA's carry at P = 256 holds its whole population, about 25 MB on swimmer); that cell
starts again. ``restore`` unpacks it where it was.

    python -m benchmarks.state save      # before a session ends (after stopping the jobs)
    python -m benchmarks.state restore   # in a new checkout, before resuming the harnesses
"""

from __future__ import annotations

import argparse
import io
import json
import sys
import tarfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ARCHIVE = ROOT / "benchmarks" / "state" / "runs.tgz"


def _unfinished_run(folder: Path) -> bool:
    summary = folder / "summary.json"
    return not summary.is_file() or json.loads(summary.read_text()).get("stopped") != "budget"


def files_to_keep(runs: Path) -> list[Path]:
    """The files that resume every unfinished cell under ``runs``."""
    keep = []
    for config in sorted(runs.rglob("config.json")):
        folder = config.parent
        steps = [p for p in (folder / "checkpoints").glob("*") if p.name.isdigit()]
        if not steps or not (folder / "metrics.jsonl").is_file() or not _unfinished_run(folder):
            continue  # (a folder without metrics is a copy of a checkpoint, not a run: benchmarks.ur3)
        latest = max(steps, key=lambda p: int(p.name))
        keep += [config, folder / "metrics.jsonl"]
        keep += sorted(f for f in latest.rglob("*") if f.is_file())
    keep += sorted(runs.rglob("carry.pkl")) + sorted(runs.rglob("seeds.json"))
    return keep


def save(runs: Path, archive: Path = ARCHIVE, max_bytes: float = 10e6) -> int:
    files = []
    for f in files_to_keep(runs):
        if f.stat().st_size > max_bytes:
            print(f"left out (over {max_bytes / 1e6:g} MB, that cell starts again): {f}")
        else:
            files.append(f)
    archive.parent.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w:gz") as tar:
        for f in files:
            info = tar.gettarinfo(f, arcname=str(f.relative_to(runs.parent)))
            info.mtime, info.uid, info.gid, info.uname, info.gname = 0, 0, 0, "", ""
            with f.open("rb") as fh:
                tar.addfile(info, fh)
    archive.write_bytes(buf.getvalue())
    return len(files)


def restore(runs: Path, archive: Path = ARCHIVE) -> int:
    if not archive.is_file():
        return 0
    with tarfile.open(archive) as tar:
        members = [m for m in tar.getmembers() if m.isfile()]
        for m in members:
            target = (runs.parent / m.name).resolve()
            if runs.resolve() not in target.parents:
                raise ValueError(f"{archive}: {m.name} lies outside {runs}")
            if not target.exists():  # what is here already is newer
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_bytes(tar.extractfile(m).read())
    return len(members)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.state", description=__doc__.splitlines()[0])
    p.add_argument("action", choices=("save", "restore"))
    p.add_argument("--runs", default=str(ROOT / "runs"), help="the harnesses' run folders' parent")
    p.add_argument("--archive", default=str(ARCHIVE))
    p.add_argument("--max-mb", type=float, default=10.0, help="leave out files larger than this")
    args = p.parse_args(argv)
    runs, archive = Path(args.runs), Path(args.archive)
    if args.action == "save":
        n = save(runs, archive, 1e6 * args.max_mb)
        print(f"saved {n} files of unfinished cells to {archive} ({archive.stat().st_size / 1e6:.1f} MB)")
    else:
        n = restore(runs, archive)
        print(f"restored {n} files under {runs}" if n else f"nothing to restore ({archive} absent)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
