"""The episode store: one SQLite file (WAL) under the data folder.

Usage::

    from backend import store as st

    s = st.Store.open_in(data_dir)            # or st.Store.open(path)
    ep = st.begin_episode(s, kind="raw", task="FlatHandleOpen", seed=3)
    st.append_step(s, episode_id=ep.id, t=0.0, measured_pose=p, desired_pose=p,
                   sts_mode="tactile", wrench=f, images={"wrist": rgb, "sts": sts})
    st.finish_episode(s, episode_id=ep.id, outcome="success")
    page = st.list_episodes(s, kind="raw", order="failed_first", limit=20)

Every data function is keyword-only and takes the store first. Errors:
:mod:`backend.store.errors` (NotFound, InvalidValue, Conflict, SchemaTooNew).
"""

from backend.store.calibrations import (
    activate_calibration,
    active_calibration,
    create_calibration,
    get_calibration,
    get_calibration_plot,
    list_calibrations,
    require_active_calibration,
)
from backend.store.corrections import (
    LabelCorrection,
    correct_switch_step,
    effective_switch_step,
    label_corrections,
)
from backend.store.database import DEFAULT_FILE_NAME, Store
from backend.store.datasets import create_dataset, get_dataset, list_datasets, resolve_dataset
from backend.store.episodes import (
    EpisodeFilter,
    annotate_episode,
    delete_episode,
    get_episode,
    list_episodes,
    restore_episode,
)
from backend.store.errors import (
    Conflict,
    DatasetNotFound,
    EpisodeClosed,
    EpisodePurged,
    InvalidValue,
    ModelNotFound,
    NoActiveCalibration,
    NotFound,
    SchemaError,
    SchemaTooNew,
    StoreBusy,
    StoreClosed,
    StoreError,
    StoreFull,
)
from backend.store.export import export_episode
from backend.store.jobs import (
    create_job,
    fail_orphaned_jobs,
    get_job,
    list_jobs,
    request_cancel,
    update_job,
)
from backend.store.maintenance import (
    BACKUPS_FOLDER,
    BackupFile,
    BackupResult,
    PurgeCandidate,
    PurgeResult,
    StoreUsage,
    VacuumResult,
    backup,
    backup_to_data_folder,
    list_backups,
    purge_candidates,
    purge_episodes,
    store_usage,
    vacuum,
)
from backend.store.models import get_model, list_models, register_model
from backend.store.recording import abort_episode, append_step, begin_episode, finish_episode
from backend.store.records import Calibration, Dataset, Episode, Frame, Job, Model, Page, Step
from backend.store.recovery import INTERRUPTED, recover_interrupted
from backend.store.schema import SCHEMA_VERSION
from backend.store.steps import frame_index, get_frame, get_steps

__all__ = [
    "BACKUPS_FOLDER",
    "DEFAULT_FILE_NAME",
    "INTERRUPTED",
    "SCHEMA_VERSION",
    "BackupFile",
    "BackupResult",
    "Calibration",
    "Conflict",
    "Dataset",
    "DatasetNotFound",
    "Episode",
    "EpisodeClosed",
    "EpisodeFilter",
    "EpisodePurged",
    "Frame",
    "InvalidValue",
    "Job",
    "LabelCorrection",
    "Model",
    "ModelNotFound",
    "NoActiveCalibration",
    "NotFound",
    "Page",
    "PurgeCandidate",
    "PurgeResult",
    "SchemaError",
    "SchemaTooNew",
    "Step",
    "Store",
    "StoreBusy",
    "StoreClosed",
    "StoreError",
    "StoreFull",
    "StoreUsage",
    "VacuumResult",
    "abort_episode",
    "activate_calibration",
    "active_calibration",
    "annotate_episode",
    "append_step",
    "backup",
    "backup_to_data_folder",
    "begin_episode",
    "correct_switch_step",
    "create_calibration",
    "create_dataset",
    "create_job",
    "delete_episode",
    "effective_switch_step",
    "export_episode",
    "fail_orphaned_jobs",
    "finish_episode",
    "frame_index",
    "get_calibration",
    "get_calibration_plot",
    "get_dataset",
    "get_episode",
    "get_frame",
    "get_job",
    "get_model",
    "get_steps",
    "label_corrections",
    "list_backups",
    "list_calibrations",
    "list_datasets",
    "list_episodes",
    "list_jobs",
    "list_models",
    "purge_candidates",
    "purge_episodes",
    "recover_interrupted",
    "register_model",
    "request_cancel",
    "require_active_calibration",
    "resolve_dataset",
    "restore_episode",
    "store_usage",
    "update_job",
    "vacuum",
]
