"""The twin's uncertain physics: one table of what nobody measured on the real rig.

Each :class:`PhysicsParameter` has a nominal value (what the twin uses), a plausible
range (what a random draw or a sensitivity sweep covers) and the source or reasoning
for both. Values are applied to a live :class:`sim.twin.Twin` (its model's arrays and
its hinge springs) with :func:`apply`; :func:`draw` picks values uniformly within the
ranges from a seed, so an episode can record exactly what it ran with.

The hinge spring's nominal stiffness, 7 Nm/rad, is identified from the paper's reported
behaviour together with a plausibility argument, not measured. The paper reports that
plain (not force-matched) replays slip off in all four tasks while force-matched ones
succeed (its section 9). In the twin (``experiment replay-fm --sweep hinge_stiffness=...``,
the scripted demonstrator of :mod:`sim.demonstrator`) that holds from 6 Nm/rad on: at 4
Nm/rad plain replays of both close tasks succeed, at 6 and 8 they fail in every task while
force-matched ones succeed. A kitchen cabinet's self-closing hinges plausibly pull with
2-4 Nm at closed (two concealed hinges of ~1-2 Nm each), i.e. 6-11 Nm/rad over a 0.35 rad
closing region. 7 Nm/rad is the middle of the twin's 6-8 Nm/rad band and inside that
estimate; from about 11 Nm/rad the scripted demonstrator loses the glass knob. With the
"real-matched" STS optics (the twin's default since session 11; session 12's sweep, 5
demos per task and value) the band is 7-8 Nm/rad: at 6 one plain GlassKnobClose replay
of five still succeeds, and from 9 the force-matched glass-knob opening fails (40 % at 9,
0 % at 10, where one raw demo of five fails too): the door then needs more pull than
the knob's grip gives. 7 stays inside both bands. In
its first version the twin used 4 Nm/rad, because its demonstrator could not open against more
(its pull along the arc was capped near 5 N, below what the spring needs at closed).
Measuring the real cabinet's closing torque (a spring scale on the handle at a few
angles) would replace this identification.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from sim.configs import ConfigError

if TYPE_CHECKING:
    from sim.twin import Twin


def _joints(twin: Twin, names: tuple[str, ...], kind: str) -> list[int]:
    m = twin.model
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in names]
    if kind == "dof":
        return [int(m.jnt_dofadr[i]) for i in ids]
    return [int(i) for i in ids]


def _geom(twin: Twin, name: str) -> int:
    return int(mujoco.mj_name2id(twin.model, mujoco.mjtObj.mjOBJ_GEOM, name))


HINGES = ("hinge_flat", "hinge_knob")


def _set_spring(field: str) -> Callable[[Twin, float], None]:
    def set_(twin: Twin, value: float) -> None:
        twin.doors.spring = dataclasses.replace(twin.doors.spring, **{field: value})

    return set_


def _get_spring(field: str) -> Callable[[Twin], float]:
    return lambda twin: float(getattr(twin.doors.spring, field))


def _set_dof(array: str, joints: tuple[str, ...]) -> Callable[[Twin, float], None]:
    def set_(twin: Twin, value: float) -> None:
        getattr(twin.model, array)[_joints(twin, joints, "dof")] = value

    return set_


def _get_dof(array: str, joints: tuple[str, ...]) -> Callable[[Twin], float]:
    return lambda twin: float(getattr(twin.model, array)[_joints(twin, joints, "dof")[0]])


def _set_stiffness(joints: tuple[str, ...]) -> Callable[[Twin, float], None]:
    def set_(twin: Twin, value: float) -> None:
        twin.model.jnt_stiffness[_joints(twin, joints, "jnt")] = value

    return set_


def _get_stiffness(joints: tuple[str, ...]) -> Callable[[Twin], float]:
    return lambda twin: float(twin.model.jnt_stiffness[_joints(twin, joints, "jnt")[0]])


def _set_friction(geom: str) -> Callable[[Twin, float], None]:
    def set_(twin: Twin, value: float) -> None:
        # MuJoCo gives a contact the larger of its geoms' coefficients; the membrane's is
        # set below every object's, so the object's value is the pair's
        twin.model.geom_friction[_geom(twin, geom), 0] = value

    return set_


def _get_friction(geom: str) -> Callable[[Twin], float]:
    return lambda twin: float(twin.model.geom_friction[_geom(twin, geom), 0])


@dataclass(frozen=True)
class PhysicsParameter:
    """One uncertain parameter: ``nominal`` within [``low``, ``high``] ``unit``; ``source``
    says where the numbers come from."""

    name: str
    unit: str
    nominal: float
    low: float
    high: float
    source: str
    set: Callable[[Twin, float], None] = dataclasses.field(repr=False, compare=False)
    get: Callable[[Twin], float] = dataclasses.field(repr=False, compare=False)
    #: False where the sensor calibration (pressing the locked glass knob door) cannot
    #: depend on it: the hinges' parameters and the handle's friction
    touches_calibration: bool = True

    def check(self, value: float) -> float:
        """``value`` as a float if finite and > 0, else ConfigError."""
        v = float(value)
        if not np.isfinite(v) or v <= 0:
            raise ConfigError(f"{self.name} must be a finite number > 0 {self.unit}, got {value}")
        return v


PHYSICS: dict[str, PhysicsParameter] = {
    p.name: p
    for p in (
        PhysicsParameter(
            "hinge_stiffness", "Nm/rad", 7.0, 3.0, 12.0,
            "identified from the paper's behaviour (plain replays slip in all four tasks, "
            "force-matched ones succeed): the twin shows it at 6-8 Nm/rad (7-8 with the "
            "real-matched optics), not at 4; two "
            "concealed self-closing hinges give 2-4 Nm at closed = 6-11 Nm/rad over 0.35 "
            "rad (estimate); 7 is the middle of 6-8 (module docstring)",
            _set_spring("stiffness"), _get_spring("stiffness"),
            touches_calibration=False,
        ),
        PhysicsParameter(
            "hinge_region", "rad", 0.35, 0.25, 0.5,
            "self-closing concealed hinges pull the last 15-30 degrees shut (estimate)",
            _set_spring("region"), _get_spring("region"),
            touches_calibration=False,
        ),
        PhysicsParameter(
            "hinge_damping", "Nm s/rad", 0.4, 0.2, 0.8,
            "guess: a door let go inside the spring region closes in ~1 s; no soft-close "
            "damper is reported",
            _set_dof("dof_damping", HINGES), _get_dof("dof_damping", HINGES),
            touches_calibration=False,
        ),
        PhysicsParameter(
            "hinge_friction", "Nm", 0.15, 0.05, 0.3,
            "guess: a door let go beyond the spring region stays where it is (paper's "
            "task set-up); a few tenths of a Nm holds a light door",
            _set_dof("dof_frictionloss", HINGES), _get_dof("dof_frictionloss", HINGES),
            touches_calibration=False,
        ),
        PhysicsParameter(
            "handle_friction", "-", 0.8, 0.5, 1.0,
            "silicone gel on brushed metal; the paper's demos slip continuously on it "
            "(sec. 9, fig. 'example sensor data'), so not far above 1",
            _set_friction("flat_handle"), _get_friction("flat_handle"),
            touches_calibration=False,
        ),
        PhysicsParameter(
            "knob_friction", "-", 1.0, 0.7, 1.3,
            "silicone gel on glass, clean and dry: about 1 (tacky gels reach more)",
            _set_friction("glass_knob"), _get_friction("glass_knob"),
        ),
        PhysicsParameter(
            "gel_normal_stiffness", "N/m", 3000.0, 2000.0, 5000.0,
            "the finger's lumped normal stiffness; chosen so a plain replay under the "
            "750 N/m controller reproduces 17-43 % of the demo force (DESIGN sec. 3)",
            _set_stiffness(("sts_pad_z",)), _get_stiffness(("sts_pad_z",)),
        ),
        PhysicsParameter(
            "gel_shear_stiffness", "N/m", 1500.0, 1000.0, 2500.0,
            "the finger's lumped shear stiffness: the membrane's stuck patch (4.5 kN/m at "
            "a 5 mm footprint, 10 kN/m at the glass knob's 11 mm; "
            "sim.sts.config.MEMBRANE_SHEAR_MODULUS) in series with the housing and "
            "gripper mount",
            _set_stiffness(("sts_pad_x", "sts_pad_y")), _get_stiffness(("sts_pad_x", "sts_pad_y")),
        ),
    )
}  # fmt: skip


def parameter(name: str) -> PhysicsParameter:
    """The named parameter; ConfigError listing the valid names."""
    try:
        return PHYSICS[name]
    except KeyError:
        raise ConfigError(
            f"unknown physics parameter {name!r}; valid: {', '.join(PHYSICS)}"
        ) from None


def nominal() -> dict[str, float]:
    """Every parameter at its nominal value."""
    return {name: p.nominal for name, p in PHYSICS.items()}


def apply(twin: Twin, values: Mapping[str, float]) -> dict[str, float]:
    """Set the named parameters on ``twin`` (call between episodes, from its thread);
    returns the values set. Unknown names or bad values raise ConfigError, setting none."""
    checked = {name: parameter(name).check(v) for name, v in values.items()}
    for name, v in checked.items():
        PHYSICS[name].set(twin, v)
    return checked


def current(twin: Twin) -> dict[str, float]:
    """Every parameter's value on ``twin`` now."""
    return {name: p.get(twin) for name, p in PHYSICS.items()}


def draw(seed: int, episode_seed: int = 0) -> dict[str, float]:
    """Values drawn uniformly within each parameter's range, reproducibly from
    (``seed``, ``episode_seed``): the same pair gives the same values."""
    rng = np.random.default_rng([int(seed), int(episode_seed)])
    return {name: float(rng.uniform(p.low, p.high)) for name, p in PHYSICS.items()}


def table() -> str:
    """The domain as a plain-text table (name, nominal, range, unit, source)."""
    lines = [f"{'parameter':<22} {'nominal':>8} {'range':>13} {'unit':<9} source"]
    for p in PHYSICS.values():
        lines.append(
            f"{p.name:<22} {p.nominal:>8g} {f'{p.low:g}-{p.high:g}':>13} {p.unit:<9} {p.source}"
        )
    return "\n".join(lines)


def draw_and_apply(twin: Twin, seed: int | None, episode_seed: int) -> dict | None:
    """For an episode: None (nothing changed) when ``seed`` is None, else draw values
    from (``seed``, ``episode_seed``), apply them and return ``{"seed", "values"}`` to
    record in the episode's settings."""
    if seed is None:
        return None
    return {"seed": int(seed), "values": apply(twin, draw(seed, episode_seed))}
