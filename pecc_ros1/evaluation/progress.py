"""The progress bar of the grid's executors (grid.LocalExecutor, cluster.DaskExecutor).

In a module of its own so both executors can name its type: cluster must not import grid (grid
starts a DaskExecutor when a scheduler is given). tqdm is imported only when a bar is shown.
"""
import sys


class ProgressBar(object):
    """tqdm on stderr for an executor's map(), which reports how many units are done (tqdm counts steps);
    it redraws at most every 0.1 s on a terminal, every 30 s into a log file."""

    def __init__(self, total, label):
        # type: (int, str) -> None
        from tqdm import tqdm  # only when a bar is shown: worker processes never need it
        interactive = bool(getattr(sys.stderr, 'isatty', lambda: False)())
        self.bar = tqdm(total=total, desc=label, unit='run', mininterval=0.1 if interactive else 30.0)

    def update(self, done):
        # type: (int) -> None
        self.bar.update(done - self.bar.n)

    def close(self):
        # type: () -> None
        self.bar.close()
