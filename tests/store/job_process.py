"""Run as a subprocess by test_concurrency.py: a job reporting progress into the store."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from backend import store as st


def main(path: str, job_id: int, updates: int) -> None:
    with st.Store.open(path) as store:
        st.update_job(store, job_id=job_id, status="running", pid=0)
        for i in range(1, updates + 1):
            st.update_job(store, job_id=job_id, progress=i / updates, message=f"step {i}")
        st.update_job(store, job_id=job_id, status="succeeded", result={"updates": updates})


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]))
