"""Teach, replay with a mode switch, force matching, and the headless CLI's refusals."""

from __future__ import annotations

import numpy as np
import pytest

from backend import store as st
from backend.workflows.replay import RawDemo, replay_program, switch_step_for
from backend.workflows.service import force_error
from studio.cli import main


def test_teach_records_a_raw_demo_in_tactile_mode(store, raw_demos):
    demo = raw_demos["GlassKnobOpen"]
    assert demo.outcome == "success"
    ep = st.get_episode(store, episode_id=demo.episode_id)
    assert ep.kind == "raw" and ep.status == "complete" and ep.outcome == "success"
    steps = st.get_steps(store, episode_id=demo.episode_id, images=True)
    assert len(steps) == demo.steps > 20
    assert {s.sts_mode for s in steps} == {"tactile"}
    assert any(s.contact for s in steps) and max(s.wrench[2] for s in steps) > 0
    assert steps[0].images["sts"].shape == (120, 212, 3) and steps[0].images["wrist"].shape == (
        120,
        212,
        3,
    )


def test_replay_starts_at_the_raw_demo_start_joints_and_the_switch_lands_on_its_step(
    rig, store, raw_demos
):
    raw = RawDemo.from_store(store, raw_demos["GlassKnobOpen"].episode_id)
    asked = []

    def operator(step: int) -> bool:
        asked.append(step)
        return step == 11

    res = rig.run(replay_program, raw, labels="operator", operator_switch=operator)
    ep = st.get_episode(store, episode_id=res.episode_id)
    assert ep.kind == "replay" and ep.parent_id == raw.episode_id
    np.testing.assert_allclose(ep.start_joints, raw.start_joints, atol=1e-9)
    steps = st.get_steps(store, episode_id=res.episode_id)
    labels = [s.mode_label for s in steps]
    assert res.switch_step == 11 and asked[:12] == list(range(12))
    assert labels[:11] == ["visual"] * 11 and set(labels[11:]) == {"tactile"}
    # the sensor itself switched: the frame of that step is tactile, the one before visual
    assert steps[10].sts_mode == "visual" and steps[11].sts_mode == "tactile"
    assert steps[10].wrench is None and steps[12].wrench is not None


@pytest.mark.parametrize("task", ["GlassKnobOpen", "GlassKnobClose"])
def test_first_contact_labels_come_from_the_raw_demo_at_its_touch(store, raw_demos, task):
    raw = RawDemo.from_store(store, raw_demos[task].episode_id)
    k = switch_step_for("first_contact", raw)
    assert k is not None and raw.contact[k] and not raw.contact[:k].any()
    # the STS flag (no truth in it) comes at most a step after the twin's true first touch,
    # as the paper's demonstrators pressed (within 0.1 s): the first-contact label with it
    steps = st.get_steps(store, episode_id=raw.episode_id)
    touched = next(s.index for s in steps if (s.ground_truth or {}).get("contact"))
    assert 0 <= k - touched <= 1, (k, touched)


@pytest.mark.parametrize("task", ["GlassKnobOpen", "GlassKnobClose"])
def test_force_matched_replay_reproduces_the_demo_force_and_plain_replay_does_not(
    rig, store, raw_demos, calibration_run, task
):
    raw = RawDemo.from_store(store, raw_demos[task].episode_id)
    switch = switch_step_for("first_contact", raw)
    fm = rig.run(replay_program, raw, calibration=calibration_run.calibration, switch_at=switch)
    plain = rig.run(replay_program, raw, switch_at=switch)
    fm_err = force_error(raw.wrench, raw.contact, fm.wrench)
    plain_err = force_error(raw.wrench, raw.contact, plain.wrench)
    print(f"{task}: F~z error force-matched {fm_err:.3f}, plain {plain_err:.3f}")
    assert fm_err < 0.2, fm_err  # DESIGN section 6: within 20 % in contact
    assert plain_err > fm_err + 0.25, (fm_err, plain_err)  # plain: markedly worse
    assert fm.outcome == "success"
    # and, as on the real rig (the paper's section 9), the plain replay slips off the knob
    assert plain.outcome == "failure", plain.reason


def test_a_plain_replay_dataset_keeps_the_failed_replays_when_asked(store, raw_demos, capsys):
    import json

    st.create_dataset(
        store, name="knob-close", episode_ids=[raw_demos["GlassKnobClose"].episode_id]
    )
    data = str(store.path.parent)
    args = ["replay", "knob-close", "--no-fm", "--data", data, "--json"]
    assert main([*args, "--out", "plain"]) == 1  # it slipped: no dataset
    assert "0/1 replays succeeded" in capsys.readouterr().out
    assert main([*args, "--out", "kept", "--keep-failed"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["dataset"] == "kept" and out["success"] == 0 and len(out["dataset_episodes"]) == 1
    kept = st.get_dataset(store, name="kept")
    assert "0 succeeded, 1 failed kept" in kept.description
    (ep_id,) = st.resolve_dataset(store, name="kept")
    assert st.get_episode(store, episode_id=ep_id).outcome == "failure"


def test_cli_refuses_bad_input_with_a_message(tmp_path, capsys):
    with pytest.raises(SystemExit) as err:
        main(["collect", "--task", "GlassKnobSmash", "--data", str(tmp_path)])
    assert err.value.code == 2
    assert "valid tasks: FlatHandleOpen" in capsys.readouterr().err
    with pytest.raises(SystemExit) as err:
        main(["collect", "--demos", "-3", "--data", str(tmp_path)])
    assert err.value.code == 2 and "positive" in capsys.readouterr().err
    with pytest.raises(SystemExit) as err:
        main(["replay", "no-such-dataset", "--data", str(tmp_path)])
    assert err.value.code == 2 and "no-such-dataset" in capsys.readouterr().err
