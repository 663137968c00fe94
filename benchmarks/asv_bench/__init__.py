"""auvid's speed and memory benchmarks as an asv (airspeed velocity) suite; see ``asv.conf.json``
at the repository root and ``benchmarks/README.md`` for the commands."""
