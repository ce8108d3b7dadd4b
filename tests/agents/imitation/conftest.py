"""Imitation tests run torch on one thread (the CI machine is shared)."""

import torch

torch.set_num_threads(1)
