"""Every workflow has one set of defaults: the ``sts-studio`` options and the HTTP bodies
(rig programs, job configs) of the same workflow default each shared field alike.

The CLI side is the real argparse parser the command table builds; the HTTP side is the
JSON schema the API serves for it (``GET /rig/programs`` serves
``request_model(spec.params)``; a job config omitted key takes the job request's
default, the same model's).
"""

from __future__ import annotations

import argparse
import dataclasses
from typing import Any

import pytest

from backend.api.schemas.requests import request_model
from backend.workflows.programs import PROGRAMS
from backend.workflows.requests import CalibrateRequest, VariantsRequest
from models.request import EvalRequest, TrainRequest
from studio.cli import _resolve, all_commands
from studio.cli_options import add_config_arguments

REQUIRED = object()

#: workflow -> (CLI command, HTTP body, CLI dest -> HTTP field where they are named apart)
WORKFLOWS: dict[str, tuple[str | None, Any, dict[str, str]]] = {
    "calibrate": ("calibrate", PROGRAMS["calibrate"].params, {}),
    "collect": ("collect", PROGRAMS["scripted-demo"].params, {}),
    "replay": ("replay", PROGRAMS["replay"].params, {}),
    "variants": ("variants", VariantsRequest, {}),
    "train": ("train", TrainRequest, {"seeds": "seed"}),
    "evaluate": ("eval", EvalRequest, {}),
    "experiment": ("experiment replay-fm", None, {}),
}


def _plain(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def cli_defaults(command: str) -> tuple[dict[str, Any], type]:
    """dest -> default (REQUIRED for a required option or positional) of a command."""
    (row,) = [c for c in all_commands() if c.name == command]
    config = _resolve(row.config)
    parser = argparse.ArgumentParser()
    add_config_arguments(parser, config)
    out = {}
    for action in parser._actions:
        if action.dest == "help":
            continue
        positional_required = not action.option_strings and action.nargs is None
        required = action.required or positional_required
        out[action.dest] = REQUIRED if required else _plain(action.default)
    return out, config


def http_defaults(request_cls: type) -> dict[str, Any]:
    """field -> default (REQUIRED when the body must give it) of the served JSON schema."""
    schema = request_model(request_cls).model_json_schema()
    required = set(schema.get("required", ()))
    return {
        name: REQUIRED if name in required else prop.get("default")
        for name, prop in schema["properties"].items()
    }


@pytest.mark.parametrize("workflow", sorted(WORKFLOWS))
def test_cli_and_http_defaults_of_a_workflow_are_equal(workflow):
    command, body, renamed = WORKFLOWS[workflow]
    assert command is not None or body is not None
    if command is None:  # offered over HTTP only: the body still has the request's defaults
        fields = {f.name: f for f in dataclasses.fields(body)}
        for name, default in http_defaults(body).items():
            f = fields[name]
            want = REQUIRED if f.default is dataclasses.MISSING else _plain(f.default)
            assert default == want, (workflow, name)
        return
    cli, config = cli_defaults(command)
    if body is None:  # the command line only: its options are its request's fields
        fields = {f.name: f for f in dataclasses.fields(config)}
        for dest, default in cli.items():
            f = fields[dest]
            want = REQUIRED if f.default is dataclasses.MISSING else _plain(f.default)
            assert default == want, (workflow, dest)
        return
    http = http_defaults(body)
    shared = 0
    for dest, default in cli.items():
        name = renamed.get(dest, dest)
        if name not in http:
            continue  # the shell's own option (--data, --json) or another surface's input
        shared += 1
        want = http[name]
        if dest in renamed:  # --seeds: one run per seed; its default is the one seed
            want = [want]
        assert default == want, (
            f"{workflow}: CLI --{dest} defaults to {default!r}, HTTP {name} to {want!r}"
        )
    assert shared >= 2, (workflow, sorted(cli), sorted(http))


def test_calibration_is_accepted_by_default_on_every_surface():
    cli, _ = cli_defaults("calibrate")
    assert cli["accept"] is True
    assert http_defaults(CalibrateRequest)["accept"] is True
    assert PROGRAMS["calibrate"].params is CalibrateRequest
