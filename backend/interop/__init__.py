"""Datasets out of and into the store: LeRobotDataset v3.0, robomimic hdf5, tactile-il.

- :mod:`.lerobot_export` / :mod:`.lerobot_import`: LeRobot v3.0 (layout, features, names
  and units in :mod:`.lerobot_layout`), written with pyarrow and PyAV;
- :mod:`.robomimic`: one robomimic hdf5 file, written with h5py;
- :mod:`.tactile_il`: the authors' tactile-il demonstration folders (import only), read
  through :mod:`.safe_pickle`, which refuses anything but plain data;
- :mod:`.episodes`: a store episode as arrays, the shape every format goes through;
- :mod:`.output`: exports are written beside their name and renamed when complete;
- :mod:`.job`: export and import as jobs (progress, cancel), :mod:`.cli` the commands.

Neither ``lerobot`` nor ``robomimic`` is a dependency: both formats are written from their
published layouts.
"""
