"""The torch side of MlpModel: build the network, train it (Adam on the MSE, full batch, cosine-decayed
lr) and hand its layers back as numpy arrays.

Imported only by MlpModel.fit, so nothing on the robot's runtime path imports torch (torch 1.10 API).
It knows nothing of MlpModel: inputs and outputs arrive standardised, layers leave as (weight, bias)
arrays, so mlp.py and this module do not import each other.
"""
from typing import Any, List, Sequence, Tuple

import numpy as np
import torch

from pecc_ros1.progress import ProgressBar

# Cosine decay to this fraction of lr: large steps early, fine convergence at the end.
FINAL_LR_FRACTION = 0.01
# One thread: these matrices are tiny, and two threads spin-waiting on a shared 2-core machine made a
# 1.5 s fit take 28 s when another process was busy (measured); one thread is as fast when idle.
TRAINING_THREADS = 1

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
    bar = ProgressBar(int(epochs), label) if progress else None
    loss_value = float('nan')
    for epoch in range(int(epochs)):
        optimiser.zero_grad()
        loss = torch.nn.functional.mse_loss(network(x).squeeze(1), y)
        loss.backward()
        optimiser.step()
        schedule.step()
        loss_value = float(loss.item())
        if bar is not None:
            bar.update(epoch + 1, 'loss %.2e' % loss_value)
    if bar is not None:
        bar.close()
    return network, loss_value


def _torch_network(hidden, activation, width):
    # type: (Sequence[int], str, int) -> Any
    layers = []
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
