"""``auvid tune [worker|collect]``: tune the per-DOF DTCN hyperparameters (Table 5, Figure 11).

* ``auvid tune`` runs every (sampler, DOF, seed) study of ``tune.samplers`` x ``tune.dofs`` x
  ``train.seeds`` to ``tune.n_trials`` in one process (rounds of stacked trials, see
  ``auvid.tuning.runner``), then collects.
* ``auvid tune worker`` joins the same studies from another process or machine (same config and
  storage); it never fails RUNNING trials and never collects.
* ``auvid tune collect`` writes the tables, the tuned hyperparameters and the figures.

The study matrix itself (open, run, collect) is ``auvid.tuning.matrix``.
"""

from __future__ import annotations

import time

from auvid.config import ConfigError


def run(cfg, *subcommands: str) -> None:
    from auvid import progress
    from auvid.tracking.names import redact
    from auvid.tuning import matrix

    mode = subcommands[0] if subcommands else "run"
    if mode not in {"run", "worker", "collect"} or len(subcommands) > 1:
        raise ConfigError(f"auvid tune takes one of: (nothing), worker, collect; got {list(subcommands)}")
    start = time.perf_counter()
    t, model, train = matrix.tune_settings(cfg)
    handles, data_folder = matrix.open_studies(cfg, t, model, train)
    done = []
    if mode != "collect":
        ran = matrix.tune_studies(cfg, t, model, train, handles, data_folder,
                                  worker=(mode == "worker"))
        done.append(f"{ran} trials over {len(handles)} studies in "
                    f"{redact(handles[0].info.get('storage', '')) if handles else '-'}")
    if mode == "collect" or (mode == "run" and not (t.only_dof or t.only_sampler)):
        done.append(matrix.collect(cfg, t, handles))
    progress.summary("tune" if mode == "run" else f"tune {mode}", "; ".join(done), start)
