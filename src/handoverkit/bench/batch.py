"""The batch runner is handoverkit/batch.py: learning runs its data generation through it too, and
learning may not import bench. Commands, scripts and tests import it by this name as well."""
from handoverkit.batch import BACKENDS, WorkerDied, note, run_batch

__all__ = ["BACKENDS", "WorkerDied", "note", "run_batch"]
