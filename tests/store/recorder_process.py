"""Run as a subprocess by test_crash.py: record 3 complete episodes, then keep
recording a 4th until killed. Prints ``READY <episode id>`` once the 4th has steps."""

from __future__ import annotations

import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE.parents[1]), str(HERE)]  # the repository and store_helpers

from store_helpers import POSE, record, sts_image, wrist_image  # noqa: E402

from backend import store as st  # noqa: E402


def main(path: str) -> None:
    store = st.Store.open(path)
    for _ in range(3):
        record(store, steps=4)
    ep = st.begin_episode(store, kind="raw", task="GlassKnobOpen")
    i = 0
    while True:
        st.append_step(
            store,
            episode_id=ep.id,
            t=0.1 * i,
            measured_pose=POSE,
            desired_pose=POSE,
            sts_mode="tactile",
            images={"wrist": wrist_image(i), "sts": sts_image(i)},
        )
        i += 1
        if i == 3:
            print(f"READY {ep.id}", flush=True)
        time.sleep(0.002)


if __name__ == "__main__":
    main(sys.argv[1])
