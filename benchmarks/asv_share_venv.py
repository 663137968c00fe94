"""Let an asv virtualenv use the project's own ``.venv`` packages (torch, Lightning, numba, ...).

    python benchmarks/asv_share_venv.py VENV        (run by asv, inside the environment it builds)

asv builds every benchmarked commit's auvid as a wheel and installs it, without dependencies, into
its virtualenv under ``.asv/env``; this script, run by ``asv.conf.json``'s ``install_command``
with that environment's interpreter, writes a ``.pth`` file there that appends VENV's
site-packages to ``sys.path``. The environment's own packages (auvid at the commit, asv_runner)
come first; the dependencies are VENV's, the same for every commit, so that two commits'
figures differ by auvid's code only; nothing is downloaded per commit. VENV's editable auvid is
not seen: ``.pth`` files in an appended folder are not processed. VENV must run the same Python
version (``pythons`` in ``asv.conf.json``).
"""

from __future__ import annotations

import sys
import sysconfig
from pathlib import Path

PTH = "auvid-asv-shared-venv.pth"


def main(argv: list[str]) -> int:
    if len(argv) != 1 or argv[0] in ("-h", "--help"):
        print(__doc__, file=sys.stderr)
        return 0 if argv in (["-h"], ["--help"]) else 2
    version = f"python{sys.version_info.major}.{sys.version_info.minor}"
    venv = Path(argv[0]).resolve()
    shared = list(dict.fromkeys(p.resolve() for p in (venv / "lib" / version / "site-packages",
                                                      venv / "lib64" / version / "site-packages")
                                if p.is_dir()))
    if not shared:
        print(f"asv_share_venv: no {version} site-packages under {venv} (make setup builds "
              f".venv; asv.conf.json's pythons must be its version)", file=sys.stderr)
        return 1
    if Path(sys.prefix).resolve() == venv:
        print(f"asv_share_venv: refusing to write into {venv} itself", file=sys.stderr)
        return 1
    here = Path(sysconfig.get_paths()["purelib"])
    (here / PTH).write_text("".join(f"{p}\n" for p in shared))
    print(f"asv_share_venv: {here / PTH} -> {', '.join(map(str, shared))}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
