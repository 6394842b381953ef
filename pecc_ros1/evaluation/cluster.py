"""The grid's runs on a dask.distributed cluster: the executor pecc_evaluate --scheduler uses.

Worlds x seeds x setups grow past what one machine runs in minutes. DaskExecutor has the map() of the
grid's LocalExecutor: the worker context (profile, backends, spec) is scattered to every worker once,
each work unit becomes one task that prepares its worker with that context and runs, and the results
come back in unit order, so the grid is the same whatever worker ran what, or when (every run depends
only on its own seed). A progress bar advances as tasks finish; Ctrl-C keeps the
results that came back (pecc_evaluate writes them, marked partial).

The scheduler is an address (tcp://host:8786, a dask-scheduler started elsewhere, its dask-workers run
from this package's venv with the package on PYTHONPATH) or local:N, a LocalCluster of N one-thread
worker processes started here and closed at the end. dask and distributed are imported only here and
only when --scheduler is given (dev side; the robot never needs them).
"""
import contextlib
import logging
import re
import signal
import threading
from typing import TYPE_CHECKING, Callable, Dict, List, Optional, Sequence, Tuple

from pecc_ros1.evaluation.progress import ProgressBar

if TYPE_CHECKING:  # imported where used: only when --scheduler is given
    from distributed import Client, LocalCluster

LOG = logging.getLogger(__name__)
_LOCAL = re.compile(r'^local:(\d+)$')
_PACKAGE_HINT = ("start dask scheduler and dask worker from this package's venv with the package on PYTHONPATH "
                 "(docs/tools.md, pecc_evaluate, 'On a dask cluster')")


class ClusterError(Exception):
    """The cluster could not be reached, or its workers cannot run the grid (one line for the user)."""


def parse_scheduler(text):
    # type: (str) -> Tuple[Optional[int], Optional[str]]
    """(N, None) for local:N, (None, address) for an address; ValueError for anything else."""
    text = str(text).strip()
    match = _LOCAL.match(text)
    if match:
        workers = int(match.group(1))
        if workers < 1:
            raise ValueError('--scheduler local:N: at least one worker')
        return workers, None
    if text.startswith('local'):
        raise ValueError('--scheduler %r: local:N with N workers, e.g. local:2' % text)
    if not text or ' ' in text:
        raise ValueError('--scheduler %r: an address such as tcp://host:8786, or local:N' % text)
    return None, text


@contextlib.contextmanager
def _sigint_ignored():
    """SIGINT ignored while the block starts processes (in the main thread only, where signals are
    set): Ctrl-C reaches the whole process group, and a LocalCluster worker that took it would print a
    traceback per process, as a pool worker would (grid._pool_worker_init)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _run_unit(context, initializer, function, unit):
    """On a worker: prepare the worker's module state from context (cheap, a few assignments), run."""
    initializer(*context)
    return function(unit)


class DaskExecutor(object):
    """map(function, units, progress) on a dask.distributed cluster (module doc); a context manager."""

    def __init__(self, scheduler, initializer, context):
        # type: (str, Callable, Sequence) -> None
        self.workers, self.address = parse_scheduler(scheduler)
        self.initializer = initializer
        self.context = tuple(context)
        self.cluster = None  # type: Optional[LocalCluster]
        self.client = None  # type: Optional[Client]
        self._context_future = None
        self.interrupted = False  # Ctrl-C stopped a map(): it returned what had finished

    def __enter__(self):
        from distributed import Client, LocalCluster
        logging.getLogger('distributed').setLevel(logging.WARNING)  # its INFO lines would drown the progress bar
        if self.workers is not None:
            with _sigint_ignored():  # the workers inherit it: Ctrl-C is the parent's to handle
                self.cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                                            dashboard_address=':0')
            self.client = Client(self.cluster)
        else:
            try:
                self.client = Client(self.address)
            except (OSError, TimeoutError) as error:
                raise ClusterError('--scheduler %s: no scheduler reached (%s)' % (self.address, error))
        try:
            self.set_context(self.context)
        except Exception as error:
            self.__exit__(None, None, None)
            raise self._worker_error(error, 'sending the grid to the workers')
        return self

    def _worker_error(self, error, doing):
        # type: (BaseException, str) -> BaseException
        """A ClusterError for a scheduler or worker that cannot import the package (it cannot unpickle
        the grid's functions); any other error as it is."""
        text = str(error)
        if isinstance(error, ImportError) or 'No module named' in text or 'deserializ' in text:
            return ClusterError('--scheduler %s: %s failed, the scheduler or a worker cannot import the package '
                                '(%s): %s' % (self.address or 'local', doing, text, _PACKAGE_HINT))
        return error

    def _started(self):
        # type: () -> Client
        """The client of the cluster (map() and set_context() need the executor entered)."""
        if self.client is None:
            raise RuntimeError('DaskExecutor: not started (use it in a with block)')
        return self.client

    def set_context(self, context):
        # type: (Sequence) -> None
        """The worker context of the next map() calls (one cluster can run several grids)."""
        self.context = tuple(context)
        [self._context_future] = self._started().scatter([self.context], broadcast=True, hash=False)

    def __exit__(self, *exc):
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()
        self.client = self.cluster = None
        return False

    def map(self, function, units, progress=None):
        # type: (Callable, Sequence, Optional[ProgressBar]) -> List
        """function over units on the cluster, results in unit order. Ctrl-C cancels the tasks not yet
        finished and returns the results that had come back (in unit order), as LocalExecutor.map does;
        each result is fetched as its task finishes, so what finished is here whatever the workers do
        with the signal."""
        from distributed import as_completed
        client = self._started()
        futures = client.map(_run_unit, [self._context_future] * len(units), [self.initializer] * len(units),
                             [function] * len(units), list(units), pure=False)
        index = dict((future.key, position) for position, future in enumerate(futures))
        done = {}  # type: Dict[int, object]
        try:
            for future, result in as_completed(futures, with_results=True):
                done[index[future.key]] = result
                if progress is not None:
                    progress.update(len(done))
        except KeyboardInterrupt:
            self.interrupted = True
            self._cancel(futures)
        except Exception as error:
            self._cancel(futures)
            raise self._worker_error(error, 'running the grid')
        finally:
            if progress is not None:
                progress.close()
        return [done[position] for position in sorted(done)]

    def _cancel(self, futures):
        # type: (List) -> None
        """Drop the unfinished tasks from the scheduler (a remote cluster would run them on)."""
        try:
            self._started().cancel(futures)
        except Exception:  # the client or the cluster went with the signal: nothing left to cancel
            LOG.debug('cancelling the unfinished tasks failed', exc_info=True)
