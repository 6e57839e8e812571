"""The "sample" session: six scripted demonstrations on a studio's first start."""

from __future__ import annotations

from app.services.core import Core
from app.services.demos import synthesize_into
from app.services.jobs import Job
from app.store import SAMPLE_SESSION, Store

__all__ = ["SAMPLE_COUNT", "first_start", "start_sample"]

#: Demonstrations in the sample session.
SAMPLE_COUNT = 6


def first_start(store: Store) -> bool:
    """An empty store, or one whose only content is an unfinished sample session."""
    if store.counts()["demonstrations"] > 0:
        return False
    names = [s["name"] for s in store.sessions.list()]
    return names in ([], [SAMPLE_SESSION])


def start_sample(st: Core) -> None:
    """Synthesise the sample session in the background ("synth" lane); its progress is
    ``st.sample`` (shown by ``/api/health``)."""
    session_id = st.store.sessions.ensure(SAMPLE_SESSION)
    st.sample.status = "pending"

    def work(job: Job) -> object:
        st.sample.status = "running"

        def report(fraction: float, stage: str) -> None:
            job.report(fraction, stage)
            st.sample.progress = fraction

        try:
            result = synthesize_into(
                st, session_id, SAMPLE_COUNT, 0, 100.0, report=report, stop=job.stop_event
            )
        except BaseException as exc:
            st.sample.status, st.sample.error = "failed", f"{type(exc).__name__}: {exc}"
            raise
        st.sample.demos = len(result["demo_ids"])
        st.sample.status = "done" if st.sample.demos == SAMPLE_COUNT else "failed"
        return result

    st.jobs.submit("synth", work, ref={"session_id": session_id, "sample": True})
