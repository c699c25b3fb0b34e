"""One timed training block as a job would run it: ``python -m models.bench_block PROFILE STEPS``.

Started by :mod:`models.bench_beside` with the job runner's environment; applies the
job's priority and thread counts as a job process does, times ``STEPS`` training steps of
``PROFILE`` on the synthetic bench data and prints one JSON line.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence


def main(argv: Sequence[str] | None = None) -> int:
    from backend.jobs.resources import apply_in_job
    from models.devices import configure_threads

    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) != 2 or not args[1].isdigit():
        print("usage: python -m models.bench_block PROFILE STEPS", file=sys.stderr)
        return 2
    applied = apply_in_job()
    threads = configure_threads()
    from models.bench import bench_profile
    from models.synthetic import make_episodes

    episodes = make_episodes(n_episodes=4, steps=30, width=212, height=120, seed=0)
    result = bench_profile(args[0], int(args[1]), 5, episodes)
    print(json.dumps({**result, "threads": threads, "nice": applied["nice"]}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
