"""Jobs: long work (training, evaluation, dataset variants) in subprocesses (DESIGN.md §2)."""
