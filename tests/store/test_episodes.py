"""Listing, labelling, soft delete and restore: what the review panel relies on."""

from __future__ import annotations

import pytest
from store_helpers import record

from backend import store as st


def _make(store: st.Store) -> dict[str, st.Episode]:
    eps = {
        "ok1": record(store, steps=1, images=False, outcome="success"),
        "bad1": record(store, steps=1, images=False, outcome="failure"),
        "unk": record(store, steps=1, images=False, outcome="unknown", task="GlassKnobOpen"),
        "ok2": record(store, steps=1, images=False, outcome="success", task="GlassKnobOpen"),
        "bad2": record(store, steps=1, images=False, outcome="failure", labels=["slip"]),
    }
    eps["replay"] = record(store, steps=1, images=False, kind="replay", parent_id=eps["ok1"].id)
    return eps


def test_filters_and_paging_report_the_full_total(store: st.Store) -> None:
    eps = _make(store)
    page = st.list_episodes(store, limit=2, offset=0)
    assert page.total == 6 and [e.id for e in page.items] == [eps["replay"].id, eps["bad2"].id]
    assert [e.id for e in st.list_episodes(store, limit=2, offset=4).items] == [
        eps["bad1"].id,
        eps["ok1"].id,
    ]
    assert st.list_episodes(store, kind="replay").total == 1
    assert st.list_episodes(store, parent_id=eps["ok1"].id).items[0].id == eps["replay"].id
    assert {e.id for e in st.list_episodes(store, task="GlassKnobOpen").items} == {
        eps["unk"].id,
        eps["ok2"].id,
    }
    assert st.list_episodes(store, outcome="failure").total == 2
    assert [e.id for e in st.list_episodes(store, label="slip").items] == [eps["bad2"].id]
    assert st.list_episodes(store, order="oldest").items[0].id == eps["ok1"].id


def test_failed_first_puts_failures_then_unknown_then_successes(store: st.Store) -> None:
    eps = _make(store)
    order = [e.id for e in st.list_episodes(store, order="failed_first", kind="raw").items]
    assert order == [eps["bad2"].id, eps["bad1"].id, eps["unk"].id, eps["ok2"].id, eps["ok1"].id]


def test_labelling_changes_only_labels(store: st.Store) -> None:
    ep = record(store, steps=2, images=False)
    out = st.annotate_episode(
        store,
        episode_id=ep.id,
        outcome="failure",
        failure_reason="door slammed",
        labels=["slam", "review-me"],
        notes="finger slipped at 4 s",
        review=True,
    )
    assert (out.outcome, out.failure_reason, out.labels) == (
        "failure",
        "door slammed",
        ["slam", "review-me"],
    )
    assert out.notes == "finger slipped at 4 s" and out.review
    out = st.annotate_episode(
        store, episode_id=ep.id, add_labels=["new"], remove_labels=["review-me"]
    )
    assert out.labels == ["slam", "new"]
    assert st.list_episodes(store, review=True).total == 1
    out = st.annotate_episode(store, episode_id=ep.id, outcome="success")
    assert out.failure_reason is None  # a success has no failure reason
    assert out.step_count == 2 and out.created_at == ep.created_at and out.ended_at == ep.ended_at


def test_soft_delete_hides_and_restore_brings_back(store: st.Store) -> None:
    ep = record(store, steps=1, images=False)
    deleted = st.delete_episode(store, episode_id=ep.id, reason="bumped the cabinet")
    assert deleted.status == "deleted" and deleted.deleted_reason == "bumped the cabinet"
    assert st.list_episodes(store).total == 0
    assert st.list_episodes(store, include_deleted=True).total == 1
    assert st.list_episodes(store, status="deleted").items[0].id == ep.id
    assert len(st.get_steps(store, episode_id=ep.id)) == 1  # still in the file
    with pytest.raises(st.Conflict, match="already deleted"):
        st.delete_episode(store, episode_id=ep.id, reason="again")
    restored = st.restore_episode(store, episode_id=ep.id)
    assert restored.status == "complete" and restored.deleted_reason is None
    with pytest.raises(st.Conflict, match="not deleted"):
        st.restore_episode(store, episode_id=ep.id)

    aborted = st.begin_episode(store, kind="raw", task="FlatHandleOpen")
    with pytest.raises(st.Conflict, match="still recording"):
        st.delete_episode(store, episode_id=aborted.id, reason="x")
    st.abort_episode(store, episode_id=aborted.id, reason="operator stop")
    st.delete_episode(store, episode_id=aborted.id, reason="x")
    assert st.restore_episode(store, episode_id=aborted.id).status == "aborted"


@pytest.mark.parametrize(
    ("call", "error", "message"),
    [
        (lambda s: st.list_episodes(s, kind="demo"), st.InvalidValue, "'raw', 'replay'"),
        (lambda s: st.list_episodes(s, order="random"), st.InvalidValue, "'failed_first'"),
        (lambda s: st.list_episodes(s, limit=0), st.InvalidValue, "limit"),
        (lambda s: st.list_episodes(s, colour="red"), st.InvalidValue, "valid: kind"),
        (lambda s: st.get_episode(s, episode_id=123), st.NotFound, "episode 123 not found"),
        (
            lambda s: st.annotate_episode(s, episode_id=1, outcome="meh"),
            st.InvalidValue,
            "'success'",
        ),
        (
            lambda s: st.annotate_episode(s, episode_id=1, labels="slip"),
            st.InvalidValue,
            "list of strings",
        ),
        (
            lambda s: st.annotate_episode(s, episode_id=1, failure_reason="x"),
            st.InvalidValue,
            "only a failure has a reason",
        ),
        (lambda s: st.delete_episode(s, episode_id=1, reason=" "), st.InvalidValue, "say why"),
        (
            lambda s: st.get_frame(s, episode_id=1, index=0, camera="left"),
            st.InvalidValue,
            "'wrist', 'sts'",
        ),
        (lambda s: st.get_frame(s, episode_id=1, index=9, camera="sts"), st.NotFound, "valid 0..0"),
        (
            lambda s: st.append_step(
                s, episode_id=2, t=0, measured_pose=[0] * 6, desired_pose=[0] * 7, sts_mode="visual"
            ),
            st.InvalidValue,
            "measured_pose: has 6 values; expected 7",
        ),
        (
            lambda s: st.append_step(
                s,
                episode_id=2,
                t=0,
                measured_pose=[0] * 7,
                desired_pose=[0] * 7,
                action=[float("nan")] * 6,
                sts_mode="visual",
            ),
            st.InvalidValue,
            "non-finite",
        ),
        (
            lambda s: st.append_step(
                s, episode_id=2, t=0, measured_pose=[0] * 7, desired_pose=[0] * 7, sts_mode="led"
            ),
            st.InvalidValue,
            "'visual', 'tactile'",
        ),
        (
            lambda s: st.append_step(
                s,
                episode_id=2,
                t=0,
                measured_pose=[0] * 7,
                desired_pose=[0] * 7,
                sts_mode="visual",
                images={"sts": [[1]]},
            ),
            st.InvalidValue,
            "numpy uint8 array",
        ),
    ],
)
def test_bad_values_are_refused_with_what_is_valid(store: st.Store, call, error, message) -> None:
    record(store, steps=1, images=True)
    st.begin_episode(store, kind="raw", task="FlatHandleOpen")  # episode 2, recording
    with pytest.raises(error, match=message.replace("(", r"\(").replace(".", r"\.")):
        call(store)
    assert st.get_episode(store, episode_id=2).step_count == 0  # nothing half-written
