"""The backend's rows of the ``sts-studio`` command table (keep it a plain list)."""

from __future__ import annotations

from sim.configs import Command

COMMANDS = [
    Command(
        name="bench sensor",
        config="backend.workflows.sensor_bench:SensorBenchConfig",
        run="backend.workflows.sensor_bench:run",
        help="simulated STS: visual/tactile/processing ms per frame and F~ vs K e R^2 over the calibration motions",
        twin=True,
    ),
    Command(
        name="bench deformation",
        config="backend.workflows.deformation_bench:BenchDeformationConfig",
        run="backend.workflows.deformation_bench:run",
        help="the twin's STS marker motion on scripted demos per task against real STS footage",
        twin=True,
    ),
    Command(
        name="bench store",
        config="backend.workflows.store_bench:BenchStoreConfig",
        run="backend.workflows.store_bench:run",
        help="time recording a step and reading an episode in the SQLite store",
    ),
    Command(
        name="bench codecs",
        config="backend.workflows.codec_bench:BenchCodecsConfig",
        run="backend.workflows.codec_bench:run",
        help="size, speed and F~ error of frame codecs on recorded twin episodes",
    ),
    Command(
        name="collect",
        config="backend.workflows.cli:CollectConfig",
        run="backend.workflows.cli:run_collect",
        help="teach N scripted raw demos of a task on the twin and store them as a dataset",
        twin=True,
    ),
    Command(
        name="calibrate",
        config="backend.workflows.cli:CalibrateConfig",
        run="backend.workflows.cli:run_calibrate",
        help="run the autonomous calibration on the twin, fit it and (by default) accept it",
        twin=True,
    ),
    Command(
        name="replay",
        config="backend.workflows.cli:ReplayConfig",
        run="backend.workflows.cli:run_replay",
        help="replay a dataset of raw demos (force-matched or not, with mode labels) into a new dataset",
        twin=True,
    ),
    Command(
        name="variants",
        config="backend.workflows.cli:VariantsConfig",
        run="backend.workflows.cli:run_variants",
        help="re-replay the raw demos behind a dataset as a variant (no_fm, fm, tactile_only, visual_only)",
        twin=True,
    ),
    Command(
        name="experiment replay-fm",
        config="backend.workflows.experiment:ReplayFmConfig",
        run="backend.workflows.experiment:run",
        help="replay success and force error with and without force matching, per task",
        twin=True,
    ),
    Command(
        name="store info",
        config="backend.workflows.store_cli:StoreInfoConfig",
        run="backend.workflows.store_cli:run_info",
        help="what the store file holds: size on disk, free pages, episodes and frames per kind and status",
    ),
    Command(
        name="store purge",
        config="backend.workflows.store_cli:StorePurgeConfig",
        run="backend.workflows.store_cli:run_purge",
        help="remove the steps and frames of deleted episodes for good (lists them without --yes); --vacuum shrinks the file",
    ),
    Command(
        name="store backup",
        config="backend.workflows.store_cli:StoreBackupConfig",
        run="backend.workflows.store_cli:run_backup",
        help="a consistent, compact copy of the store file, safe while the studio runs",
    ),
    Command(
        name="rig check",
        config="backend.rig.check:RigCheckConfig",
        run="backend.rig.check:run",
        help="validate a rig file and connect to its robot, cameras and LED switch",
    ),
    Command(
        name="bench idle",
        config="backend.idle_bench:BenchIdleConfig",
        run="backend.idle_bench:run",
        help="CPU share of an idle studio (nobody watching, nothing recording)",
    ),
    Command(
        name="bench rig",
        config="backend.rig_bench:BenchRigConfig",
        run="backend.rig_bench:run",
        help="time the live rig through the server: stream rate, per-tick cost, command latency",
    ),
]
