"""The torch side of MlpModel: build the network, train it (Adam on the MSE, full batch, cosine-decayed
lr) and hand its layers back as numpy arrays.

Imported only by MlpModel.fit, so nothing on the robot's runtime path imports torch (torch 1.10 API).
It knows nothing of MlpModel: inputs and outputs arrive standardised, layers leave as (weight, bias)
arrays, so mlp.py and this module do not import each other.
"""
import sys
from typing import Any, List, Sequence, Tuple

import numpy as np
import torch
from tqdm import tqdm

# Cosine decay to this fraction of lr: large steps early, fine convergence at the end.
FINAL_LR_FRACTION = 0.01
# One thread: these matrices are tiny, and two threads spin-waiting on a shared 2-core machine made a
# 1.5 s fit take 28 s when another process was busy (measured); one thread is as fast when idle.
TRAINING_THREADS = 1
# The progress bar (stderr) redraws at most this often on a terminal; into a log file far less often.
BAR_INTERVAL_S = 0.1
BAR_INTERVAL_NOT_A_TTY_S = 30.0

Layer = Tuple[np.ndarray, np.ndarray]


def train_layers(inputs, outputs, hidden, activation, epochs, lr, seed, progress=False, label=''):
    # type: (np.ndarray, np.ndarray, Sequence[int], str, int, float, int, bool, str) -> Tuple[List[Layer], float, str]
    """Fit a network on standardised inputs (n x 2) and outputs (n,); returns (layers, final loss, the
    torch version). The thread count is restored afterwards."""
    previous_threads = torch.get_num_threads()
    torch.set_num_threads(TRAINING_THREADS)
    try:
        network, loss_value = _train_network(inputs, outputs, hidden, activation, epochs, lr, seed, progress, label)
    finally:
        torch.set_num_threads(previous_threads)
    return _layers_of(network), loss_value, str(torch.__version__)


def _train_network(inputs, outputs, hidden, activation, epochs, lr, seed, progress, label):
    # type: (np.ndarray, np.ndarray, Sequence[int], str, int, float, int, bool, str) -> Tuple[Any, float]
    """Adam on the MSE of the standardised outputs, full batch; returns (network, final loss)."""
    torch.manual_seed(seed)  # the weights' initialisation; the split uses its own RandomState(seed)
    network = _torch_network(hidden, activation, inputs.shape[1])
    x = torch.from_numpy(inputs)
    y = torch.from_numpy(outputs)
    optimiser = torch.optim.Adam(network.parameters(), lr=lr)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, T_max=int(epochs), eta_min=lr * FINAL_LR_FRACTION)
    interactive = bool(getattr(sys.stderr, 'isatty', lambda: False)())
    bar = tqdm(total=int(epochs), desc=label, unit='epoch', disable=not progress,
               mininterval=BAR_INTERVAL_S if interactive else BAR_INTERVAL_NOT_A_TTY_S)
    loss_value = float('nan')
    for _ in range(int(epochs)):
        optimiser.zero_grad()
        loss = torch.nn.functional.mse_loss(network(x).squeeze(1), y)
        loss.backward()
        optimiser.step()
        schedule.step()
        loss_value = float(loss.item())
        bar.set_postfix_str('loss %.2e' % loss_value, refresh=False)
        bar.update(1)
    bar.close()
    return network, loss_value


def _torch_network(hidden, activation, width):
    # type: (Sequence[int], str, int) -> Any
    layers = []  # type: List[torch.nn.Module]
    for size in hidden:
        layers.append(torch.nn.Linear(width, int(size)))
        layers.append(torch.nn.Tanh() if activation == 'tanh' else torch.nn.ReLU())
        width = int(size)
    layers.append(torch.nn.Linear(width, 1))
    return torch.nn.Sequential(*layers).double()


def _layers_of(network):
    # type: (Any) -> List[Layer]
    return [(m.weight.detach().cpu().numpy().astype(float), m.bias.detach().cpu().numpy().astype(float))
            for m in network if isinstance(m, torch.nn.Linear)]
